// The config loader on arbitrary YAML, and on arbitrary `--set` lines when the input starts with
// a 0 byte. Holds: a rejected input is a ConfigError (the message names the problem), never a
// crash; an accepted config writes YAML that loads back to the same values.
#include <unistd.h>

#include <cstdint>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "fuzz_util.h"
#include "tdaher/config/config.h"

namespace {

std::string temp_file() {
  static const std::string path = "/tmp/tdaher_fuzz_config_" + std::to_string(::getpid()) + ".yaml";
  return path;
}

void check_round_trip(const tdaher::config::RunConfig& c) {
  { std::ofstream(temp_file(), std::ios::trunc) << tdaher::config::to_yaml(c); }
  const tdaher::config::RunConfig again = tdaher::config::load(temp_file());
  FUZZ_CHECK(tdaher::config::field_values(again) == tdaher::config::field_values(c));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    if (!text.empty() && text[0] == '\0') {
      std::vector<std::string> lines;
      std::stringstream in(text.substr(1));
      for (std::string line; std::getline(in, line);) lines.push_back(line);
      check_round_trip(tdaher::config::from_overrides(lines));
    } else {
      { std::ofstream(temp_file(), std::ios::trunc | std::ios::binary) << text; }
      check_round_trip(tdaher::config::load(temp_file()));
    }
  } catch (const tdaher::config::ConfigError&) {
  }
  return 0;
}
