#include "tdaher/config/config.h"

#include <arpa/inet.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cmath>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <variant>

namespace tdaher::config {
namespace {

using StringList = std::vector<std::string>;
using Target = std::variant<int*, std::int64_t*, std::uint64_t*, double*, float*, bool*, std::string*, StringList*>;

// The shortest text that reads back as the same float ("0.001", not "0.00100000005").
std::string float_text(float v) {
  char buf[32];
  for (int digits = 6; digits <= 9; ++digits) {
    std::snprintf(buf, sizeof buf, "%.*g", digits, static_cast<double>(v));
    if (std::strtof(buf, nullptr) == v) break;
  }
  return buf;
}

// What each string (or list item) must be, beyond `choices`.
enum class Format { kAny, kIpv4 };

struct Field {
  std::string path;
  Target target;
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  std::vector<std::string> choices;  // for strings; empty = any
  std::string help;
  Format format = Format::kAny;
};

constexpr double kInf = std::numeric_limits<double>::infinity();

// The schema: every configurable value, once.
std::vector<Field> fields(RunConfig& c) {
  return {
      {"task", &c.task, 0, 0, {"FetchReach", "FetchPush", "FetchSlide", "FetchPickAndPlace"}, "Fetch task"},
      {"seed", &c.seed, 0, kInf, {}, "seed of every random stream in the run"},
      {"reward", &c.reward, 0, 0, {"sparse", "dense"}, "sparse: -(d > 0.05); dense: -d"},
      {"train.epochs", &c.train.epochs, 1, 1e6, {}, "epochs (each ends with test rollouts)"},
      {"train.cycles_per_epoch", &c.train.cycles_per_epoch, 1, 1e6, {}, "rollout/update cycles per epoch"},
      {"train.n_actors", &c.train.n_actors, 1, 1024, {}, "rollout workers"},
      {"train.rollouts_per_actor", &c.train.rollouts_per_actor, 1, 1024, {}, "episodes per worker per cycle"},
      {"train.batches_per_cycle", &c.train.batches_per_cycle, 0, 1e6, {}, "gradient steps per cycle"},
      {"train.batch_size", &c.train.batch_size, 1, 1 << 20, {}, "transitions per gradient step"},
      {"train.n_test_rollouts",
       &c.train.n_test_rollouts,
       1,
       1e6,
       {},
       "deterministic test episodes per worker per test round (async distributed: actors 0 .. n_actors-1 run them, "
       "however many actors)"},
      {"train.eval_every",
       &c.train.eval_every,
       0,
       1e12,
       {},
       "training env steps between test rounds, one progress row each, besides each epoch's (0: once per epoch)"},
      {"train.max_env_steps",
       &c.train.max_env_steps,
       0,
       1e12,
       {},
       "stop after this many training env steps (0: no cap)"},
      {"train.checkpoint_every", &c.train.checkpoint_every, 1, 1e6, {}, "epochs between checkpoints"},
      {"train.rollout_threads",
       &c.train.rollout_threads,
       0,
       1024,
       {},
       "--inproc: threads stepping the workers' episodes (0: one per core; any count gives the same run)"},
      {"train.profile",
       &c.train.profile,
       0,
       0,
       {},
       "print where the wall time went at the end: --inproc its parts (rollouts, replay, sampling, updates, test "
       "rounds, checkpoints); distributed each node's parts and CPU seconds"},
      {"ddpg.threads",
       &c.ddpg.threads,
       0,
       256,
       {},
       "learner threads: each update is split across them, by pass and by rows (0: one per core; a fixed count "
       "reproduces a run, and 2 threads give 1 thread's updates where the actor steps)"},
      {"ddpg.precision",
       &c.ddpg.precision,
       0,
       0,
       {"fp32", "bf16"},
       "the nets' matrix products: fp32, or bf16 operands with fp32 sums (parameters, Adam and targets stay fp32; "
       "needs AVX-512)"},
      {"ddpg.hidden", &c.ddpg.hidden, 1, 8192, {}, "units per hidden layer"},
      {"ddpg.layers", &c.ddpg.layers, 1, 16, {}, "hidden layers in actor and critic"},
      {"ddpg.layer_norm", &c.ddpg.layer_norm, 0, 0, {}, "LayerNorm before each hidden ReLU, in actor and critic"},
      {"ddpg.twin_critics",
       &c.ddpg.twin_critics,
       0,
       0,
       {},
       "clipped double Q (TD3): two critics learn from the smaller of their targets' values; the actor follows the "
       "first"},
      {"ddpg.critics",
       &c.ddpg.critics,
       1,
       16,
       {},
       "critics in an ensemble (REDQ): each learns from the smallest of ddpg.target_critics of their targets' "
       "values, drawn at every update; the actor follows their mean (1: DDPG's one critic)"},
      {"ddpg.target_critics",
       &c.ddpg.target_critics,
       0,
       16,
       {},
       "ensemble critics whose smallest target value makes each update's target, drawn at random per update (0: "
       "all ddpg.critics)"},
      {"ddpg.actor_every",
       &c.ddpg.actor_every,
       1,
       1000,
       {},
       "the actor steps on every this-many-th update only (TD3's policy delay); the others are the critics' "
       "alone"},
      {"ddpg.actor_lr", &c.ddpg.actor_lr, 0, 1, {}, "actor Adam learning rate"},
      {"ddpg.critic_lr", &c.ddpg.critic_lr, 0, 1, {}, "critic Adam learning rate"},
      {"ddpg.polyak", &c.ddpg.polyak, 0, 1, {}, "target <- polyak * target + (1 - polyak) * main"},
      {"ddpg.target_update_every",
       &c.ddpg.target_update_every,
       0,
       1e6,
       {},
       "gradient steps between target updates (0: once per cycle, after its batches)"},
      {"ddpg.gamma", &c.ddpg.gamma, 0, 1, {}, "discount"},
      {"ddpg.action_l2", &c.ddpg.action_l2, 0, kInf, {}, "weight of the actor's mean squared action"},
      {"ddpg.clip_return", &c.ddpg.clip_return, 0, kInf, {}, "critic targets clipped to [-clip_return, 0]"},
      {"ddpg.norm_eps", &c.ddpg.norm_eps, 0, kInf, {}, "normaliser std floor"},
      {"ddpg.norm_clip", &c.ddpg.norm_clip, 0, kInf, {}, "normalised inputs clipped to +-norm_clip"},
      {"ddpg.clip_obs", &c.ddpg.clip_obs, 0, kInf, {}, "raw observations and goals clipped to +-clip_obs"},
      {"explore.random_eps", &c.explore.random_eps, 0, 1, {}, "probability of a uniformly random action"},
      {"explore.noise_eps", &c.explore.noise_eps, 0, kInf, {}, "Gaussian action noise std (fraction of range)"},
      {"explore.approach_p",
       &c.explore.approach_p,
       0,
       1,
       {},
       "per exploring step while the gripper is > 3 cm from the object: probability of a step toward it instead "
       "(RHER-style guided exploration; 0: off)"},
      {"explore.relay_p",
       &c.explore.relay_p,
       0,
       1,
       {},
       "her.relay: per exploring step while the gripper is > 3 cm from the object, probability that the learned reach "
       "policy acts (RHER: 0.5)"},
      {"her.strategy",
       &c.her.strategy,
       0,
       0,
       {"future", "futureactual", "none"},
       "hindsight relabelling: future; futureactual (half of the relabelled goals are other episodes' desired goals); "
       "none"},
      {"her.replay_k", &c.her.replay_k, 0, 1000, {}, "relabel probability 1 - 1/(1 + k)"},
      {"her.goal_jitter",
       &c.her.goal_jitter,
       0,
       1,
       {},
       "GER: radius (m) of the uniform ball a sampled goal moves in (0: off)"},
      {"her.goal_jitter_p", &c.her.goal_jitter_p, 0, 1, {}, "GER: probability that a sampled goal is jittered"},
      {"her.relay",
       &c.her.relay,
       0,
       0,
       {},
       "RHER's relay: the nets also learn the sub-task 'gripper to the object' (one more update per batch, on a reach "
       "batch), and exploration uses it (explore.relay_p)"},
      {"replay.capacity", &c.replay.capacity, 50, 1e10, {}, "replay buffer size in transitions"},
      {"tda.enabled", &c.tda.enabled, 0, 0, {}, "transformed data augmentation on (off: plain HER)"},
      {"tda.copies", &c.tda.copies, 1, 1000, {}, "m: augmented with probability eps m / (1 + eps m)"},
      {"tda.translate", &c.tda.ranges.translate, 0, 0, {}, "random translations"},
      {"tda.translate_x", &c.tda.ranges.translate_x, 0, 1, {}, "translation range in x, +-m"},
      {"tda.translate_y", &c.tda.ranges.translate_y, 0, 1, {}, "translation range in y, +-m"},
      {"tda.translate_z", &c.tda.ranges.translate_z, 0, 1, {}, "translation range in z, +-m"},
      {"tda.rotate", &c.tda.ranges.rotate, 0, 0, {}, "random rotations about a vertical axis"},
      {"tda.rotate_max_deg", &c.tda.ranges.rotate_max_deg, 0, 180, {}, "rotation range, +-degrees"},
      {"tda.pivot_x", &c.tda.ranges.pivot_x, -10, 10, {}, "x of the vertical rotation axis"},
      {"tda.pivot_y", &c.tda.ranges.pivot_y, -10, 10, {}, "y of the vertical rotation axis"},
      {"tda.mirror", &c.tda.ranges.mirror, 0, 0, {}, "random mirrors across the plane y = mirror_y"},
      {"tda.mirror_y", &c.tda.ranges.mirror_y, -10, 10, {}, "mirror plane (0.7441: the robot's own)"},
      {"tda.mirror_prob", &c.tda.ranges.mirror_prob, 0, 1, {}, "probability that a transform mirrors"},
      {"tda.max_resample", &c.tda.ranges.max_resample, 0, 1000, {}, "re-draws when an action leaves [-1, 1]"},
      {"tda.schedule", &c.tda.schedule, 0, 0, {"reward", "constant", "exponential"}, "participation factor schedule"},
      {"tda.metric", &c.tda.metric, 0, 0, {"test_success", "test_return"}, "metric the reward schedule watches"},
      {"tda.r_target", &c.tda.r_target, -50, 1, {}, "Algorithm 1: eps is 0 once the metric reaches this"},
      {"tda.r_threshold", &c.tda.r_threshold, -50, 1, {}, "Algorithm 1: first threshold"},
      {"tda.n_steps", &c.tda.n_steps, 1, 10000, {}, "Algorithm 1: steps from eps 1 to 0"},
      {"tda.epsilon", &c.tda.epsilon, 0, 1, {}, "constant eps, or the exponential schedule's start"},
      {"tda.decay", &c.tda.decay, 0, 1, {}, "exponential schedule: eps *= decay per epoch"},
      {"dds.run", &c.dds.run, 0, 0, {}, "run name, the DDS topic prefix (empty: the run dir's name, else TASK-seedN)"},
      {"dds.vendor", &c.dds.vendor, 0, 0, {"fastdds", "cyclonedds"}, "DDS implementation of the distributed run"},
      {"dds.schedule",
       &c.dds.schedule,
       0,
       0,
       {"async", "lockstep"},
       "async: free-running, rate-limited; lockstep: reproduces --inproc"},
      {"dds.domain_id", &c.dds.domain_id, 0, 230, {}, "DDS domain id (concurrent runs: distinct ids)"},
      {"dds.samples_per_insert",
       &c.dds.samples_per_insert,
       0,
       1e6,
       {},
       "sampled per inserted transition (0: as lockstep)"},
      {"dds.min_replay_size",
       &c.dds.min_replay_size,
       0,
       1e10,
       {},
       "transitions stored before the first batch (0: one cycle)"},
      {"dds.error_buffer", &c.dds.error_buffer, 0, 1e12, {}, "rate limiter tolerance in samples (0: two cycles)"},
      {"dds.credits", &c.dds.credits, 1, 1024, {}, "batches the learner keeps requested ahead"},
      {"dds.weights_timeout",
       &c.dds.weights_timeout,
       0,
       86400,
       {},
       "async actors: seconds without any weights once the learner's writer is gone while another is matched (or "
       "while a second one is matched beside it), or without the actor's DDS loop coming round, before the actor "
       "exits to be restarted (0: never)"},
      {"dds.eval",
       &c.dds.eval,
       0,
       0,
       {"inline", "background"},
       "async actors' test episodes: inline (between exploring episodes) or background (a nice-19 thread beside "
       "exploring, on the cores training leaves idle)"},
      {"dds.peers",
       &c.dds.peers,
       0,
       0,
       {},
       "unicast discovery peers: the other hosts (multi-host runs)",
       Format::kIpv4},
      {"dds.interfaces",
       &c.dds.interfaces,
       0,
       0,
       {},
       "local addresses DDS may use (empty: the profile's)",
       Format::kIpv4},
      {"dds.transport",
       &c.dds.transport,
       0,
       0,
       {"shm", "udp"},
       "shm: the profile's shared memory + UDP; udp: UDP only"},
      {"dds.max_message_size",
       &c.dds.max_message_size,
       0,
       65500,
       {},
       "largest UDP datagram DDS sends, bytes (0: the profile's; 1472 below a 1500-byte MTU: no IP fragments, for "
       "links that lose packets)"},
      {"dds.profile", &c.dds.profile, 0, 0, {}, "vendor XML profile (empty: deploy/dds/<vendor>_local.xml)"},
      {"dds.security.enabled",
       &c.dds.security.enabled,
       0,
       0,
       {},
       "DDS Security: authentication, access control, encryption (the files in dds.security.dir)"},
      {"dds.security.dir",
       &c.dds.security.dir,
       0,
       0,
       {},
       "folder of `tdaher security init`: ca.pem, governance.p7s, permissions.p7s, IDENTITY.pem/.key"},
      {"dds.insecure",
       &c.dds.insecure,
       0,
       0,
       {},
       "allow a multi-host run (dds.peers, a non-loopback dds.interfaces) without DDS Security (docs/security.md)"},
  };
}

std::string type_name(const Target& t) {
  return std::visit(
      [](auto* p) -> std::string {
        using T = std::remove_pointer_t<decltype(p)>;
        if constexpr (std::is_same_v<T, bool>)
          return "a boolean";
        else if constexpr (std::is_same_v<T, std::string>)
          return "a string";
        else if constexpr (std::is_same_v<T, StringList>)
          return "a list of strings";
        else if constexpr (std::is_same_v<T, double> || std::is_same_v<T, float>)
          return "a number";
        else
          return "an integer";
      },
      t);
}

std::string join(const std::vector<std::string>& v);

std::string value_string(const Target& t) {
  return std::visit(
      [](auto* p) -> std::string {
        using T = std::remove_pointer_t<decltype(p)>;
        if constexpr (std::is_same_v<T, bool>)
          return *p ? "true" : "false";
        else if constexpr (std::is_same_v<T, std::string>)
          return p->empty() ? "\"\"" : *p;
        else if constexpr (std::is_same_v<T, StringList>)
          return std::string("[").append(join(*p)).append("]");
        else if constexpr (std::is_same_v<T, float>)
          return float_text(*p);
        else {
          std::ostringstream s;
          s << *p;
          return s.str();
        }
      },
      t);
}

std::string join(const std::vector<std::string>& v) {
  std::string out;
  for (const auto& s : v) out += (out.empty() ? "" : ", ") + s;
  return out;
}

// 1000000 rather than 1e+06 for whole numbers.
std::string bound(double v) {
  std::ostringstream s;
  if (v == std::floor(v) && std::abs(v) < 1e15) {
    s << static_cast<long long>(v);
  } else {
    s << v;
  }
  return s.str();
}

std::string expectation(const Field& f) {
  if (f.format == Format::kIpv4) {
    return std::holds_alternative<StringList*>(f.target) ? "a list of IPv4 addresses" : "an IPv4 address";
  }
  std::string e = type_name(f.target);
  if (!f.choices.empty()) return e + ", one of " + join(f.choices);
  if (std::holds_alternative<std::string*>(f.target) || std::holds_alternative<bool*>(f.target)) return e;
  if (std::isfinite(f.lo) && std::isfinite(f.hi)) return e + " in [" + bound(f.lo) + ", " + bound(f.hi) + "]";
  if (std::isfinite(f.lo)) return e + " >= " + bound(f.lo);
  return e;
}

// A loaded YAML tree plus where each leaf came from (the file or a --set).
class Loader {
 public:
  Loader(RunConfig& c, std::string file) : fields_(fields(c)), file_(std::move(file)) {}

