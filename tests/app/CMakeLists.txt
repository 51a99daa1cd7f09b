# Runs the real `tdaher` binary and checks what it prints and how it exits.
tdaher_add_test(cli_test SOURCES cli_test.cc LIBS nlohmann_json::nlohmann_json)
add_dependencies(cli_test tdaher)
target_compile_definitions(cli_test PRIVATE TDAHER_BINARY="$<TARGET_FILE:tdaher>"
  TDAHER_DOCS_DIR="${PROJECT_SOURCE_DIR}/docs" TDAHER_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
