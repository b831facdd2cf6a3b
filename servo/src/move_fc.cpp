// MoveFC: admittance-controlled bolt insertion; the math is in move_fc.hpp.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <stdexcept>

#include <linework/models/kinematics.hpp>
#include <linework/models/pose.hpp>
#include <linework/servo/move_fc.hpp>

namespace linework::servo {

std::string_view toString(MoveFCStatus status) {
  switch (status) {
    case MoveFCStatus::kInserted:
      return "inserted";
    case MoveFCStatus::kForceLimit:
      return "force limit";
    case MoveFCStatus::kTimeout:
      return "timeout";
    case MoveFCStatus::kSearchFailed:
      return "search failed";
    case MoveFCStatus::kArmRefused:
      return "arm refused";
    case MoveFCStatus::kDeviceFault:
      return "device fault";
    case MoveFCStatus::kInvalidRequest:
      return "invalid request";
    case MoveFCStatus::kStopped:
      return "stopped";
  }
  return "?";
}

namespace {

std::string fmt(const char* format, double a, double b = 0.0, double c = 0.0, double d = 0.0) {
  char buf[256];
  std::snprintf(buf, sizeof buf, format, a, b, c, d);
  return buf;
}

std::string num(double v) { return fmt("%g", v); }

/// One axis of M x'' + D x' + K x = F, implicit Euler over dt (stable for any dt > 0).
struct Axis {
  double x = 0.0, v = 0.0;
  void step(double F, double M, double D, double K, double dt, double v_max = INFINITY) {
    v = (v + dt / M * (F - K * x)) / (1.0 + dt * D / M + dt * dt * K / M);
    v = std::clamp(v, -v_max, v_max);
    x += dt * v;
  }
};

}  // namespace

std::string MoveFCSummary::report() const {
  return std::string(toString(status)) + ": " + message +
         fmt(" (depth %.2f mm, peak %.1f N, %.2f s", depth_m * 1e3, peak_force_N, duration_s) +
         (searched ? ", searched)" : ")");
}

std::string validate(const MoveFCRequest& r) {
  struct Field {
    const char* name;
    double value;
    bool zero_ok;
  };
  const Field positive[] = {
      {"force_N", r.force_N, false},
      {"depth_m", r.depth_m, false},
      {"force_limit_N", r.force_limit_N, false},
      {"timeout_s", r.timeout_s, false},
      {"mass_kg", r.mass_kg, false},
      {"damping_ratio", r.damping_ratio, false},
      {"force_filter_hz", r.force_filter_hz, false},
      {"tilt_inertia_kgm2", r.tilt_inertia_kgm2, false},
      {"contact_stiffness_Npm", r.contact_stiffness_Npm, false},
      {"max_axial_speed_mps", r.max_axial_speed_mps, false},
      {"entry_speed_mps", r.entry_speed_mps, false},
      {"stall_time_s", r.stall_time_s, false},
      {"progress_m", r.progress_m, false},
      {"lateral_stiffness_Npm", r.lateral_stiffness_Npm, true},
      {"tilt_stiffness_Nmprad", r.tilt_stiffness_Nmprad, true},
      {"spiral_radius_m", r.spiral_radius_m, true},
      {"search_lateral_stiffness_Npm", r.search_lateral_stiffness_Npm, true},
      {"bias_time_s", r.bias_time_s, true},
      {"backoff_m", r.backoff_m, true},
      {"entry_uncertainty_m", r.entry_uncertainty_m, true},
  };
  for (const Field& f : positive) {
    if (!std::isfinite(f.value))
      return std::string(f.name) + " (" + num(f.value) + ") is not finite";
    if (f.zero_ok ? f.value < 0.0 : f.value <= 0.0)
      return std::string(f.name) + " (" + num(f.value) + ") must be " +
             (f.zero_ok ? ">= 0" : "> 0");
  }
  if (r.force_limit_N <= r.force_N)
    return "force_limit_N (" + num(r.force_limit_N) + ") must be greater than force_N (" +
           num(r.force_N) + ")";
  if (r.entry_speed_mps > r.max_axial_speed_mps)
    return "entry_speed_mps (" + num(r.entry_speed_mps) +
           ") must not exceed max_axial_speed_mps (" + num(r.max_axial_speed_mps) + ")";
  if (r.spiral_radius_m > 0.0) {
    const Field spiral[] = {{"spiral_pitch_m", r.spiral_pitch_m, false},
                            {"spiral_speed_mps", r.spiral_speed_mps, false},
                            {"search_force_N", r.search_force_N, false}};
    for (const Field& f : spiral) {
      if (!std::isfinite(f.value) || f.value <= 0.0)
        return std::string(f.name) + " (" + num(f.value) + ") must be > 0 when spiral_radius_m > 0";
    }
    if (r.search_force_N > r.force_N)
      return "search_force_N (" + num(r.search_force_N) + ") must not exceed force_N (" +
             num(r.force_N) + ")";
  }
  const Eigen::Matrix4d& T = r.T_base_hole.matrix();
  if (!T.allFinite()) return "T_base_hole is not finite";
  const Eigen::Matrix3d R = r.T_base_hole.linear();
  if ((R.transpose() * R - Eigen::Matrix3d::Identity()).norm() > 1e-6 || R.determinant() < 0.0)
    return "T_base_hole is not a rigid transform (its rotation is not orthonormal)";
  return "";
}

MoveFC::MoveFC(const models::RobotModel& robot) : robot_(robot) {
  if (!robot_.ft)
    throw std::invalid_argument("MoveFC: robot '" + robot_.name + "' has no F/T sensor (ft)");
  if (!robot_.tool.held_object || robot_.tool.held_object->tip_frame.empty())
    throw std::invalid_argument("MoveFC: robot '" + robot_.name +
                                "' holds no bolt with a tip frame (tool.held_object)");
  tip_frame_ = robot_.tool.held_object->tip_frame;
  chamfer_m_ = robot_.tool.held_object->chamfer_m;
  // Both frames hang below the last arm joint: T_tip_sensor is the same for every q.
  const models::Kinematics kin(robot_);
  const Eigen::VectorXd q = Eigen::VectorXd::Zero(kin.armDof());
  T_tip_sensor_ = models::inverse(kin.fk(q, tip_frame_)) * kin.fk(q, robot_.ft->frame);
}

namespace {

struct Loop {
  const MoveFCRequest& req;
  PoseStreamer& streamer;
  models::ForceTorqueSensor& ft;
  const std::function<bool()>& wait;
  MoveFCSummary& sum;
  double dt = 0.0;

