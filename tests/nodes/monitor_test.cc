// The monitor: in one process, NodeStatus and EvalResult from real DDS writers become one entry
// per node and the latest test success (domain 110); end to end, `tdaher monitor --once --json`
// lists the replay, the learner and every actor of a running `tdaher train` with live pids, over
// Fast DDS (8 actors, domain 111) and Cyclone DDS (2 actors, --run-dir, domain 112); and the
// command's bad input gets a clear error.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fcntl.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "dds_test_util.h"
#include "node_test_util.h"
#include "tdaher/nodes/heartbeat.h"
#include "tdaher/nodes/monitor.h"
#include "tdaher/nodes/participant.h"
#include "tdaher/nodes/run_id.h"

namespace tdaher::nodes {
namespace {

using namespace std::chrono_literals;
using test::eventually;
using Clock = std::chrono::steady_clock;

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

dds::NodeStatus status(const std::string& run, const std::string& role, std::uint32_t pid) {
  dds::NodeStatus s;
  s.run = run;
  s.role = role;
  s.host = "hostA";
  s.pid = pid;
  s.state = dds::NodeState::kRunning;
  s.timestamp_ns = now_ns();
  return s;
}

dds::EvalResult eval(const std::string& run, std::uint32_t actor, std::uint32_t version, float success) {
  return dds::EvalResult{run, default_run_id(run), actor, version, 10, success, -5.0f * (1 - success)};
}

// ---- in process

TEST(MonitorTest, KeepsOneEntryPerNodeFlagsStaleOnesAndTracksTheLatestTestSuccess) {
  constexpr int kDomain = 110;
  const std::string run = dds::test::unique_run("monitor");
  const auto cfg =
      config::from_overrides({"task=FetchReach", "dds.domain_id=110", "train.cycles_per_epoch=10", "train.n_actors=2"});
  Monitor latest({cfg, run, 0});    // the latest round seen
  Monitor complete({cfg, run, 2});  // complete rounds of 2 actors only
  {
    dds::Participant p(participant_options(cfg, run));
    dds::Participant other(participant_options(cfg, run + "_other"));  // another run, same domain
    auto statuses = p.writer<dds::NodeStatus>();
    auto evals = p.writer<dds::EvalResult>();
    auto other_statuses = other.writer<dds::NodeStatus>();
    ASSERT_TRUE(statuses.wait_for_matched(2, dds::test::kMatchTimeout));
    ASSERT_TRUE(evals.wait_for_matched(2, dds::test::kMatchTimeout));
    const auto poll_both = [&] {
      latest.poll(20ms);
      complete.poll(0ms);
    };

    // five nodes, written out of order; another run's reports on either topic are not shown
    auto replay = status(run, "replay", 100);
    replay.buffer_size = 12345;
    replay.epsilon = 0.75f;
    replay.episodes_per_s = 16;
    replay.env_steps_per_s = 800;
    auto learner = status(run, "learner", 200);
    learner.updates_per_s = 61.5;
    learner.weight_version = 42;
    auto a303 = status(run, "actor", 303), a301 = status(run, "actor", 301), a302 = status(run, "actor", 302);
    a301.policy_lag = 2;
    a301.weight_version = 40;
    a301.dropped = 7;
    for (const auto& s : {a303, learner, a301, replay, a302}) ASSERT_TRUE(statuses.write(s));
    ASSERT_TRUE(statuses.write(status(run + "_other", "actor", 999)));        // foreign run name on our topic
    ASSERT_TRUE(other_statuses.write(status(run + "_other", "actor", 998)));  // another run's topic
    ASSERT_TRUE(eventually(
        [&] {
          poll_both();
          return latest.snapshot().ignored >= 1 && latest.snapshot().nodes.size() >= 5;
        },
        5s));

    auto snap = latest.snapshot();
    EXPECT_EQ(snap.run, run);
    EXPECT_EQ(snap.domain_id, kDomain);
    EXPECT_EQ(snap.ignored, 1u);
    ASSERT_EQ(snap.nodes.size(), 5u);
    const std::vector<std::pair<std::string, std::uint32_t>> order = {
        {"replay", 100}, {"learner", 200}, {"actor", 301}, {"actor", 302}, {"actor", 303}};
    for (std::size_t i = 0; i < order.size(); ++i) {
      EXPECT_EQ(snap.nodes[i].status.role, order[i].first) << i;
      EXPECT_EQ(snap.nodes[i].status.pid, order[i].second) << i;
      EXPECT_EQ(snap.nodes[i].status.host, "hostA");
      EXPECT_EQ(snap.nodes[i].reports, 1u);
      EXPECT_FALSE(snap.nodes[i].stale);
      EXPECT_GE(snap.nodes[i].heartbeat_age_s, 0.0);
      EXPECT_LT(snap.nodes[i].heartbeat_age_s, 5.0);
    }
    EXPECT_EQ(snap.nodes[0].status, replay);
    EXPECT_EQ(snap.nodes[1].status, learner);
    EXPECT_EQ(snap.nodes[2].status, a301);
    EXPECT_FALSE(snap.test.has_value());

    // a node's next report replaces its last one
    a301.state = dds::NodeState::kPaused;
    a301.policy_lag = 0;
    ASSERT_TRUE(statuses.write(a301));
    ASSERT_TRUE(eventually(
        [&] {
          poll_both();
          return latest.snapshot().nodes[2].reports == 2;
        },
        5s));
    snap = latest.snapshot();
    EXPECT_EQ(snap.nodes.size(), 5u);
    EXPECT_EQ(node_state_text(snap.nodes[2].status), "paused");
    EXPECT_EQ(node_state_text(snap.nodes[0].status), "serving");
    EXPECT_EQ(node_state_text(snap.nodes[1].status), "training");
    EXPECT_EQ(snap.nodes[2].status.policy_lag, 0u);

    // stale after 5 s without a report: aged by the snapshot's clock
    const auto received = snap.nodes[2].received;
    auto later = latest.snapshot(received + 4900ms);
    EXPECT_FALSE(later.nodes[2].stale);
    later = latest.snapshot(received + 5100ms);
    EXPECT_TRUE(later.nodes[2].stale);
    EXPECT_TRUE(later.nodes[4].stale);  // actor 303 reported before 301's second report
    EXPECT_NEAR(later.nodes[2].heartbeat_age_s, 5.1, 1e-6);

    // eval round 1 (versions 10..19 with 10 cycles per epoch), then round 2
    ASSERT_TRUE(evals.write(eval(run, 0, 10, 0.5f)));
    ASSERT_TRUE(evals.write(eval(run + "_other", 1, 10, 0.0f)));  // another run: not counted
    ASSERT_TRUE(eventually(
        [&] {
          poll_both();
          return latest.snapshot().test.has_value();
        },
        5s));
    EXPECT_FALSE(complete.snapshot().test.has_value());  // 1 of 2 actors
    ASSERT_TRUE(evals.write(eval(run, 1, 11, 1.0f)));
    ASSERT_TRUE(eventually(
        [&] {
          poll_both();
          return complete.snapshot().test.has_value();
        },
        5s));
    for (const Monitor* m : {&latest, &complete}) {
      const auto t = *m->snapshot().test;
      EXPECT_EQ(t.round, 1);
      EXPECT_EQ(t.epoch, 0);
      EXPECT_EQ(t.policy_version, 10u);
      EXPECT_EQ(t.actors, 2);
      EXPECT_EQ(t.episodes, 20);
      EXPECT_DOUBLE_EQ(t.success_rate, 0.75);
      EXPECT_EQ(t.complete, m == &complete);
    }
    ASSERT_TRUE(evals.write(eval(run, 0, 20, 0.9f)));
    ASSERT_TRUE(evals.write(eval(run, 0, 20, 0.1f)));  // a restarted actor's repeat: not counted
    ASSERT_TRUE(evals.write(eval(run, 2, 12, 0.0f)));  // late for round 1: the view stays on round 2
    ASSERT_TRUE(eventually(
        [&] {
          poll_both();
          return latest.snapshot().test->round == 2;
        },
        5s));
    std::this_thread::sleep_for(300ms);
    poll_both();
    auto t = *latest.snapshot().test;
    EXPECT_EQ(t.round, 2);
    EXPECT_EQ(t.actors, 1);
    EXPECT_NEAR(t.success_rate, 0.9, 1e-6);
    EXPECT_EQ(complete.snapshot().test->round, 1);  // round 2 has 1 of 2 actors
    ASSERT_TRUE(evals.write(eval(run, 1, 21, 0.7f)));
    ASSERT_TRUE(eventually(
        [&] {
          poll_both();
          return complete.snapshot().test->round == 2;
        },
        5s));
    t = *complete.snapshot().test;
    EXPECT_TRUE(t.complete);
    EXPECT_EQ(t.actors, 2);
    EXPECT_NEAR(t.success_rate, 0.8, 1e-6);
    EXPECT_EQ(latest.snapshot().ignored, 2u);  // the foreign status and the foreign eval
  }
  dds::test::remove_leftover_shm(kDomain);
}

// ---- end to end

struct Output {
  bool finished = false;
  int status = 0;
  std::string out, err;
};

pid_t spawn(const std::vector<std::string>& args, const std::string& out, const std::string& err) {
  const pid_t pid = fork();
  if (pid != 0) return pid;
  dup2(::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644), 1);
  dup2(::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644), 2);
  std::vector<char*> argv = {const_cast<char*>(TDAHER_BINARY)};
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  execv(TDAHER_BINARY, argv.data());
  _exit(127);
}

