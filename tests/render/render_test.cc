#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "tdaher/envs/fetch_env.h"
#include "tdaher/experiment/run_folder.h"
#include "tdaher/render/episode_video.h"
#include "tdaher/render/offscreen.h"
#include "tdaher/render/video.h"
#include "tdaher/train/lockstep_trainer.h"

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libswscale/swscale.h>
}

namespace tdaher::render {
namespace {

namespace fs = std::filesystem;

// Every test runs headless: no X display to fall back on.
class Headless : public ::testing::Environment {
 public:
  void SetUp() override {
    unsetenv("DISPLAY");
    unsetenv("WAYLAND_DISPLAY");
  }
};
const auto* const kHeadless = ::testing::AddGlobalTestEnvironment(new Headless);

fs::path temp_dir(const std::string& name) {
  auto dir = fs::temp_directory_path() / ("tdaher_render_test_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

using Rgb = std::vector<std::uint8_t>;

struct DecodedVideo {
  int width = 0, height = 0;
  AVCodecID codec = AV_CODEC_ID_NONE;
  double fps = 0;
  std::vector<Rgb> frames;  // RGB24, top row first
};

// Decodes every frame of `path` with libavformat / libavcodec, converted back to RGB.
DecodedVideo decode(const std::string& path) {
  DecodedVideo out;
  AVFormatContext* fmt = nullptr;
  if (avformat_open_input(&fmt, path.c_str(), nullptr, nullptr) < 0) {
    ADD_FAILURE() << "cannot open " << path;
    return out;
  }
  std::unique_ptr<AVFormatContext, void (*)(AVFormatContext*)> input(
      fmt, [](AVFormatContext* f) { avformat_close_input(&f); });
  EXPECT_GE(avformat_find_stream_info(fmt, nullptr), 0);
  const int s = av_find_best_stream(fmt, AVMEDIA_TYPE_VIDEO, -1, -1, nullptr, 0);
  if (s < 0) {
    ADD_FAILURE() << "no video stream in " << path;
    return out;
  }
  const AVCodecParameters* par = fmt->streams[s]->codecpar;
  out.width = par->width;
  out.height = par->height;
  out.codec = par->codec_id;
  out.fps = av_q2d(fmt->streams[s]->avg_frame_rate);
  const AVCodec* dec = avcodec_find_decoder(par->codec_id);
  std::unique_ptr<AVCodecContext, void (*)(AVCodecContext*)> ctx(avcodec_alloc_context3(dec),
                                                                 [](AVCodecContext* c) { avcodec_free_context(&c); });
  avcodec_parameters_to_context(ctx.get(), par);
  EXPECT_GE(avcodec_open2(ctx.get(), dec, nullptr), 0);
  std::unique_ptr<AVPacket, void (*)(AVPacket*)> pkt(av_packet_alloc(), [](AVPacket* p) { av_packet_free(&p); });
  std::unique_ptr<AVFrame, void (*)(AVFrame*)> frame(av_frame_alloc(), [](AVFrame* f) { av_frame_free(&f); });
  SwsContext* sws = sws_getContext(out.width, out.height, static_cast<AVPixelFormat>(par->format), out.width,
                                   out.height, AV_PIX_FMT_RGB24, SWS_BILINEAR, nullptr, nullptr, nullptr);
  auto receive = [&] {
    while (avcodec_receive_frame(ctx.get(), frame.get()) == 0) {
      Rgb rgb(static_cast<std::size_t>(out.width) * out.height * 3);
      std::uint8_t* dst[1] = {rgb.data()};
      const int stride[1] = {3 * out.width};
      sws_scale(sws, frame->data, frame->linesize, 0, out.height, dst, stride);
      out.frames.push_back(std::move(rgb));
    }
  };
  while (av_read_frame(fmt, pkt.get()) >= 0) {
    if (pkt->stream_index == s) {
      avcodec_send_packet(ctx.get(), pkt.get());
      receive();
    }
    av_packet_unref(pkt.get());
  }
  avcodec_send_packet(ctx.get(), nullptr);
  receive();
  sws_freeContext(sws);
  return out;
}

int distinct_colours(const Rgb& rgb) {
  std::vector<std::uint32_t> c;
  for (std::size_t i = 0; i + 2 < rgb.size(); i += 3) c.push_back(rgb[i] << 16 | rgb[i + 1] << 8 | rgb[i + 2]);
  std::sort(c.begin(), c.end());
  return static_cast<int>(std::unique(c.begin(), c.end()) - c.begin());
}

double mean_of_rows(const Rgb& rgb, int width, int y0, int y1) {
  double sum = 0;
  for (int y = y0; y < y1; ++y) {
    for (int x = 0; x < 3 * width; ++x) sum += rgb[static_cast<std::size_t>(y * 3 * width + x)];
  }
  return sum / ((y1 - y0) * 3.0 * width);
}

TEST(OffscreenRendererTest, DrawsTheSceneTopRowFirstWithoutADisplay) {
  envs::FetchEnv env(*envs::find_task("FetchReach"));
  envs::Observation obs = env.make_observation();
  env.reset(1, &obs);
  OffscreenRenderer renderer(env.model(), 160, 120);
  EXPECT_NE(renderer.gl_description().find("EGL"), std::string::npos) << renderer.gl_description();
  const auto frame = renderer.render(env.data());
  const Rgb rgb(frame.begin(), frame.end());
  ASSERT_EQ(rgb.size(), 160u * 120u * 3u);
  EXPECT_GT(distinct_colours(rgb), 20);
  // the default camera sees the dark sky above and the floor and table below: upright means the
  // bottom quarter is brighter than the top quarter (glReadPixels is bottom-up)
  EXPECT_GT(mean_of_rows(rgb, 160, 90, 120), mean_of_rows(rgb, 160, 0, 30) + 10);
}

TEST(OffscreenRendererTest, PlacedGoalSiteAndBorderAreDrawn) {
  envs::FetchEnv env(*envs::find_task("FetchReach"));
  envs::Observation obs = env.make_observation();
  env.reset(1, &obs);
  OffscreenRenderer renderer(env.model(), 160, 120);
  const Rgb plain = [&] {
    auto f = renderer.render(env.data());
    return Rgb(f.begin(), f.end());
  }();
  renderer.place_site("target0", {1.3, 0.75, 0.6});  // over the table's centre, in view
  Overlay overlay;
  overlay.border = true;
  overlay.border_rgb = {0, 1, 0};
  const auto f = renderer.render(env.data(), overlay);
  const Rgb marked(f.begin(), f.end());
  EXPECT_NE(plain, marked);
  // the border's middle pixel on the top edge is pure green
  const std::size_t top = 3 * 80;
  EXPECT_LT(marked[top], 30);
  EXPECT_GT(marked[top + 1], 220);
  EXPECT_LT(marked[top + 2], 30);
  EXPECT_THROW(renderer.place_site("no_such_site", {0, 0, 0}), RenderError);
}

TEST(OffscreenRendererTest, TwoRenderersTakeTurns) {
  envs::FetchEnv env(*envs::find_task("FetchPush"));
  envs::Observation obs = env.make_observation();
  env.reset(3, &obs);
  auto a = std::make_unique<OffscreenRenderer>(env.model(), 96, 64);
  const auto first = a->render(env.data());
  const Rgb a1(first.begin(), first.end());
  {
    OffscreenRenderer b(env.model(), 64, 48);
    EXPECT_EQ(b.render(env.data()).size(), 64u * 48u * 3u);
    const auto again = a->render(env.data());
    EXPECT_EQ(Rgb(again.begin(), again.end()), a1);
  }
  // b is gone (its context destroyed); a still draws the same
  const auto after = a->render(env.data());
  EXPECT_EQ(Rgb(after.begin(), after.end()), a1);
}

// 2 episodes x (51 frames + 3 held) = 108 frames.
TEST(EpisodeVideoTest, ScriptedReachVideoDecodesWithTheExpectedFramesAndSize) {
  const fs::path dir = temp_dir("video");
  EpisodeVideoOptions o;
  o.policy = "scripted";
  o.task = "FetchReach";
  o.episodes = 2;
  o.width = 160;
  o.height = 120;
  o.hold_frames = 3;
  o.out = (dir / "reach.mp4").string();
  std::vector<int> seen;
  const EpisodeVideoSummary s = render_episodes(o, [&](int k, bool) { seen.push_back(k); });
  EXPECT_EQ(seen, (std::vector<int>{1, 2}));
  EXPECT_EQ(s.task, "FetchReach");
  ASSERT_EQ(s.success.size(), 2u);
  EXPECT_TRUE(s.success[0]);  // the scripted Reach controller always reaches
  EXPECT_TRUE(s.success[1]);
  const int per_episode = envs::kMaxEpisodeSteps + 1 + o.hold_frames;
  EXPECT_EQ(s.frames, 2 * per_episode);
  EXPECT_EQ(s.rendered, 2 * (envs::kMaxEpisodeSteps + 1));

  const DecodedVideo v = decode(o.out);
  EXPECT_EQ(v.codec, AV_CODEC_ID_H264);
  EXPECT_EQ(v.width, 160);
  EXPECT_EQ(v.height, 120);
  EXPECT_NEAR(v.fps, 25.0, 1e-9);
  ASSERT_EQ(static_cast<int>(v.frames.size()), 2 * per_episode);
  for (int i : {0, per_episode - 1, per_episode, 2 * per_episode - 1}) {
    EXPECT_GT(distinct_colours(v.frames[static_cast<std::size_t>(i)]), 20) << "frame " << i;
  }
  EXPECT_NE(v.frames[0], v.frames[25]);  // the arm moves
  // the last frame of a successful episode has a green border (top edge, middle)
  const Rgb& last = v.frames[static_cast<std::size_t>(per_episode - 1)];
  const std::size_t top = 3 * 80;
  EXPECT_GT(last[top + 1], 150);
  EXPECT_LT(last[top], 100);
  fs::remove_all(dir);
}

// --policy checkpoint runs tdaher eval's episodes: the same outcomes, drawn.
TEST(EpisodeVideoTest, CheckpointVideoShowsTheEpisodesEvalMeasures) {
  const fs::path dir = temp_dir("checkpoint");
  train::LockstepTrainer trainer(
      config::from_overrides({"train.epochs=1", "train.cycles_per_epoch=2", "train.batches_per_cycle=2",
                              "ddpg.hidden=16", "train.max_env_steps=100"}),
      (dir / "run").string());
  trainer.run();
  EpisodeVideoOptions o;
  o.run_dir = (dir / "run").string();
  o.episodes = 4;
  o.width = 64;
  o.height = 48;
  o.hold_frames = 0;
  const EpisodeVideoSummary s = render_episodes(o);
  EXPECT_EQ(s.output, (dir / "run" / "render-checkpoint.mp4").string());
  EXPECT_EQ(s.frames, 4 * (envs::kMaxEpisodeSteps + 1));
  EXPECT_EQ(static_cast<int>(decode(s.output).frames.size()), s.frames);
  const double rate = static_cast<double>(std::count(s.success.begin(), s.success.end(), true)) / 4;
  EXPECT_EQ(rate, experiment::evaluate_run(o.run_dir, 4));
  // a second video goes beside the first, which stays as it was
  const auto first_size = fs::file_size(s.output);
  o.episodes = 1;
  const EpisodeVideoSummary again = render_episodes(o);
  EXPECT_EQ(again.output, (dir / "run" / "render-checkpoint-2.mp4").string());
  EXPECT_EQ(fs::file_size(s.output), first_size);
  EXPECT_EQ(static_cast<int>(decode(again.output).frames.size()), envs::kMaxEpisodeSteps + 1);
  fs::remove_all(dir);
}

TEST(EpisodeVideoTest, OddSizeIsRefused) {
  EpisodeVideoOptions o;
  o.policy = "scripted";
  o.task = "FetchReach";
  o.width = 161;
  o.height = 120;
  try {
    validate(o);
    FAIL() << "161x120 accepted";
  } catch (const VideoError& e) {
    EXPECT_NE(std::string(e.what()).find("even width and height"), std::string::npos) << e.what();
  }
  EXPECT_THROW(Mp4Writer("/tmp/never.mp4", 64, 47), VideoError);
  EXPECT_FALSE(fs::exists("/tmp/never.mp4"));
}

TEST(EpisodeVideoTest, MissingRunDirConfigOrCheckpointIsNamed) {
  auto message = [](const EpisodeVideoOptions& o) {
    try {
      render_episodes(o);
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const fs::path dir = temp_dir("runs");
  EpisodeVideoOptions o;
  o.run_dir = (dir / "missing").string();
  EXPECT_NE(message(o).find("no such folder"), std::string::npos) << message(o);
  fs::create_directories(dir / "empty");
  o.run_dir = (dir / "empty").string();
  EXPECT_NE(message(o).find("config.yaml is missing"), std::string::npos) << message(o);
  std::ofstream(dir / "empty" / "config.yaml") << "task: FetchReach\n";
  EXPECT_NE(message(o).find("has no checkpoint yet"), std::string::npos) << message(o);
  o.task = "FetchPush";
  EXPECT_NE(message(o).find("a checkpoint acts on its run's task"), std::string::npos) << message(o);
  o.task.clear();
  o.run_dir.clear();
  EXPECT_NE(message(o).find("needs --run-dir"), std::string::npos) << message(o);
  o.policy = "scripted";
  EXPECT_NE(message(o).find("give --run-dir or --task"), std::string::npos) << message(o);
  o.task = "FetchJuggle";
  EXPECT_NE(message(o).find("unknown task"), std::string::npos) << message(o);
  fs::remove_all(dir);
}

TEST(EpisodeVideoTest, UnwritableOutputIsNamed) {
  EpisodeVideoOptions o;
  o.policy = "random";
  o.task = "FetchReach";
  o.width = 64;
  o.height = 48;
  o.out = "/nonexistent_tdaher_dir/x.mp4";
  try {
    validate(o);
    FAIL() << "accepted " << o.out;
  } catch (const RenderError& e) {
    EXPECT_NE(std::string(e.what()).find("does not exist"), std::string::npos) << e.what();
  }
  // a folder that exists but cannot hold files (even for root)
  try {
    Mp4Writer writer("/proc/tdaher_render_test.mp4", 64, 48);
    FAIL() << "opened a file in /proc";
  } catch (const VideoError& e) {
    EXPECT_NE(std::string(e.what()).find("cannot write '/proc/tdaher_render_test.mp4'"), std::string::npos) << e.what();
  }
}

TEST(Mp4WriterTest, RejectsAFrameOfTheWrongSize) {
  const fs::path dir = temp_dir("writer");
  Mp4Writer writer((dir / "w.mp4").string(), 64, 48);
  std::vector<std::uint8_t> small(10);
  EXPECT_THROW(writer.write_frame(small), VideoError);
  std::vector<std::uint8_t> grey(64 * 48 * 3, 128);
  writer.write_frame(grey);
  writer.close();
  EXPECT_EQ(writer.frames_written(), 1);
  EXPECT_EQ(decode((dir / "w.mp4").string()).frames.size(), 1u);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace tdaher::render
