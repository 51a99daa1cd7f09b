add_executable(envs_bench ${CMAKE_CURRENT_LIST_DIR}/envs_bench.cc)
target_link_libraries(envs_bench PRIVATE tdaher::envs benchmark::benchmark tdaher_warnings)
