// DDS between processes on this host, through tdaher::dds (the real Participant API, the default
// loopback profiles, each topic's real QoS). Not Google Benchmark: every figure spans processes.
//   ./build/bin/dds_bench --vendor fastdds --domain 130 [--what all] [--seconds 10] [--actors 8] [--json]
// (a) episodes: W writer processes (W = 1 and --actors) publish FetchPush-sized Episodes (obs 25,
//     goal 3, action 4, 50 steps) as fast as the reliable keep-all writer accepts; one reader
//     process counts what arrives per second over --seconds after a 1 s warm-up, and checks each
//     writer's episode_seq for gaps (reliable keep-all must lose nothing).
// (b) broadcast: one publisher writes 1 MiB PolicyWeights (262144 floats) at --rate-hz to
//     --actors subscriber processes; each answers every version with a small EvalResult
//     (policy_version = version). The publisher times write -> all answered. Half a period later
//     it sends a small BatchRequest "ping" answered the same way: that round trip alone, to
//     subtract. The delivery itself is also timed directly: the write's start (steady clock, which
//     is CLOCK_MONOTONIC, one clock for every process of the host) travels in PolicyWeights.run_id,
//     and each subscriber answers with the milliseconds from it to the moment take() handed it the
//     checked 1 MiB (in EvalResult.mean_return): "received by all" is the largest of the 8. The
//     first 10 rounds are warm-up and not counted.
// Children are fork()ed before this process creates any participant, and ended by PID (SIGTERM,
// SIGKILL after 10 s; episode writers before their reader, see measure_episodes); the domain's
// Fast DDS shared-memory leftovers are removed at the end. Exit 0: every figure measured; 1: one
// failed (the message says which); 2: bad flags.
#include <fcntl.h>
#include <poll.h>
#include <pthread.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "tdaher/dds/dds.h"

namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
namespace dds = tdaher::dds;

constexpr const char* kUsage =
    "usage: dds_bench --domain N [--vendor fastdds|cyclonedds] [--what episodes|broadcast|all]\n"
    "                 [--seconds S] [--actors N] [--rate-hz R] [--no-data-sharing]\n"
    "                 [--security DIR --run NAME] [--json]\n"
    "  --domain   DDS domain id 0..230 (required: use one no other run is on)\n"
    "  --vendor   fastdds (default) | cyclonedds\n"
    "  --what     all (default) | episodes | broadcast\n"
    "  --seconds  measured seconds per episode run, and of broadcasting (default 10)\n"
    "  --actors   writer processes of the second episode run, broadcast subscribers (default 8)\n"
    "  --rate-hz  weights versions per second in the broadcast (default 10)\n"
    "  --no-data-sharing  weights without Fast DDS data-sharing: as a participant that does not know\n"
    "             the weights' size (by default each knows it, as the nodes of a run do)\n"
    "  --security DIR: DDS Security with the files of `tdaher security init --run NAME --out DIR --actors N`\n"
    "             (N >= --actors): episode writers and broadcast subscribers are actor-I, the episode\n"
    "             reader the replay, the broadcaster the learner; no ping (actors may not read requests)\n"
    "  --run      the run name those files grant (required with --security; default: one per measurement)\n"
    "  --json     print one JSON object on stdout (the text report goes to stderr)\n";

constexpr int kObsDim = 25, kGoalDim = 3, kActionDim = 4, kSteps = 50;  // FetchPush
constexpr std::size_t kWeightFloats = (1u << 20) / sizeof(float);       // 1 MiB
constexpr int kWarmupRounds = 10;
constexpr auto kMatchTimeout = 30s;  // 9 processes on 2 loaded cores: discovery can take seconds

std::atomic<bool> g_stop{false};

// SIGTERM / SIGINT set g_stop. They are blocked in every thread and taken by one sigwait thread:
// a handler could run on a vendor thread and interrupt its blocking calls. Call it before any
// participant exists (threads inherit the mask), and again in each forked child.
void start_signal_thread() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGTERM);
  sigaddset(&set, SIGINT);
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
  std::thread([set] {
    int sig = 0;
    sigwait(&set, &sig);
    g_stop = true;
  }).detach();
}

struct Options {
  dds::Vendor vendor = dds::Vendor::kFastDds;
  int domain = -1;
  std::string what = "all";
  double seconds = 10;
  int actors = 8;
  double rate_hz = 10;
  bool json = false;
  bool data_sharing = true;  // participants know the weights' size (ParticipantOptions::policy_weights_floats)
  std::string security_dir, run;
};