  /// Hold, then (back_off) retreat backoff_m along -z of the hole and hold again.
  void stop(bool back_off) noexcept {
    try {
      stopImpl(back_off);
    } catch (...) {
    }
  }
  void stopImpl(bool back_off) {
    streamer.hold();
    if (!back_off || req.backoff_m <= 0.0) return;
    const Eigen::Isometry3d T0 = streamer.commandedPose();
    const Eigen::Vector3d dir = -req.T_base_hole.linear().col(2);
    const int n = std::max(1, int(std::ceil(req.backoff_m / (req.max_axial_speed_mps * dt))));
    for (int i = 1; i <= n; ++i) {
      if (!wait()) break;
      ++sum.periods;
      Eigen::Isometry3d T = T0;
      T.translation() += dir * (req.backoff_m * double(i) / n);
      if (!commanded(streamer.commandPose(T))) break;
    }
    streamer.read();
    streamer.hold();
  }
};

}  // namespace

MoveFCSummary MoveFC::run(const MoveFCRequest& req, PoseStreamer& streamer,
                          models::ForceTorqueSensor& ft,
                          const std::function<bool()>& wait_next_period) const {
  MoveFCSummary sum;
  sum.status = MoveFCStatus::kInvalidRequest;
  if (std::string why = validate(req); !why.empty()) {
    sum.message = why;
    return sum;
  }
  if (streamer.frame() != tip_frame_) {
    sum.message = "the streamer commands frame '" + streamer.frame() +
                  "', MoveFC needs the bolt tip '" + tip_frame_ + "'";
    return sum;
  }
  Loop loop{req, streamer, ft, wait_next_period, sum, streamer.options().period_s};
  const double dt = loop.dt;
  auto finish = [&](MoveFCStatus status, std::string message, bool back_off) {
    loop.stop(back_off);
    sum.status = status;
    sum.message = std::move(message);
    sum.duration_s = sum.periods * dt;
    return sum;
  };
  try {
    // --- Bias at rest ---------------------------------------------------------------------
    const int n_bias = std::max(1, int(std::lround(req.bias_time_s / dt)));
    Eigen::Matrix<double, 6, 1> bias = Eigen::Matrix<double, 6, 1>::Zero();
    models::Wrench w;
    for (int i = 0; i < n_bias; ++i) {
      if (!wait_next_period())
        return finish(MoveFCStatus::kStopped, "stopped while taking the F/T bias", false);
      ++sum.periods;
      if (ft.read(w) != models::DeviceStatus::kOk)
        return finish(MoveFCStatus::kDeviceFault, "F/T sensor: " + ft.lastError(), false);
      bias.head<3>() += w.force_N;
      bias.tail<3>() += w.torque_Nm;
    }
    bias /= double(n_bias);
    if (streamer.read() != StreamStatus::kOk)
      return finish(MoveFCStatus::kDeviceFault, "arm: " + streamer.lastError(), false);

    // --- Admittance state from the commanded pose -----------------------------------------
    const Eigen::Isometry3d& T_bh = req.T_base_hole;
    const Eigen::Matrix3d R_bh = T_bh.linear();
    const Eigen::Isometry3d T_hb = models::inverse(T_bh);
    const Eigen::Isometry3d T_cmd0 = streamer.commandedPose();
    const Eigen::Vector3d c0 = T_hb * T_cmd0.translation();
    const Eigen::Matrix3d R_align =
        Eigen::Quaterniond::FromTwoVectors(T_cmd0.linear().col(2), R_bh.col(2)).toRotationMatrix();
    const Eigen::Matrix3d R_ref = R_align * T_cmd0.linear();
    const Eigen::Vector3d t0 = R_bh.transpose() * -models::toRotationVector(R_align);
    Axis az, ax, ay, tx, ty;
    az.x = c0.z();
    ax.x = c0.x();
    ay.x = c0.y();
    tx.x = t0.x();
    ty.x = t0.y();
    Eigen::Vector2d spiral_point = Eigen::Vector2d::Zero();  // s, in H

    const double M = req.mass_kg, J = req.tilt_inertia_kgm2, zeta = req.damping_ratio;
    const double Kc = req.contact_stiffness_Npm;
    const double Da = 2.0 * zeta * std::sqrt(M * Kc);
    auto lateralDamping = [&](double K) { return 2.0 * zeta * std::sqrt(M * (K + Kc)); };
    const double Dt =
        2.0 * zeta * std::sqrt(J * (req.tilt_stiffness_Nmprad + Kc * req.depth_m * req.depth_m));
    const double a = 1.0 - std::exp(-2.0 * M_PI * req.force_filter_hz * dt);
    const double entry_depth = chamfer_m_ + 0.001;
    const double found_gain = std::max(0.5 * chamfer_m_, 2.0 * req.progress_m);
    const double b = req.spiral_pitch_m / (2.0 * M_PI);

    Eigen::Vector3d f_filt = Eigen::Vector3d::Zero(), tau_filt = Eigen::Vector3d::Zero();
    bool searching = false;
    bool landed = false;
    int searches = 0;
    double phi = 0.0, search_depth = 0.0;
    Eigen::Vector2d search_centre = Eigen::Vector2d::Zero();
    double best_depth = -INFINITY, t_best = 0.0;
    double depth = 0.0;
    sum.history.reserve(std::size_t(req.timeout_s / dt) + 2);
    const int start_period = sum.periods;

    while (true) {
      if (!wait_next_period())
        return finish(MoveFCStatus::kStopped, "stopped by the caller", false);
      ++sum.periods;
      const double t = (sum.periods - start_period) * dt;
      if (ft.read(w) != models::DeviceStatus::kOk)
        return finish(MoveFCStatus::kDeviceFault, "F/T sensor: " + ft.lastError(), false);
      if (streamer.read() != StreamStatus::kOk)
        return finish(MoveFCStatus::kDeviceFault, "arm: " + streamer.lastError(), false);
      if (!w.force_N.allFinite() || !w.torque_Nm.allFinite())
        return finish(MoveFCStatus::kDeviceFault, "F/T sensor: non-finite wrench", false);

      // Sensing (move_fc.hpp).
      f_filt += a * (w.force_N - bias.head<3>() - f_filt);
      tau_filt += a * (w.torque_Nm - bias.tail<3>() - tau_filt);
      const Eigen::Isometry3d T_bt = streamer.measuredPose();
      const Eigen::Isometry3d T_bs = T_bt * T_tip_sensor_;
      const Eigen::Vector3d f_b = T_bs.linear() * f_filt;
      const Eigen::Vector3d tau_b =
          T_bs.linear() * tau_filt - (T_bt.translation() - T_bs.translation()).cross(f_b);
      const Eigen::Vector3d f_h = R_bh.transpose() * f_b;
      const Eigen::Vector3d tau_h = R_bh.transpose() * tau_b;
      depth = (T_hb * T_bt.translation()).z() - sum.entry_correction_m;
      const double force = f_filt.norm();
      sum.peak_force_N = std::max(sum.peak_force_N, force);
      sum.depth_m = depth;
      sum.history.push_back({t, depth, f_h.z(), std::hypot(f_h.x(), f_h.y())});

      // Ends.
      if (force > req.force_limit_N)
        return finish(MoveFCStatus::kForceLimit,
                      fmt("force %.1f N above the %.4g N limit at depth %.2f mm; backed off", force,
                          req.force_limit_N, depth * 1e3),
                      true);
      if (depth >= req.depth_m)
        return finish(MoveFCStatus::kInserted,
                      fmt("reached %.2f mm (asked %.2f mm)", depth * 1e3, req.depth_m * 1e3),
                      false);
      if (t > req.timeout_s)
        return finish(MoveFCStatus::kTimeout,
                      fmt("not inserted within %.4g s (depth %.2f mm of %.2f)", req.timeout_s,
                          depth * 1e3, req.depth_m * 1e3),
                      true);

      // Progress and phases.
      if (depth > best_depth + req.progress_m) {
        best_depth = depth;
        t_best = t;
      }
      const double push = searching ? req.search_force_N : req.force_N;
      const bool pressing = -f_h.z() >= 0.5 * push;
      if (searching) {
        if (depth > search_depth + found_gain) {  // fell into the hole: freeze the spiral
          searching = false;
          best_depth = depth;
          t_best = t;
        } else {
          const double r = b * phi;
          phi += req.spiral_speed_mps * dt / std::sqrt(r * r + b * b);
          if (b * phi > req.spiral_radius_m)
            return finish(MoveFCStatus::kSearchFailed,
                          fmt("spiral searched out to %.2f mm without finding the hole (depth "
                              "%.2f mm)",
                              req.spiral_radius_m * 1e3, depth * 1e3),
                          true);
          spiral_point = search_centre + b * phi * Eigen::Vector2d(std::cos(phi), std::sin(phi));
        }
      } else if (pressing && t - t_best > req.stall_time_s) {
        if (depth > entry_depth + (landed ? 0.0 : req.entry_uncertainty_m))
          return finish(MoveFCStatus::kTimeout,
                        fmt("stalled %.2f mm deep (no progress for %.2f s at %.1f N axial): "
                            "the bore is blocked",
                            depth * 1e3, t - t_best, -f_h.z()),
                        true);
        if (req.spiral_radius_m <= 0.0)
          return finish(MoveFCStatus::kSearchFailed,
                        fmt("landed beside the hole (depth %.2f mm) and the spiral search is off",
                            depth * 1e3),
                        true);
        if (searches >= 3)
          return finish(MoveFCStatus::kSearchFailed,
                        fmt("landed beside the hole again after %.0f searches (depth %.2f mm)",
                            searches, depth * 1e3),
                        true);
        if (!landed) {  // the tip rests on the face: the entry plane is here
          landed = true;
          sum.entry_correction_m += depth;
          best_depth -= depth;
          depth = 0.0;
        }
        ++searches;
        searching = true;
        sum.searched = true;
        phi = 0.0;
        search_depth = depth;
        // Centre the spiral where the commanded tip is; the deviation restarts from 0.
        search_centre = spiral_point + Eigen::Vector2d(ax.x, ay.x);
        spiral_point = search_centre;
        ax = Axis{};
        ay = Axis{};
      }

      // Admittance (implicit Euler per axis).
      const double Kl = searching ? req.search_lateral_stiffness_Npm : req.lateral_stiffness_Npm;
      const double Dl = lateralDamping(Kl);
      // Slow where the face may be: the believed entry +- its uncertainty until the tip has
      // landed (then the entry is known).
      const double u = landed ? 0.0 : req.entry_uncertainty_m;
      const bool at_entry = depth > -0.002 - u && depth < entry_depth + u;
      az.step(push + f_h.z(), M, Da, 0.0, dt,
              at_entry || searching ? req.entry_speed_mps : req.max_axial_speed_mps);
      ax.step(f_h.x(), M, Dl, Kl, dt);
      ay.step(f_h.y(), M, Dl, Kl, dt);
      tx.step(tau_h.x(), J, Dt, req.tilt_stiffness_Nmprad, dt);
      ty.step(tau_h.y(), J, Dt, req.tilt_stiffness_Nmprad, dt);

      Eigen::Isometry3d T_cmd = Eigen::Isometry3d::Identity();
      T_cmd.translation() =
          T_bh * Eigen::Vector3d(spiral_point.x() + ax.x, spiral_point.y() + ay.x, az.x);
      const Eigen::Vector3d tilt_b = R_bh * Eigen::Vector3d(tx.x, ty.x, 0.0);
      const double angle = tilt_b.norm();
      T_cmd.linear() = (angle > 0.0 ? Eigen::AngleAxisd(angle, tilt_b / angle).toRotationMatrix()
                                    : Eigen::Matrix3d::Identity()) *
                       R_ref;
      const StreamStatus s = streamer.commandPose(T_cmd);
      if (!commanded(s))
        return finish(MoveFCStatus::kArmRefused,
                      std::string("streamer refused a step (") + std::string(toString(s)) +
                          "): " + streamer.lastError(),
                      false);
    }
  } catch (const std::exception& e) {
    return finish(MoveFCStatus::kDeviceFault, std::string("exception: ") + e.what(), false);
  } catch (...) {
    return finish(MoveFCStatus::kDeviceFault, "unknown exception", false);
  }
}

}  // namespace linework::servo
