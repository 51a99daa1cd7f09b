# actor: rollout workers (exploration noise, policy inference).
# Its parameter struct alone (exploration.h), for config/ to embed without linking the library.
add_library(tdaher_actor_params INTERFACE)
target_include_directories(tdaher_actor_params INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
add_library(tdaher_actor src/rollout_worker.cc)
add_library(tdaher::actor ALIAS tdaher_actor)
target_include_directories(tdaher_actor PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(tdaher_actor PUBLIC tdaher::envs tdaher::learner tdaher::replay PRIVATE tdaher_warnings)