[[noreturn]] void usage_error(const std::string& message) {
  std::fprintf(stderr, "dds_bench: %s\n%s", message.c_str(), kUsage);
  std::exit(2);
}

double parse_number(const std::string& flag, const std::string& text, double low, double high) {
  double value = 0;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (text.empty() || ec != std::errc() || ptr != end || !std::isfinite(value)) {
    usage_error(flag + " needs a number, got '" + text + "'");
  }
  if (value < low || value > high) {
    std::ostringstream os;
    os << flag << " " << text << " is out of range " << low << ".." << high;
    usage_error(os.str());
  }
  return value;
}

int parse_int(const std::string& flag, const std::string& text, int low, int high) {
  const double v = parse_number(flag, text, low, high);
  if (v != std::floor(v)) usage_error(flag + " needs a whole number, got '" + text + "'");
  return static_cast<int>(v);
}

Options parse_args(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    std::string flag = argv[i], value;
    if (flag == "--help" || flag == "-h") {
      std::fputs(kUsage, stdout);
      std::exit(0);
    }
    if (flag == "--json") {
      o.json = true;
      continue;
    }
    if (flag == "--no-data-sharing") {
      o.data_sharing = false;
      continue;
    }
    if (const auto eq = flag.find('='); eq != std::string::npos) {
      value = flag.substr(eq + 1);
      flag = flag.substr(0, eq);
    } else {
      if (flag.rfind("--", 0) != 0) usage_error("unexpected argument '" + flag + "'");
      if (i + 1 >= argc) usage_error(flag + " needs a value");
      value = argv[++i];
    }
    if (flag == "--vendor") {
      try {
        o.vendor = dds::parse_vendor(value);
      } catch (const dds::Error& e) {
        usage_error(std::string("--vendor: ") + e.what());
      }
    } else if (flag == "--domain") {
      o.domain = parse_int(flag, value, 0, 230);
    } else if (flag == "--what") {
      if (value != "episodes" && value != "broadcast" && value != "all") {
        usage_error("--what '" + value + "' is not one of episodes | broadcast | all");
      }
      o.what = value;
    } else if (flag == "--seconds") {
      o.seconds = parse_number(flag, value, 1, 3600);
    } else if (flag == "--actors") {
      o.actors = parse_int(flag, value, 1, 120);  // the Cyclone profile allows 128 participants per host
    } else if (flag == "--security") {
      o.security_dir = std::filesystem::absolute(value).string();
    } else if (flag == "--run") {
      o.run = value;
    } else if (flag == "--rate-hz") {
      o.rate_hz = parse_number(flag, value, 0.1, 1000);
    } else {
      usage_error("unknown flag '" + flag + "'");
    }
  }
  if (o.domain < 0) usage_error("--domain is required");
  if (!o.security_dir.empty() && o.run.empty()) usage_error("--security needs --run: the run its files grant");
  return o;
}

// ---- Child processes: fork, run a body, send its one-line result back through a pipe.

struct Child {
  pid_t pid = -1;
  int fd = -1;  // read end of the child's result pipe
  std::string name;
};

int g_result_fd = -1;  // in a child: the write end of its result pipe

// A child's one-line result, read by the parent with read_result / read_line.
void send_result(const std::string& result) {
  const std::string line = result + "\n";
  if (write(g_result_fd, line.data(), line.size()) != static_cast<ssize_t>(line.size())) {
    throw std::runtime_error("cannot send the result to the parent: " + std::string(std::strerror(errno)));
  }
}

// Runs `body` in a forked child, which exits 0 when it returns and 1 (with the message) when it
// throws. The body reports with send_result().
Child spawn(const std::string& name, const std::function<void()>& body) {
  int fds[2];
  if (pipe(fds) != 0) throw std::runtime_error("pipe: " + std::string(std::strerror(errno)));
  std::fflush(stdout);
  std::fflush(stderr);
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error("fork: " + std::string(std::strerror(errno)));
  if (pid == 0) {
    close(fds[0]);
    g_result_fd = fds[1];
    start_signal_thread();
    prctl(PR_SET_PDEATHSIG, SIGTERM);  // never outlive the bench
    if (getppid() != parent) std::_Exit(3);
    int code = 0;
    try {
      body();
    } catch (const std::exception& e) {
      std::fprintf(stderr, "dds_bench %s: %s\n", name.c_str(), e.what());
      code = 1;
    }
    close(fds[1]);
    std::exit(code);  // runs the vendors' static destructors, as a normal process would
  }
  close(fds[1]);
  return {pid, fds[0], name};
}