// Waits for `pid` up to `timeout`; past it SIGKILLs it (finished stays false).
bool wait_bounded(pid_t pid, int& status, std::chrono::seconds timeout) {
  const auto end = Clock::now() + timeout;
  while (Clock::now() < end) {
    if (waitpid(pid, &status, WNOHANG) == pid) return true;
    std::this_thread::sleep_for(50ms);
  }
  ::kill(pid, SIGKILL);
  waitpid(pid, &status, 0);
  return false;
}

// `tdaher ARGS`, stdout and stderr apart, bounded.
Output tdaher(const std::vector<std::string>& args, const std::string& scratch, std::chrono::seconds timeout = 60s) {
  Output o;
  const pid_t pid = spawn(args, scratch + ".stdout", scratch + ".stderr");
  o.finished = wait_bounded(pid, o.status, timeout);
  o.out = read_file(scratch + ".stdout");
  o.err = read_file(scratch + ".stderr");
  std::filesystem::remove(scratch + ".stdout");
  std::filesystem::remove(scratch + ".stderr");
  return o;
}

std::vector<pid_t> children_of(pid_t pid) {
  std::vector<pid_t> out;
  std::istringstream list(read_file("/proc/" + std::to_string(pid) + "/task/" + std::to_string(pid) + "/children"));
  for (pid_t child; list >> child;) out.push_back(child);
  return out;
}

