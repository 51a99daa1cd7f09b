// `tdaher monitor`: a live table of a distributed run's nodes from their NodeStatus reports, and
// the latest test success; `--once --json` prints one snapshot for scripts.
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "commands.h"
#include "tdaher/launch/stop_signals.h"
#include "tdaher/config/config.h"
#include "tdaher/dds/dds.h"
#include "tdaher/nodes/heartbeat.h"
#include "tdaher/nodes/monitor.h"
#include "tdaher/nodes/run_id.h"

namespace tdaher::app {
namespace {

using nodes::Monitor;
using Clock = std::chrono::steady_clock;

struct MonitorArgs {
  std::string config_path, run, run_dir;
  std::vector<std::string> overrides;
  int actors = 0;
  bool once = false, json = false;
  double wait_s = 5, interval_s = 1;
};

// What to watch, resolved from --config/--run or --run-dir.
struct Target {
  config::RunConfig config;
  std::string run;
  std::string run_dir;  // empty with --config
};

Target resolve(const MonitorArgs& a) {
  namespace fs = std::filesystem;
  Target t;
  if (!a.run_dir.empty()) {
    if (!fs::is_directory(a.run_dir)) throw std::runtime_error("--run-dir '" + a.run_dir + "' is not a directory");
    const fs::path config = fs::path(a.run_dir) / "config.yaml";
    if (!fs::exists(config)) {
      throw std::runtime_error("no run at '" + a.run_dir + "': " + config.string() +
                               " is missing (the learner writes it when the run starts)");
    }
    t.config = config::load(config.string(), a.overrides);
    t.run = a.run.empty() ? recorded_run_name(a.run_dir, t.config) : a.run;
    t.run_dir = a.run_dir;
    return t;
  }
  if (a.config_path.empty()) throw std::runtime_error("tdaher monitor needs --config C --run NAME, or --run-dir DIR");
  if (a.run.empty())
    throw std::runtime_error("--run NAME is needed with --config (the run name `tdaher train` printed)");
  t.config = config::load(a.config_path, a.overrides);
  t.run = a.run;
  return t;
}

// The last row of RUN_DIR/progress.csv: a test success to show before the monitor sees an eval
// round (EvalResults are volatile, one round per epoch).
std::optional<std::map<std::string, std::string>> last_progress_row(const std::string& run_dir) {
  if (run_dir.empty()) return std::nullopt;
  std::ifstream in(std::filesystem::path(run_dir) / "progress.csv");
  std::string header, line, last;
  if (!std::getline(in, header)) return std::nullopt;
  while (std::getline(in, line)) {
    if (!line.empty()) last = line;
  }
  if (last.empty()) return std::nullopt;
  std::map<std::string, std::string> row;
  std::istringstream names(header), values(last);
  for (std::string name, value; std::getline(names, name, ',') && std::getline(values, value, ',');) row[name] = value;
  if (!row.count("epoch") || !row.count("test_success_rate")) return std::nullopt;
  return row;
}

std::string utc_now() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof(buf), "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

nlohmann::json test_json(const Monitor::Snapshot& s, const Target& t) {
  if (s.test) {
    const auto& x = *s.test;
    return {{"source", "eval"},
            {"round", x.round},
            {"epoch", x.epoch},
            {"policy_version", x.policy_version},
            {"success_rate", x.success_rate},
            {"mean_return", x.mean_return},
            {"actors", x.actors},
            {"episodes", x.episodes},
            {"complete", x.complete},
            {"age_s", x.age_s}};
  }
  if (const auto row = last_progress_row(t.run_dir)) {
    nlohmann::json j{{"source", "progress.csv"}};
    try {
      j["epoch"] = std::stoi(row->at("epoch"));
      j["success_rate"] = std::stod(row->at("test_success_rate"));
      if (row->count("env_steps")) j["env_steps"] = std::stoll(row->at("env_steps"));
    } catch (const std::exception&) {
      return nullptr;  // a row being written
    }
    return j;
  }
  return nullptr;
}

nlohmann::json snapshot_json(const Monitor::Snapshot& s, const Target& t) {
  nlohmann::json nodes = nlohmann::json::array();
  for (const auto& n : s.nodes) {
    const auto& st = n.status;
    nodes.push_back({{"role", st.role},
                     {"host", st.host},
                     {"pid", st.pid},
                     {"state", nodes::node_state_text(st)},
                     {"episodes_per_s", st.episodes_per_s},
                     {"env_steps_per_s", st.env_steps_per_s},
                     {"updates_per_s", st.updates_per_s},
                     {"buffer_size", st.buffer_size},
                     {"epsilon", st.epsilon},
                     {"weight_version", st.weight_version},
                     {"policy_lag", st.policy_lag},
                     {"run_id", nodes::run_id_text(st.run_id)},
                     {"dropped", st.dropped},
                     {"dropped_foreign", st.dropped_foreign},
                     {"dropped_invalid", st.dropped_invalid},
                     {"dropped_unexpected", st.dropped_unexpected},
                     {"actor_id", st.actor_id},
                     {"actor_workers", st.actor_workers},
                     {"restarts", st.restarts},
                     {"episodes", st.episodes},
                     {"sim_warnings", st.sim_warnings},
                     {"heartbeat_age_s", n.heartbeat_age_s},
                     {"stale", n.stale},
                     {"reports", n.reports},
                     {"timestamp_ns", st.timestamp_ns}});
  }
  return {{"run", s.run},
          {"vendor", dds::vendor_name(s.vendor)},
          {"domain", s.domain_id},
          {"time", utc_now()},
          {"latest_test", test_json(s, t)},
          {"ignored", s.ignored},
          {"nodes", std::move(nodes)}};
}

// Numbers a role does not report print as "-" (its NodeStatus sends 0 there).
bool reports(const std::string& role, const char* field) {
  const std::string f = field;
  if (role == "replay") return f == "episodes_per_s" || f == "steps" || f == "buffer" || f == "epsilon";
  if (role == "learner") return f == "updates" || f == "version";
  if (role == "actor") return f == "episodes_per_s" || f == "steps" || f == "version" || f == "lag";
  return true;
}

std::string cell(const std::string& role, const char* field, const char* fmt, double value) {
  if (!reports(role, field)) return "-";
  char buf[32];
  std::snprintf(buf, sizeof(buf), fmt, value);
  return buf;
}

std::string test_line(const nlohmann::json& test) {
  char buf[256];
  if (test.is_null()) return "latest test success: none yet (actors report at each epoch's end)";
  if (test["source"] == "eval") {
    std::snprintf(
        buf, sizeof(buf), "latest test success: %.3f  (epoch %d, weights v%u, %d actor%s%s, %d episodes, %.0f s ago)",
        test["success_rate"].get<double>(), test["epoch"].get<int>(), test["policy_version"].get<unsigned>(),
        test["actors"].get<int>(), test["actors"].get<int>() == 1 ? "" : "s",
        test["complete"].get<bool>() ? ", complete" : "", test["episodes"].get<int>(), test["age_s"].get<double>());
  } else {
    std::snprintf(buf, sizeof(buf), "latest test success: %.3f  (epoch %d, from progress.csv)",
                  test["success_rate"].get<double>(), test["epoch"].get<int>());
  }
  return buf;
}

std::string render_table(const Monitor::Snapshot& s, const nlohmann::json& j) {
  std::map<std::string, int> roles;
  std::size_t host_w = 4, state_w = 5;
  for (const auto& n : s.nodes) {
    roles[n.status.role] += 1;
    host_w = std::max(host_w, n.status.host.size());
    state_w = std::max(state_w, nodes::node_state_text(n.status).size());
  }
  std::ostringstream out;
  out << "tdaher monitor: run " << s.run << " on " << dds::vendor_name(s.vendor) << " domain " << s.domain_id << "  "
      << j["time"].get<std::string>() << "\n";
  // "10 nodes: 1 replay, 1 learner, 8 actors"
  std::vector<std::string> parts;
  for (const char* r : {"replay", "learner", "actor"}) {
    if (roles.count(r)) parts.push_back(std::to_string(roles[r]) + " " + r + (roles[r] > 1 ? "s" : ""));
  }
  for (const auto& [r, k] : roles) {
    if (r != "replay" && r != "learner" && r != "actor") parts.push_back(std::to_string(k) + " " + r);
  }
  out << s.nodes.size() << " nodes" << (parts.empty() ? "" : ":");
  for (std::size_t i = 0; i < parts.size(); ++i) out << (i ? ", " : " ") << parts[i];
  out << "\n" << test_line(j["latest_test"]) << "\n";
  std::uint64_t sim_warnings = 0;
  for (const auto& n : s.nodes) sim_warnings += n.status.sim_warnings;
  if (sim_warnings > 0) {
    out << "WARNING: MuJoCo reported " << sim_warnings << " simulation warnings in the actors' envs (an unstable "
        << "simulation; see the actors' logs)\n";
  }
  std::set<std::uint64_t> run_ids;
  std::uint64_t foreign = 0, invalid = 0, unexpected = 0;
  for (const auto& n : s.nodes) {
    run_ids.insert(n.status.run_id);
    foreign += n.status.dropped_foreign;
    invalid += n.status.dropped_invalid;
    unexpected += n.status.dropped_unexpected;
  }
  if (run_ids.size() > 1) {
    out << "WARNING: nodes of " << run_ids.size() << " run instances report under this run name (two runs of one "
        << "name on this domain?); each drops the other's messages\n";
  }
  if (foreign + invalid + unexpected > 0) {
    out << "Dropped messages: " << foreign << " of another run instance, " << invalid << " malformed or implausible, "
        << unexpected << " not from this run's state (unknown actor, unpublished version, excess credits)\n";
  }
  out << "\n";
  char line[512];
  const int hw = static_cast<int>(host_w), sw = static_cast<int>(state_w);
  // EPISODES/S and EPISODES count episodes; TDA_EPS is the participation factor epsilon; LAG is how
  // many weight versions an actor's policy is behind the newest it has seen.
  std::snprintf(line, sizeof(line), "%-8s %-7s %-*s %8s %8s  %-*s %10s %9s %8s %7s %9s %7s %6s %4s %8s  %s\n", "ROLE",
                "ACTOR", hw, "HOST", "PID", "RESTARTS", sw, "STATE", "EPISODES/S", "EPISODES", "STEPS/S", "UPD/S",
                "BUFFER", "TDA_EPS", "WVER", "LAG", "DROPPED", "HEARTBEAT");
  out << line;
  for (const auto& n : s.nodes) {
    const auto& st = n.status;
    const std::string& r = st.role;
    char beat[48], actor[24] = "-";
    std::snprintf(beat, sizeof(beat), "%.1f s ago%s", n.heartbeat_age_s, n.stale ? "  STALE" : "");
    if (st.actor_id >= 0 && st.actor_workers > 1) {
      std::snprintf(actor, sizeof(actor), "%d-%lld", st.actor_id,
                    static_cast<long long>(st.actor_id) + st.actor_workers - 1);
    } else if (st.actor_id >= 0) {
      std::snprintf(actor, sizeof(actor), "%d", st.actor_id);
    }
    std::snprintf(line, sizeof(line), "%-8s %-7s %-*s %8u %8u  %-*s %10s %9llu %8s %7s %9s %7s %6s %4s %8llu  %s\n",
                  r.c_str(), actor, hw, st.host.c_str(), st.pid, st.restarts, sw, nodes::node_state_text(st).c_str(),
                  cell(r, "episodes_per_s", "%.1f", st.episodes_per_s).c_str(),
                  static_cast<unsigned long long>(st.episodes), cell(r, "steps", "%.0f", st.env_steps_per_s).c_str(),
                  cell(r, "updates", "%.1f", st.updates_per_s).c_str(),
                  cell(r, "buffer", "%.0f", static_cast<double>(st.buffer_size)).c_str(),
                  cell(r, "epsilon", "%.3f", st.epsilon).c_str(), cell(r, "version", "%.0f", st.weight_version).c_str(),
                  cell(r, "lag", "%.0f", st.policy_lag).c_str(), static_cast<unsigned long long>(st.dropped), beat);
    out << line;
  }
  if (s.nodes.empty()) out << "(no node of this run seen yet)\n";
  return out.str();
}

void print(const Monitor::Snapshot& s, const Target& t, bool json, bool live, bool tty) {
  const nlohmann::json j = snapshot_json(s, t);
  if (json) {
    std::cout << (live ? j.dump() : j.dump(2)) << "\n";  // live: one object per line
  } else if (tty && live) {
    std::cout << "\033[H\033[2J" << render_table(s, j) << "\n(Ctrl-C to quit)\n";
  } else {
    std::cout << render_table(s, j) << (live ? "\n" : "");
  }
  std::cout.flush();
}

// Polls until `until` or a stop signal.
void collect(Monitor& m, Clock::time_point until) {
  using std::chrono::milliseconds;
  while (!launch::stop_requested().load()) {
    const auto left = std::chrono::duration_cast<milliseconds>(until - Clock::now());
    if (left <= milliseconds(0)) return;
    m.poll(std::min(left, milliseconds(100)));
  }
}

Clock::duration seconds(double s) {
  return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
}

void run_once(Monitor& m, const Target& t, const MonitorArgs& a) {
  collect(m, Clock::now() + seconds(a.wait_s));
  // nodes discovered but not yet heard from (each reports about once a second): a moment more
  const auto extra = Clock::now() + std::chrono::seconds(2);
  while (!launch::stop_requested().load() && m.matched_writers() > m.nodes_seen() && Clock::now() < extra) {
    m.poll(std::chrono::milliseconds(100));
  }
  const Monitor::Snapshot s = m.snapshot();
  if (s.nodes.empty()) {
    char msg[512];
    std::snprintf(msg, sizeof(msg),
                  "no node of run '%s' reported on %s domain %d within %.3g s: is the run going, and are the run "
                  "name, dds.vendor and dds.domain_id the run's (%zu status writers matched)?",
                  t.run.c_str(), t.config.dds.vendor.c_str(), t.config.dds.domain_id, a.wait_s, m.matched_writers());
    throw std::runtime_error(msg);
  }
  print(s, t, a.json, false, false);
}

void run_live(Monitor& m, const Target& t, const MonitorArgs& a) {
  const bool tty = ::isatty(STDOUT_FILENO) == 1;
  auto next = Clock::now() + seconds(std::min(a.interval_s, 1.0));  // the first view once discovery had a moment
  while (!launch::stop_requested().load()) {
    collect(m, next);
    if (launch::stop_requested().load()) break;
    print(m.snapshot(), t, a.json, true, tty);
    next += seconds(a.interval_s);
  }
}

void run_monitor(const MonitorArgs& a) {
  const Target t = resolve(a);
  launch::stop_on_signals();  // SIGINT/SIGTERM end the loop; the Monitor's DDS entities go with it
  Monitor m({t.config, t.run, a.actors});
  if (a.once) {
    run_once(m, t, a);
  } else {
    run_live(m, t, a);
  }
}

}  // namespace

void add_monitor_command(CLI::App& app) {
  auto a = std::make_shared<MonitorArgs>();
  auto* cmd = app.add_subcommand(
      "monitor",
      "Live view of a distributed run: every node's role, actor id, host, pid, restarts, state, episodes (per s "
      "and in all), rates, buffer, TDA epsilon, weight version and lag, drops and heartbeat (from NodeStatus over "
      "DDS), and the latest test success");
  auto* config =
      cmd->add_option("--config", a->config_path, "The run's YAML config (with --run)")->check(CLI::ExistingFile);
  cmd->add_option(
      "--run", a->run,
      "Run name (as `tdaher train` printed it); default with --run-dir: the name DIR/config.yaml records (dds.run)");
  cmd->add_option("--run-dir", a->run_dir, "The run's folder: reads DIR/config.yaml (resolved, as the run wrote it)")
      ->excludes(config);
  cmd->add_option("--set", a->overrides,
                  "Override a config key, e.g. dds.domain_id=3 or dds.vendor=cyclonedds (repeatable)");
  cmd->add_option("--actors", a->actors,
                  "The run's actor workers: report only complete rounds, those the first train.n_actors of them "
                  "reported (default: the latest round seen)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_flag("--once", a->once, "Collect for --wait seconds, print one snapshot and exit (1 if no node reported)");
  cmd->add_flag("--json", a->json, "Print JSON: one object with a `nodes` list (live: one object per line)");
  cmd->add_option("--wait", a->wait_s,
                  "--once: seconds to listen, and up to 2 s more for nodes discovered but not yet heard from "
                  "(discovery can take one 3 s announcement period, then a node reports about once a second)")
      ->check(CLI::Range(0.1, 86400.0))
      ->capture_default_str();
  cmd->add_option("--interval", a->interval_s, "Live: seconds between refreshes")
      ->check(CLI::Range(0.1, 86400.0))
      ->capture_default_str();
  cmd->footer(
      "Joins the run's DDS domain read-only (same dds.vendor and dds.domain_id as the run) and publishes nothing.\n"
      "A node is STALE after 5 s without a report; reports and eval results sent before the monitor joined are not\n"
      "seen, so with --run-dir the test success comes from progress.csv until the next eval round.\n"
      "Examples:\n"
      "  tdaher monitor --run-dir runs/reach\n"
      "  tdaher monitor --config config/fetch_reach.yaml --run reach --set dds.domain_id=3 --once --json");
  cmd->callback([a] { run_monitor(*a); });
}

}  // namespace tdaher::app
