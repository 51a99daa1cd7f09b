# envs: the four Fetch tasks on MuJoCo 2.2, their MJCF assets, observation layouts and rewards.
add_library(tdaher_envs
  src/fetch_env.cc
  src/reward.cc
  src/rotations.cc
  src/scripted.cc
  src/tasks.cc)
add_library(tdaher::envs ALIAS tdaher_envs)
target_include_directories(tdaher_envs PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(tdaher_envs PUBLIC mujoco::mujoco tdaher::util PRIVATE tdaher::paths tdaher_warnings)
target_compile_definitions(tdaher_envs PRIVATE
  TDAHER_SOURCE_ASSET_DIR="${CMAKE_CURRENT_SOURCE_DIR}/assets/fetch")
