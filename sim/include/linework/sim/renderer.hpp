// Headless rendering of a World through MuJoCo's OpenGL renderer on EGL
// (EGL_PLATFORM_SURFACELESS_MESA; Mesa llvmpipe where there is no GPU).
//
// renderPinhole() gives the IDEAL image of a pinhole camera with the exact fx, fy,
// cx, cy asked for (no distortion, no noise). Lens distortion and sensor noise are
// applied on top by SimStereoCamera (sim_camera.hpp).
//
// How arbitrary intrinsics are reached (MuJoCo 2.2 cameras have only a vertical field
// of view, a centred principal point and square pixels):
//
//  * The renderer does not use MuJoCo's camera projection. After mjv_updateScene it
//    overwrites the OpenGL camera of the scene (mjvScene::camera[0..1]: position,
//    forward, up and the frustum) with the exact pose and an OFF-CENTRE frustum.
//    mjr_render draws glFrustum(l, r, b, t, n, f) with l, r = center -+ halfwidth and
//    halfwidth = 0.5 (W / H) (t - b), so the frustum can be placed anywhere but its
//    aspect always gives square pixels. For an image of W x H pixels with pixel (0, 0)
//    the centre of the top-left pixel (camera.hpp), the image edges u = -0.5,
//    u = W - 0.5, v = -0.5, v = H - 0.5 are the normalized coordinates
//    x = (u - cx) / fx, y = (v - cy) / fy, so, at the near plane n (OpenGL's y is up,
//    Linework's v is down):
//        l = -n (cx + 0.5) / fx          r = n (W - 0.5 - cx) / fx
//        t =  n (cy + 0.5) / fy          b = -n (H - 0.5 - cy) / fy
//    and center = (l + r) / 2. This is EXACT for any cx, cy when fx == fy (the only
//    rounding is float32 in the GL pipeline: ~1e-7 relative, < 1e-4 px at 1000 px).
//  * fx != fy: the scene is rendered with square pixels of focal length fy (so the rows
//    are exact, no vertical resampling) into a W_r x H image whose column u_r maps to
//    the output column u = (fx / fy) u_r; i.e. the square-pixel camera has
//    cx_r = (fy / fx) cx and W_r = floor((fy / fx)(W - 1)) + 2. Each output pixel is
//    then linearly interpolated along its row at u_r = (fy / fx) u. The mapping is exact
//    (weights computed in double, stored as float: < 1e-6 px); the only error is that of
//    linear interpolation of the sampled intensity, at most max|d2I/du_r2| / 8 grey
//    levels per pixel and zero for intensity that is linear across the pixel pair. The
//    interpolant is unbiased in position (its hat kernel is symmetric), so edges and
//    centroids stay where they are up to that intensity error and the 8-bit rounding of
//    the output: tests/sim/render_test.cpp measures disc centroids within 0.03 px of
//    PinholeCamera::project in this path, as in the exact one. Depth in
//    this path takes the nearest column (blending depths across an edge would invent
//    surfaces), so a depth sample is off by at most 0.5 px along x.
//
// Frames: Linework's camera frame is x right, y down, z forward; MuJoCo/OpenGL's
// eye frame is x right, y up, looking along -z. The GL camera is given
// pos = t_world_cam, forward = R_world_cam e_z, up = -R_world_cam e_y. OpenGL images
// are bottom-up; the renderer flips them so row 0 is the top (models::Image).
//
// Depth: the depth buffer value d in [0, 1] (window depth, glDepthRange 0..1) of a
// perspective frustum with near n and far f is d = f (z - n) / ((f - n) z), z being the
// distance along the optical axis; inverted,
//        z = n f / (f - d (f - n))      (metres; d = 1, the cleared buffer, -> 0: no hit)
// evaluated in double. n and f are MuJoCo's: n = m->vis.map.znear * m->stat.extent,
// f = m->vis.map.zfar * m->stat.extent (what mjv_updateCamera puts in the scene; the
// renderer reads them back from the scene so the formula uses the planes that were
// drawn), unless RendererOptions overrides them. With a 24-bit depth buffer the
// quantisation step is dz = z^2 (f - n) / (n f) 2^-24, e.g. 1.2e-5 m at z = 2 m for
// n = 0.02 m, f = 100 m.
//
// Offscreen buffer: MuJoCo sizes its offscreen framebuffer from the model's
// <visual><global offwidth offheight/> when the render context is made. The world
// builder cannot know the size a renderer needs, so the Renderer sets
// m->vis.global.offwidth/offheight (and m->vis.quality.offsamples, and
// m->vis.quality.shadowsize when shadow_map_px is set) from RendererOptions just for
// the mjr_makeContext call and restores the model's values afterwards. The buffer
// starts at 640 x 480 (or the maximum, if smaller) and GROWS to the largest image
// asked for so far, by remaking the context (a few tens of ms, once): with llvmpipe and
// MSAA a frame costs in proportion to the whole buffer, not to the viewport (a 640 x 480
// frame takes about twice the CPU time in a 2048 x 2048 buffer as in a 680 x 500 one),
// so the buffer is kept no larger than needed. RendererOptions::max_width_px /
// max_height_px only bound it. A renderer used for one large view and then for small
// images keeps the large buffer; use separate renderers for the two.
//
// What is drawn: geoms of groups 0-2 (MuJoCo's default), no sites, joints, cameras,
// lights, contact points or other decorations, so a rendered camera sees only matter.
// The world's data must be current (mj_forward or a step after any change of state);
// the renderer does not run any physics function.
//
// Threads: a Renderer owns an EGL context; use it from one thread at a time. Several
// Renderers may coexist (each makes its context current before drawing).
#pragma once

