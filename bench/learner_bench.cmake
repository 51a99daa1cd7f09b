# learner_bench: DDPG updates/s at FetchPush sizes, against Eigen's GEMM throughput on the same
# layer shapes, so the learner's fraction of the machine's GEMM limit can be read off.
add_executable(learner_bench ${CMAKE_CURRENT_SOURCE_DIR}/learner_bench.cc)
target_link_libraries(learner_bench PRIVATE tdaher::learner benchmark::benchmark tdaher_warnings
                      tdaher_eigen_gcc12_workaround)