  // The file (if any), then the overrides in order, then one check of every key and value.
  void load(const std::vector<std::string>& overrides, bool with_file) {
    if (with_file) parse_file();
    for (const std::string& o : overrides) apply_override(o);
    check_keys(root_, "");
    read_values();
  }

 private:
  void parse_file() {
    try {
      root_ = YAML::LoadFile(file_);
    } catch (const YAML::BadFile&) {
      throw ConfigError(file_ + ": cannot read the config file");
    } catch (const YAML::Exception& e) {
      throw ConfigError(file_ + ": not valid YAML: " + e.what());
    }
    // An empty file is more likely a mistake (a wrong path, a failed copy) than a wish for every default.
    if (root_.IsNull()) throw ConfigError(file_ + ": the config file is empty (no keys; at least `task:` is expected)");
    if (!root_.IsMap()) throw ConfigError(file_ + ": expected a mapping of keys at the top level");
    check_no_key_twice(root_, "");
  }

  // A key's name; YAML also allows a mapping or a list as a key ("? [a, b]: 1"), which no config
  // key is (the fuzzer's first find here: yaml-cpp's bad conversion escaped the loader).
  std::string key_name(const YAML::Node& key, const std::string& prefix) const {
    if (!key.IsScalar()) {
      throw ConfigError(file_ + ": a key " +
                        (prefix.empty() ? "at the top level" : "under '" + prefix.substr(0, prefix.size() - 1) + "'") +
                        " is a mapping or a list (line " + std::to_string(key.Mark().line + 1) + "), not a name");
    }
    return key.Scalar();
  }

