// Simulated stereo camera: ideal render -> true lens distortion (cv::remap) -> noise ->
// 8 bits. The maps, the noise model and the latency rule are documented in
// sim_camera.hpp.
#include <algorithm>
#include <array>
#include <cmath>
#include <future>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <random>
#include <stdexcept>
#include <utility>
#include <vector>

#include <linework/models/pose.hpp>
#include <linework/sim/sim_camera.hpp>

namespace linework::sim {

std::string SimStereoCameraOptions::validate() const {
  if (!std::isfinite(pixel_noise_sigma) || pixel_noise_sigma < 0 || pixel_noise_sigma > 50) {
    return "SimStereoCameraOptions: pixel_noise_sigma must be in [0, 50] grey levels, got " +
           std::to_string(pixel_noise_sigma);
  }
  if (latency_frames < 0 || latency_frames > 1000) {
    return "SimStereoCameraOptions: latency_frames must be in [0, 1000], got " +
           std::to_string(latency_frames);
  }
  if (supersampling < 1 || supersampling > 4) {
    return "SimStereoCameraOptions: supersampling must be 1, 2, 3 or 4, got " +
           std::to_string(supersampling);
  }
  return {};
}

namespace {

constexpr int kNoiseTableBits = 16;
constexpr int kNoiseTableSize = 1 << kNoiseTableBits;

/// Phi^-1(p) for p in (0, 1): Acklam's rational approximation (relative error
/// < 1.2e-9) refined by one Halley step on erfc, which brings it to double precision.
double inverseNormalCdf(double p) {
  static constexpr double a[] = {-3.969683028665376e+01, 2.209460984245205e+02,
                                 -2.759285104469687e+02, 1.383577518672690e+02,
                                 -3.066479806614716e+01, 2.506628277459239e+00};
  static constexpr double b[] = {-5.447609879822406e+01, 1.615858368580409e+02,
                                 -1.556989798598866e+02, 6.680131188771972e+01,
                                 -1.328068155288572e+01};
  static constexpr double c[] = {-7.784894002430293e-03, -3.223964580411365e-01,
                                 -2.400758277161838e+00, -2.549732539343734e+00,
                                 4.374664141464968e+00,  2.938163982698783e+00};
  static constexpr double d[] = {7.784695709041462e-03, 3.224671290700398e-01,
                                 2.445134137142996e+00, 3.754408661907416e+00};
  constexpr double p_low = 0.02425;
  double x;
  if (p < p_low) {
    const double q = std::sqrt(-2 * std::log(p));
    x = (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
  } else if (p <= 1 - p_low) {
    const double q = p - 0.5;
    const double r = q * q;
    x = (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
        (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1);
  } else {
    const double q = std::sqrt(-2 * std::log(1 - p));
    x = -(((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
  }
  const double e = 0.5 * std::erfc(-x / std::sqrt(2.0)) - p;
  const double u = e * std::sqrt(2 * M_PI) * std::exp(x * x / 2);
  return x - u / (1 + x * u / 2);
}

/// round(sigma * z_i), z_i the unit-variance midpoint quantiles (sim_camera.hpp).
/// Antisymmetric by construction, so the noise has zero mean. Rounding the noise alone is
/// exact: for an integer pixel value p, floor(p + n + 0.5) = p + floor(n + 0.5).
std::vector<std::int16_t> makeNoiseTable(double sigma) {
  std::vector<double> z(kNoiseTableSize);
  for (int i = 0; i < kNoiseTableSize / 2; ++i) {
    z[i] = inverseNormalCdf((i + 0.5) / kNoiseTableSize);
    z[kNoiseTableSize - 1 - i] = -z[i];
  }
  double sum_sq = 0;
  for (double zi : z) sum_sq += zi * zi;
  const double scale = sigma / std::sqrt(sum_sq / kNoiseTableSize);
  std::vector<std::int16_t> table(kNoiseTableSize);
  for (int i = 0; i < kNoiseTableSize; ++i) {
    table[i] = static_cast<std::int16_t>(std::floor(scale * z[i] + 0.5));
  }
  return table;
}

/// n rounded noise samples, four per 64-bit draw (low 16 bits first), in order.
void drawNoiseSamples(std::vector<std::int16_t>& noise, size_t n, std::mt19937_64& rng,
                      const std::vector<std::int16_t>& table) {
  noise.resize(n);
  std::int16_t* out = noise.data();
  const std::int16_t* t = table.data();
  size_t i = 0;
  for (; i + 4 <= n; i += 4) {
    const std::uint64_t r = rng();
    out[i] = t[r & 0xffff];
    out[i + 1] = t[(r >> 16) & 0xffff];
    out[i + 2] = t[(r >> 32) & 0xffff];
    out[i + 3] = t[r >> 48];
  }
  if (i < n) {
    std::uint64_t r = rng();
    for (; i < n; ++i, r >>= kNoiseTableBits) out[i] = t[r & 0xffff];
  }
}

/// data[i] = clamp(data[i] + noise[i], 0, 255).
void applyNoise(std::vector<std::uint8_t>& data, const std::vector<std::int16_t>& noise) {
  const size_t n = std::min(data.size(), noise.size());
  std::uint8_t* p = data.data();
  const std::int16_t* q = noise.data();
  for (size_t i = 0; i < n; ++i) {
    p[i] = static_cast<std::uint8_t>(std::clamp(p[i] + q[i], 0, 255));
  }
}

void checkRigid(const Eigen::Isometry3d& T, const std::string& what) {
  if (!T.matrix().allFinite() || !models::isRotation(T.linear(), 1e-6)) {
    throw std::invalid_argument("SimStereoCamera: " + what + " is not a finite rigid transform");
  }
}

/// One camera's path from the ideal render to the output image.
struct CameraPipeline {
  models::PinholeCamera true_camera;
  bool distorted = false;
  // Distorted: the square-pixel ideal render and the maps from output to it.
  std::optional<models::PinholeCamera> render_camera;
  cv::Mat map_linear_xy;    // CV_16SC2: integer part of the bilinear map (OpenCV fixed point)
  cv::Mat map_linear_frac;  // CV_16UC1: its 1/32 px fraction index
  cv::Mat map_nearest;      // CV_16SC2: the nearest-neighbour map for depth
  cv::Mat map_x, map_y;     // CV_32FC1, one per output pixel: where it samples the ideal render
  cv::Point window_origin;  // region of interest: the ideal window's top-left in the ideal render
  int supersampling = 1;    // the ideal render and the bilinear map are this much finer
  cv::Mat fine;             // CV_8UC3: the remapped image before the box average (s > 1)
  cv::Mat valid;            // CV_8UC1: 255 valid, 0 not
  int invalid_count = 0;
  models::Image ideal;  // reused buffers
  models::DepthImage ideal_depth;

  explicit CameraPipeline(const models::PinholeCamera& camera) : true_camera(camera) {}
};

/// Builds the map of sim_camera.hpp for one camera; `max_w`, `max_h` bound the render.
void buildDistortionMap(CameraPipeline& pipe, int max_w, int max_h, const char* name,
                        int supersampling) {
  const models::PinholeCamera& cam = pipe.true_camera;
  const int w = cam.width();
  const int h = cam.height();
  const double f_r = std::max(cam.fx(), cam.fy());
  cv::Mat map_x(h, w, CV_32FC1);
  cv::Mat map_y(h, w, CV_32FC1);
  pipe.valid = cv::Mat(h, w, CV_8UC1);
  // First pass: undistorted normalized points scaled by f_r (render pixels without the
  // principal point), and their bounding box.
  std::vector<double> xr(static_cast<size_t>(w) * h), yr(static_cast<size_t>(w) * h);
  double min_x = 1e300, max_x = -1e300, min_y = 1e300, max_y = -1e300;
  pipe.invalid_count = 0;
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const models::Undistorted und = cam.undistort(Eigen::Vector2d(u, v));
      const size_t i = static_cast<size_t>(v) * w + u;
      if (!und.summary.converged() || !und.normalized.allFinite()) {
        pipe.valid.at<std::uint8_t>(v, u) = 0;
        ++pipe.invalid_count;
        xr[i] = yr[i] = std::nan("");
        continue;
      }
      pipe.valid.at<std::uint8_t>(v, u) = 255;
      xr[i] = f_r * und.normalized.x();
      yr[i] = f_r * und.normalized.y();
      min_x = std::min(min_x, xr[i]);
      max_x = std::max(max_x, xr[i]);
      min_y = std::min(min_y, yr[i]);
      max_y = std::max(max_y, yr[i]);
    }
  }
  if (pipe.invalid_count == w * h) {
    throw std::invalid_argument(std::string("SimStereoCamera: no pixel of the ") + name +
                                " camera can be undistorted (distortion not invertible)");
  }
  // Principal point and size of the ideal render: every sample at least 1 px inside,
  // both bilinear taps inside.
  const double cx_r = std::ceil(-min_x) + 1.0;
  const double cy_r = std::ceil(-min_y) + 1.0;
  const int w_r = static_cast<int>(std::ceil(max_x + cx_r)) + 2;
  const int h_r = static_cast<int>(std::ceil(max_y + cy_r)) + 2;
  // Supersampled: the same field of view with s x s render pixels per pixel, so a
  // coordinate x of the 1x render is s (x + 1/2) - 1/2 in the fine one.
  const int s = supersampling;
  if (s * w_r > max_w || s * h_r > max_h) {
    throw std::invalid_argument(
        std::string("SimStereoCamera: the ") + name + " camera needs an ideal render of " +
        std::to_string(s * w_r) + " x " + std::to_string(s * h_r) + " px (distortion margin" +
        (s > 1 ? ", supersampling " + std::to_string(s) : std::string()) +
        "), larger than the renderer's " + std::to_string(max_w) + " x " + std::to_string(max_h) +
        " px buffer (raise RendererOptions::max_width_px/max_height_px)");
  }
  pipe.render_camera.emplace(s * w_r, s * h_r, s * f_r, s * f_r, s * (cx_r + 0.5) - 0.5,
                             s * (cy_r + 0.5) - 0.5);
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const size_t i = static_cast<size_t>(v) * w + u;
      const bool ok = pipe.valid.at<std::uint8_t>(v, u) != 0;
      // Invalid pixels sample far outside: BORDER_CONSTANT makes them 0.
      map_x.at<float>(v, u) = ok ? static_cast<float>(s * (xr[i] + cx_r + 0.5) - 0.5) : -10.0f;
      map_y.at<float>(v, u) = ok ? static_cast<float>(s * (yr[i] + cy_r + 0.5) - 0.5) : -10.0f;
    }
  }
  cv::Mat unused;
  cv::convertMaps(map_x, map_y, pipe.map_nearest, unused, CV_16SC2, true);
  pipe.map_x = map_x;
  pipe.map_y = map_y;
  pipe.supersampling = s;
  if (s > 1) {
    // The s x s sub-pixel centres (u - 1/2 + (i + 1/2) / s) are where cv::resize's linear
    // interpolation puts the fine grid's centres; the map is smooth (its second difference
    // is ~1e-4 px per px^2 for this lens), so interpolating it errs by ~1e-5 px. Near an
    // invalid pixel the interpolation mixes in its -10 marker: those sub-samples fall
    // outside (0) and the output pixel is masked below anyway.
    cv::Mat fx, fy;
    cv::resize(map_x, fx, cv::Size(s * w, s * h), 0, 0, cv::INTER_LINEAR);
    cv::resize(map_y, fy, cv::Size(s * w, s * h), 0, 0, cv::INTER_LINEAR);
    cv::convertMaps(fx, fy, pipe.map_linear_xy, pipe.map_linear_frac, CV_16SC2, false);
  } else {
    cv::convertMaps(map_x, map_y, pipe.map_linear_xy, pipe.map_linear_frac, CV_16SC2, false);
  }
  pipe.distorted = true;
}

}  // namespace

struct SimStereoCamera::Impl {
  World& world;
  Renderer& renderer;
  SimStereoCameraSetup setup;
  SimStereoCameraOptions options;
  std::array<CameraPipeline, 2> pipes;
  std::vector<std::int16_t> noise_table;           // empty: no noise
  std::array<std::vector<std::int16_t>, 2> noise;  // each camera's next samples
  std::mt19937_64 rng;
  std::array<cv::Rect, 2> roi;            // empty: the whole image
  std::vector<models::StereoFrame> ring;  // latency_frames + 1 slots
  std::int64_t renders = 0;
  std::string last_error;