// Reads the child's result line, waiting until `deadline`; empty if the child ended without one.
std::string read_line(Child& c, Clock::time_point deadline) {
  std::string out;
  char ch = 0;
  while (out.empty() || out.back() != '\n') {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count();
    if (left <= 0 || g_stop) return "";
    pollfd p{c.fd, POLLIN, 0};
    const int ready = poll(&p, 1, static_cast<int>(std::min<long long>(left, 200)));
    if (ready <= 0) continue;
    if (read(c.fd, &ch, 1) != 1) return "";  // EOF: the child exited without a result
    out.push_back(ch);
  }
  out.pop_back();
  return out;
}

// Waits until the child exits or `deadline`; then SIGKILLs it. Returns the exit code, -1 if killed.
int reap(Child& c, Clock::time_point deadline) {
  int status = 0;
  while (waitpid(c.pid, &status, WNOHANG) == 0) {
    if (Clock::now() > deadline) {
      std::fprintf(stderr, "dds_bench: %s (pid %d) did not exit in time, SIGKILL\n", c.name.c_str(), c.pid);
      kill(c.pid, SIGKILL);
      waitpid(c.pid, &status, 0);
      c.pid = -1;
      return -1;
    }
    std::this_thread::sleep_for(20ms);
  }
  c.pid = -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string read_result(Child& c) {
  std::string out;
  char buf[512];
  ssize_t n = 0;
  while ((n = read(c.fd, buf, sizeof buf)) > 0) out.append(buf, static_cast<std::size_t>(n));
  close(c.fd);
  c.fd = -1;
  return out;
}

struct Ended {
  int code = 0;        // exit code; -1: killed or died of a signal
  std::string result;  // what the child sent and the parent had not read yet
};

// SIGTERM to each by PID, then reaps each (SIGKILL after 10 s), in order.
std::vector<Ended> stop_children(std::vector<Child>& children) {
  for (const Child& c : children) {
    if (c.pid > 0) kill(c.pid, SIGTERM);
  }
  std::vector<Ended> ended;
  const auto deadline = Clock::now() + 10s;
  for (Child& c : children) {
    Ended e;
    e.code = c.pid > 0 ? reap(c, deadline) : 0;
    if (c.fd >= 0) e.result = read_result(c);
    ended.push_back(e);
  }
  return ended;
}

// Ends every child and the run on any exit path, so no process outlives the measurement.
struct ChildGuard {
  std::vector<Child>& children;
  ~ChildGuard() { stop_children(children); }
};

// With --security, the participant proves `identity` (a role of the run's permissions).
dds::ParticipantOptions participant_options(const Options& o, const std::string& run,
                                            const std::string& identity = "") {
  dds::ParticipantOptions p;
  p.vendor = o.vendor;
  p.domain_id = o.domain;
  p.run = run;
  if (o.data_sharing) p.policy_weights_floats = static_cast<std::uint32_t>(kWeightFloats);
  if (!o.security_dir.empty() && !identity.empty()) {
    const auto f = [&](const std::string& name) { return o.security_dir + "/" + name; };
    p.security = {f("ca.pem"), f(identity + ".pem"), f(identity + ".key"), f("governance.p7s"), f("permissions.p7s")};
  }
  return p;
}

std::string unique_run(const Options& o, const std::string& what) {
  return o.run.empty() ? "ddsbench_" + what + "_" + std::to_string(getpid()) : o.run;
}
std::string actor_identity(std::uint32_t id) { return "actor-" + std::to_string(id); }

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// ---- (a) Episodes

dds::Episode make_episode(const std::string& run, std::uint32_t actor) {
  dds::Episode e;
  e.run = run;
  e.actor_id = actor;
  e.obs_dim = kObsDim;
  e.goal_dim = kGoalDim;
  e.action_dim = kActionDim;
  e.steps = kSteps;
  const auto fill = [](std::size_t n) {
    std::vector<float> v(n);
    for (std::size_t i = 0; i < n; ++i) v[i] = 0.001f * static_cast<float>(i);
    return v;
  };
  e.o = fill((kSteps + 1) * kObsDim);
  e.ag = fill((kSteps + 1) * kGoalDim);
  e.g = fill(kSteps * kGoalDim);
  e.u = fill(kSteps * kActionDim);
  e.episode_return = -10.0f;
  return e;
}

// About the XCDR1 size of an Episode (padding approximated): the float arrays, their lengths, the
// string and the scalars.
std::size_t episode_wire_bytes(const dds::Episode& e) {
  const std::size_t floats = e.o.size() + e.ag.size() + e.g.size() + e.u.size();
  const std::size_t run = (4 + e.run.size() + 1 + 3) / 4 * 4;
  return 4 /*encapsulation*/ + run + 4 + 4 /*pad*/ + 8 + 5 * 4 + 4 * 4 + 4 * floats + 4 + 4;
}

void episode_writer(const Options& o, const std::string& run, std::uint32_t id) {
  dds::Participant p(participant_options(o, run, actor_identity(id)));
  auto w = p.writer<dds::Episode>();
  if (!w.wait_for_matched(1, kMatchTimeout)) throw dds::Error("episode writer matched no reader within 30 s");
  dds::Episode e = make_episode(run, id);
  std::uint64_t written = 0, refused = 0;
  double refused_max_ms = 0;  // how long a refused write blocked (the QoS allows 2 s)
  while (!g_stop) {
    e.episode_seq = written;  // a refused write is retried with the same seq: gaps mean losses
    const auto t0 = Clock::now();
    if (w.write(e)) {
      ++written;
    } else if (!g_stop) {  // a write cut short by the stop does not count
      ++refused;
      refused_max_ms = std::max(refused_max_ms, std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
    }
  }
  send_result(std::to_string(written) + " " + std::to_string(refused) + " " + std::to_string(refused_max_ms));
}

struct EpisodeResult {
  int writers = 0;
  double seconds = 0;
  std::uint64_t received = 0;
  double msgs_per_s = 0, mb_per_s = 0, min_bin = 0, max_bin = 0;
  std::uint64_t gaps = 0, refused = 0, written = 0;  // refused: write() returned false
  double refused_max_ms = 0;
  std::size_t wire_bytes = 0;
  bool ok = false;
};

// Result line: received seconds gaps min_bin max_bin bytes_per_msg. Then keeps draining until
// stopped, so the writers never block on a reader that stopped taking.
void episode_reader(const Options& o, const std::string& run, int writers) {
  dds::Participant p(participant_options(o, run, "replay"));
  auto r = p.reader<dds::Episode>();
  dds::Episode e;
  // Drain while the other writers are discovered, so the first ones never block meanwhile.
  const auto give_up = Clock::now() + kMatchTimeout;
  while (r.matched() < static_cast<std::size_t>(writers)) {
    if (g_stop || Clock::now() > give_up) {
      throw dds::Error("episode reader matched " + std::to_string(r.matched()) + " of " + std::to_string(writers) +
                       " writers within 30 s");
    }
    (void)r.take(e, 20ms);
  }
  while (!r.take(e, 200ms)) {
    if (g_stop || Clock::now() > give_up) throw dds::Error("no episode arrived within 30 s");
  }
  std::map<std::uint32_t, std::uint64_t> next_seq;
  std::uint64_t gaps = 0;
  const auto check = [&] {
    const auto it = next_seq.try_emplace(e.actor_id, e.episode_seq).first;  // the first seen may follow drained ones
    if (e.episode_seq > it->second) gaps += e.episode_seq - it->second;
    it->second = e.episode_seq + 1;
  };
  check();
  const auto warm_end = Clock::now() + 1s;
  while (Clock::now() < warm_end && !g_stop) {
    if (r.take(e, 50ms)) check();
  }
  const int bins = static_cast<int>(std::ceil(o.seconds));
  std::vector<std::uint64_t> per_bin(static_cast<std::size_t>(bins), 0);
  const auto t0 = Clock::now();
  const auto t_end = t0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(o.seconds));
  std::uint64_t received = 0;
  std::size_t bytes = 0;
  while (!g_stop) {
    const auto now = Clock::now();
    if (now >= t_end) break;
    if (!r.take(e, std::chrono::duration_cast<std::chrono::milliseconds>(t_end - now) + 1ms)) continue;
    if (Clock::now() >= t_end) break;
    check();
    ++received;
    bytes = episode_wire_bytes(e);
    const auto bin = static_cast<std::size_t>(seconds_since(t0));
    if (bin < per_bin.size()) ++per_bin[bin];
  }
  if (g_stop) throw dds::Error("stopped");
  // Only whole seconds count for min/max (the last bin is partial when --seconds is fractional).
  const std::size_t whole = static_cast<std::size_t>(std::floor(o.seconds));
  const auto [lo, hi] =
      std::minmax_element(per_bin.begin(), per_bin.begin() + static_cast<long>(std::max<std::size_t>(whole, 1)));
  std::ostringstream os;
  os << received << " " << o.seconds << " " << gaps << " " << *lo << " " << *hi << " " << bytes;
  send_result(os.str());
  while (!g_stop) (void)r.take(e, 100ms);
}

EpisodeResult measure_episodes(const Options& o, int writers) {
  const std::string run = unique_run(o, "ep" + std::to_string(writers));
  std::vector<Child> reader, writer_procs;
  EpisodeResult res;
  res.writers = writers;
  {
    ChildGuard reader_guard{reader};  // destroyed last: the reader outlives the writers
    ChildGuard writers_guard{writer_procs};
    reader.push_back(spawn("episode reader", [&] { episode_reader(o, run, writers); }));
    for (int i = 0; i < writers; ++i) {
      writer_procs.push_back(spawn("episode writer " + std::to_string(i),
                                   [&, i] { episode_writer(o, run, static_cast<std::uint32_t>(i)); }));
    }
    // The reader reports after matching (<= 30 s), the first sample, 1 s warm-up and the window.
    std::istringstream in(
        read_line(reader[0], Clock::now() + kMatchTimeout * 2 + std::chrono::seconds(static_cast<int>(o.seconds) + 5)));
    in >> res.received >> res.seconds >> res.gaps >> res.min_bin >> res.max_bin >> res.wire_bytes;
    res.ok = static_cast<bool>(in);
    // Writers first, while the reader still drains and acknowledges: a Fast DDS 2.9 writer whose
    // reader disappears while its keep-all history is full can deadlock in matched_reader_remove.
    const std::vector<Ended> ended = stop_children(writer_procs);
    for (std::size_t i = 0; i < ended.size(); ++i) {
      std::istringstream w(ended[i].result);
      std::uint64_t written = 0, refused = 0;
      double blocked_ms = 0;
      if (ended[i].code == 0 && w >> written >> refused >> blocked_ms) {
        res.written += written;
        res.refused += refused;
        res.refused_max_ms = std::max(res.refused_max_ms, blocked_ms);
      } else {
        res.ok = false;
        std::fprintf(stderr, "dds_bench: %s gave no result\n", writer_procs[i].name.c_str());
      }
    }
    if (stop_children(reader)[0].code != 0) res.ok = false;  // the reader failed on its way out
  }
  dds::remove_leftover_shm(o.domain);
  if (res.ok) {
    res.msgs_per_s = static_cast<double>(res.received) / res.seconds;
    res.mb_per_s = res.msgs_per_s * static_cast<double>(res.wire_bytes) / 1e6;
  }
  return res;
}

// ---- (b) Weights broadcast

constexpr std::uint32_t kWeightsAnswer = 0, kPingAnswer = 1;  // EvalResult.episodes marks which

// Answers every weights version and every ping with an EvalResult; success_rate 1 when the
// weights had the expected size and markers, mean_return the ms from the write's start (run_id) to
// the take.
void weights_subscriber(const Options& o, const std::string& run, std::uint32_t id) {
  dds::Participant p(participant_options(o, run, actor_identity(id)));
  auto weights = p.reader<dds::PolicyWeights>();
  std::optional<dds::Reader<dds::BatchRequest>> ping;
  if (o.security_dir.empty()) ping.emplace(p.reader<dds::BatchRequest>());
  auto answer = p.writer<dds::EvalResult>();
  if (!answer.wait_for_matched(1, kMatchTimeout)) throw dds::Error("answer writer matched no reader within 30 s");
  std::atomic<std::uint64_t> pings{0};
  std::thread pinger([&] {
    dds::BatchRequest b;
    while (!g_stop && ping) {
      if (!ping->take(b, 100ms)) continue;
      if (answer.write(dds::EvalResult{run, 0, id, static_cast<std::uint32_t>(b.run_id), kPingAnswer, 1.0f, 0.0f})) {
        ++pings;
      }
    }
  });
  std::uint64_t versions = 0;
  dds::PolicyWeights w;
  while (!g_stop) {
    if (!weights.take(w, 100ms)) continue;
    const auto now_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch()).count();
    const auto received_ms =
        static_cast<float>(static_cast<double>(now_ns - static_cast<std::int64_t>(w.run_id)) / 1e6);
    const bool intact = w.params.size() == kWeightFloats && w.params.front() == static_cast<float>(w.version) &&
                        w.params.back() == -static_cast<float>(w.version);
    if (answer.write(dds::EvalResult{run, 0, id, w.version, kWeightsAnswer, intact ? 1.0f : 0.0f, received_ms}))
      ++versions;
  }
  pinger.join();
  send_result(std::to_string(versions) + " " + std::to_string(pings.load()));
}

