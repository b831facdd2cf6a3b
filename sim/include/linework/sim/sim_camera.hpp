// A simulated stereo camera: renders the World through a Renderer with the TRUE rig
// (intrinsics, distortion, T_left_right, mount) and reports the BELIEVED rig (the
// calibration the user has) from rig(), so that calibration error is part of the
// simulation (DESIGN.md section 6).
//
// Pipeline per camera and grab:
//   1. ideal pinhole render (Renderer::renderPinhole) at the true intrinsics;
//   2. the true lens distortion, by resampling the ideal image with cv::remap;
//   3. Gaussian pixel noise (seeded);
//   4. rounding to 8 bits.
//
// Distortion map (built once, in the constructor). The map goes from the OUTPUT
// (distorted) image to the ideal one, as cv::remap needs: for each distorted output
// pixel p_d the true camera's PinholeCamera::undistort(p_d) gives the undistorted
// normalized point x, and the map samples the ideal image at the pixel where x
// projects. The ideal image is a square-pixel render (focal f_r = max(fx, fy), so it is
// at least as fine as the output everywhere near the centre) with its own principal
// point and size chosen to contain every such sample plus a one-pixel margin: with
// barrel distortion the output corners see rays OUTSIDE the undistorted output frame,
// so the ideal render is larger than the output. Output pixels whose undistortion does
// not converge (or converges onto the folded branch of the polynomial, see camera.hpp)
// have no preimage: they are marked invalid, rendered black (0), and counted
// (invalidPixelCount, validMask). Depth is registered to the distorted left image
// with the same map and nearest-neighbour sampling (a blended depth across an edge
// would be a surface that is not there); the depth of a distorted pixel is that of its
// ray, z along the camera axis, since distortion does not move the camera frame.
//
// Resampling error bound: the map itself is exact to the undistortion tolerance
// (1e-9 px). cv::remap's bilinear interpolation quantises each sample position to
// 1/32 px (OpenCV's INTER_TAB_SIZE), so a sample is displaced by at most 1/64 px per
// axis, which bounds the displacement of any edge or centroid to 1/64 = 0.016 px; the
// interpolated intensity errs by at most max|d2I| / 8 grey levels per pixel. With zero
// distortion and supersampling 1 there is no remap at all (step 2 is skipped and the
// render is the output).
//
// Supersampling (options.supersampling = s > 1): a sensor pixel integrates the light over
// its area; the renderer's MSAA (RendererOptions::multisamples, 4 on Mesa's llvmpipe, which
// does not go higher) gives each pixel only 4 coverage samples, so an edge's grey level is
// quantised to fifths and a small contour's sub-pixel position with it. With s > 1 the
// ideal render has s x s pixels per output pixel (focal s f_r, same field of view), the map
// samples it at the s x s sub-pixel centres of each output pixel (the 1x map interpolated,
// see buildDistortionMap), and cv::resize(INTER_AREA) averages each block: 4 s^2 samples
// per pixel, a box filter over the pixel (in the outermost half pixel of the image the
// interpolated map holds the border pixel's value, so the first and last rows and columns
// put their outer sub-samples at the pixel centre). Measured on the 10 px rim of an 18 mm hole at
// 1 m (vision_find_bench, no noise): the rim fit's centre is 0.09-0.11 px RMS off the true
// ellipse centre with s = 1 (0.2 px without MSAA) and ~0.03 px with s = 2. The render costs
// s^2 as many pixels. Depth stays one nearest sample per pixel.
//
// Noise: independent zero-mean Gaussian per pixel and channel, standard deviation
// pixel_noise_sigma in grey levels (of 255), added to the 8-bit value before rounding
// and clamping to [0, 255] (the table holds the rounded samples: for an integer value p,
// round(p + n) = p + round(n), so this is the same). Samples are drawn from one
// std::mt19937_64 seeded with `seed`, in a fixed order (left then right image,
// row-major, channel), through a 65536-entry inverse-CDF table (the midpoint quantiles
// Phi^-1((i + 0.5) / 65536), scaled to unit variance; tails truncated at 4.3 sigma):
// each 64-bit draw gives four samples, low 16 bits first. The images are therefore
// bitwise identical for the same seed, options and sequence of grabs (on the same
// platform build). grab() draws the left image's noise and post-processes it on a second
// thread while OpenGL renders the right image; the order of the draws does not change.
//
// Regions of interest (setRegionsOfInterest): a region's output pixels sample a known box
// of the ideal render (the map above), so only that box is rendered, through a camera with
// the render's focal length and its principal point moved by the box's corner (the
// renderer's off-centre frustum draws exactly that sub-image), and the maps over the region,
// shifted by the corner, resample it. The region's pixels are therefore those of the whole
// image up to the GL pipeline's float rounding at the new frustum (tests/sim/sim_camera_test
// compares them); the rest of the image is 0 and StereoFrame::region says which pixels hold
// data. Noise is drawn for the region's pixels only, in the same order. Depth is not
// rendered while a region is set.
//
// Latency: with latency_frames = N, grab() renders the world as it is now and returns
// the frame rendered N grabs ago; during the first N grabs there is no such frame and
// grab() returns kNoData (outputs unchanged). A frame's stamps are the simulation time
// of its render and its index counts renders from 0, so the age is visible.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <string>

