// The sub-commands of `tdaher`, each registered on the CLI11 app by one function.
#pragma once

#include <CLI/CLI.hpp>

namespace tdaher::app {

// `tdaher envs` and `tdaher rollout`.
void add_envs_commands(CLI::App& app);
// `tdaher train`, `tdaher eval` and `tdaher config`.
void add_train_commands(CLI::App& app);

}  // namespace tdaher::app