struct Stats {
  std::size_t n = 0;
  double median = 0, p90 = 0, max = 0, min = 0;
};

Stats stats_of(std::vector<double> v) {
  Stats s;
  s.n = v.size();
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  s.min = v.front();
  s.median = v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
  const auto rank = static_cast<std::size_t>(std::ceil(0.9 * static_cast<double>(v.size())));  // nearest rank
  s.p90 = v[std::max<std::size_t>(rank, 1) - 1];
  s.max = v.back();
  return s;
}

struct BroadcastResult {
  int actors = 0, rounds = 0;
  Stats weights_all, weights_first, ping_all, write_call;
  Stats received_all, received_first;  // the subscribers' own clocks: write -> take()
  int weights_missed = 0, ping_missed = 0, corrupt = 0;
  bool ok = false;
};

// Milliseconds: from the write to the first and to the last answer, and the first and last
// receipt by the subscribers' own clocks (weights only).
struct Round {
  double first = 0, all = 0, received_first = 0, received_all = 0;
};

// Takes answers until every subscriber answered (kind, version) or the deadline; false if some
// never came.
bool collect_answers(dds::Reader<dds::EvalResult>& answers, std::uint32_t kind, std::uint32_t version, int n,
                     Clock::time_point t0, Round* round, int* corrupt) {
  std::set<std::uint32_t> seen;
  dds::EvalResult a;
  const auto deadline = t0 + 2s;
  while (static_cast<int>(seen.size()) < n) {
    const auto now = Clock::now();
    if (now >= deadline || g_stop) return false;
    if (!answers.take(a, std::chrono::duration_cast<std::chrono::milliseconds>(deadline - now) + 1ms)) continue;
    if (a.episodes != kind || a.policy_version != version) continue;  // a late answer to an earlier round
    if (!seen.insert(a.actor_id).second) continue;
    const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    const bool first = seen.size() == 1;
    if (first) round->first = ms;
    round->all = ms;
    round->received_first = first ? a.mean_return : std::min<double>(round->received_first, a.mean_return);
    round->received_all = first ? a.mean_return : std::max<double>(round->received_all, a.mean_return);
    if (a.success_rate != 1.0f) ++*corrupt;
  }
  return true;
}

