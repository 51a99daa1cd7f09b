# replay: the episode store and the HER sampler (the replay node joins them with the wire later).
add_library(tdaher_replay src/episode_store.cc src/her_sampler.cc)
add_library(tdaher::replay ALIAS tdaher_replay)
target_include_directories(tdaher_replay PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(tdaher_replay PUBLIC tdaher::envs PRIVATE tdaher_warnings)
