#include <chrono>
#include <cstdio>
#include <memory>
#include <string>

#include "commands.h"
#include "tdaher/console/progress_line.h"
#include "tdaher/render/episode_video.h"

namespace tdaher::app {
namespace {

struct RenderCliOptions {
  render::EpisodeVideoOptions video;
  std::uint64_t seed = 0;
  bool seed_given = false;
};

void run_render(RenderCliOptions& cli) {
  render::EpisodeVideoOptions& o = cli.video;
  if (cli.seed_given) o.seed = cli.seed;
  console::ProgressLine bar;  // on a terminal: episodes done, frames/s, ETA
  const auto start = std::chrono::steady_clock::now();
  const render::EpisodeVideoSummary s = render::render_episodes(o, [&](int k, bool success) {
    bar.clear();
    std::printf("episode %d: %s\n", k, success ? "success" : "failure");
    std::fflush(stdout);
    const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    bar.update({"render", "episode", k, o.episodes, -1, -1, t / k * (o.episodes - k)});
  });
  bar.clear();
  int successes = 0;
  for (bool ok : s.success) successes += ok ? 1 : 0;
  std::printf("%s, %s policy: %d/%zu episodes succeeded\n", s.task.c_str(), o.policy.c_str(), successes,
              s.success.size());
  std::printf("wrote %s: %d frames, %dx%d at %d fps (%.1f s)\n", s.output.c_str(), s.frames, o.width, o.height, o.fps,
              static_cast<double>(s.frames) / o.fps);
  std::printf("render %.1f ms per drawn frame (%d), encode %.1f ms per written frame (%s)\n",
              1000.0 * s.render_s / s.rendered, s.rendered, 1000.0 * s.encode_s / s.frames, s.gl.c_str());
}

}  // namespace

void add_render_command(CLI::App& app) {
  auto cli = std::make_shared<RenderCliOptions>();
  render::EpisodeVideoOptions& o = cli->video;
  auto* cmd = app.add_subcommand("render", "Render test episodes offscreen (headless EGL, no display) to an H.264 MP4");
  cmd->footer(
      "Each episode gives 51 frames (after the reset and after each of the 50 steps) plus --hold copies\n"
      "of its last frame, which says success or failure with a green or red border; frames where the\n"
      "gripper or object is at the goal have a green border. The goal is the red sphere. Per-episode\n"
      "success is printed too.\n"
      "Examples:\n"
      "  tdaher render --run-dir runs/push1 --episodes 5            (checkpoint: tdaher eval's episodes)\n"
      "  tdaher render --task FetchPush --policy scripted --out push.mp4 --width 320 --height 240");
  cmd->add_option("--run-dir", o.run_dir, "Run folder written by train (DIR/config.yaml, DIR/checkpoints/learner.bin)");
  cmd->add_option("--policy", o.policy,
                  "checkpoint (the run's learner, deterministic) | scripted | random (as tdaher rollout)")
      ->check(CLI::IsMember({"checkpoint", "scripted", "random"}))
      ->capture_default_str();
  cmd->add_option("--task", o.task, "scripted / random: the task, instead of the run dir's");
  cmd->add_option("--episodes", o.episodes, "Number of episodes")->check(CLI::PositiveNumber)->capture_default_str();
  cmd->add_option("--seed", cli->seed,
                  "checkpoint: episodes of tdaher eval for this run seed (default: the run's); "
                  "scripted/random: episode i is reset with seed + i (default 0)")
      ->each([cli](const std::string&) { cli->seed_given = true; });
  cmd->add_option("--out", o.out, "Output MP4 (default DIR/render-POLICY.mp4, or render-TASK-POLICY.mp4)");
  cmd->add_option("--width", o.width, "Frame width (even)")->capture_default_str();
  cmd->add_option("--height", o.height, "Frame height (even)")->capture_default_str();
  cmd->add_option("--fps", o.fps, "Frames per second (25 = real time: one env step is 0.04 s)")->capture_default_str();
  cmd->add_option("--hold", o.hold_frames, "Extra copies of each episode's last frame")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->callback([cli] { run_render(*cli); });
}

}  // namespace tdaher::app