bool alive(pid_t pid) { return ::kill(pid, 0) == 0 || errno != ESRCH; }

// Starts `tdaher train` with `actors` actor processes, waits for its first progress row, runs
// `tdaher monitor ARGS --once --json` and checks the snapshot lists the replay, the learner and
// every actor with live child pids; then stops the run with SIGTERM and checks nothing is left.
void check_monitor_on_a_running_train(const std::string& vendor, int domain, int actors, bool by_run_dir) {
  const std::string run = dds::test::unique_run("monitor_" + vendor);
  // A dir not named after the run (and with a '.'): `monitor --run-dir` must take the run name
  // from the dir's config.yaml, not from the dir's name.
  const std::string dir = (std::filesystem::temp_directory_path() / ("dir." + run)).string();
  std::filesystem::remove_all(dir);
  const std::string set_domain = "dds.domain_id=" + std::to_string(domain), set_vendor = "dds.vendor=" + vendor;
  pid_t train = -1;
  struct Cleanup {  // however the test ends
    pid_t& train;
    std::string dir;
    int domain;
    ~Cleanup() {
      if (train > 0) {
        int st = 0;
        ::kill(train, SIGTERM);
        wait_bounded(train, st, 30s);
      }
      tdaher::dds::test::remove_leftover_shm(domain);
      std::filesystem::remove_all(dir);
      std::filesystem::remove(dir + ".out");
      std::filesystem::remove(dir + ".err");
    }
  } cleanup{train, dir, domain};
  // the budget only bounds a run the test fails to stop; SIGTERM ends it well before
  train = spawn({"train", "--config", TDAHER_CONFIG_DIR "/fetch_reach.yaml", "--actors", std::to_string(actors),
                 "--run", run, "--run-dir", dir, "--set", set_domain, "--set", set_vendor, "--set", "train.epochs=1000",
                 "--set", "train.max_env_steps=1000000"},
                dir + ".out", dir + ".err");
  ASSERT_GT(train, 0);
  const auto start = Clock::now();
  int status = 0;
  const bool started = eventually(
      [&] {
        const std::string csv = read_file(dir + "/progress.csv");
        return std::count(csv.begin(), csv.end(), '\n') >= 2 || waitpid(train, &status, WNOHANG) == train;
      },
      120s);
  const auto logs = [&] { return read_file(dir + ".out") + read_file(dir + ".err"); };
  ASSERT_TRUE(started) << "no progress row within 120 s\n" << logs();
  ASSERT_EQ(waitpid(train, &status, WNOHANG), 0) << "train ended early\n" << logs();
  const double first_row_s = std::chrono::duration<double>(Clock::now() - start).count();

  std::vector<std::string> args = {"monitor"};
  if (by_run_dir) {
    args.insert(args.end(), {"--run-dir", dir});  // config.yaml holds the vendor and domain
  } else {
    args.insert(args.end(), {"--config", TDAHER_CONFIG_DIR "/fetch_reach.yaml", "--run", run, "--set", set_domain,
                             "--set", set_vendor});
  }
  args.insert(args.end(), {"--once", "--json"});
  const auto t0 = Clock::now();
  const Output mon = tdaher(args, dir + ".monitor");
  const double monitor_s = std::chrono::duration<double>(Clock::now() - t0).count();
  const std::vector<pid_t> children = children_of(train);
  ASSERT_TRUE(mon.finished) << mon.err;
  ASSERT_TRUE(WIFEXITED(mon.status) && WEXITSTATUS(mon.status) == 0) << mon.out << mon.err;
  nlohmann::json j;
  ASSERT_NO_THROW(j = nlohmann::json::parse(mon.out)) << mon.out;

  EXPECT_EQ(j["run"], run);
  EXPECT_EQ(j["vendor"], vendor);
  EXPECT_EQ(j["domain"], domain);
  ASSERT_TRUE(j["nodes"].is_array()) << mon.out;
  std::map<std::string, int> roles;
  std::set<pid_t> pids;
  for (const auto& n : j["nodes"]) {
    roles[n["role"].get<std::string>()] += 1;
    const auto pid = n["pid"].get<pid_t>();
    pids.insert(pid);
    EXPECT_EQ(n["host"], host_name()) << n;
    EXPECT_NE(std::find(children.begin(), children.end(), pid), children.end()) << "not a child of train: " << n;
    EXPECT_TRUE(alive(pid)) << n;
    EXPECT_FALSE(n["stale"].get<bool>()) << n;
    const std::string state = n["state"].get<std::string>();
    EXPECT_TRUE(state == "serving" || state == "throttling" || state == "training" || state == "collecting" ||
                state == "paused")
        << n;
    EXPECT_EQ(n["sim_warnings"].get<std::uint64_t>(), 0u) << "FetchReach's simulation is stable: " << n;
    EXPECT_LT(n["heartbeat_age_s"].get<double>(), 5.0) << n;
  }
  EXPECT_EQ(roles["replay"], 1) << mon.out;
  EXPECT_EQ(roles["learner"], 1) << mon.out;
  EXPECT_EQ(roles["actor"], actors) << mon.out;
  std::set<int> actor_ids;  // one process per actor id, none restarted, non-actors without an id
  for (const auto& n : j["nodes"]) {
    EXPECT_EQ(n["restarts"], 0) << n;
    if (n["role"] == "actor") {
      actor_ids.insert(n["actor_id"].get<int>());
      EXPECT_EQ(n["actor_workers"], 1) << n;
    } else {
      EXPECT_EQ(n["actor_id"], -1) << n;
    }
  }
  EXPECT_EQ(actor_ids.size(), static_cast<std::size_t>(actors)) << mon.out;
  EXPECT_EQ(*actor_ids.begin(), 0) << mon.out;
  EXPECT_EQ(*actor_ids.rbegin(), actors - 1) << mon.out;
  EXPECT_EQ(j["nodes"].size(), static_cast<std::size_t>(actors + 2)) << mon.out;
  EXPECT_EQ(pids.size(), j["nodes"].size());
  if (by_run_dir) {  // an eval round or, before the monitor saw one, progress.csv's last row
    ASSERT_TRUE(j["latest_test"].is_object()) << mon.out;
    EXPECT_GE(j["latest_test"]["success_rate"].get<double>(), 0.0);
  }

  // SIGTERM ends the run: train exits, every node with it
  ::kill(train, SIGTERM);
  const bool exited = wait_bounded(train, status, 30s);
  train = -1;
  ASSERT_TRUE(exited) << "train still running 30 s after SIGTERM\n" << logs();
  EXPECT_TRUE(WIFEXITED(status)) << logs();
  EXPECT_EQ(WEXITSTATUS(status), 0) << logs();
  for (const pid_t c : children) EXPECT_FALSE(alive(c)) << "child " << c << " outlived train";
  std::printf("%s: first progress row after %.1f s; monitor --once --json took %.1f s and listed %zu nodes\n",
              vendor.c_str(), first_row_s, monitor_s, j["nodes"].size());
}