  Impl(World& w, Renderer& r, SimStereoCameraSetup s, const SimStereoCameraOptions& o)
      : world(w),
        renderer(r),
        setup(std::move(s)),
        options(o),
        pipes{CameraPipeline(setup.true_rig.left), CameraPipeline(setup.true_rig.right)},
        rng(o.seed) {}

  /// The ideal render of camera `index` (into `out` directly when there is no
  /// distortion, else into the pipeline's ideal image). Main thread only (OpenGL).
  models::DeviceStatus renderIdeal(int index, const Eigen::Isometry3d& T_world_cam,
                                   models::Image& out, models::DepthImage* depth);
  /// Draws camera `index`'s noise for its next image from the generator (in order).
  void drawNoise(int index);
  /// Distortion remap and noise of camera `index`; touches only that camera's buffers,
  /// so it may run beside the other camera's renderIdeal.
  void postProcess(int index, models::Image& out, models::DepthImage* depth);
  /// The region-of-interest path of renderIdeal + postProcess (sim_camera.hpp, "Regions
  /// of interest"): only the ideal pixels that the region samples are rendered.
  models::DeviceStatus renderRegion(int index, const Eigen::Isometry3d& T_world_cam);
  void postProcessRegion(int index, models::Image& out);
};

SimStereoCamera::SimStereoCamera(World& world, Renderer& renderer, SimStereoCameraSetup setup,
                                 const SimStereoCameraOptions& options) {
  if (const std::string why = options.validate(); !why.empty()) throw std::invalid_argument(why);
  const auto same_size = [](const models::PinholeCamera& a, const models::PinholeCamera& b) {
    return a.width() == b.width() && a.height() == b.height();
  };
  if (!same_size(setup.believed_rig.left, setup.true_rig.left) ||
      !same_size(setup.believed_rig.right, setup.true_rig.right)) {
    throw std::invalid_argument(
        "SimStereoCamera: the believed and the true rig must have the same image sizes");
  }
  checkRigid(setup.true_rig.T_left_right, "true_rig.T_left_right");
  checkRigid(setup.T_frame_left_true, "T_frame_left_true (mount error)");
  try {
    (void)world.trueWorldPose(setup.left_frame);
  } catch (const std::out_of_range&) {
    throw std::invalid_argument("SimStereoCamera: the world has no frame named '" +
                                setup.left_frame + "' for the left camera");
  }
  impl_ = std::make_unique<Impl>(world, renderer, std::move(setup), options);
  const char* names[] = {"left", "right"};
  for (int i = 0; i < 2; ++i) {
    CameraPipeline& pipe = impl_->pipes[i];
    if (!pipe.true_camera.distortion().isZero() || options.supersampling > 1) {
      buildDistortionMap(pipe, renderer.maxWidth(), renderer.maxHeight(), names[i],
                         options.supersampling);
    } else {
      pipe.valid =
          cv::Mat(pipe.true_camera.height(), pipe.true_camera.width(), CV_8UC1, cv::Scalar(255));
    }
  }
  if (options.pixel_noise_sigma > 0) impl_->noise_table = makeNoiseTable(options.pixel_noise_sigma);
  impl_->ring.resize(static_cast<size_t>(options.latency_frames) + 1);
}

SimStereoCamera::~SimStereoCamera() = default;

const models::StereoRig& SimStereoCamera::rig() const { return impl_->setup.believed_rig; }
const models::StereoRig& SimStereoCamera::trueRig() const { return impl_->setup.true_rig; }
std::string SimStereoCamera::lastError() const { return impl_->last_error; }

Eigen::Isometry3d SimStereoCamera::trueWorldPoseLeft() const {
  return impl_->world.trueWorldPose(impl_->setup.left_frame) * impl_->setup.T_frame_left_true;
}

int SimStereoCamera::invalidPixelCount(int camera_index) const {
  return impl_->pipes.at(camera_index == 0 ? 0 : 1).invalid_count;
}

models::Image SimStereoCamera::validMask(int camera_index) const {
  const cv::Mat& valid = impl_->pipes.at(camera_index == 0 ? 0 : 1).valid;
  models::Image mask;
  mask.width = valid.cols;
  mask.height = valid.rows;
  mask.channels = 1;
  mask.data.assign(valid.datastart, valid.dataend);
  return mask;
}

models::DeviceStatus SimStereoCamera::Impl::renderIdeal(int index,
                                                        const Eigen::Isometry3d& T_world_cam,
                                                        models::Image& out,
                                                        models::DepthImage* depth) {
  CameraPipeline& pipe = pipes[index];
  const RenderStatus status =
      pipe.distorted ? renderer.renderPinhole(world, *pipe.render_camera, T_world_cam, pipe.ideal,
                                              depth ? &pipe.ideal_depth : nullptr)
                     : renderer.renderPinhole(world, pipe.true_camera, T_world_cam, out, depth);
  if (status != RenderStatus::kOk) {
    last_error = "SimStereoCamera: render failed: " + renderer.lastError();
    return models::DeviceStatus::kFault;
  }
  return models::DeviceStatus::kOk;
}

void SimStereoCamera::Impl::postProcess(int index, models::Image& out, models::DepthImage* depth) {
  CameraPipeline& pipe = pipes[index];
  if (pipe.distorted) {
    const int w = pipe.true_camera.width();
    const int h = pipe.true_camera.height();
    out.data.resize(static_cast<size_t>(w) * h * 3);
    const cv::Mat ideal(pipe.ideal.height, pipe.ideal.width, CV_8UC3, pipe.ideal.data.data());
    cv::Mat distorted(h, w, CV_8UC3, out.data.data());
    if (pipe.supersampling > 1) {
      // s x s samples per output pixel, averaged over the pixel's square (a sensor
      // integrates over its pixel area); cv::INTER_AREA at an integer factor is that box.
      cv::remap(ideal, pipe.fine, pipe.map_linear_xy, pipe.map_linear_frac, cv::INTER_LINEAR,
                cv::BORDER_CONSTANT, cv::Scalar::all(0));
      cv::resize(pipe.fine, distorted, cv::Size(w, h), 0, 0, cv::INTER_AREA);
      if (pipe.invalid_count > 0) distorted.setTo(cv::Scalar::all(0), pipe.valid == 0);
    } else {
      cv::remap(ideal, distorted, pipe.map_linear_xy, pipe.map_linear_frac, cv::INTER_LINEAR,
                cv::BORDER_CONSTANT, cv::Scalar::all(0));
    }
    out.width = w;
    out.height = h;
    out.channels = 3;
    out.stamp_s = pipe.ideal.stamp_s;
    if (depth) {
      depth->depth_m.resize(static_cast<size_t>(w) * h);
      const cv::Mat ideal_depth(pipe.ideal_depth.height, pipe.ideal_depth.width, CV_32FC1,
                                pipe.ideal_depth.depth_m.data());
      cv::Mat distorted_depth(h, w, CV_32FC1, depth->depth_m.data());
      cv::remap(ideal_depth, distorted_depth, pipe.map_nearest, cv::Mat(), cv::INTER_NEAREST,
                cv::BORDER_CONSTANT, cv::Scalar::all(0));
      depth->width = w;
      depth->height = h;
      depth->stamp_s = pipe.ideal_depth.stamp_s;
    }
  }
  if (!noise_table.empty()) applyNoise(out.data, noise[index]);
}

void SimStereoCamera::Impl::drawNoise(int index) {
  if (noise_table.empty()) return;
  const models::PinholeCamera& cam = pipes[index].true_camera;
  const size_t pixels = roi[index].empty() ? static_cast<size_t>(cam.width()) * cam.height()
                                           : static_cast<size_t>(roi[index].area());
  drawNoiseSamples(noise[index], pixels * 3, rng, noise_table);
}

models::DeviceStatus SimStereoCamera::setRegionsOfInterest(const models::PixelRegion& left,
                                                           const models::PixelRegion& right) {
  Impl& im = *impl_;
  const models::PixelRegion regions[2] = {left, right};
  std::array<cv::Rect, 2> rects;
  for (int i = 0; i < 2; ++i) {
    const models::PinholeCamera& cam = im.pipes[i].true_camera;
    const models::PixelRegion& r = regions[i];
    if (r.empty()) continue;
    if (!im.pipes[i].distorted && cam.fx() != cam.fy()) {
      im.last_error =
          "SimStereoCamera: regions of interest need square pixels when the image "
          "is not resampled (no distortion, supersampling 1)";
      return models::DeviceStatus::kUnsupported;
    }
    if (r.x < 0 || r.y < 0 || r.x + r.width > cam.width() || r.y + r.height > cam.height()) {
      im.last_error = std::string("SimStereoCamera: the ") + (i == 0 ? "left" : "right") +
                      " region of interest " + std::to_string(r.width) + " x " +
                      std::to_string(r.height) + " at (" + std::to_string(r.x) + ", " +
                      std::to_string(r.y) + ") is not inside the " + std::to_string(cam.width()) +
                      " x " + std::to_string(cam.height()) + " image";
      return models::DeviceStatus::kInvalidInput;
    }
    rects[i] = cv::Rect(r.x, r.y, r.width, r.height);
  }
  im.roi = rects;
  return models::DeviceStatus::kOk;
}

models::DeviceStatus SimStereoCamera::Impl::renderRegion(int index,
                                                         const Eigen::Isometry3d& T_world_cam) {
  CameraPipeline& pipe = pipes[index];
  const cv::Rect r = roi[index];
  double f = 0, cx = 0, cy = 0;
  cv::Rect box;
  if (!pipe.distorted) {
    // No distortion and no supersampling: square pixels (setRegionsOfInterest), the ideal
    // render is the output.
    const models::PinholeCamera& c = pipe.true_camera;
    f = c.fx(), cx = c.cx(), cy = c.cy();
    box = r;
  } else {
    // The ideal pixels the region samples: the 1x map's box over the region's valid pixels,
    // widened by the supersampled sub-pixel centres (+-s/2 around each 1x sample) and the
    // bilinear taps.
    const cv::Mat valid_roi = pipe.valid(r);
    if (cv::countNonZero(valid_roi) == 0) {
      pipe.ideal.width = pipe.ideal.height = 0;  // nothing to render: the region stays 0
      pipe.ideal.stamp_s = world.time_s();
      return models::DeviceStatus::kOk;
    }
    double min_x, max_x, min_y, max_y;
    cv::minMaxLoc(pipe.map_x(r), &min_x, &max_x, nullptr, nullptr, valid_roi);
    cv::minMaxLoc(pipe.map_y(r), &min_y, &max_y, nullptr, nullptr, valid_roi);
    const models::PinholeCamera& rc = *pipe.render_camera;
    const int s = pipe.supersampling;
    const int a0 = std::max(0, static_cast<int>(std::floor(min_x)) - s - 1);
    const int b0 = std::max(0, static_cast<int>(std::floor(min_y)) - s - 1);
    const int a1 = std::min(rc.width(), static_cast<int>(std::ceil(max_x)) + s + 2);
    const int b1 = std::min(rc.height(), static_cast<int>(std::ceil(max_y)) + s + 2);
    f = rc.fx(), cx = rc.cx(), cy = rc.cy();
    box = cv::Rect(a0, b0, a1 - a0, b1 - b0);
  }
  pipe.window_origin = box.tl();
  if (renderer.renderWindow(world, f, cx - box.x, cy - box.y, box.width, box.height, T_world_cam,
                            pipe.ideal) != RenderStatus::kOk) {
    last_error = "SimStereoCamera: render failed: " + renderer.lastError();
    return models::DeviceStatus::kFault;
  }
  return models::DeviceStatus::kOk;
}

void SimStereoCamera::Impl::postProcessRegion(int index, models::Image& out) {
  CameraPipeline& pipe = pipes[index];
  const cv::Rect r = roi[index];
  const int w = pipe.true_camera.width();
  const int h = pipe.true_camera.height();
  out.width = w;
  out.height = h;
  out.channels = 3;
  out.data.assign(static_cast<size_t>(w) * h * 3, 0);
  out.stamp_s = pipe.ideal.stamp_s;
  cv::Mat image(h, w, CV_8UC3, out.data.data());
  cv::Mat dst = image(r);
  if (pipe.ideal.width > 0) {
    const cv::Mat ideal(pipe.ideal.height, pipe.ideal.width, CV_8UC3, pipe.ideal.data.data());
    if (!pipe.distorted) {
      ideal.copyTo(dst);
    } else {
      // The full image's maps over the region, moved to the window's origin: integer
      // parts shift exactly, the 1/32 px fractions are unchanged, so every output pixel
      // samples what it samples in the whole image.
      const int s = pipe.supersampling;
      const cv::Rect fine_r(s * r.x, s * r.y, s * r.width, s * r.height);
      cv::Mat xy;
      cv::subtract(pipe.map_linear_xy(fine_r),
                   cv::Scalar(pipe.window_origin.x, pipe.window_origin.y), xy);
      if (s > 1) {
        cv::Mat fine;
        cv::remap(ideal, fine, xy, pipe.map_linear_frac(fine_r), cv::INTER_LINEAR,
                  cv::BORDER_CONSTANT, cv::Scalar::all(0));
        cv::resize(fine, dst, r.size(), 0, 0, cv::INTER_AREA);
      } else {
        cv::remap(ideal, dst, xy, pipe.map_linear_frac(fine_r), cv::INTER_LINEAR,
                  cv::BORDER_CONSTANT, cv::Scalar::all(0));
      }
      if (pipe.invalid_count > 0) dst.setTo(cv::Scalar::all(0), pipe.valid(r) == 0);
    }
  }
  if (noise_table.empty()) return;
  const std::int16_t* q = noise[index].data();
  for (int v = r.y; v < r.y + r.height; ++v) {
    std::uint8_t* p = image.ptr<std::uint8_t>(v) + 3 * r.x;
    for (int k = 0; k < 3 * r.width; ++k, ++q)
      p[k] = static_cast<std::uint8_t>(std::clamp(p[k] + *q, 0, 255));
  }
}

models::DeviceStatus SimStereoCamera::grab(models::StereoFrame& frame) {
  Impl& im = *impl_;
  try {
    const Eigen::Isometry3d T_world_left =
        im.world.trueWorldPose(im.setup.left_frame) * im.setup.T_frame_left_true;
    const Eigen::Isometry3d T_world_right = T_world_left * im.setup.true_rig.T_left_right;
    const size_t slots = im.ring.size();
    models::StereoFrame& slot = im.ring[static_cast<size_t>(im.renders % slots)];
    const bool regions = !im.roi[0].empty() || !im.roi[1].empty();
    // Depth is a whole-image product: not rendered while regions of interest are set.
    models::DepthImage* depth_left = im.options.depth && !regions ? &slot.depth_left : nullptr;
    const auto render = [&](int i, const Eigen::Isometry3d& T, models::Image& out,
                            models::DepthImage* depth) {
      return im.roi[i].empty() ? im.renderIdeal(i, T, out, depth) : im.renderRegion(i, T);
    };
    const auto post = [&](int i, models::Image& out, models::DepthImage* depth) {
      if (im.roi[i].empty()) {
        im.postProcess(i, out, depth);
      } else {
        im.postProcessRegion(i, out);
      }
    };
    // While OpenGL draws the right image, a second thread draws the left image's noise,
    // remaps and noises it, and draws the right image's noise. The draws stay in their
    // order (left then right), so the images do not depend on the overlap.
    models::DeviceStatus status = render(0, T_world_left, slot.left, depth_left);
    if (status != models::DeviceStatus::kOk) return status;
    std::future<void> left_post = std::async(std::launch::async, [&] {
      im.drawNoise(0);
      post(0, slot.left, depth_left);
      im.drawNoise(1);
    });
    status = render(1, T_world_right, slot.right, nullptr);
    left_post.get();  // rethrows what the left's post-processing threw
    if (status != models::DeviceStatus::kOk) return status;
    post(1, slot.right, nullptr);
    for (int i = 0; i < 2; ++i) {
      const cv::Rect& r = im.roi[i];
      slot.region[i] =
          r.empty() ? models::PixelRegion{} : models::PixelRegion{r.x, r.y, r.width, r.height};
    }
    if (!depth_left) {
      slot.depth_left.depth_m.clear();
      slot.depth_left.width = slot.depth_left.height = 0;
      slot.depth_left.stamp_s = 0;
    }
    slot.index = im.renders;
    slot.stamp_s = slot.left.stamp_s;
    ++im.renders;
    if (im.renders <= im.options.latency_frames) return models::DeviceStatus::kNoData;
    // The frame rendered latency_frames grabs ago; its slot is the next one written, so
    // handing its buffers to the caller (swap) is safe and allocation-free.
    std::swap(frame, im.ring[static_cast<size_t>((im.renders - 1 - im.options.latency_frames) %
                                                 static_cast<std::int64_t>(slots))]);
    return models::DeviceStatus::kOk;
  } catch (const std::exception& e) {
    im.last_error = std::string("SimStereoCamera: ") + e.what();
    return models::DeviceStatus::kFault;
  } catch (...) {
    im.last_error = "SimStereoCamera: unknown error while grabbing";
    return models::DeviceStatus::kFault;
  }
}

}  // namespace linework::sim
