#include "tdaher/render/offscreen.h"

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GL/gl.h>
#include <mujoco/mujoco.h>

#include <algorithm>
#include <cstdio>
#include <cstring>

namespace tdaher::render {
namespace {

// EGL rather than OSMesa: Debian's Mesa ships EGL with the surfaceless platform, which needs no
// display and runs on llvmpipe without a GPU, and the same code uses a GPU's EGL device where
// there is one. libmujoco's glad loader finds eglGetProcAddress in the process (we link libEGL
// and libOpenGL, not libGLX) and loads GL from the context made current here.

std::string egl_error() {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "0x%04x", static_cast<unsigned>(eglGetError()));
  return buf;
}

bool has_extension(const char* list, const char* name) {
  if (!list) return false;
  const std::size_t n = std::strlen(name);
  for (const char* p = std::strstr(list, name); p; p = std::strstr(p + n, name)) {
    if ((p == list || p[-1] == ' ') && (p[n] == ' ' || p[n] == '\0')) return true;
  }
  return false;
}

// A headless EGL display: Mesa's surfaceless platform, else the first EGL device.
EGLDisplay open_display(std::string* platform) {
  const char* client = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  if (!client || !*client) {
    throw RenderError(
        "no EGL implementation found (libEGL has no vendor library); install Mesa's EGL "
        "(Debian: libegl-mesa0 libgl1-mesa-dri)");
  }
  if (!has_extension(client, "EGL_EXT_platform_base")) {
    throw RenderError("EGL has no EGL_EXT_platform_base (client extensions: " + std::string(client) +
                      "); install Mesa's EGL (Debian: libegl-mesa0 libgl1-mesa-dri)");
  }
  auto get_display = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
  if (has_extension(client, "EGL_MESA_platform_surfaceless")) {
    EGLDisplay d = get_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    if (d != EGL_NO_DISPLAY && eglInitialize(d, nullptr, nullptr)) {
      *platform = "surfaceless";
      return d;
    }
  }
  if (has_extension(client, "EGL_EXT_platform_device")) {
    auto query_devices = reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
    EGLDeviceEXT device{};
    EGLint n = 0;
    if (query_devices && query_devices(1, &device, &n) && n > 0) {
      EGLDisplay d = get_display(EGL_PLATFORM_DEVICE_EXT, device, nullptr);
      if (d != EGL_NO_DISPLAY && eglInitialize(d, nullptr, nullptr)) {
        *platform = "device";
        return d;
      }
    }
  }
  throw RenderError("no headless EGL display (tried the surfaceless platform and EGL devices; last EGL error " +
                    egl_error() + "); install Mesa's EGL and drivers (Debian: libegl-mesa0 libgl1-mesa-dri)");
}

// The display and a desktop-OpenGL context current on this thread, with no surface where the
// display allows it (MuJoCo draws into its own framebuffer object) and a 1x1 pbuffer otherwise.
class EglContext {
 public:
  EglContext() {
    display_ = open_display(&platform_);
    if (!eglBindAPI(EGL_OPENGL_API)) fail("eglBindAPI(EGL_OPENGL_API) failed: no desktop OpenGL through EGL");
    const EGLint attribs[] = {EGL_SURFACE_TYPE,
                              EGL_PBUFFER_BIT,
                              EGL_RENDERABLE_TYPE,
                              EGL_OPENGL_BIT,
                              EGL_RED_SIZE,
                              8,
                              EGL_GREEN_SIZE,
                              8,
                              EGL_BLUE_SIZE,
                              8,
                              EGL_ALPHA_SIZE,
                              8,
                              EGL_DEPTH_SIZE,
                              24,
                              EGL_NONE};
    EGLConfig config{};
    EGLint n = 0;
    const bool have_config = eglChooseConfig(display_, attribs, &config, 1, &n) && n > 0;
    const char* ext = eglQueryString(display_, EGL_EXTENSIONS);
    const bool surfaceless = has_extension(ext, "EGL_KHR_surfaceless_context");
    if (!have_config && !(surfaceless && has_extension(ext, "EGL_KHR_no_config_context"))) {
      fail("no EGL config for an OpenGL pbuffer (RGBA8, depth 24)");
    }
    context_ = eglCreateContext(display_, have_config ? config : EGL_NO_CONFIG_KHR, EGL_NO_CONTEXT, nullptr);
    if (context_ == EGL_NO_CONTEXT) fail("eglCreateContext failed (EGL error " + egl_error() + ")");
    if (!surfaceless) {
      const EGLint size[] = {EGL_WIDTH, 1, EGL_HEIGHT, 1, EGL_NONE};
      surface_ = eglCreatePbufferSurface(display_, config, size);
      if (surface_ == EGL_NO_SURFACE) fail("eglCreatePbufferSurface failed (EGL error " + egl_error() + ")");
    }
    make_current();
  }
  ~EglContext() { release(); }
  EglContext(const EglContext&) = delete;
  EglContext& operator=(const EglContext&) = delete;

