# config: the typed, validated run configuration (YAML files live beside it in config/*.yaml).
add_library(tdaher_config src/config.cc)
add_library(tdaher::config ALIAS tdaher_config)
target_include_directories(tdaher_config PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(tdaher_config PRIVATE yaml-cpp tdaher_warnings)