  // YAML leaves a key given twice to the parser (yaml-cpp keeps both, and a lookup sees the
  // first): refused, so that the value that counts is never a guess.
  void check_no_key_twice(const YAML::Node& node, const std::string& prefix) const {
    std::set<std::string> seen;
    for (const auto& kv : node) {
      const std::string path = prefix + key_name(kv.first, prefix);
      if (!seen.insert(path).second) throw ConfigError(file_ + ": key '" + path + "' is given twice");
      if (kv.second.IsMap()) check_no_key_twice(kv.second, path + ".");
    }
  }

  void apply_override(const std::string& assignment) {
    const auto eq = assignment.find('=');
    if (eq == std::string::npos || eq == 0) {
      throw ConfigError("--set '" + assignment + "': expected key.path=value");
    }
    const std::string path = assignment.substr(0, eq);
    if (!find(path)) throw ConfigError("--set " + path + ": " + unknown_key_message(path));
    YAML::Node value;
    try {
      value = YAML::Load(assignment.substr(eq + 1));
    } catch (const YAML::Exception& e) {
      throw ConfigError("--set " + path + ": cannot parse the value: " + e.what());
    }
    YAML::Node node = root_;
    std::istringstream parts(path);
    std::vector<std::string> keys;
    for (std::string k; std::getline(parts, k, '.');) keys.push_back(k);
    for (std::size_t i = 0; i + 1 < keys.size(); ++i) {
      if (!node[keys[i]] || !node[keys[i]].IsMap()) node[keys[i]] = YAML::Node(YAML::NodeType::Map);
      node.reset(node[keys[i]]);  // rebind: operator= would overwrite the parent's value
    }
    node[keys.back()] = value.IsNull() ? YAML::Node("") : value;
    source_[path] = "--set " + path;
  }