  void make_current() {
    if (!try_make_current()) throw RenderError("eglMakeCurrent failed (EGL error " + egl_error() + ")");
  }
  bool try_make_current() noexcept {
    return eglGetCurrentContext() == context_ || eglMakeCurrent(display_, surface_, surface_, context_);
  }
  std::string description() const {
    const char* vendor = eglQueryString(display_, EGL_VENDOR);
    return "EGL " + std::string(eglQueryString(display_, EGL_VERSION)) + " " + (vendor ? vendor : "") + " (" +
           platform_ + ")";
  }

 private:
  [[noreturn]] void fail(const std::string& what) {
    release();
    throw RenderError(what);
  }
  // The display is not terminated: EGL gives every caller the same display handle and
  // eglTerminate is not reference-counted, so it would end the contexts of other renderers.
  void release() noexcept {
    if (display_ == EGL_NO_DISPLAY) return;
    if (eglGetCurrentContext() == context_) eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    if (surface_ != EGL_NO_SURFACE) eglDestroySurface(display_, surface_);
    if (context_ != EGL_NO_CONTEXT) eglDestroyContext(display_, context_);
    display_ = EGL_NO_DISPLAY;
  }

  EGLDisplay display_ = EGL_NO_DISPLAY;
  EGLContext context_ = EGL_NO_CONTEXT;
  EGLSurface surface_ = EGL_NO_SURFACE;
  std::string platform_;
};

const char* gl_string(GLenum name) {
  const auto* s = reinterpret_cast<const char*>(glGetString(name));
  return s ? s : "";
}

// mjr_makeContext calls mju_error (which exits) on an old GL; say so first, as an exception.
std::string check_gl(int width, int height) {
  const std::string version = gl_string(GL_VERSION);
  int major = 0, minor = 0;
  if (std::sscanf(version.c_str(), "%d.%d", &major, &minor) != 2 || major * 10 + minor < 15) {
    throw RenderError("OpenGL 1.5 or newer is needed; the EGL context has '" + version + "'");
  }
  GLint max_dims[2] = {0, 0};  // width, height
  glGetIntegerv(GL_MAX_VIEWPORT_DIMS, max_dims);
  if (max_dims[0] > 0 && (width > max_dims[0] || height > max_dims[1])) {
    throw RenderError("frame " + std::to_string(width) + "x" + std::to_string(height) + " exceeds the GL limit " +
                      std::to_string(max_dims[0]) + "x" + std::to_string(max_dims[1]));
  }
  return "OpenGL " + version + ", " + gl_string(GL_RENDERER);
}

}  // namespace

struct OffscreenRenderer::Impl {
  EglContext egl;
  mjModel* model = nullptr;  // our copy, with vis.global.offwidth/offheight set
  mjData* data = nullptr;    // the state to draw, copied from the caller's
  mjvScene scene;
  mjvCamera camera;
  mjvOption option;
  mjrContext context;
  std::vector<std::pair<int, std::array<double, 3>>> placed_sites;
  std::vector<std::uint8_t> raw, frame;  // bottom-up as GL reads, top-down as returned
  bool scene_made = false, context_made = false;

  ~Impl() {
    // without our context current, freeing MuJoCo's GL objects would hit another context
    if (context_made && egl.try_make_current()) mjr_freeContext(&context);
    if (scene_made) mjv_freeScene(&scene);
    if (data) mj_deleteData(data);
    if (model) mj_deleteModel(model);
  }
};

