#include "tdaher/render/episode_video.h"

#include <array>
#include <chrono>
#include <filesystem>
#include <memory>
#include <random>

#include "tdaher/config/config.h"
#include "tdaher/envs/fetch_env.h"
#include "tdaher/util/random.h"
#include "tdaher/envs/scripted.h"
#include "tdaher/experiment/run_folder.h"
#include "tdaher/render/video.h"

namespace tdaher::render {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

constexpr const char* kGoalSite = "target0";  // every task's MJCF has it (envs/assets/fetch)
constexpr std::array<float, 3> kGreen = {0.1f, 0.8f, 0.2f};
constexpr std::array<float, 3> kRed = {0.9f, 0.15f, 0.1f};

double seconds_since(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

// The task a scripted or random video shows: --task, else the run's config.
std::string task_of(const EpisodeVideoOptions& o) {
  if (!o.task.empty()) return o.task;
  return config::load((fs::path(o.run_dir) / "config.yaml").string()).task;
}

// Draws and encodes the frames of the episodes, with their labels.
class Recorder {
 public:
  Recorder(OffscreenRenderer& renderer, Mp4Writer& writer, const EpisodeVideoOptions& options,
           EpisodeVideoSummary* summary)
      : renderer_(renderer), writer_(writer), options_(options), summary_(summary) {}

  void start_episode(int k) { episode_ = k; }

  // The state after step t (t = 0: after the reset); the last step's frame shows the outcome.
  void frame(int t, const envs::FetchEnv& env, const envs::Observation& obs, bool is_success) {
    const int T = envs::kMaxEpisodeSteps;
    renderer_.place_site(kGoalSite, {obs.desired_goal[0], obs.desired_goal[1], obs.desired_goal[2]});
    Overlay overlay;
    overlay.left = "episode " + std::to_string(episode_) + "/" + std::to_string(options_.episodes) + "\nstep " +
                   std::to_string(t) + "/" + std::to_string(T);
    if (t == T) {
      overlay.right = "episode " + std::to_string(episode_) + ": " + (is_success ? "success" : "failure");
      overlay.border = true;
      overlay.border_rgb = is_success ? kGreen : kRed;
    } else if (is_success) {
      overlay.right = "at goal";
      overlay.border = true;
      overlay.border_rgb = kGreen;
    }
    const auto start = Clock::now();
    const auto rgb = renderer_.render(env.data(), overlay);
    summary_->render_s += seconds_since(start);
    ++summary_->rendered;
    const int copies = t == T ? 1 + options_.hold_frames : 1;
    const auto encode_start = Clock::now();
    for (int i = 0; i < copies; ++i) writer_.write_frame(rgb);
    summary_->encode_s += seconds_since(encode_start);
  }

 private:
  OffscreenRenderer& renderer_;
  Mp4Writer& writer_;
  const EpisodeVideoOptions& options_;
  EpisodeVideoSummary* summary_;
  int episode_ = 0;
};

// `tdaher rollout`'s episodes: reset seed (seed + i), uniform actions from the same stream.
class ScriptedEpisodes {
 public:
  ScriptedEpisodes(const envs::TaskSpec& task, const EpisodeVideoOptions& o)
      : env_(task),
        scripted_(envs::make_scripted_policy(task)),
        random_(o.policy == "random"),
        seed_(o.seed.value_or(0)),
        action_rng_(seed_ ^ 0x9e3779b97f4a7c15ULL),
        obs_(env_.make_observation()) {}

  const envs::FetchEnv& env() const { return env_; }

  bool run(int i, Recorder& recorder) {
    env_.reset(seed_ + static_cast<std::uint64_t>(i), &obs_);
    scripted_->reset();
    recorder.frame(0, env_, obs_, false);
    envs::StepResult r{};
    for (int t = 0; t < envs::kMaxEpisodeSteps; ++t) {
      std::array<double, envs::kActionDim> a;
      if (random_) {
        for (double& x : a) x = tdaher::uniform(action_rng_, -1.0, 1.0);
      } else {
        a = scripted_->act(obs_);
      }
      r = env_.step(a, &obs_);
      recorder.frame(t + 1, env_, obs_, r.is_success);
    }
    return r.is_success;
  }

 private:
  envs::FetchEnv env_;
  std::unique_ptr<envs::ScriptedPolicy> scripted_;
  bool random_;
  std::uint64_t seed_;
  std::mt19937_64 action_rng_;
  envs::Observation obs_;
};

}  // namespace

std::string default_output(const EpisodeVideoOptions& o) {
  // numbered when taken (render-checkpoint-2.mp4), so that a second render keeps the first video
  if (!o.run_dir.empty())
    return experiment::fresh_file_path((fs::path(o.run_dir) / ("render-" + o.policy + ".mp4")).string());
  return experiment::fresh_file_path("render-" + o.task + "-" + o.policy + ".mp4");
}

void validate(const EpisodeVideoOptions& o) {
  if (o.policy != "checkpoint" && o.policy != "scripted" && o.policy != "random") {
    throw RenderError("unknown policy '" + o.policy + "'; choose checkpoint, scripted or random");
  }
  if (o.episodes < 1) throw RenderError("episodes must be at least 1 (got " + std::to_string(o.episodes) + ")");
  if (o.hold_frames < 0) throw RenderError("hold frames must be 0 or more (got " + std::to_string(o.hold_frames) + ")");
  check_video_size(o.width, o.height, o.fps);
  if (o.policy == "checkpoint" && o.run_dir.empty()) {
    throw RenderError("--policy checkpoint needs --run-dir (scripted and random take --task instead)");
  }
  if (o.run_dir.empty() && o.task.empty()) throw RenderError("give --run-dir or --task");
  if (o.policy == "checkpoint" && !o.task.empty()) {
    throw RenderError("--task is for scripted and random; a checkpoint acts on its run's task");
  }
  if (!o.run_dir.empty()) {
    const fs::path dir(o.run_dir);
    if (!fs::is_directory(dir)) throw RenderError("no run at '" + o.run_dir + "': no such folder");
    if (!fs::exists(dir / "config.yaml")) {
      throw RenderError("no run at '" + o.run_dir + "': " + (dir / "config.yaml").string() + " is missing");
    }
    if (o.policy == "checkpoint" && !fs::exists(dir / "checkpoints" / "learner.bin")) {
      throw RenderError("run '" + o.run_dir + "' has no checkpoint yet (" +
                        (dir / "checkpoints" / "learner.bin").string() + " is missing)");
    }
  }
  if (!o.task.empty() && !envs::find_task(o.task)) {
    throw RenderError("unknown task '" + o.task + "'; choose one of " + envs::task_names());
  }
  const std::string out = o.out.empty() ? default_output(o) : o.out;
  const fs::path parent = fs::path(out).parent_path();
  if (!parent.empty() && !fs::is_directory(parent)) {
    throw RenderError("cannot write '" + out + "': folder '" + parent.string() + "' does not exist");
  }
}

EpisodeVideoSummary render_episodes(const EpisodeVideoOptions& options,
                                    const std::function<void(int, bool)>& on_episode) {
  validate(options);
  EpisodeVideoSummary summary;
  summary.output = options.out.empty() ? default_output(options) : options.out;

  // the episode source: the run's test worker, or the rollout command's env and policies
  std::optional<experiment::RunPolicy> run;
  std::unique_ptr<ScriptedEpisodes> scripted;
  const envs::FetchEnv* env = nullptr;
  if (options.policy == "checkpoint") {
    run = experiment::load_run_policy(options.run_dir, options.seed);
    env = &run->worker->env();
  } else {
    const std::string name = task_of(options);
    const envs::TaskSpec* task = envs::find_task(name);
    if (!task) throw RenderError("unknown task '" + name + "' in " + options.run_dir + "/config.yaml");
    scripted = std::make_unique<ScriptedEpisodes>(*task, options);
    env = &scripted->env();
  }
  summary.task = std::string(env->spec().name);

  OffscreenRenderer renderer(env->model(), options.width, options.height, options.camera);
  summary.gl = renderer.gl_description();
  Mp4Writer writer(summary.output, options.width, options.height, options.fps);
  Recorder recorder(renderer, writer, options, &summary);
  for (int k = 1; k <= options.episodes; ++k) {
    recorder.start_episode(k);
    bool success = false;
    if (run) {
      success = run->worker
                    ->run_episode(/*explore=*/false, [&](int t, const envs::FetchEnv& e, const envs::Observation& obs,
                                                         bool is_success) { recorder.frame(t, e, obs, is_success); })
                    .success;
    } else {
      success = scripted->run(k - 1, recorder);
    }
    summary.success.push_back(success);
    if (on_episode) on_episode(k, success);
  }
  const auto close_start = Clock::now();
  writer.close();
  summary.encode_s += seconds_since(close_start);
  summary.frames = writer.frames_written();
  return summary;
}

}  // namespace tdaher::render