  void check_keys(const YAML::Node& node, const std::string& prefix) {
    for (const auto& kv : node) {
      const std::string path = prefix + key_name(kv.first, prefix);
      if (find(path)) continue;
      if (has_children(path)) {
        if (!kv.second.IsMap()) throw ConfigError(file_ + ": key '" + path + "' expects a mapping of keys");
        check_keys(kv.second, path + ".");
        continue;
      }
      throw ConfigError(file_ + ": " + unknown_key_message(path));
    }
  }

  void read_values() {
    for (const Field& f : fields_) {
      YAML::Node node = lookup(f.path);
      if (!node) continue;
      const std::string where = source_.count(f.path) ? source_[f.path] : file_ + ": key '" + f.path + "'";
      if (auto* list = std::get_if<StringList*>(&f.target)) {
        **list = read_list(node, f, where);
        continue;
      }
      if (!node.IsScalar()) throw ConfigError(where + " expects " + expectation(f));
      const std::string text = node.Scalar();
      const std::string bad = where + " expects " + expectation(f) + ", got '" + text + "'";
      try {
        std::visit([&](auto* p) { assign(p, node, f, bad); }, f.target);
      } catch (const YAML::Exception&) {
        throw ConfigError(bad);
      }
    }
  }

  // A YAML sequence of strings, or one string of comma-separated items (how --set writes a
  // list: dds.peers=10.0.0.1,10.0.0.2); empty or null is the empty list.
  static StringList read_list(const YAML::Node& node, const Field& f, const std::string& where) {
    StringList items;
    if (node.IsSequence()) {
      for (const YAML::Node& item : node) {
        if (!item.IsScalar()) throw ConfigError(where + " expects " + expectation(f) + ", got a nested list or map");
        items.push_back(item.Scalar());
      }
    } else if (node.IsScalar()) {
      std::istringstream parts(node.Scalar());
      for (std::string item; std::getline(parts, item, ',');) {
        const auto a = item.find_first_not_of(" \t"), b = item.find_last_not_of(" \t");
        items.push_back(a == std::string::npos ? "" : item.substr(a, b - a + 1));
      }
      if (items.size() == 1 && items[0].empty()) items.clear();  // "" (or a bare `key:`)
    } else if (!node.IsNull()) {
      throw ConfigError(where + " expects " + expectation(f) + ", got a map");
    }
    for (std::size_t i = 0; i < items.size(); ++i) {
      if (!valid(items[i], f)) {
        throw ConfigError(where + " expects " + expectation(f) + ", got '" + items[i] + "' (item " +
                          std::to_string(i + 1) + ")");
      }
    }
    return items;
  }

