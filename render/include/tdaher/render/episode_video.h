// Videos of test episodes (what `tdaher render` does): a run's checkpoint policy acting
// deterministically, as `tdaher eval` runs it, or the scripted / random policy of `tdaher rollout`,
// drawn offscreen and encoded to an H.264 MP4.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "tdaher/render/offscreen.h"

namespace tdaher::render {

struct EpisodeVideoOptions {
  std::string policy = "checkpoint";  // checkpoint | scripted | random
  // The run folder (DIR/config.yaml, DIR/checkpoints/learner.bin). Needed for `checkpoint`; for
  // scripted or random it gives the task unless `task` is set.
  std::string run_dir;
  std::string task;  // scripted / random: the task when there is no run dir
  int episodes = 3;
  // checkpoint: unset gives `tdaher eval`'s test episodes of the run's seed, set gives those of
  // this seed. scripted / random: episode i is reset with seed + i, as `tdaher rollout` does
  // (unset: 0).
  std::optional<std::uint64_t> seed;
  std::string out;  // the MP4; empty: default_output(options)
  int width = 640, height = 480, fps = 25;
  // Extra copies of each episode's last frame, which shows its outcome (12 at 25 fps: ~0.5 s).
  int hold_frames = 12;
  Camera camera;
};

// DIR/render-POLICY.mp4 with a run dir, else render-TASK-POLICY.mp4 in the working directory;
// numbered (render-POLICY-2.mp4, ...) when that file exists, so that no video is overwritten. An
// explicit `out` is the caller's choice and is replaced.
std::string default_output(const EpisodeVideoOptions& options);

// Throws RenderError (or VideoError for the size) with a message naming what is wrong: unknown
// policy, episodes < 1, hold_frames < 0, odd or non-positive size, bad fps, checkpoint without a
// run dir or with a task, missing run dir / config / checkpoint, neither a run dir nor a task, unknown task, an
// output folder that does not exist.
void validate(const EpisodeVideoOptions& options);

struct EpisodeVideoSummary {
  std::string task;
  std::string output;
  std::vector<bool> success;  // per episode: is_success at the last step (as eval counts it)
  int frames = 0;             // written: episodes * (T + 1 + hold_frames), T = 50
  int rendered = 0;           // drawn: episodes * (T + 1) (held frames are copies)
  double render_s = 0;        // spent in OffscreenRenderer::render
  double encode_s = 0;        // spent in Mp4Writer
  std::string gl;             // OffscreenRenderer::gl_description()
};

// Validates, then runs the episodes, drawing the state after the reset and after each step, and
// writes the MP4. Each frame is labelled "episode k/N" and "step t/T"; a frame whose step reached
// the goal has a green border; the last frame of an episode says "success" (green border) or
// "failure" (red) and is held `hold_frames` more frames. `on_episode(k, success)` (k from 1) is
// called after each episode. The goal is drawn at the desired goal as the target site.
EpisodeVideoSummary render_episodes(const EpisodeVideoOptions& options,
                                    const std::function<void(int, bool)>& on_episode = {});

}  // namespace tdaher::render
