// tdaher._core: the C++ libraries as Python sees them. The Python package (tdaher/__init__.py)
// wraps these in a Gymnasium-style interface; nothing here re-implements what the libraries do.
// Every C++ exception becomes a Python one with its message (pybind11: std::invalid_argument ->
// ValueError, other std::exception -> RuntimeError), never an abort of the interpreter.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "tdaher/envs/fetch_env.h"
#include "tdaher/envs/scripted.h"
#include "tdaher/envs/task.h"
#include "tdaher/experiment/run_folder.h"
#include "tdaher/experiment/trained_policy.h"
#include "tdaher/plot/curves.h"

namespace py = pybind11;

namespace tdaher::python {
namespace {

using DoubleArray = py::array_t<double, py::array::c_style | py::array::forcecast>;
using FloatArray = py::array_t<float, py::array::c_style | py::array::forcecast>;

const envs::TaskSpec& require_task(const std::string& name) {
  const envs::TaskSpec* task = envs::find_task(name);
  if (!task) throw std::invalid_argument("unknown task '" + name + "'; choose one of " + envs::task_names());
  return *task;
}

py::array_t<double> to_array(const std::vector<double>& v) {
  return py::array_t<double>(static_cast<py::ssize_t>(v.size()), v.data());
}

py::dict to_dict(const envs::Observation& obs) {
  py::dict d;
  d["observation"] = to_array(obs.observation);
  d["achieved_goal"] = to_array(obs.achieved_goal);
  d["desired_goal"] = to_array(obs.desired_goal);
  return d;
}

// The leading shape of `a`, whose last dimension must be `last` (the message names `what`).
std::vector<py::ssize_t> leading_shape(const py::array& a, py::ssize_t last, const std::string& what) {
  if (a.ndim() < 1 || a.shape(a.ndim() - 1) != last) {
    std::string shape = "(";
    for (py::ssize_t i = 0; i < a.ndim(); ++i) {
      if (i > 0) shape += ", ";
      shape += std::to_string(a.shape(i));
    }
    throw std::invalid_argument(what + " must have shape (..., " + std::to_string(last) + "), got " + shape +
                                (a.ndim() == 1 ? ",)" : ")"));
  }
  return {a.shape(), a.shape() + a.ndim() - 1};
}

py::ssize_t rows_of(const std::vector<py::ssize_t>& leading) {
  py::ssize_t n = 1;
  for (py::ssize_t d : leading) n *= d;
  return n;
}

// One Fetch env: FetchEnv as the rollout command and the actors step it.
class Env {
 public:
  Env(const std::string& task, bool dense)
      : env_(require_task(task), dense ? envs::RewardType::kDense : envs::RewardType::kSparse),
        obs_(env_.make_observation()) {}

  py::dict reset(std::optional<std::uint64_t> seed) {
    if (seed) {
      env_.reset(*seed, &obs_);
    } else {
      env_.reset(&obs_);
    }
    return to_dict(obs_);
  }

  // (obs, reward, is_success)
  py::tuple step(const DoubleArray& action) {
    if (action.ndim() != 1 || action.shape(0) != envs::kActionDim) {
      throw std::invalid_argument("action must have shape (" + std::to_string(envs::kActionDim) + ",), got " +
                                  std::to_string(action.size()) + " values in " + std::to_string(action.ndim()) +
                                  " dimensions");
    }
    const envs::StepResult r = env_.step({action.data(), static_cast<std::size_t>(envs::kActionDim)}, &obs_);
    return py::make_tuple(to_dict(obs_), r.reward, r.is_success);
  }

  py::array_t<double> compute_reward(const DoubleArray& achieved, const DoubleArray& desired) const {
    const auto shape = leading_shape(achieved, envs::kGoalDim, "achieved_goal");
    if (leading_shape(desired, envs::kGoalDim, "desired_goal") != shape) {
      throw std::invalid_argument("achieved_goal and desired_goal must have the same shape");
    }
    const auto n = static_cast<std::size_t>(rows_of(shape));
    py::array_t<double> rewards(shape);
    env_.compute_reward({achieved.data(), 3 * n}, {desired.data(), 3 * n}, {rewards.mutable_data(), n});
    return rewards;
  }

  int episode_step() const { return env_.episode_step(); }
  std::int64_t sim_warnings() const { return env_.sim_warnings(); }

 private:
  envs::FetchEnv env_;
  envs::Observation obs_;
};

// The hand-written controller of `tdaher rollout --policy scripted`.
class Scripted {
 public:
  explicit Scripted(const std::string& task) : task_(require_task(task)), policy_(envs::make_scripted_policy(task_)) {}
  void reset() { policy_->reset(); }
  py::array_t<double> act(const DoubleArray& observation, const DoubleArray& achieved, const DoubleArray& desired) {
    envs::Observation obs;
    const auto copy = [](const DoubleArray& a, std::size_t n, const char* what) {
      if (a.ndim() != 1 || static_cast<std::size_t>(a.size()) != n) {
        throw std::invalid_argument(std::string(what) + " must have shape (" + std::to_string(n) + ",)");
      }
      return std::vector<double>(a.data(), a.data() + n);
    };
    obs.observation = copy(observation, static_cast<std::size_t>(task_.obs_dim()), "observation");
    obs.achieved_goal = copy(achieved, envs::kGoalDim, "achieved_goal");
    obs.desired_goal = copy(desired, envs::kGoalDim, "desired_goal");
    const std::array<double, envs::kActionDim> a = policy_->act(obs);
    return py::array_t<double>(envs::kActionDim, a.data());
  }

 private:
  const envs::TaskSpec& task_;
  std::unique_ptr<envs::ScriptedPolicy> policy_;
};

// A run's deterministic policy (experiment::TrainedPolicy) on batches of NumPy rows.
class Policy {
 public:
  explicit Policy(const std::string& path) : policy_(path) {}