OffscreenRenderer::OffscreenRenderer(const mjModel_* model, int width, int height, Camera camera)
    : width_(width), height_(height) {
  if (width <= 0 || height <= 0) {
    throw RenderError("bad frame size " + std::to_string(width) + "x" + std::to_string(height));
  }
  impl_ = std::make_unique<Impl>();
  Impl& r = *impl_;
  mjv_defaultScene(&r.scene);
  mjv_defaultCamera(&r.camera);
  mjv_defaultOption(&r.option);
  mjr_defaultContext(&r.context);
  gl_description_ = r.egl.description() + ", " + check_gl(width, height);

  r.model = mj_copyModel(nullptr, model);
  r.model->vis.global.offwidth = std::max(r.model->vis.global.offwidth, width);
  r.model->vis.global.offheight = std::max(r.model->vis.global.offheight, height);
  r.data = mj_makeData(r.model);
  mjv_makeScene(r.model, &r.scene, 2000);
  r.scene_made = true;
  mjr_makeContext(r.model, &r.context, height >= 400 ? mjFONTSCALE_150 : mjFONTSCALE_100);
  r.context_made = true;
  mjr_setBuffer(mjFB_OFFSCREEN, &r.context);
  if (r.context.currentBuffer != mjFB_OFFSCREEN) throw RenderError("MuJoCo could not make its offscreen framebuffer");

  r.camera.type = mjCAMERA_FREE;
  std::copy(camera.lookat.begin(), camera.lookat.end(), r.camera.lookat);
  r.camera.distance = camera.distance;
  r.camera.azimuth = camera.azimuth;
  r.camera.elevation = camera.elevation;
  r.raw.resize(static_cast<std::size_t>(width) * height * 3);
  r.frame.resize(r.raw.size());
}

OffscreenRenderer::~OffscreenRenderer() = default;

void OffscreenRenderer::place_site(std::string_view name, const std::array<double, 3>& pos) {
  const std::string n(name);
  const int id = mj_name2id(impl_->model, mjOBJ_SITE, n.c_str());
  if (id < 0) throw RenderError("the model has no site '" + n + "'");
  const int group = impl_->model->site_group[id];
  if (group >= 0 && group < mjNGROUP) impl_->option.sitegroup[group] = 1;
  for (auto& [site, p] : impl_->placed_sites) {
    if (site == id) {
      p = pos;
      return;
    }
  }
  impl_->placed_sites.emplace_back(id, pos);
}

std::span<const std::uint8_t> OffscreenRenderer::render(const mjData_* data, const Overlay& overlay) {
  Impl& r = *impl_;
  r.egl.make_current();
  // a copy, so that the scene may use the data's scratch stack and move sites without touching
  // the caller's simulation
  mj_copyData(r.data, r.model, data);
  for (const auto& [site, pos] : r.placed_sites) std::copy(pos.begin(), pos.end(), r.data->site_xpos + 3 * site);
  mjv_updateScene(r.model, r.data, &r.option, nullptr, &r.camera, mjCAT_ALL, &r.scene);

  const mjrRect viewport = {0, 0, width_, height_};
  mjr_render(viewport, &r.scene, &r.context);
  if (overlay.border) {
    const int t = std::max(2, height_ / 40);
    const auto [cr, cg, cb] = overlay.border_rgb;
    for (const mjrRect& edge : {mjrRect{0, 0, width_, t}, mjrRect{0, height_ - t, width_, t}, mjrRect{0, 0, t, height_},
                                mjrRect{width_ - t, 0, t, height_}}) {
      mjr_rectangle(edge, cr, cg, cb, 1.0f);
    }
  }
  if (!overlay.left.empty())
    mjr_overlay(mjFONT_NORMAL, mjGRID_TOPLEFT, viewport, overlay.left.c_str(), nullptr, &r.context);
  if (!overlay.right.empty())
    mjr_overlay(mjFONT_NORMAL, mjGRID_TOPRIGHT, viewport, overlay.right.c_str(), nullptr, &r.context);
  mjr_readPixels(r.raw.data(), nullptr, viewport, &r.context);

  // glReadPixels gives the bottom row first
  const std::size_t row = static_cast<std::size_t>(width_) * 3;
  for (int y = 0; y < height_; ++y) {
    std::memcpy(&r.frame[static_cast<std::size_t>(y) * row], &r.raw[static_cast<std::size_t>(height_ - 1 - y) * row],
                row);
  }
  return r.frame;
}

}  // namespace tdaher::render