BroadcastResult measure_broadcast(const Options& o) {
  const std::string run = unique_run(o, "bc");
  const bool ping_on = o.security_dir.empty();
  const int n = o.actors;
  BroadcastResult res;
  res.actors = n;
  std::vector<Child> children;
  {
    ChildGuard guard{children};
    for (int i = 0; i < n; ++i) {  // before this process creates its participant
      children.push_back(spawn("weights subscriber " + std::to_string(i),
                               [&, i] { weights_subscriber(o, run, static_cast<std::uint32_t>(i)); }));
    }
    dds::Participant p(participant_options(o, run, "learner"));
    auto weights = p.writer<dds::PolicyWeights>();
    auto ping = p.writer<dds::BatchRequest>();
    auto answers = p.reader<dds::EvalResult>();
    const auto un = static_cast<std::size_t>(n);
    if (!weights.wait_for_matched(un, kMatchTimeout) || (ping_on && !ping.wait_for_matched(un, kMatchTimeout)) ||
        !answers.wait_for_matched(un, kMatchTimeout)) {
      std::fprintf(stderr, "dds_bench: broadcast matched %zu / %zu / %zu of %d subscribers within 30 s\n",
                   weights.matched(), ping.matched(), answers.matched(), n);
      return res;
    }
    dds::PolicyWeights msg{run, 0, 0, std::vector<float>(kWeightFloats, 0.5f)};
    const auto period = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / o.rate_hz));
    const int rounds = kWarmupRounds + std::max(1, static_cast<int>(std::lround(o.seconds * o.rate_hz)));
    std::vector<double> all, first, received_all, received_first, ping_all, write_ms;
    const auto start = Clock::now();
    for (int k = 1; k <= rounds && !g_stop; ++k) {
      const bool counted = k > kWarmupRounds;
      std::this_thread::sleep_until(start + k * period);
      msg.version = static_cast<std::uint32_t>(k);
      msg.params.front() = static_cast<float>(k);
      msg.params.back() = -static_cast<float>(k);
      Round r;
      int corrupt = 0;
      const auto t0 = Clock::now();
      msg.run_id = static_cast<std::uint64_t>(
          std::chrono::duration_cast<std::chrono::nanoseconds>(t0.time_since_epoch()).count());
      if (!weights.write(msg)) std::fprintf(stderr, "dds_bench: weights v%d not written\n", k);
      const double wms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
      const bool got = collect_answers(answers, kWeightsAnswer, msg.version, n, t0, &r, &corrupt);
      if (counted) {
        res.corrupt += corrupt;
        write_ms.push_back(wms);
        if (got) {
          all.push_back(r.all);
          first.push_back(r.first);
          received_all.push_back(r.received_all);
          received_first.push_back(r.received_first);
        } else {
          ++res.weights_missed;
        }
      }
      if (!ping_on) continue;
      std::this_thread::sleep_until(start + k * period + period / 2);
      const auto t1 = Clock::now();
      if (!ping.write(dds::BatchRequest{run, static_cast<std::uint64_t>(k), 0})) {
        std::fprintf(stderr, "dds_bench: ping %d not written\n", k);
      }
      Round pong_round;
      const bool pong = collect_answers(answers, kPingAnswer, msg.version, n, t1, &pong_round, &corrupt);
      if (counted) {
        if (pong) {
          ping_all.push_back(pong_round.all);
        } else {
          ++res.ping_missed;
        }
      }
    }
    res.rounds = rounds - kWarmupRounds;
    res.weights_all = stats_of(all);
    res.weights_first = stats_of(first);
    res.received_all = stats_of(received_all);
    res.received_first = stats_of(received_first);
    res.ping_all = stats_of(ping_all);
    res.write_call = stats_of(write_ms);
    res.ok = !g_stop && !all.empty();
    const std::vector<Ended> sub = stop_children(children);  // while our reader still acks
    for (std::size_t i = 0; i < sub.size(); ++i) {
      if (sub[i].code != 0 || sub[i].result.empty()) {
        res.ok = false;
        std::fprintf(stderr, "dds_bench: weights subscriber %zu gave no result\n", i);
      }
    }
  }
  dds::remove_leftover_shm(o.domain);
  return res;
}