  // o (..., obs_dim) and g (..., 3) -> u (..., action_dim), float32 as the actors compute it.
  py::array_t<float> act(const FloatArray& o, const FloatArray& g) {
    const auto shape = leading_shape(o, policy_.obs_dim(), "observation");
    if (leading_shape(g, envs::kGoalDim, "desired_goal") != shape) {
      throw std::invalid_argument("observation and desired_goal must have the same leading shape");
    }
    std::vector<py::ssize_t> out_shape = shape;
    out_shape.push_back(policy_.action_dim());
    py::array_t<float> u(out_shape);
    const auto n = static_cast<int>(rows_of(shape));
    policy_.act(o.data(), g.data(), n, u.mutable_data());
    return u;
  }

  const experiment::TrainedPolicy& trained() const { return policy_; }

 private:
  experiment::TrainedPolicy policy_;
};

py::list tasks() {
  py::list out;
  for (const envs::TaskSpec& t : envs::all_tasks()) {
    py::dict d;
    d["name"] = std::string(t.name);
    d["obs_dim"] = t.obs_dim();
    d["goal_dim"] = envs::kGoalDim;
    d["action_dim"] = envs::kActionDim;
    d["max_episode_steps"] = envs::kMaxEpisodeSteps;
    out.append(d);
  }
  return out;
}

py::array_t<float> rows(const std::vector<float>& v, py::ssize_t width) {
  return py::array_t<float>({static_cast<py::ssize_t>(v.size()) / width, width}, v.data());
}

// `tdaher eval`'s episodes: (success rate, [episode dicts] when asked).
py::tuple evaluate(const std::string& run_dir, int episodes, bool return_episodes) {
  if (episodes < 1) throw std::invalid_argument("episodes must be at least 1 (got " + std::to_string(episodes) + ")");
  std::vector<actor::EpisodeResult> results;
  double rate = 0;
  {
    py::gil_scoped_release release;
    rate = experiment::evaluate_run(run_dir, episodes, [&](int, const actor::EpisodeResult& r) {
      if (return_episodes) results.push_back(r);
    });
  }
  py::list out;
  for (const actor::EpisodeResult& r : results) {
    const auto obs_dim = static_cast<py::ssize_t>(r.episode.o.size() / (envs::kMaxEpisodeSteps + 1));
    py::dict d;
    d["observation"] = rows(r.episode.o, obs_dim);
    d["achieved_goal"] = rows(r.episode.ag, envs::kGoalDim);
    d["desired_goal"] = rows(r.episode.g, envs::kGoalDim);
    d["action"] = rows(r.episode.u, envs::kActionDim);
    d["is_success"] = r.success;
    d["return"] = r.episode_return;
    out.append(d);
  }
  return py::make_tuple(rate, out);
}

py::dict read_progress(const std::string& path) {
  const std::filesystem::path p(path);
  const std::string csv = std::filesystem::is_directory(p) ? (p / "progress.csv").string() : path;
  const plot::Table table = plot::read_csv(csv);
  py::dict out;
  for (std::size_t i = 0; i < table.names.size(); ++i) {
    const std::vector<double>& c = table.columns[i];
    out[py::str(table.names[i])] = py::array_t<double>(static_cast<py::ssize_t>(c.size()), c.data());
  }
  return out;
}

}  // namespace
}  // namespace tdaher::python

PYBIND11_MODULE(_core, m) {
  using namespace tdaher::python;
  m.doc() = "TDAHER's C++ core: Fetch envs, trained policies and run folders (see the tdaher package)";
  m.def("tasks", &tasks, "The tasks with their sizes, as `tdaher envs --json` lists them");
  m.def("default_asset_dir", &tdaher::envs::default_asset_dir, "Where the MJCF files are read from");

  py::class_<Env>(m, "Env")
      .def(py::init<const std::string&, bool>(), py::arg("task"), py::arg("dense") = false)
      .def("reset", &Env::reset, py::arg("seed") = py::none())
      .def("step", &Env::step, py::arg("action"))
      .def("compute_reward", &Env::compute_reward, py::arg("achieved_goal"), py::arg("desired_goal"))
      .def_property_readonly("episode_step", &Env::episode_step)
      .def_property_readonly("sim_warnings", &Env::sim_warnings);

  py::class_<Scripted>(m, "Scripted")
      .def(py::init<const std::string&>(), py::arg("task"))
      .def("reset", &Scripted::reset)
      .def("act", &Scripted::act, py::arg("observation"), py::arg("achieved_goal"), py::arg("desired_goal"));

  py::class_<Policy>(m, "Policy")
      .def(py::init<const std::string&>(), py::arg("path"))
      .def("act", &Policy::act, py::arg("observation"), py::arg("desired_goal"))
      .def_property_readonly("task", [](const Policy& p) { return p.trained().config().task; })
      .def_property_readonly("obs_dim", [](const Policy& p) { return p.trained().obs_dim(); })
      .def_property_readonly("action_dim", [](const Policy& p) { return p.trained().action_dim(); })
      .def_property_readonly("relay", [](const Policy& p) { return p.trained().relay(); })
      .def_property_readonly("max_u", [](const Policy& p) { return p.trained().net().max_u; })
      .def_property_readonly("run_dir", [](const Policy& p) { return p.trained().run_dir(); })
      .def_property_readonly("checkpoint", [](const Policy& p) { return p.trained().checkpoint(); });

  m.def("evaluate", &evaluate, py::arg("run_dir"), py::arg("episodes") = 100, py::arg("return_episodes") = false);
  m.def("read_progress", &read_progress, py::arg("path"));
}
