# config: the typed, validated run configuration (YAML files live beside it in config/*.yaml).
add_library(tdaher_config src/config.cc)
add_library(tdaher::config ALIAS tdaher_config)
target_include_directories(tdaher_config PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# The run config embeds the parts' own parameter structs (header-only, no dependencies of their own).
target_link_libraries(tdaher_config PUBLIC tdaher_actor_params tdaher_augment_params tdaher_learner_params PRIVATE yaml-cpp tdaher_warnings)
