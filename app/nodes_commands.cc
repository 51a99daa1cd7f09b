// The distributed nodes as sub-commands, and `tdaher train` running them under a supervisor.
#include <unistd.h>

#include <atomic>
#include <cctype>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

#include "commands.h"
#include "tdaher/config/config.h"
#include "tdaher/dds/dds.h"
#include "tdaher/experiment/actor_count.h"
#include "tdaher/experiment/builders.h"
#include "tdaher/experiment/run_folder.h"
#include "tdaher/experiment/schedule.h"
#include "tdaher/launch/stop_signals.h"
#include "tdaher/launch/supervisor.h"
#include "tdaher/learner/ddpg_config.h"
#include "tdaher/nodes/actor_node.h"
#include "tdaher/nodes/learner_node.h"
#include "tdaher/nodes/monitor.h"
#include "tdaher/nodes/participant.h"
#include "tdaher/nodes/replay_node.h"
#include "tdaher/nodes/run_id.h"

namespace tdaher::app {
namespace {

struct NodeArgs {
  std::string config_path;
  std::vector<std::string> overrides;
  std::string run;
  std::string run_id;
  std::string identity;
  int actors = 1;
};

void add_common(CLI::App* cmd, NodeArgs& a) {
  cmd->add_option("--config", a.config_path, "YAML run config")->required()->check(CLI::ExistingFile);
  cmd->add_option("--run", a.run, "Run name: DDS topic prefix, carried by every message")->required();
  cmd->add_option("--run-id", a.run_id,
                  "Run instance id, 1-16 hex digits, the same on every node of the run (tdaher train draws one per "
                  "run); messages of another are dropped. Default: derived from --run");
  cmd->add_option("--identity", a.identity,
                  "With dds.security: the certificate this node proves, dds.security.dir/IDENTITY.pem "
                  "(default: replay, learner, or actor-ID)");
  cmd->add_option("--set", a.overrides, "Override a config key (repeatable)");
}

nodes::NodeOptions node_options(const NodeArgs& a) {
  nodes::NodeOptions o;
  o.config = config::load(a.config_path, a.overrides);
  if (const std::string problem = nodes::network_exposure_problem(o.config); !problem.empty()) {
    throw CLI::ValidationError("dds.insecure", problem);
  }
  o.run = a.run;
  dds::check_run_name(o.run);
  if (!a.run_id.empty()) {
    try {
      o.run_id = nodes::parse_run_id(a.run_id);
    } catch (const std::invalid_argument& e) {
      throw CLI::ValidationError("--run-id", e.what());
    }
  }
  o.config.dds.run = o.run;  // so that the learner's DIR/config.yaml records it
  o.identity = a.identity;
  o.expected_actors = a.actors;
  o.stop = &launch::stop_requested();
  return o;
}

std::string self_exe() {
  std::error_code ec;
  const auto p = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ec ? std::string("/proc/self/exe") : p.string();
}

}  // namespace

void add_node_commands(CLI::App& app) {
  auto actor_args = std::make_shared<NodeArgs>();
  auto count = std::make_shared<int>(1);
  auto first_id = std::make_shared<int>(0);
  auto* actor = app.add_subcommand("actor", "Distributed actor: rollout workers publishing episodes over DDS");
  add_common(actor, *actor_args);
  actor->add_option("--count", *count, "Rollout workers (threads) in this process")
      ->check(CLI::Range(1, 1024))
      ->capture_default_str();
  actor->add_option("--id", *first_id, "Actor id of the first worker (the others follow)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  actor->callback([actor_args, count, first_id] {
    launch::stop_on_signals();
    nodes::NodeOptions o = node_options(*actor_args);
    if (o.identity.empty()) o.identity = nodes::actor_identity(*first_id);
    nodes::ActorNode node(std::move(o), *first_id, *count);
    node.run();
  });

  auto replay_args = std::make_shared<NodeArgs>();
  auto replay_dir = std::make_shared<std::string>();
  auto replay_resume = std::make_shared<bool>(false);
  auto* replay = app.add_subcommand("replay", "Distributed replay: stores episodes, serves batches against credits");
  add_common(replay, *replay_args);
  replay->add_option("--actors", replay_args->actors, "Actor workers of the run (eval rounds)")->capture_default_str();
  replay->add_option("--run-dir", *replay_dir,
                     "Checkpoint the buffer to RUN_DIR/checkpoints/replay.bin (default: none)");
  replay->add_flag("--resume", *replay_resume, "Start from RUN_DIR's replay checkpoint if it has one");
  replay->callback([replay_args, replay_dir, replay_resume] {
    launch::stop_on_signals();
    nodes::ReplayNode node(node_options(*replay_args), *replay_dir, *replay_resume);
    node.run();
  });

