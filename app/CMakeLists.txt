# app: the `tdaher` command.
add_executable(tdaher main.cc envs_commands.cc train_commands.cc nodes_commands.cc monitor_command.cc render_command.cc plot_command.cc security_command.cc export_command.cc)
target_link_libraries(tdaher PRIVATE tdaher::envs tdaher::experiment tdaher::train tdaher::nodes tdaher::launch tdaher::console tdaher::render tdaher::plot tdaher::policy_export CLI11::CLI11 nlohmann_json::nlohmann_json tdaher_warnings)
target_compile_definitions(tdaher PRIVATE TDAHER_VERSION="${PROJECT_VERSION}")
install(TARGETS tdaher RUNTIME DESTINATION bin)
