add_executable(replay_bench ${CMAKE_CURRENT_LIST_DIR}/replay_bench.cc)
target_link_libraries(replay_bench PRIVATE tdaher::replay benchmark::benchmark tdaher_warnings)