  auto learner_args = std::make_shared<NodeArgs>();
  auto run_dir = std::make_shared<std::string>();
  auto resume = std::make_shared<bool>(false);
  auto* learner =
      app.add_subcommand("learner", "Distributed learner: DDPG updates, weights, progress.csv, checkpoints");
  add_common(learner, *learner_args);
  learner->add_option("--run-dir", *run_dir, "Where config.yaml, progress.csv and checkpoints go")->required();
  learner->add_option("--actors", learner_args->actors, "Actor workers of the run (eval rounds)")
      ->capture_default_str();
  learner->add_flag("--resume", *resume, "Continue from RUN_DIR's checkpoint if it has one (else start anew)");
  learner->callback([learner_args, run_dir, resume] {
    launch::stop_on_signals();
    nodes::LearnerNode node(node_options(*learner_args), *run_dir, *resume);
    const int code = node.run();
    if (code != 0) throw CLI::RuntimeError(code);
  });
}

std::string sanitize_run_name(std::string s) {
  for (char& ch : s) {
    if (!std::isalnum(static_cast<unsigned char>(ch)) && ch != '_' && ch != '-' && ch != '.') ch = '_';
  }
  return s.empty() ? "run" : s;
}

std::string run_name_of_dir(const std::string& run_dir) {
  std::filesystem::path p = std::filesystem::path(run_dir).lexically_normal();
  if (!p.has_filename()) p = p.parent_path();  // "runs/push1/" names the run push1
  return sanitize_run_name(p.filename().string());
}

std::string recorded_run_name(const std::string& run_dir, const config::RunConfig& recorded) {
  return recorded.dds.run.empty() ? run_name_of_dir(run_dir) : recorded.dds.run;
}

namespace {

// --run, else (resuming a run dir) the name its config.yaml recorded, else dds.run, else the run
// dir's name, else TASK-seedN; refused here, before any child starts, if DDS cannot carry it.
std::string resolve_run_name(const DistributedTrain& opt, const config::RunConfig& cfg) {
  std::string run = opt.run;
  const auto recorded = std::filesystem::path(opt.run_dir) / "config.yaml";
  if (run.empty() && opt.resume && !opt.run_dir.empty() && std::filesystem::exists(recorded)) {
    run = recorded_run_name(opt.run_dir, config::load(recorded.string()));
  }
  if (run.empty()) run = cfg.dds.run;
  if (run.empty()) {
    run = opt.run_dir.empty() ? sanitize_run_name(experiment::default_run_name(cfg)) : run_name_of_dir(opt.run_dir);
  }
  try {
    dds::check_run_name(run);
  } catch (const dds::Error& e) {
    throw CLI::ValidationError("--run", e.what());
  }
  return run;
}

// Nodes report NodeStatus once a second; listening this long (discovery included) hears a live
// run's nodes on either vendor: longer than Fast DDS's 3 s participant announcement period, as a
// loaded machine can miss the initial burst (2.5 s missed a live run under ctest -j2 twice). A
// status writer matched by then is a live node whose report is still on its way: listened for up
// to kLiveRunListenMatched.
constexpr auto kLiveRunListen = std::chrono::milliseconds(4000);
constexpr auto kLiveRunListenMatched = std::chrono::seconds(15);

// Two runs of one name on one domain would share every topic: each would take the other's
// episodes, weights and eval results. Refused before anything starts if a node of `run` reports.
void refuse_a_live_run(const config::RunConfig& cfg, const std::string& run) {
  nodes::Monitor monitor({cfg, run});
  const auto start = std::chrono::steady_clock::now();
  const auto listening = [&] {
    const auto waited = std::chrono::steady_clock::now() - start;
    return monitor.nodes_seen() == 0 &&
           (waited < kLiveRunListen || (monitor.matched_writers() > 0 && waited < kLiveRunListenMatched));
  };
  while (listening()) monitor.poll(std::chrono::milliseconds(100));
  const nodes::Monitor::Snapshot snap = monitor.snapshot();
  if (snap.nodes.empty()) return;
  const dds::NodeStatus& s = snap.nodes.front().status;
  throw CLI::ValidationError("--run",
                             "run " + run + " is already running on " + cfg.dds.vendor + " domain " +
                                 std::to_string(cfg.dds.domain_id) + " (its " + s.role + " on " + s.host + ", pid " +
                                 std::to_string(s.pid) +
                                 ", is reporting); two runs of one name would "
                                 "share every topic: stop it, or pick another --run, --run-dir or dds.domain_id");
}

// train.profile: each node prints where its wall time went when it ends (the learner on our
// stderr, the others into their logs); the last such line of each log, after the learner's.
void print_node_profiles(const std::vector<launch::ChildSpec>& children) {
  for (const launch::ChildSpec& c : children) {
    if (c.log_path.empty()) continue;
    std::ifstream log(c.log_path);
    std::string line, last;
    while (std::getline(log, line)) {
      if (line.rfind("profile: ", 0) == 0) last = line;
    }
    if (!last.empty()) std::fprintf(stderr, "%s\n", last.c_str());
  }
}

}  // namespace

