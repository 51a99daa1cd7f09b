tdaher_add_test(config_test SOURCES config_test.cc LIBS tdaher::config)
target_compile_definitions(config_test PRIVATE TDAHER_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")