// ---- Reports

void print_episodes_text(std::FILE* f, const EpisodeResult& r) {
  if (!r.ok) {
    std::fprintf(f, "episodes, %d writer(s): FAILED (see messages above)\n", r.writers);
    return;
  }
  std::fprintf(
      f,
      "episodes, %d writer process(es) -> 1 reader: %.0f msgs/s, %.1f MB/s (%zu B each; per-second "
      "min %.0f, max %.0f; %llu received in %.1f s; gaps %llu; writes refused %llu, the longest after %.0f ms)\n",
      r.writers, r.msgs_per_s, r.mb_per_s, r.wire_bytes, r.min_bin, r.max_bin,
      static_cast<unsigned long long>(r.received), r.seconds, static_cast<unsigned long long>(r.gaps),
      static_cast<unsigned long long>(r.refused), r.refused_max_ms);
}

void print_stats_text(std::FILE* f, const char* what, const Stats& s) {
  std::fprintf(f, "  %-44s median %7.2f ms, p90 %7.2f, max %7.2f, min %7.2f (n = %zu)\n", what, s.median, s.p90, s.max,
               s.min, s.n);
}

void print_broadcast_text(std::FILE* f, const BroadcastResult& r, double rate_hz) {
  if (!r.ok) {
    std::fprintf(f, "broadcast to %d actors: FAILED (see messages above)\n", r.actors);
    return;
  }
  std::fprintf(f, "broadcast 1 MiB PolicyWeights to %d actor processes at %.3g Hz, %d rounds after %d warm-up:\n",
               r.actors, rate_hz, r.rounds, kWarmupRounds);
  print_stats_text(f, "write -> all answered (1 MiB + answer)", r.weights_all);
  print_stats_text(f, "write -> first answered", r.weights_first);
  print_stats_text(f, "write -> received by all (their clocks)", r.received_all);
  print_stats_text(f, "write -> received by the first", r.received_first);
  print_stats_text(f, "small ping -> all answered (subtract this)", r.ping_all);
  print_stats_text(f, "write() call itself", r.write_call);
  std::fprintf(
      f,
      "  median 1 MiB received by all: %.2f ms (answered, less the ping round trip: %.2f ms); missed rounds %d "
      "(ping %d); corrupt %d\n",
      r.received_all.median, r.weights_all.median - r.ping_all.median, r.weights_missed, r.ping_missed, r.corrupt);
}

