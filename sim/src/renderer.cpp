// Headless MuJoCo rendering on EGL. The math (off-centre frustum, fx != fy
// resampling, depth linearisation) is documented in renderer.hpp.
#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <mutex>
#include <stdexcept>
#include <vector>

#include <linework/models/pose.hpp>
#include <linework/sim/renderer.hpp>

#include "world_impl.hpp"

namespace linework::sim {

std::string_view toString(RenderStatus status) {
  switch (status) {
    case RenderStatus::kOk:
      return "ok";
    case RenderStatus::kInvalidInput:
      return "invalid input";
    case RenderStatus::kContextLost:
      return "rendering context lost";
  }
  return "unknown render status";
}

std::string RendererOptions::validate() const {
  if (max_width_px < 1 || max_height_px < 1 || max_width_px > 16384 || max_height_px > 16384) {
    return "RendererOptions: max_width_px and max_height_px must be in [1, 16384], got " +
           std::to_string(max_width_px) + " x " + std::to_string(max_height_px);
  }
  if (multisamples < 0 || multisamples > 16) {
    return "RendererOptions: multisamples must be in [0, 16], got " + std::to_string(multisamples);
  }
  if (shadow_map_px < 0 || shadow_map_px > 16384) {
    return "RendererOptions: shadow_map_px must be in [0, 16384] (0: the model's), got " +
           std::to_string(shadow_map_px);
  }
  if (!std::isfinite(znear_m) || !std::isfinite(zfar_m) || znear_m < 0 || zfar_m < 0) {
    return "RendererOptions: znear_m and zfar_m must be finite and >= 0 (0: the model's)";
  }
  if (znear_m > 0 && zfar_m > 0 && zfar_m <= znear_m) {
    return "RendererOptions: zfar_m must be greater than znear_m";
  }
  return {};
}

namespace {

// One EGL display for the process, initialised on first use and never terminated:
// eglTerminate is not reference counted (it would end the display under every other
// Renderer's context), and it unloads Mesa's driver, which then leaks its internal
// allocations (LeakSanitizer reports them in the sanitizer build). Left initialised, the
// driver's memory stays reachable and is released with the process.
std::mutex g_display_mutex;
EGLDisplay g_display = EGL_NO_DISPLAY;

std::string eglErrorText(const char* step) {
  char buf[128];
  std::snprintf(buf, sizeof buf, "Renderer: %s failed (EGL error 0x%04x)", step, eglGetError());
  return buf;
}

EGLDisplay processDisplay() {
  std::lock_guard<std::mutex> lock(g_display_mutex);
  if (g_display != EGL_NO_DISPLAY) return g_display;
  EGLDisplay display = EGL_NO_DISPLAY;
  auto get_platform_display = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(
      eglGetProcAddress("eglGetPlatformDisplayEXT"));
  if (get_platform_display) {
    display = get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
  }
  EGLint major = 0, minor = 0;
  if (display == EGL_NO_DISPLAY || !eglInitialize(display, &major, &minor)) {
    // Not Mesa (e.g. a vendor driver): the default display may still work headless.
    display = eglGetDisplay(EGL_DEFAULT_DISPLAY);
    if (display == EGL_NO_DISPLAY || !eglInitialize(display, &major, &minor)) {
      throw std::runtime_error(
          eglErrorText("eglInitialize of the EGL_PLATFORM_SURFACELESS_MESA display "
                       "(is libegl-mesa0 installed?)"));
    }
  }
  g_display = display;
  return g_display;
}

bool finite(const Eigen::Isometry3d& T) { return T.matrix().allFinite(); }

// The offscreen buffer starts at this size (or the options' maximum if smaller) and
// grows to the largest image drawn (renderer.hpp).
constexpr int kInitialWidthPx = 640;
constexpr int kInitialHeightPx = 480;

}  // namespace

struct Renderer::Impl {
  EGLDisplay display = EGL_NO_DISPLAY;
  EGLContext egl_context = EGL_NO_CONTEXT;
  const mjModel* model = nullptr;
  RendererOptions options;
  mjrContext context;
  mjvScene scene;
  mjvOption option;
  mjvCamera camera;
  bool context_made = false;
  bool scene_made = false;
  std::vector<unsigned char> rgb_gl;      // bottom-up, as OpenGL reads it
  std::vector<float> depth_gl;            // window depth in [0, 1], bottom-up
  std::vector<unsigned char> rgb_square;  // fx != fy: the square-pixel render, top-down
  std::vector<float> depth_square;
  std::string last_error;