  static bool valid(const std::string& text, const Field& f) {
    if (!f.choices.empty() && std::find(f.choices.begin(), f.choices.end(), text) == f.choices.end()) return false;
    in_addr addr{};
    return f.format != Format::kIpv4 || inet_pton(AF_INET, text.c_str(), &addr) == 1;
  }

  template <typename T> static void assign(T* out, const YAML::Node& node, const Field& f, const std::string& bad) {
    if constexpr (std::is_same_v<T, std::string>) {
      *out = node.as<std::string>();
      if (!valid(*out, f)) throw ConfigError(bad);
    } else if constexpr (std::is_same_v<T, StringList>) {
      throw ConfigError(bad);  // lists are read by read_list
    } else if constexpr (std::is_same_v<T, bool>) {
      *out = node.as<bool>();
    } else if constexpr (std::is_same_v<T, float>) {
      // read as a double, checked, then rounded once to the float the learner uses
      const double d = node.as<double>();
      if (!std::isfinite(d) || d < f.lo || d > f.hi) throw ConfigError(bad);
      *out = static_cast<float>(d);
    } else {
      // integers must be written as integers: yaml-cpp would truncate "3.5" only for some types
      if constexpr (!std::is_same_v<T, double>) {
        if (node.Scalar().find_first_of(".eE") != std::string::npos &&
            node.Scalar().find_first_not_of("0123456789+-.eE") == std::string::npos) {
          const double d = node.as<double>();
          // range first: casting a double beyond T's range (1e300) is undefined behaviour
          if (d != std::floor(d) || d < f.lo || d > f.hi || d >= static_cast<double>(std::numeric_limits<T>::max())) {
            throw ConfigError(bad);
          }
          *out = static_cast<T>(d);
        } else {
          *out = node.as<T>();
        }
      } else {
        *out = node.as<double>();
        if (!std::isfinite(*out)) throw ConfigError(bad);
      }
      const double v = static_cast<double>(*out);
      if (v < f.lo || v > f.hi) throw ConfigError(bad);
    }
  }

