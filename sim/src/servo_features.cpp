// Simulated bolt image points and Find-like hole measurement (see servo_features.hpp).
#include <cmath>
#include <optional>
#include <stdexcept>

#include <linework/sim/servo_features.hpp>
#include <linework/vision/triangulation.hpp>

namespace linework::sim {

namespace {

/// Standard normal from two 53-bit uniforms (Box-Muller), the same on every standard
/// library (std::normal_distribution is not).
double gaussian(std::mt19937_64& rng) {
  const double u1 = double(rng() >> 11) * 0x1.0p-53;
  const double u2 = double(rng() >> 11) * 0x1.0p-53;
  return std::sqrt(-2.0 * std::log(1.0 - u1)) * std::cos(2.0 * M_PI * u2);
}

bool rigid(const Eigen::Isometry3d& T) {
  const Eigen::Matrix3d R = T.linear();
  return T.matrix().allFinite() &&
         (R.transpose() * R - Eigen::Matrix3d::Identity()).norm() < 1e-9 && R.determinant() > 0;
}

/// Raw pixels of a world point in both true cameras; nullopt when behind or off-image.
bool projectTrue(const SimStereoCameraSetup& s, const Eigen::Isometry3d& T_world_left,
                 const Eigen::Vector3d& p_world, Eigen::Vector2d& left, Eigen::Vector2d& right) {
  const Eigen::Vector3d p_left = T_world_left.inverse() * p_world;
  const Eigen::Vector3d p_right = s.true_rig.T_right_left() * p_left;
  const auto l = s.true_rig.left.project(p_left);
  const auto r = s.true_rig.right.project(p_right);
  if (!l || !r || !s.true_rig.left.inImage(*l) || !s.true_rig.right.inImage(*r)) return false;
  left = *l;
  right = *r;
  return true;
}

}  // namespace

std::string SimBoltFeaturesOptions::validate() const {
  if (tip_frame.empty()) return "tip_frame must not be empty";
  if (!(tail_offset_m > 0.0) || !std::isfinite(tail_offset_m))
    return "tail_offset_m must be finite and > 0, got " + std::to_string(tail_offset_m);
  if (!(pixel_sigma_px >= 0.0) || !std::isfinite(pixel_sigma_px))
    return "pixel_sigma_px must be finite and >= 0, got " + std::to_string(pixel_sigma_px);
  if (latency_frames < 0)
    return "latency_frames must be >= 0, got " + std::to_string(latency_frames);
  return "";
}

SimBoltFeatures::SimBoltFeatures(const World& world, SimStereoCameraSetup setup,
                                 const SimBoltFeaturesOptions& options)
    : world_(world), setup_(std::move(setup)), options_(options), rng_(options.seed) {
  if (const std::string why = options_.validate(); !why.empty())
    throw std::invalid_argument("SimBoltFeatures: " + why);
  if (!rigid(setup_.T_frame_left_true) || !rigid(setup_.true_rig.T_left_right))
    throw std::invalid_argument("SimBoltFeatures: T_frame_left_true or T_left_right is not rigid");
  try {
    (void)world_.trueWorldPose(options_.tip_frame);
    (void)world_.trueWorldPose(setup_.left_frame);
  } catch (const std::out_of_range& e) {
    throw std::invalid_argument(std::string("SimBoltFeatures: ") + e.what());
  }
}

models::DeviceStatus SimBoltFeatures::start() {
  rng_.seed(options_.seed);
  queue_.clear();
  frame_ = 0;
  last_error_.clear();
  return models::DeviceStatus::kOk;
}

Eigen::Isometry3d SimBoltFeatures::trueWorldPoseLeft() const {
  return world_.trueWorldPose(setup_.left_frame) * setup_.T_frame_left_true;
}

bool SimBoltFeatures::truePixels(vision::BoltImagePoints& points) const {
  const Eigen::Isometry3d T_world_tip = world_.trueWorldPose(options_.tip_frame);
  const Eigen::Isometry3d T_world_left = trueWorldPoseLeft();
  const Eigen::Vector3d tip = T_world_tip.translation();
  const Eigen::Vector3d tail = T_world_tip * Eigen::Vector3d(0, 0, -options_.tail_offset_m);
  points.stamp_s = world_.time_s();
  return projectTrue(setup_, T_world_left, tip, points.tip_px[0], points.tip_px[1]) &&
         projectTrue(setup_, T_world_left, tail, points.tail_px[0], points.tail_px[1]);
}

models::DeviceStatus SimBoltFeatures::measure(vision::BoltImagePoints& points) {
  vision::BoltImagePoints now;
  bool seen = visible_ && truePixels(now);
  now.frame = frame_++;
  if (seen) {
    for (Eigen::Vector2d* p : {&now.tip_px[0], &now.tip_px[1], &now.tail_px[0], &now.tail_px[1]}) {
      const double nu = gaussian(rng_), nv = gaussian(rng_);
      *p += options_.pixel_sigma_px * Eigen::Vector2d(nu, nv);
    }
  }
  queue_.emplace_back(seen, now);
  if (int(queue_.size()) <= options_.latency_frames) {
    last_error_ = "latency pipeline filling";
    return models::DeviceStatus::kNoData;
  }
  const auto [ok, out] = queue_.front();
  queue_.pop_front();
  if (!ok) {
    last_error_ = "bolt not seen in both images (frame " + std::to_string(out.frame) + ")";
    return models::DeviceStatus::kNoData;
  }
  points = out;
  last_error_.clear();
  return models::DeviceStatus::kOk;
}

HoleMeasurement measureHoleForServo(const World& world, const SimStereoCameraSetup& setup,
                                    const std::string& hole,
                                    const HoleMeasurementOptions& options) {
  Eigen::Isometry3d T_world_hole, T_world_left;
  try {
    T_world_hole = world.trueWorldPose(hole);
    T_world_left = world.trueWorldPose(setup.left_frame) * setup.T_frame_left_true;
  } catch (const std::out_of_range& e) {
    HoleMeasurement m;
    m.message = std::string("measureHoleForServo: ") + e.what();
    return m;
  }
  return measureHoleForServo(setup, hole, T_world_hole, T_world_left, options);
}

HoleMeasurement measureHoleForServo(const SimStereoCameraSetup& setup, const std::string& hole,
                                    const Eigen::Isometry3d& T_world_hole,
                                    const Eigen::Isometry3d& T_world_left,
                                    const HoleMeasurementOptions& options) {
  HoleMeasurement m;
  std::mt19937_64 rng(options.seed);
  m.T_left_hole_true = T_world_left.inverse() * T_world_hole;
  // The entry centre and an axis point axis_point_m before the entry, triangulated from
  // their true pixels: the TRUE axis as the believed stereo geometry sees it. The position
  // is the entry centre triangulated again from noisy pixels. The axis direction does not
  // depend on that noise: Find takes it from the tracked crossarm's rotation, not from the
  // line through the triangulated centre (the rotation error below is the tracker's).
  Eigen::Vector3d p_b[3];
  const Eigen::Vector3d p_world[3] = {T_world_hole.translation(),
                                      T_world_hole * Eigen::Vector3d(0, 0, -options.axis_point_m),
                                      T_world_hole.translation()};
  vision::TriangulationOptions topt;
  topt.compute_covariance = false;
  for (int i = 0; i < 3; ++i) {
    Eigen::Vector2d l, r;
    if (!projectTrue(setup, T_world_left, p_world[i], l, r)) {
      m.message = "measureHoleForServo: the " +
                  std::string(i == 1 ? "axis point" : "entry centre") + " of " + hole +
                  " is not in both images";
      return m;
    }
    if (i == 2) {
      for (Eigen::Vector2d* p : {&l, &r}) {
        const double nu = gaussian(rng), nv = gaussian(rng);
        *p += options.position_sigma_px * Eigen::Vector2d(nu, nv);
      }
    }
    const vision::TriangulatedPoint t = vision::triangulate(setup.believed_rig, l, r, topt);
    if (!t.ok()) {
      m.message = "measureHoleForServo: triangulation of the entry centre or axis point failed";
      return m;
    }
    p_b[i] = t.p_left_m;
  }
  // Believed axis: from the axis point to the centre; x from the true orientation made
  // orthogonal to it.
  const Eigen::Vector3d z = (p_b[0] - p_b[1]).normalized();
  const Eigen::Vector3d x =
      (m.T_left_hole_true.linear().col(0) - z * z.dot(m.T_left_hole_true.linear().col(0)))
          .normalized();
  Eigen::Matrix3d R_b;
  R_b << x, z.cross(x), z;
  Eigen::Vector3d rotvec;
  for (int i = 0; i < 3; ++i) rotvec[i] = options.rotation_sigma_rad * gaussian(rng);
  const double angle = rotvec.norm();
  const Eigen::Matrix3d E = angle > 0 ? Eigen::AngleAxisd(angle, rotvec / angle).toRotationMatrix()
                                      : Eigen::Matrix3d::Identity();
  m.T_left_hole.linear() = R_b * E;
  m.T_left_hole.translation() = p_b[2];
  m.ok = true;
  return m;
}

}  // namespace linework::sim