std::string json_stats(const Stats& s) {
  std::ostringstream os;
  os << "{\"n\": " << s.n << ", \"median_ms\": " << s.median << ", \"p90_ms\": " << s.p90 << ", \"max_ms\": " << s.max
     << ", \"min_ms\": " << s.min << "}";
  return os.str();
}

void print_json(const Options& o, const std::vector<EpisodeResult>& eps, const BroadcastResult* bc) {
  std::ostringstream os;
  os << "{\"vendor\": \"" << dds::vendor_name(o.vendor) << "\", \"domain\": " << o.domain
     << ", \"seconds\": " << o.seconds;
  if (!eps.empty()) {
    os << ", \"episodes\": [";
    for (std::size_t i = 0; i < eps.size(); ++i) {
      const EpisodeResult& r = eps[i];
      os << (i ? ", " : "") << "{\"writers\": " << r.writers << ", \"ok\": " << (r.ok ? "true" : "false")
         << ", \"msgs_per_s\": " << r.msgs_per_s << ", \"mb_per_s\": " << r.mb_per_s
         << ", \"bytes_per_msg\": " << r.wire_bytes << ", \"min_per_s\": " << r.min_bin
         << ", \"max_per_s\": " << r.max_bin << ", \"received\": " << r.received << ", \"gaps\": " << r.gaps
         << ", \"refused\": " << r.refused << ", \"refused_max_ms\": " << r.refused_max_ms << "}";
    }
    os << "]";
  }
  if (bc) {
    os << ", \"broadcast\": {\"actors\": " << bc->actors << ", \"ok\": " << (bc->ok ? "true" : "false")
       << ", \"rate_hz\": " << o.rate_hz << ", \"rounds\": " << bc->rounds
       << ", \"weights_all\": " << json_stats(bc->weights_all)
       << ", \"weights_first\": " << json_stats(bc->weights_first)
       << ", \"received_all\": " << json_stats(bc->received_all)
       << ", \"received_first\": " << json_stats(bc->received_first) << ", \"ping_all\": " << json_stats(bc->ping_all)
       << ", \"write_call\": " << json_stats(bc->write_call) << ", \"weights_missed\": " << bc->weights_missed
       << ", \"ping_missed\": " << bc->ping_missed << ", \"corrupt\": " << bc->corrupt << "}";
  }
  os << "}\n";
  std::fputs(os.str().c_str(), stdout);
}

}  // namespace

