# Runs the real `tdaher` binary and checks what it prints and how it exits.
tdaher_add_test(cli_test FAST_DDS SOURCES cli_test.cc LIBS nlohmann_json::nlohmann_json)
add_dependencies(cli_test tdaher)
target_compile_definitions(cli_test PRIVATE TDAHER_BINARY="$<TARGET_FILE:tdaher>"
  TDAHER_DOCS_DIR="${PROJECT_SOURCE_DIR}/docs" TDAHER_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The live monitor in a real terminal (tmux), with an actor killed and restarted (domain 114).
add_test(NAME MonitorInTmux COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/monitor_tmux_test.sh $<TARGET_FILE:tdaher>
         ${PROJECT_SOURCE_DIR}/config/fetch_reach.yaml 114)
set_tests_properties(MonitorInTmux PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)

# The live progress line of `train --inproc` in a real terminal (tmux), none when piped.
add_test(NAME ProgressLineInTmux COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/progress_tmux_test.sh $<TARGET_FILE:tdaher>
         ${PROJECT_SOURCE_DIR}/config/fetch_reach.yaml)
set_tests_properties(ProgressLineInTmux PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
if(TDAHER_FAST_DDS_TEST_ENV)
  set_tests_properties(MonitorInTmux PROPERTIES ${TDAHER_FAST_DDS_TEST_ENV})
endif()
