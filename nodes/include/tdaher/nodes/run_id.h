#pragma once

#include <cstdint>
#include <string>

namespace tdaher::nodes {

// The run instance id (every message's run_id). `tdaher train` draws a new one per run and hands
// it to its nodes (--run-id), so that a second run of the same name on the domain, or a program
// that writes our messages without reading the run's, is told apart and dropped. Nodes started
// by hand without --run-id use default_run_id(run), so that a cluster's nodes agree by default.
std::uint64_t default_run_id(const std::string& run);  // FNV-1a of the name
std::uint64_t new_run_id();                            // random, never 0
std::string run_id_text(std::uint64_t id);             // 16 hex digits
// 1 to 16 hex digits, not 0; throws std::invalid_argument saying what is wrong.
std::uint64_t parse_run_id(const std::string& text);

}  // namespace tdaher::nodes