  bool makeCurrent() {
    if (eglGetCurrentContext() == egl_context) return true;
    if (!eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, egl_context)) {
      last_error = eglErrorText("eglMakeCurrent");
      return false;
    }
    return true;
  }

  /// (Re)makes MuJoCo's render context with a w x h offscreen buffer. The buffer size,
  /// MSAA and shadow map size come from the model at context creation: set them for
  /// the call, then give the model its own values back. Throws std::runtime_error.
  void makeContext(mjModel* m, int w, int h) {
    if (context_made) {
      mjr_freeContext(&context);
      context_made = false;
    }
    const int saved_width = m->vis.global.offwidth;
    const int saved_height = m->vis.global.offheight;
    const int saved_samples = m->vis.quality.offsamples;
    const int saved_shadow = m->vis.quality.shadowsize;
    m->vis.global.offwidth = w;
    m->vis.global.offheight = h;
    m->vis.quality.offsamples = options.multisamples;
    if (options.shadow_map_px > 0) m->vis.quality.shadowsize = options.shadow_map_px;
    mjr_defaultContext(&context);
    mjr_makeContext(m, &context, mjFONTSCALE_100);
    m->vis.global.offwidth = saved_width;
    m->vis.global.offheight = saved_height;
    m->vis.quality.offsamples = saved_samples;
    m->vis.quality.shadowsize = saved_shadow;
    context_made = true;
    mjr_setBuffer(mjFB_OFFSCREEN, &context);
    if (context.currentBuffer != mjFB_OFFSCREEN || context.offWidth < w || context.offHeight < h) {
      throw std::runtime_error("Renderer: MuJoCo could not make a " + std::to_string(w) + " x " +
                               std::to_string(h) + " px offscreen framebuffer");
    }
  }

  /// Grows the offscreen buffer (never shrinks it) so that a w x h image fits; w, h are
  /// within the options' maximum (checked by the callers).
  RenderStatus reserve(const World& world, int w, int h) {
    if (w <= context.offWidth && h <= context.offHeight) return RenderStatus::kOk;
    if (!makeCurrent()) return RenderStatus::kContextLost;
    try {
      makeContext(world.impl().model, std::max(w, context.offWidth),
                  std::max(h, context.offHeight));
    } catch (const std::exception& e) {
      last_error = e.what();
      return RenderStatus::kContextLost;
    }
    return RenderStatus::kOk;
  }

  /// Square-pixel render (focal f_px both ways, principal point cx, cy) into top-down
  /// RGB (w * h * 3) and, when depth_m is not null, linear depth along z (w * h).
  RenderStatus renderSquare(const World& world, int w, int h, double f_px, double cx, double cy,
                            const Eigen::Isometry3d& T_world_cam, unsigned char* rgb,
                            float* depth_m);
  /// The checks of every camera render: the renderer's own world, a finite rigid pose
  /// (false with last_error set).
  bool checkWorldAndPose(const World& world, const Eigen::Isometry3d& T_world_cam,
                         const char* what);
};

