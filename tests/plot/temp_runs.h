// A temporary folder of progress.csv files and run dirs for the plot tests, removed afterwards.
#pragma once

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "tdaher/config/config.h"

namespace tdaher::plot::test {

// "epoch,env_steps,wall_s,test_success_rate" and one row per success value: epoch k at
// (k + 1) * 1000 env steps and 10 (k + 1) + seconds_offset seconds.
inline std::string progress_csv(const std::vector<double>& success, double seconds_offset = 0) {
  std::string out = "epoch,env_steps,wall_s,test_success_rate\n";
  for (std::size_t k = 0; k < success.size(); ++k) {
    out += std::to_string(k) + "," + std::to_string((k + 1) * 1000) + "," +
           std::to_string(10.0 * static_cast<double>(k + 1) + seconds_offset) + "," + std::to_string(success[k]) + "\n";
  }
  return out;
}

class TempRuns {
 public:
  TempRuns()
      : root_(std::filesystem::temp_directory_path() /
              ("tdaher_plot_test_" + std::to_string(::getpid()) + "_" + std::to_string(counter_++))) {
    std::filesystem::create_directories(root_);
  }
  ~TempRuns() { std::filesystem::remove_all(root_); }
  TempRuns(const TempRuns&) = delete;
  TempRuns& operator=(const TempRuns&) = delete;

  std::string path(const std::string& name) const { return (root_ / name).string(); }

  // Writes `text` to root/name (folders created) and returns its path.
  std::string file(const std::string& name, const std::string& text) const {
    const auto p = root_ / name;
    std::filesystem::create_directories(p.parent_path());
    std::ofstream(p, std::ios::binary) << text;
    return p.string();
  }

  // A run dir as `tdaher train` writes it: config.yaml (the defaults with `overrides`) and
  // progress.csv (`csv`). Returns the dir.
  std::string run_dir(const std::string& name, const std::vector<std::string>& overrides,
                      const std::string& csv) const {
    file(name + "/config.yaml", config::to_yaml(config::from_overrides(overrides)));
    file(name + "/progress.csv", csv);
    return path(name);
  }

 private:
  static inline int counter_ = 0;
  std::filesystem::path root_;
};

}  // namespace tdaher::plot::test
