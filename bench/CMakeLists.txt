# Throughput benchmarks (Google Benchmark); figures and commands go to docs/results/.
find_package(benchmark REQUIRED)
foreach(name envs_bench learner_bench replay_bench)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${name}.cmake)
    include(${CMAKE_CURRENT_SOURCE_DIR}/${name}.cmake)
  endif()
endforeach()
