// tdaher: DDPG + HER + transformed data augmentation on the MuJoCo Fetch tasks.
#include <cstdio>
#include <exception>

#include <CLI/CLI.hpp>

#include "commands.h"

int main(int argc, char** argv) {
  CLI::App app{
      "tdaher: DDPG + Hindsight Experience Replay + transformed data augmentation\n"
      "on the MuJoCo Fetch tasks (Reach, Push, Slide, PickAndPlace)."};
  app.set_version_flag("--version", std::string("tdaher ") + TDAHER_VERSION);
  app.require_subcommand(1);
  tdaher::app::add_envs_commands(app);
  tdaher::app::add_train_commands(app);
  tdaher::app::add_node_commands(app);
  tdaher::app::add_monitor_command(app);
  tdaher::app::add_render_command(app);
  tdaher::app::add_plot_command(app);
  tdaher::app::add_export_command(app);
  tdaher::app::add_security_command(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "tdaher: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