Renderer::Renderer(const World& world, const RendererOptions& options)
    : impl_(std::make_unique<Impl>()) {
  if (const std::string why = options.validate(); !why.empty()) throw std::invalid_argument(why);
  Impl& im = *impl_;
  im.options = options;
  mjModel* m = world.impl().model;
  if (!m) throw std::invalid_argument("Renderer: the world has no MuJoCo model");
  im.model = m;

  im.display = processDisplay();
  try {
    const EGLint config_attribs[] = {EGL_RED_SIZE,
                                     8,
                                     EGL_GREEN_SIZE,
                                     8,
                                     EGL_BLUE_SIZE,
                                     8,
                                     EGL_ALPHA_SIZE,
                                     8,
                                     EGL_DEPTH_SIZE,
                                     24,
                                     EGL_STENCIL_SIZE,
                                     8,
                                     EGL_COLOR_BUFFER_TYPE,
                                     EGL_RGB_BUFFER,
                                     EGL_SURFACE_TYPE,
                                     EGL_PBUFFER_BIT,
                                     EGL_RENDERABLE_TYPE,
                                     EGL_OPENGL_BIT,
                                     EGL_NONE};
    EGLConfig config = nullptr;
    EGLint n_configs = 0;
    if (!eglChooseConfig(im.display, config_attribs, &config, 1, &n_configs) || n_configs < 1) {
      throw std::runtime_error(eglErrorText("eglChooseConfig (RGBA8, depth 24, OpenGL)"));
    }
    if (!eglBindAPI(EGL_OPENGL_API)) throw std::runtime_error(eglErrorText("eglBindAPI(OpenGL)"));
    // MuJoCo 2.2 draws with the fixed-function pipeline: the default (compatibility)
    // context, no attributes.
    im.egl_context = eglCreateContext(im.display, config, EGL_NO_CONTEXT, nullptr);
    if (im.egl_context == EGL_NO_CONTEXT) {
      throw std::runtime_error(eglErrorText("eglCreateContext"));
    }
    // Surfaceless: no pbuffer, MuJoCo draws into its own framebuffer object.
    if (!eglMakeCurrent(im.display, EGL_NO_SURFACE, EGL_NO_SURFACE, im.egl_context)) {
      throw std::runtime_error(eglErrorText("eglMakeCurrent(EGL_NO_SURFACE)"));
    }

    im.makeContext(m, std::min(kInitialWidthPx, options.max_width_px),
                   std::min(kInitialHeightPx, options.max_height_px));

    mjv_defaultScene(&im.scene);
    mjv_makeScene(m, &im.scene, std::max(2000, 4 * m->ngeom + 100));
    im.scene_made = true;
    im.scene.flags[mjRND_SHADOW] = options.shadows ? 1 : 0;

    // Only matter: geom groups 0-2 (MuJoCo's default), no sites or decorations.
    mjv_defaultOption(&im.option);
    std::fill(std::begin(im.option.sitegroup), std::end(im.option.sitegroup), mjtByte{0});
    for (int flag : {mjVIS_JOINT, mjVIS_CAMERA, mjVIS_ACTUATOR, mjVIS_ACTIVATION, mjVIS_LIGHT,
                     mjVIS_RANGEFINDER, mjVIS_CONSTRAINT, mjVIS_INERTIA, mjVIS_PERTFORCE,
                     mjVIS_PERTOBJ, mjVIS_CONTACTPOINT, mjVIS_CONTACTFORCE, mjVIS_TRANSPARENT,
                     mjVIS_AUTOCONNECT, mjVIS_COM, mjVIS_SELECT}) {
      im.option.flags[flag] = 0;
    }
    im.option.frame = mjFRAME_NONE;
    im.option.label = mjLABEL_NONE;
    mjv_defaultCamera(&im.camera);
    im.camera.type = mjCAMERA_FREE;
  } catch (...) {
    if (im.scene_made) mjv_freeScene(&im.scene);
    if (im.context_made) mjr_freeContext(&im.context);
    if (im.egl_context != EGL_NO_CONTEXT) {
      eglMakeCurrent(im.display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
      eglDestroyContext(im.display, im.egl_context);
    }
    throw;
  }
}

Renderer::~Renderer() {
  Impl& im = *impl_;
  im.makeCurrent();
  if (im.scene_made) mjv_freeScene(&im.scene);
  if (im.context_made) mjr_freeContext(&im.context);
  eglMakeCurrent(im.display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
  eglDestroyContext(im.display, im.egl_context);
}

void Renderer::release() {
  if (eglGetCurrentContext() == impl_->egl_context)
    eglMakeCurrent(impl_->display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
}

int Renderer::maxWidth() const { return impl_->options.max_width_px; }
int Renderer::maxHeight() const { return impl_->options.max_height_px; }
std::string Renderer::lastError() const { return impl_->last_error; }

RenderStatus Renderer::Impl::renderSquare(const World& world, int w, int h, double f_px, double cx,
                                          double cy, const Eigen::Isometry3d& T_world_cam,
                                          unsigned char* rgb, float* depth_m) {
  if (!makeCurrent()) return RenderStatus::kContextLost;
  mjModel* m = world.impl().model;
  mjData* d = world.impl().data;

  const Eigen::Vector3d pos = T_world_cam.translation();
  const Eigen::Vector3d forward = T_world_cam.linear().col(2);
  const Eigen::Vector3d up = -T_world_cam.linear().col(1);

  // A free camera on the same position and forward direction (it cannot roll), so that
  // everything mjv_updateScene derives from the camera (headlight, transparency order)
  // is consistent; the exact GL camera replaces it below.
  camera.type = mjCAMERA_FREE;
  camera.distance = 1.0;
  for (int i = 0; i < 3; ++i) camera.lookat[i] = pos[i] + forward[i];
  camera.azimuth = std::atan2(forward.y(), forward.x()) * 180.0 / M_PI;
  camera.elevation = std::asin(std::clamp(forward.z(), -1.0, 1.0)) * 180.0 / M_PI;
  mjv_updateScene(m, d, &option, nullptr, &camera, mjCAT_ALL, &scene);

  const double n = options.znear_m > 0 ? options.znear_m : scene.camera[0].frustum_near;
  const double f = options.zfar_m > 0 ? options.zfar_m : scene.camera[0].frustum_far;
  if (!(n > 0) || !(f > n)) {
    last_error = "Renderer: invalid clipping planes near " + std::to_string(n) + " m, far " +
                 std::to_string(f) + " m (check the model's vis.map.znear/zfar)";
    return RenderStatus::kInvalidInput;
  }
  // Off-centre frustum at the near plane (renderer.hpp): image edges at u = -0.5,
  // u = w - 0.5, v = -0.5, v = h - 0.5.
  const double left = -n * (cx + 0.5) / f_px;
  const double right = n * (w - 0.5 - cx) / f_px;
  const double top = n * (cy + 0.5) / f_px;
  const double bottom = -n * (h - 0.5 - cy) / f_px;
  for (mjvGLCamera& gl : scene.camera) {
    for (int i = 0; i < 3; ++i) {
      gl.pos[i] = static_cast<float>(pos[i]);
      gl.forward[i] = static_cast<float>(forward[i]);
      gl.up[i] = static_cast<float>(up[i]);
    }
    gl.frustum_center = static_cast<float>(0.5 * (left + right));
    gl.frustum_top = static_cast<float>(top);
    gl.frustum_bottom = static_cast<float>(bottom);
    gl.frustum_near = static_cast<float>(n);
    gl.frustum_far = static_cast<float>(f);
  }
  mjv_makeLights(m, d, &scene);  // the headlight follows the exact camera

  const mjrRect viewport{0, 0, w, h};
  rgb_gl.resize(static_cast<size_t>(w) * h * 3);
  if (depth_m) depth_gl.resize(static_cast<size_t>(w) * h);
  mjr_setBuffer(mjFB_OFFSCREEN, &context);
  mjr_render(viewport, &scene, &context);
  mjr_readPixels(rgb_gl.data(), depth_m ? depth_gl.data() : nullptr, viewport, &context);
  if (const int gl_error = mjr_getError(); gl_error != 0) {
    last_error = "Renderer: OpenGL error " + std::to_string(gl_error) + " while rendering";
    return RenderStatus::kContextLost;
  }

  // Flip bottom-up to top-down; linearise depth (renderer.hpp): z = n f / (f - d (f - n)).
  const size_t row_bytes = static_cast<size_t>(w) * 3;
  for (int row = 0; row < h; ++row) {
    std::memcpy(rgb + row_bytes * row, rgb_gl.data() + row_bytes * (h - 1 - row), row_bytes);
  }
  if (depth_m) {
    for (int row = 0; row < h; ++row) {
      const float* src = depth_gl.data() + static_cast<size_t>(w) * (h - 1 - row);
      float* dst = depth_m + static_cast<size_t>(w) * row;
      for (int u = 0; u < w; ++u) {
        const double dw = src[u];
        dst[u] = dw >= 1.0 ? 0.0f : static_cast<float>(n * f / (f - dw * (f - n)));
      }
    }
  }
  return RenderStatus::kOk;
}

/// The checks of every camera render: the renderer's own world, a finite rigid pose.
bool Renderer::Impl::checkWorldAndPose(const World& world, const Eigen::Isometry3d& T_world_cam,
                                       const char* what) {
  if (world.impl().model != model) {
    last_error =
        std::string("Renderer: ") + what + " on a different world than the renderer was made for";
    return false;
  }
  if (!finite(T_world_cam) || !models::isRotation(T_world_cam.linear(), 1e-6)) {
    last_error = "Renderer: T_world_cam is not finite or its rotation is not orthonormal";
    return false;
  }
  return true;
}

RenderStatus Renderer::renderWindow(const World& world, double f_px, double cx_px, double cy_px,
                                    int width_px, int height_px,
                                    const Eigen::Isometry3d& T_world_cam, models::Image& rgb) {
  Impl& im = *impl_;
  if (!im.checkWorldAndPose(world, T_world_cam, "renderWindow")) return RenderStatus::kInvalidInput;
  if (!(std::isfinite(f_px) && f_px > 0 && std::isfinite(cx_px) && std::isfinite(cy_px)) ||
      width_px < 1 || height_px < 1 || width_px > im.options.max_width_px ||
      height_px > im.options.max_height_px) {
    im.last_error =
        "Renderer: renderWindow needs f_px > 0, a finite principal point and a "
        "size from 1 x 1 to the " +
        std::to_string(im.options.max_width_px) + " x " + std::to_string(im.options.max_height_px) +
        " px limit, got " + std::to_string(width_px) + " x " + std::to_string(height_px);
    return RenderStatus::kInvalidInput;
  }
  if (!im.context_made) {
    im.last_error = "Renderer: no MuJoCo render context (an earlier resize failed)";
    return RenderStatus::kContextLost;
  }
  if (const RenderStatus status = im.reserve(world, width_px, height_px);
      status != RenderStatus::kOk) {
    return status;
  }
  rgb.data.resize(static_cast<size_t>(width_px) * height_px * 3);
  const RenderStatus status = im.renderSquare(world, width_px, height_px, f_px, cx_px, cy_px,
                                              T_world_cam, rgb.data.data(), nullptr);
  if (status != RenderStatus::kOk) return status;
  rgb.width = width_px;
  rgb.height = height_px;
  rgb.channels = 3;
  rgb.stamp_s = world.time_s();
  return RenderStatus::kOk;
}

RenderStatus Renderer::renderPinhole(const World& world, const models::PinholeCamera& camera,
                                     const Eigen::Isometry3d& T_world_cam, models::Image& rgb,
                                     models::DepthImage* depth) {
  Impl& im = *impl_;
  if (!im.checkWorldAndPose(world, T_world_cam, "renderPinhole"))
    return RenderStatus::kInvalidInput;
  const int w = camera.width();
  const int h = camera.height();
  const double fx = camera.fx();
  const double fy = camera.fy();
  const bool square = fx == fy;
  // fx != fy: square-pixel render at focal fy whose column u_r is output column
  // (fx / fy) u_r (renderer.hpp).
  const double scale_x = fy / fx;  // u_r = scale_x * u
  const int w_render = square ? w : static_cast<int>(std::floor(scale_x * (w - 1))) + 2;
  if (w_render > im.options.max_width_px || h > im.options.max_height_px) {
    im.last_error = "Renderer: a " + std::to_string(w_render) + " x " + std::to_string(h) +
                    " px render is larger than the " + std::to_string(im.options.max_width_px) +
                    " x " + std::to_string(im.options.max_height_px) +
                    " px limit (raise RendererOptions::max_width_px/max_height_px)";
    return RenderStatus::kInvalidInput;
  }
  if (!im.context_made) {
    im.last_error = "Renderer: no MuJoCo render context (an earlier resize failed)";
    return RenderStatus::kContextLost;
  }
  if (const RenderStatus status = im.reserve(world, w_render, h); status != RenderStatus::kOk) {
    return status;
  }

  const double stamp_s = world.time_s();
  if (square) {
    rgb.data.resize(static_cast<size_t>(w) * h * 3);
    float* depth_ptr = nullptr;
    if (depth) {
      depth->depth_m.resize(static_cast<size_t>(w) * h);
      depth_ptr = depth->depth_m.data();
    }
    const RenderStatus status = im.renderSquare(world, w, h, fx, camera.cx(), camera.cy(),
                                                T_world_cam, rgb.data.data(), depth_ptr);
    if (status != RenderStatus::kOk) return status;
  } else {
    im.rgb_square.resize(static_cast<size_t>(w_render) * h * 3);
    if (depth) im.depth_square.resize(static_cast<size_t>(w_render) * h);
    const RenderStatus status =
        im.renderSquare(world, w_render, h, fy, scale_x * camera.cx(), camera.cy(), T_world_cam,
                        im.rgb_square.data(), depth ? im.depth_square.data() : nullptr);
    if (status != RenderStatus::kOk) return status;
    // Linear interpolation along each row at u_r = scale_x * u; u_r <= scale_x (w - 1) <
    // w_render - 1, so both taps are inside.
    std::vector<int> column(w);
    std::vector<float> weight(w);
    std::vector<int> nearest(w);
    for (int u = 0; u < w; ++u) {
      const double ur = scale_x * u;
      column[u] = std::min(static_cast<int>(std::floor(ur)), w_render - 2);
      weight[u] = static_cast<float>(ur - column[u]);
      nearest[u] = std::min(static_cast<int>(std::lround(ur)), w_render - 1);
    }
    rgb.data.resize(static_cast<size_t>(w) * h * 3);
    for (int v = 0; v < h; ++v) {
      const unsigned char* src = im.rgb_square.data() + static_cast<size_t>(w_render) * 3 * v;
      unsigned char* dst = rgb.data.data() + static_cast<size_t>(w) * 3 * v;
      for (int u = 0; u < w; ++u) {
        const unsigned char* a = src + 3 * column[u];
        const float t = weight[u];
        for (int c = 0; c < 3; ++c) {
          dst[3 * u + c] =
              static_cast<unsigned char>(a[c] + t * (float(a[c + 3]) - float(a[c])) + 0.5f);
        }
      }
    }
    if (depth) {
      depth->depth_m.resize(static_cast<size_t>(w) * h);
      for (int v = 0; v < h; ++v) {
        const float* src = im.depth_square.data() + static_cast<size_t>(w_render) * v;
        float* dst = depth->depth_m.data() + static_cast<size_t>(w) * v;
        for (int u = 0; u < w; ++u) dst[u] = src[nearest[u]];
      }
    }
  }
  rgb.width = w;
  rgb.height = h;
  rgb.channels = 3;
  rgb.stamp_s = stamp_s;
  if (depth) {
    depth->width = w;
    depth->height = h;
    depth->stamp_s = stamp_s;
  }
  return RenderStatus::kOk;
}

Eigen::Isometry3d Renderer::lookAt(const Eigen::Vector3d& eye_world,
                                   const Eigen::Vector3d& look_at_world) {
  if (!eye_world.allFinite() || !look_at_world.allFinite()) {
    throw std::invalid_argument("Renderer::lookAt: eye and look-at must be finite");
  }
  const Eigen::Vector3d ahead = look_at_world - eye_world;
  if (ahead.norm() < 1e-9) {
    throw std::invalid_argument("Renderer::lookAt: eye and look-at are the same point");
  }
  const Eigen::Vector3d z_cam = ahead.normalized();
  // Image up = world +z projected; straight up or down, world +x is image up.
  Eigen::Vector3d up_world = Eigen::Vector3d::UnitZ();
  if (std::abs(z_cam.dot(up_world)) > 1.0 - 1e-9) up_world = Eigen::Vector3d::UnitX();
  const Eigen::Vector3d x_cam = z_cam.cross(up_world).normalized();  // right
  const Eigen::Vector3d y_cam = z_cam.cross(x_cam);                  // down
  Eigen::Isometry3d T_world_cam = Eigen::Isometry3d::Identity();
  T_world_cam.linear() << x_cam, y_cam, z_cam;
  T_world_cam.translation() = eye_world;
  return T_world_cam;
}

RenderStatus Renderer::renderView(const World& world, const Eigen::Vector3d& eye_world,
                                  const Eigen::Vector3d& look_at_world, int width_px, int height_px,
                                  double vertical_fov_deg, models::Image& rgb) {
  Impl& im = *impl_;
  if (width_px < 1 || height_px < 1 || width_px > im.options.max_width_px ||
      height_px > im.options.max_height_px) {
    im.last_error = "Renderer: view size " + std::to_string(width_px) + " x " +
                    std::to_string(height_px) + " px is outside 1 .. " +
                    std::to_string(im.options.max_width_px) + " x " +
                    std::to_string(im.options.max_height_px) + " px";
    return RenderStatus::kInvalidInput;
  }
  if (!std::isfinite(vertical_fov_deg) || vertical_fov_deg <= 0 || vertical_fov_deg >= 180) {
    im.last_error = "Renderer: vertical field of view must be in (0, 180) degrees";
    return RenderStatus::kInvalidInput;
  }
  Eigen::Isometry3d T_world_cam;
  try {
    T_world_cam = lookAt(eye_world, look_at_world);
  } catch (const std::invalid_argument& e) {
    im.last_error = e.what();
    return RenderStatus::kInvalidInput;
  }
  const double f_px = 0.5 * height_px / std::tan(0.5 * vertical_fov_deg * M_PI / 180.0);
  const models::PinholeCamera camera(width_px, height_px, f_px, f_px, 0.5 * (width_px - 1),
                                     0.5 * (height_px - 1));
  return renderPinhole(world, camera, T_world_cam, rgb, nullptr);
}

}  // namespace linework::sim