  const Field* find(const std::string& path) const {
    for (const Field& f : fields_) {
      if (f.path == path) return &f;
    }
    return nullptr;
  }
  bool has_children(const std::string& path) const {
    return std::any_of(fields_.begin(), fields_.end(),
                       [&](const Field& f) { return f.path.rfind(path + ".", 0) == 0; });
  }
  // Names the keys beside the unknown one, under its nearest known section ('foo.bar' lists the
  // top-level keys, 'dds.security.nope' those under dds.security).
  std::string unknown_key_message(const std::string& path) const {
    const auto section_of = [](const std::string& p) {
      const auto dot = p.rfind('.');
      return dot == std::string::npos ? std::string() : p.substr(0, dot);
    };
    std::string parent = section_of(path);
    while (!parent.empty() && !has_children(parent)) parent = section_of(parent);
    const std::string prefix = parent.empty() ? "" : parent + ".";
    std::vector<std::string> siblings;
    for (const Field& f : fields_) {
      if (f.path.rfind(prefix, 0) != 0) continue;
      std::string rest = f.path.substr(prefix.size());
      rest = rest.substr(0, rest.find('.'));
      if (std::find(siblings.begin(), siblings.end(), rest) == siblings.end()) siblings.push_back(rest);
    }
    return "unknown key '" + path + "' (known keys" + (parent.empty() ? "" : " under " + parent) + ": " +
           join(siblings) + ")";
  }
  YAML::Node lookup(const std::string& path) const {
    YAML::Node node = root_;
    std::istringstream parts(path);
    for (std::string k; std::getline(parts, k, '.');) {
      if (!node.IsMap() || !node[k]) return YAML::Node(YAML::NodeType::Undefined);
      node.reset(node[k]);
    }
    return node;
  }

