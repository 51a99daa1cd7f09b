tdaher_add_test(envs_test
  SOURCES fetch_env_test.cc reward_test.cc layout_test.cc scripted_test.cc
  LIBS tdaher::envs)
target_compile_definitions(envs_test PRIVATE
  TDAHER_TEST_ASSET_DIR="${PROJECT_SOURCE_DIR}/envs/assets/fetch")