#include <linework/models/camera.hpp>
#include <linework/models/hardware.hpp>
#include <linework/sim/renderer.hpp>
#include <linework/sim/world.hpp>

namespace linework::sim {

struct SimStereoCameraOptions {
  /// Standard deviation of the Gaussian pixel noise, grey levels (0 .. 255 scale);
  /// 0 means none. At most 50.
  double pixel_noise_sigma = 0.0;
  std::uint64_t seed = 1;  ///< Seeds the noise (std::mt19937_64).
  /// Frames of latency: grab() returns the frame rendered this many grabs ago. >= 0.
  int latency_frames = 0;
  /// Render the depth of the left camera (StereoFrame::depth_left), metres along z.
  bool depth = false;
  /// Sub-pixel samples per pixel and axis, 1..4 (file comment, "Supersampling"): the ideal
  /// render is this much finer and each output pixel averages its s x s samples. 2 by
  /// default: with 1 a small rim's centre errs by ~0.1 px (MSAA quantisation).
  int supersampling = 2;
  /// Empty when usable, else the reason.
  std::string validate() const;
};

/// Where the true cameras are and what they are.
struct SimStereoCameraSetup {
  /// What rig() returns: the calibration the user has.
  models::StereoRig believed_rig;
  /// What is rendered: true intrinsics, distortion and T_left_right. Same image sizes
  /// as believed_rig.
  models::StereoRig true_rig;
  /// World frame of the left camera (World::trueWorldPose), e.g. "stereo_left".
  std::string left_frame = "stereo_left";
  /// True mount error: the true left camera is at
  /// T_world_left = trueWorldPose(left_frame) * T_frame_left_true.
  Eigen::Isometry3d T_frame_left_true = Eigen::Isometry3d::Identity();
};

class SimStereoCamera final : public models::StereoCamera {
 public:
  /// Builds the distortion maps. `world` and `renderer` must outlive the camera (and
  /// the world must not be moved from). Throws std::invalid_argument when the options
  /// are invalid, the image sizes of the two rigs differ, T_left_right or the mount
  /// error is not rigid, left_frame is not a frame of the world, or the ideal render
  /// that the distortion needs does not fit the renderer's buffer.
  SimStereoCamera(World& world, Renderer& renderer, SimStereoCameraSetup setup,
                  const SimStereoCameraOptions& options = {});
  ~SimStereoCamera() override;
  SimStereoCamera(const SimStereoCamera&) = delete;
  SimStereoCamera& operator=(const SimStereoCamera&) = delete;

  /// The believed calibration.
  const models::StereoRig& rig() const override;
  /// Renders both cameras now (see the file comment for latency). Never throws:
  /// kNoData while the latency pipeline fills, kFault when rendering fails (see
  /// lastError()).
  models::DeviceStatus grab(models::StereoFrame& frame) override;
  std::string lastError() const override;
  /// Regions of interest (file comment, "Regions of interest"); kInvalidInput with
  /// lastError() naming the camera and the region when one is not inside its image.
  models::DeviceStatus setRegionsOfInterest(const models::PixelRegion& left,
                                            const models::PixelRegion& right) override;

  /// The rig that is rendered.
  const models::StereoRig& trueRig() const;
  /// True pose of the left camera in the world now (with the mount error).
  Eigen::Isometry3d trueWorldPoseLeft() const;
  /// Number of output pixels of the left (0) or right (1) camera whose undistortion
  /// did not converge; they are black in every image. 0 without distortion.
  int invalidPixelCount(int camera_index) const;
  /// 1-channel mask of the left (0) or right (1) camera: 255 where the pixel is valid,
  /// 0 where it is not (see invalidPixelCount).
  models::Image validMask(int camera_index) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace linework::sim
