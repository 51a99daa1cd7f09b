// Offscreen rendering of a MuJoCo model with MuJoCo 2.2's own renderer (mjv_/mjr_) into its
// offscreen framebuffer (mjFB_OFFSCREEN), in a headless EGL context: Mesa's surfaceless platform
// (software llvmpipe when there is no GPU), else an EGL device. No window and no display server.
// MuJoCo loads the GL functions itself (glad, through eglGetProcAddress of the current context).
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

struct mjModel_;
struct mjData_;

namespace tdaher::render {

// No EGL display or context, OpenGL too old, a bad size, a missing site: the message says which.
class RenderError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A free camera (mjvCamera): looks at `lookat` from `distance`, angles in degrees. The default is
// Gymnasium-Robotics' Fetch camera (distance 2.5, azimuth 132, elevation -14, lookat the table).
struct Camera {
  std::array<double, 3> lookat = {1.3, 0.75, 0.55};
  double distance = 2.5;
  double azimuth = 132.0;
  double elevation = -14.0;
};

// What is drawn over one frame: text in the top-left and top-right corners (lines split by '\n')
// and, when `border` is set, a frame of that colour (RGB in [0, 1]) around the image.
struct Overlay {
  std::string left;
  std::string right;
  bool border = false;
  std::array<float, 3> border_rgb = {0, 0, 0};
};

class OffscreenRenderer {
 public:
  // Makes the EGL context and MuJoCo's render context for a private copy of `model` whose
  // offscreen buffer is set to width x height. Throws RenderError when no EGL display or context
  // can be made, OpenGL is older than 1.5 (what mjr_ needs), or the size is not positive or
  // exceeds the GL implementation's renderbuffer limit. The context is current on this thread;
  // use the renderer from the thread that made it.
  OffscreenRenderer(const mjModel_* model, int width, int height, Camera camera = {});
  ~OffscreenRenderer();
  OffscreenRenderer(const OffscreenRenderer&) = delete;
  OffscreenRenderer& operator=(const OffscreenRenderer&) = delete;

  // Draws site `name` at `pos` in the frames that follow instead of where the model puts it (the
  // envs keep the goal in the env, not in the model's target site), and makes its site group
  // visible. Throws RenderError when the model has no such site.
  void place_site(std::string_view name, const std::array<double, 3>& pos);

  // Draws the state in `data` (a state of the model given to the constructor; copied, never
  // written) and returns the frame as RGB24, top row first, width * height * 3 bytes. The span
  // stays valid until the next call.
  std::span<const std::uint8_t> render(const mjData_* data, const Overlay& overlay = {});

  int width() const { return width_; }
  int height() const { return height_; }
  // "EGL 1.5 Mesa Project (surfaceless), OpenGL 4.5 (Compatibility Profile) Mesa 22.3.6, llvmpipe".
  const std::string& gl_description() const { return gl_description_; }

 private:
  struct Impl;
  int width_, height_;
  std::string gl_description_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace tdaher::render