int run_distributed_train(const DistributedTrain& opt) {
  const config::RunConfig cfg = config::load(opt.config_path, opt.overrides);  // fail before starting anything
  if (const std::string problem = nodes::network_exposure_problem(cfg); !problem.empty()) {
    throw CLI::ValidationError("dds.insecure", problem);
  }
  try {  // the learner's settings and what this CPU allows them (ddpg.precision), before a node starts
    learner::validate(experiment::ddpg_config(cfg));
  } catch (const std::invalid_argument& e) {
    throw CLI::ValidationError(e.what());
  }
  const experiment::NodeSchedule s = experiment::node_schedule(cfg);
  // async: --actors, else chosen from this host's rates (the epoch size still comes from the
  // config); lockstep: the in-process trainer's train.n_actors workers, one process each
  if (s.lockstep && opt.actors > 0 && opt.actors != s.actors) {
    throw CLI::ValidationError("--actors", "dds.schedule lockstep runs train.n_actors = " + std::to_string(s.actors) +
                                               " actor workers; --actors " + std::to_string(opt.actors) +
                                               " differs (set train.n_actors instead)");
  }
  if (s.lockstep && opt.resume) {
    throw CLI::ValidationError("--resume", "a lockstep run cannot resume: it reproduces --inproc from the start");
  }
  std::string run_dir = opt.run_dir;
  std::string run = resolve_run_name(opt, cfg);
  if (run_dir.empty()) run_dir = experiment::default_run_dir(run);
  if (!opt.resume) {
    const std::string fresh = new_run_dir(run_dir);
    // the run name follows a numbered folder, unless --run or dds.run chose it
    if (fresh != run_dir && opt.run.empty() && cfg.dds.run.empty()) run = run_name_of_dir(fresh);
    run_dir = fresh;
  }
  if (opt.resume && !std::filesystem::exists(std::filesystem::path(run_dir) / "config.yaml")) {
    throw CLI::ValidationError("--resume", "no run to resume in '" + run_dir + "' (" + run_dir +
                                               "/config.yaml is missing); start it without --resume");
  }
  // async without --actors: as many as this host's rates call for (issue 34 item 6), measured
  // once the cheaper checks above have passed
  int actors = s.lockstep ? s.actors : opt.actors;
  std::string actors_chosen;
  if (actors <= 0) {
    const experiment::ActorCount count =
        experiment::auto_actor_count(s, cfg.train.batch_size, experiment::measure_host_rates(cfg));
    actors = count.actors;
    actors_chosen = "  " + count.reason() + "\n";
  }
  if (cfg.dds.security.enabled) {  // every node's identity, before any starts
    try {
      for (const std::string& id : {std::string("replay"), std::string("learner"), std::string("monitor")}) {
        (void)nodes::participant_options(cfg, run, id);
      }
      for (int i = 0; i < actors; ++i) (void)nodes::participant_options(cfg, run, nodes::actor_identity(i));
    } catch (const std::invalid_argument& e) {
      throw CLI::ValidationError(e.what());
    }
  }
  refuse_a_live_run(cfg, run);
  std::filesystem::create_directories(std::filesystem::path(run_dir) / "logs");

  const std::string exe = self_exe();
  // A new instance id per run: a second run of this name, or a program writing our messages
  // without having read this run's, is told apart by every node.
  const std::string run_id = nodes::run_id_text(nodes::new_run_id());
  std::vector<std::string> common = {"--config", opt.config_path, "--run", run, "--run-id", run_id};
  for (const auto& o : opt.overrides) {
    common.push_back("--set");
    common.push_back(o);
  }
  const auto argv = [&](const std::string& cmd, std::vector<std::string> extra) {
    std::vector<std::string> a = {exe, cmd};
    a.insert(a.end(), common.begin(), common.end());
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
  };
  const std::string logs = (std::filesystem::path(run_dir) / "logs").string();
  // Replay and learner are essential. In async runs a failed one is restarted from its last
  // checkpoint (--resume); the learner's exit 0 (the budget reached) ends the run. Lockstep runs
  // end instead: a restart could not reproduce the in-process run.
  const auto essential = [&](const std::string& name, std::vector<std::string> args, const std::string& log) {
    if (opt.resume) args.push_back("--resume");
    launch::ChildSpec spec{name, argv(name, args), log, /*restart=*/!s.lockstep, /*essential=*/true};
    if (!opt.resume) args.push_back("--resume");
    spec.restart_argv = argv(name, args);
    return spec;
  };
  std::vector<launch::ChildSpec> children;
  children.push_back(
      essential("replay", {"--actors", std::to_string(actors), "--run-dir", run_dir}, logs + "/replay.log"));
  // The learner prints one line per epoch: its stdout and stderr are ours.
  children.push_back(essential("learner", {"--run-dir", run_dir, "--actors", std::to_string(actors)}, ""));
  for (int i = 0; i < actors; ++i) {
    children.push_back({"actor-" + std::to_string(i), argv("actor", {"--id", std::to_string(i)}),
                        logs + "/actor-" + std::to_string(i) + ".log", true, false});
  }

  // The nodes share the host's cores (actors, replay and a multi-threaded learner on 2 cores
  // here), and libgomp's default spin-waiting lets a learner thread that waits for its sibling
  // burn a core another process needs: PASSIVE made an async FetchReach run 16 % faster
  // (docs/results/scaling.md). A user's own OMP_WAIT_POLICY wins.
  for (launch::ChildSpec& c : children) c.env_defaults = {"OMP_WAIT_POLICY=PASSIVE"};

  std::printf("tdaher train (distributed, %s): %s, seed %llu, run %s (id %s) on %s domain %d -> %s\n",
              s.lockstep ? "lockstep" : "async", cfg.task.c_str(), static_cast<unsigned long long>(cfg.seed),
              run.c_str(), run_id.c_str(), cfg.dds.vendor.c_str(), cfg.dds.domain_id, run_dir.c_str());
  if (s.lockstep) {
    std::printf(
        "  %d actor processes x %d episodes per cycle; budget %lld env steps; epoch = %lld env steps; "
        "%d updates of batch %d per cycle; logs in %s\n",
        actors, s.rollouts_per_actor, static_cast<long long>(s.budget_env_steps),
        static_cast<long long>(s.epoch_env_steps), s.updates_per_version, cfg.train.batch_size, logs.c_str());
  } else {
    std::printf(
        "  %d actor process%s; budget %lld env steps; epoch = %lld env steps; %.4g samples per inserted "
        "transition; logs in %s\n",
        actors, actors == 1 ? "" : "es", static_cast<long long>(s.budget_env_steps),
        static_cast<long long>(s.epoch_env_steps), s.samples_per_insert, logs.c_str());
  }
  std::fputs(actors_chosen.c_str(), stdout);
  experiment::print_progress_header();

  launch::Supervisor::handle_signals();
  launch::Supervisor sup(children);
  sup.start();
  const int code = sup.run();  // it says on stderr why it restarts a child, or gives up on one
  // a killed actor's Fast DDS segments and ports outlive it; every child has stopped by now
  dds::remove_leftover_shm(cfg.dds.domain_id);
  if (cfg.train.profile) print_node_profiles(children);
  int total = 0;
  for (std::size_t i = 0; i < children.size(); ++i) total += sup.state(i).restarts;
  if (code == 0) {
    std::printf("done (exit 0, %d restarts): %s/progress.csv, checkpoint %s/checkpoints/learner.bin\n", total,
                run_dir.c_str(), run_dir.c_str());
  } else {
    std::printf("stopped (exit %d, %d restarts): %s; logs in %s\n", code, total,
                sup.failure().empty() ? "the learner failed" : "the supervisor gave up on a child (above)",
                logs.c_str());
  }
  std::fflush(stdout);
  return code;
}

}  // namespace tdaher::app