  std::vector<Field> fields_;
  std::string file_;
  YAML::Node root_ = YAML::Node(YAML::NodeType::Map);
  std::map<std::string, std::string> source_;
};

// What one key's range cannot say.
void check_gaps(const RunConfig& c, const std::string& source) {
  if (c.ddpg.target_critics > c.ddpg.critics) {
    throw ConfigError(source + ": ddpg.target_critics " + std::to_string(c.ddpg.target_critics) +
                      " exceeds ddpg.critics " + std::to_string(c.ddpg.critics) +
                      ": the target's minimum is taken over a subset of the critics");
  }
  if (c.ddpg.twin_critics && (c.ddpg.critics > 1 || c.ddpg.target_critics > 0)) {
    throw ConfigError(source + ": ddpg.twin_critics with ddpg.critics " + std::to_string(c.ddpg.critics) +
                      " and ddpg.target_critics " + std::to_string(c.ddpg.target_critics) +
                      ": choose one (twin critics are two critics whose actor follows the first; an ensemble's "
                      "actor follows the mean of ddpg.critics)");
  }
  if (c.her.relay && c.ddpg.actor_every % 2 == 0) {
    throw ConfigError(source + ": ddpg.actor_every " + std::to_string(c.ddpg.actor_every) +
                      " with her.relay: the relay's updates alternate task and reach batches, so an even delay "
                      "would step the actor on reach batches only; use an odd ddpg.actor_every");
  }
  if (c.dds.max_message_size != 0 && c.dds.max_message_size < 1024) {
    throw ConfigError(source +
                      ": key 'dds.max_message_size' expects 0 (the profile's) or an integer in [1024, 65500], got " +
                      std::to_string(c.dds.max_message_size));
  }
  if (c.dds.max_message_size != 0 && c.dds.vendor == "fastdds" && c.dds.security.enabled) {
    throw ConfigError(source + ": dds.max_message_size " + std::to_string(c.dds.max_message_size) +
                      " with dds.security on Fast DDS: its security handshake's messages are not fragmented and "
                      "do not fit, so no node would authenticate; leave it 0 or use dds.vendor=cyclonedds");
  }
}

}  // namespace

RunConfig load(const std::string& path, const std::vector<std::string>& overrides) {
  RunConfig c;
  Loader(c, path).load(overrides, true);
  check_gaps(c, path);
  return c;
}

RunConfig from_overrides(const std::vector<std::string>& overrides) {
  RunConfig c;
  Loader(c, "(defaults)").load(overrides, false);
  check_gaps(c, "(defaults)");
  return c;
}

std::string to_yaml(const RunConfig& config) {
  RunConfig copy = config;
  YAML::Node root(YAML::NodeType::Map);
  for (const Field& f : fields(copy)) {
    YAML::Node node = root;
    std::istringstream parts(f.path);
    std::vector<std::string> keys;
    for (std::string k; std::getline(parts, k, '.');) keys.push_back(k);
    for (std::size_t i = 0; i + 1 < keys.size(); ++i) {
      if (!node[keys[i]]) node[keys[i]] = YAML::Node(YAML::NodeType::Map);
      node.reset(node[keys[i]]);  // rebind: operator= would overwrite the parent's value
    }
    std::visit(
        [&](auto* p) {
          if constexpr (std::is_same_v<std::remove_pointer_t<decltype(p)>, float>)
            node[keys.back()] = float_text(*p);
          else
            node[keys.back()] = *p;
        },
        f.target);
    if (std::holds_alternative<StringList*>(f.target)) node[keys.back()].SetStyle(YAML::EmitterStyle::Flow);
  }
  YAML::Emitter out;
  out.SetDoublePrecision(15);  // 0.95 stays 0.95; every shipped value round-trips
  out << root;
  return std::string(out.c_str()) + "\n";
}

std::vector<std::pair<std::string, std::string>> field_values(const RunConfig& config) {
  RunConfig copy = config;
  std::vector<std::pair<std::string, std::string>> out;
  for (const Field& f : fields(copy)) out.emplace_back(f.path, value_string(f.target));
  return out;
}

std::string reference() {
  RunConfig defaults;
  std::string out;
  for (const Field& f : fields(defaults)) {
    out += f.path + " (" + expectation(f) + "; default " + value_string(f.target) + "): " + f.help + "\n";
  }
  return out;
}

}  // namespace tdaher::config
