#include "tdaher/nodes/run_id.h"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <random>
#include <stdexcept>

namespace tdaher::nodes {

std::uint64_t default_run_id(const std::string& run) {
  std::uint64_t h = 14695981039346656037ull;
  for (const unsigned char ch : run) h = (h ^ ch) * 1099511628211ull;
  return h == 0 ? 1 : h;
}

std::uint64_t new_run_id() {
  std::random_device rd;
  std::uint64_t id = 0;
  while (id == 0) id = (static_cast<std::uint64_t>(rd()) << 32) ^ rd();
  return id;
}

std::string run_id_text(std::uint64_t id) {
  char buf[17];
  std::snprintf(buf, sizeof(buf), "%016llx", static_cast<unsigned long long>(id));
  return buf;
}

std::uint64_t parse_run_id(const std::string& text) {
  const bool hex = !text.empty() && text.size() <= 16 &&
                   std::all_of(text.begin(), text.end(), [](unsigned char c) { return std::isxdigit(c) != 0; });
  const std::uint64_t id = hex ? std::stoull(text, nullptr, 16) : 0;
  if (id == 0) throw std::invalid_argument("run id '" + text + "' is not 1 to 16 hex digits other than 0");
  return id;
}

}  // namespace tdaher::nodes