#include <Eigen/Geometry>
#include <memory>
#include <string>
#include <string_view>

#include <linework/models/camera.hpp>
#include <linework/models/hardware.hpp>
#include <linework/sim/world.hpp>

namespace linework::sim {

enum class RenderStatus { kOk, kInvalidInput, kContextLost };
std::string_view toString(RenderStatus status);

struct RendererOptions {
  /// Largest image (and offscreen buffer) the renderer will draw; the buffer itself
  /// grows to the largest image asked for (file comment).
  int max_width_px = 2048;
  int max_height_px = 2048;
  /// MSAA samples per pixel of the offscreen buffer (0 = none). Anti-aliased edges
  /// integrate over the pixel as a real sensor does, which sub-pixel measurements need:
  /// the disc centroids of tests/sim/render_test.cpp are within 0.04 px of the
  /// projection with 4, but up to 0.16 px off with 0. 4 costs about 2.2x the time of 0
  /// with llvmpipe (18 vs 8 ms for 640 x 480; 2 and 8 cost the same as 4).
  int multisamples = 4;
  /// Shadows of the model's lights (castshadow). With llvmpipe they are the largest
  /// cost of a frame: each shadow-casting light renders a shadow map first.
  bool shadows = true;
  /// Side of the square shadow map, pixels (MuJoCo's default is 4096, which llvmpipe
  /// fills slowly); 0 means the model's vis.quality.shadowsize.
  int shadow_map_px = 1024;
  /// Near and far clipping planes in metres; 0 means MuJoCo's (the model's
  /// vis.map.znear / zfar times stat.extent). Depth resolution degrades as z^2 / near.
  double znear_m = 0.0;
  double zfar_m = 0.0;
  /// Empty when usable, else the reason.
  std::string validate() const;
};

class Renderer {
 public:
  /// Creates the EGL context and MuJoCo's render context for `world`'s model (see the
  /// file comment for the offscreen buffer size). Throws std::invalid_argument for bad
  /// options and std::runtime_error naming the EGL/GL step that failed.
  explicit Renderer(const World& world, const RendererOptions& options = {});
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  /// Ideal pinhole render (distortion ignored) of the camera at T_world_cam (camera
  /// frame x right, y down, z forward). rgb: 3 channels, camera.width() x
  /// camera.height(); depth (optional): metres along z, 0 where nothing was hit.
  /// Stamps are world.time_s(). kInvalidInput (outputs unchanged, see lastError())
  /// when `world` is not the world this renderer was made for, the image (for fx != fy
  /// the square-pixel render of the file comment) is larger than the options' maximum,
  /// or T_world_cam is not finite or not rigid (rotation within 1e-6).
  RenderStatus renderPinhole(const World& world, const models::PinholeCamera& camera,
                             const Eigen::Isometry3d& T_world_cam, models::Image& rgb,
                             models::DepthImage* depth = nullptr);

  /// A window of a square-pixel ideal pinhole image: what renderPinhole gives for a
  /// camera of focal f_px and principal point (cx_px, cy_px), width_px x height_px, but
  /// without PinholeCamera's principal-point range: a window's principal point may lie
  /// far outside it (the off-centre frustum is the same math). No depth. kInvalidInput
  /// for f_px <= 0, a non-finite principal point or pose, or a size outside the limit.
  RenderStatus renderWindow(const World& world, double f_px, double cx_px, double cy_px,
                            int width_px, int height_px, const Eigen::Isometry3d& T_world_cam,
                            models::Image& rgb);

  /// A free viewpoint for people (the CG display): eye and look-at in world, z up
  /// (the image's up is the world's +z projected; when looking straight up or down,
  /// world +x is up in the image). Square pixels, principal point at the image centre.
  /// kInvalidInput for a size outside the buffer, fov outside (0, 180) degrees, eye
  /// equal to look-at or non-finite input.
  RenderStatus renderView(const World& world, const Eigen::Vector3d& eye_world,
                          const Eigen::Vector3d& look_at_world, int width_px, int height_px,
                          double vertical_fov_deg, models::Image& rgb);

  /// The camera pose renderView() uses (camera frame x right, y down, z forward);
  /// throws std::invalid_argument for eye == look-at or non-finite input.
  static Eigen::Isometry3d lookAt(const Eigen::Vector3d& eye_world,
                                  const Eigen::Vector3d& look_at_world);

  /// Makes the OpenGL context not current in the calling thread, so that another thread
  /// can render with this renderer next (one thread at a time; the constructor leaves it
  /// current in the constructing thread). Rendering makes it current again.
  void release();

  /// Largest image this renderer can draw (RendererOptions::max_width_px/max_height_px).
  int maxWidth() const;
  int maxHeight() const;

  std::string lastError() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace linework::sim
