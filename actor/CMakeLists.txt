# actor: rollout workers (exploration noise, policy inference).
add_library(tdaher_actor src/rollout_worker.cc)
add_library(tdaher::actor ALIAS tdaher_actor)
target_include_directories(tdaher_actor PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(tdaher_actor PUBLIC tdaher::envs tdaher::learner tdaher::replay PRIVATE tdaher_warnings)