int main(int argc, char** argv) {
  const Options o = parse_args(argc, argv);
  start_signal_thread();
  std::FILE* text = o.json ? stderr : stdout;
  std::fprintf(text, "dds_bench: %s, domain %d, profile %s, weights' size known: %s\n", dds::vendor_name(o.vendor),
               o.domain, dds::profile_path(participant_options(o, "x")).c_str(),
               !o.data_sharing                                               ? "no"
               : o.vendor == dds::Vendor::kFastDds && o.security_dir.empty() ? "yes (Fast DDS data-sharing)"
                                                                             : "yes (unused by this vendor/security)");
  bool ok = true;
  std::vector<EpisodeResult> eps;
  std::optional<BroadcastResult> bc;
  try {
    if (o.what != "broadcast") {
      std::vector<int> counts{1};
      if (o.actors != 1) counts.push_back(o.actors);
      for (int w : counts) {
        if (g_stop) break;
        eps.push_back(measure_episodes(o, w));
        print_episodes_text(text, eps.back());
        std::fflush(text);
        ok = ok && eps.back().ok;
      }
    }
    if (o.what != "episodes" && !g_stop) {
      bc = measure_broadcast(o);
      print_broadcast_text(text, *bc, o.rate_hz);
      ok = ok && bc->ok;
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "dds_bench: %s\n", e.what());
    ok = false;
  }
  dds::remove_leftover_shm(o.domain);
  if (o.json) print_json(o, eps, bc ? &*bc : nullptr);
  if (g_stop) return 130;
  return ok ? 0 : 1;
}