TEST(MonitorTest, OnceJsonListsReplayLearnerAndEightActorsOfARunningTrain) {
  check_monitor_on_a_running_train("fastdds", 111, 8, false);
}

TEST(MonitorTest, OnceJsonWorksWithCycloneDdsAndARunDir) {
  check_monitor_on_a_running_train("cyclonedds", 112, 2, true);
}

TEST(MonitorTest, BadRunDirOrNoNodeGivesAClearError) {
  const std::string scratch = (std::filesystem::temp_directory_path() / dds::test::unique_run("monitor_cli")).string();
  const Output missing = tdaher({"monitor", "--run-dir", scratch + "_nowhere", "--once"}, scratch);
  EXPECT_EQ(WEXITSTATUS(missing.status), 1);
  EXPECT_NE(missing.err.find("--run-dir '" + scratch + "_nowhere' is not a directory"), std::string::npos)
      << missing.err;

  std::filesystem::create_directories(scratch);
  const Output empty = tdaher({"monitor", "--run-dir", scratch, "--once"}, scratch);
  EXPECT_EQ(WEXITSTATUS(empty.status), 1);
  EXPECT_NE(empty.err.find("config.yaml is missing"), std::string::npos) << empty.err;
  std::filesystem::remove_all(scratch);

  const Output no_run = tdaher({"monitor", "--config", TDAHER_CONFIG_DIR "/fetch_reach.yaml", "--once"}, scratch);
  EXPECT_NE(WEXITSTATUS(no_run.status), 0);
  EXPECT_NE(no_run.err.find("--run NAME is needed"), std::string::npos) << no_run.err;

  // nobody runs this one: a non-zero exit naming the run, vendor and domain
  const Output nobody = tdaher({"monitor", "--config", TDAHER_CONFIG_DIR "/fetch_reach.yaml", "--run", "nobody_here",
                                "--set", "dds.domain_id=110", "--once", "--json", "--wait", "1"},
                               scratch);
  EXPECT_TRUE(nobody.finished);
  EXPECT_EQ(WEXITSTATUS(nobody.status), 1);
  EXPECT_TRUE(nobody.out.empty()) << nobody.out;
  EXPECT_NE(nobody.err.find("no node of run 'nobody_here' reported on fastdds domain 110 within 1 s"),
            std::string::npos)
      << nobody.err;

  const Output help = tdaher({"monitor", "--help"}, scratch);
  EXPECT_EQ(WEXITSTATUS(help.status), 0);
  for (const char* word : {"--once", "--json", "--run-dir", "--interval", "--wait", "STALE"}) {
    EXPECT_NE(help.out.find(word), std::string::npos) << word << "\n" << help.out;
  }
  dds::test::remove_leftover_shm(110);
}

}  // namespace
}  // namespace tdaher::nodes
