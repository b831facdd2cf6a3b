#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <sstream>
#include <stdexcept>

#include <linework/datasets/evaluation.hpp>
#include <linework/models/pose.hpp>

#include "csv.hpp"

namespace linework::datasets {

ErrorStats errorStats(std::vector<double> e) {
  ErrorStats s;
  s.count = static_cast<std::int64_t>(e.size());
  if (e.empty()) return s;
  double sum = 0, sq = 0;
  for (double v : e) {
    sum += v;
    sq += v * v;
    s.max = std::max(s.max, v);
  }
  s.mean = sum / e.size();
  s.rmse = std::sqrt(sq / e.size());
  std::sort(e.begin(), e.end());
  const std::size_t n = e.size();
  s.median = n % 2 ? e[n / 2] : 0.5 * (e[n / 2 - 1] + e[n / 2]);
  return s;
}

double slope(const std::vector<double>& x, const std::vector<double>& y) {
  const std::size_t n = std::min(x.size(), y.size());
  if (n < 2) return 0;
  double mx = 0, my = 0;
  for (std::size_t i = 0; i < n; ++i) {
    mx += x[i];
    my += y[i];
  }
  mx /= n;
  my /= n;
  double sxy = 0, sxx = 0;
  for (std::size_t i = 0; i < n; ++i) {
    sxy += (x[i] - mx) * (y[i] - my);
    sxx += (x[i] - mx) * (x[i] - mx);
  }
  return sxx > 0 ? sxy / sxx : 0;
}

namespace {

Eigen::Isometry3d truthPose(const Dataset& ds, std::int64_t frame, const std::string& name) {
  if (name == "world") return Eigen::Isometry3d::Identity();
  const auto T = ds.groundTruthPose(frame, name);
  if (!T) {
    throw std::invalid_argument("frame " + std::to_string(frame) + ": no ground truth of '" + name +
                                "'");
  }
  return *T;
}

void checkFrame(const Dataset& ds, std::int64_t frame, const char* what) {
  if (frame < 0 || frame >= ds.size()) {
    throw std::invalid_argument("frame " + std::to_string(frame) + ": " + what +
                                " estimate of a frame that is not in the dataset (" +
                                std::to_string(ds.size()) + " frames)");
  }
}

double endMinusStart(const std::vector<double>& e) {
  if (e.size() < 2) return 0;
  const std::size_t q = std::max<std::size_t>(1, e.size() / 4);
  const double start = std::accumulate(e.begin(), e.begin() + q, 0.0) / q;
  const double end = std::accumulate(e.end() - q, e.end(), 0.0) / q;
  return end - start;
}

std::string jnum(double v) {
  if (!std::isfinite(v)) return "null";
  return csv::format(v);
}

std::string jstr(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      out += buf;
    } else {
      out += c;
    }
  }
  return out + "\"";
}

std::string jstats(const ErrorStats& s) {
  return "{\"count\": " + std::to_string(s.count) + ", \"mean\": " + jnum(s.mean) +
         ", \"median\": " + jnum(s.median) + ", \"rmse\": " + jnum(s.rmse) +
         ", \"max\": " + jnum(s.max) + "}";
}

}  // namespace

Evaluation evaluate(const Dataset& ds, const Estimates& est, const EvaluationOptions& options) {
  Evaluation ev;
  const std::string object = options.object.empty() ? est.info.object : options.object;
  const std::string camera = options.camera.empty() ? est.info.camera : options.camera;
  PoseEvaluation& pe = ev.poses;
  pe.object = object;
  std::vector<double> et, er, frames_ok;
  for (const PoseEstimate& p : est.poses) {
    const std::string& name = p.object.empty() ? object : p.object;
    if (name != object) continue;
    checkFrame(ds, p.frame, "pose");
    if (object.empty()) {
      throw std::invalid_argument("frame " + std::to_string(p.frame) +
                                  ": the pose estimates name no object (give --object)");
    }
    ++pe.frames;
    if (pe.ref.empty()) pe.ref = p.ref;
    PoseError err;
    err.frame = p.frame;
    err.status = p.status;
    if (p.status == "ok") {
      const Eigen::Isometry3d T_world_obj = truthPose(ds, p.frame, object);
      const Eigen::Isometry3d T_true =
          p.ref == "world" ? T_world_obj : truthPose(ds, p.frame, camera).inverse() * T_world_obj;
      err.translation_error_m = p.T_ref_obj.translation() - T_true.translation();
      err.translation_mm = err.translation_error_m.norm() * 1e3;
      // Equal rotations give exactly 0 (R^T R may differ from I in the last bit).
      err.rotation_deg =
          p.T_ref_obj.linear() == T_true.linear()
              ? 0.0
              : models::rotationDistance(p.T_ref_obj.linear(), T_true.linear()) * 180.0 / M_PI;
      ++pe.ok;
      et.push_back(err.translation_mm);
      er.push_back(err.rotation_deg);
      frames_ok.push_back(static_cast<double>(p.frame));
    }
    pe.per_frame.push_back(err);
  }
  pe.translation_mm = errorStats(et);
  pe.rotation_deg = errorStats(er);
  pe.drift_translation_mm_per_frame = slope(frames_ok, et);
  pe.drift_rotation_deg_per_frame = slope(frames_ok, er);
  pe.drift_translation_end_minus_start_mm = endMinusStart(et);
  pe.drift_rotation_end_minus_start_deg = endMinusStart(er);

  PointEvaluation& pt = ev.points;
  std::vector<double> ep;
  double nees_sum = 0;
  int nees_n = 0;
  for (const PointEstimate& p : est.points) {
    checkFrame(ds, p.frame, "point");
    ++pt.estimates;
    if (p.status != "ok") continue;
    const auto truth = ds.groundTruthPoint(p.frame, p.name);
    if (!truth) {
      throw std::invalid_argument("frame " + std::to_string(p.frame) + ": no ground-truth point '" +
                                  p.name + "'");
    }
    const Eigen::Vector3d p_true =
        p.ref == "world" ? *truth
                         : Eigen::Vector3d(truthPose(ds, p.frame, camera).inverse() * *truth);
    PointError e;
    e.frame = p.frame;
    e.name = p.name;
    const Eigen::Vector3d d = p.p_m - p_true;
    e.error_mm = d.norm() * 1e3;
    if (p.covariance_m2.allFinite()) {
      Eigen::LLT<Eigen::Matrix3d> llt(p.covariance_m2);
      if (llt.info() == Eigen::Success) {
        e.nees = d.dot(llt.solve(d));
        nees_sum += e.nees;
        ++nees_n;
      }
    }
    ++pt.ok;
    ep.push_back(e.error_mm);
    pt.per_point.push_back(e);
  }
  pt.error_mm = errorStats(ep);
  if (nees_n > 0) pt.mean_nees = nees_sum / nees_n;
  if (pe.frames == 0 && pt.estimates == 0) {
    throw std::invalid_argument("nothing to evaluate: no pose estimate of '" + object +
                                "' and no point estimate");
  }
  return ev;
}

std::string Evaluation::report() const {
  std::ostringstream s;
  s.precision(4);
  if (poses.frames > 0) {
    s << "poses of " << poses.object << " (" << poses.ref << "): " << poses.ok << " of "
      << poses.frames << " frames ok; translation mean " << poses.translation_mm.mean
      << " mm, median " << poses.translation_mm.median << ", RMSE " << poses.translation_mm.rmse
      << ", max " << poses.translation_mm.max << " mm; rotation mean " << poses.rotation_deg.mean
      << " deg, max " << poses.rotation_deg.max << " deg; drift "
      << poses.drift_translation_mm_per_frame << " mm/frame\n";
  }
  if (points.estimates > 0) {
    s << "points: " << points.ok << " of " << points.estimates << " ok; error mean "
      << points.error_mm.mean << " mm, median " << points.error_mm.median << ", RMSE "
      << points.error_mm.rmse << ", max " << points.error_mm.max << " mm";
    if (std::isfinite(points.mean_nees))
      s << "; mean NEES " << points.mean_nees << " (3 = consistent)";
    s << "\n";
  }
  return s.str();
}

std::string Evaluation::toJson(const std::string& dataset_dir,
                               const std::string& estimates_dir) const {
  std::ostringstream s;
  s << "{\n  \"format\": \"linework-eval\",\n  \"version\": 1,\n";
  s << "  \"dataset\": " << jstr(dataset_dir) << ",\n  \"estimates\": " << jstr(estimates_dir)
    << ",\n";
  s << "  \"poses\": {\n    \"object\": " << jstr(poses.object)
    << ",\n    \"ref\": " << jstr(poses.ref) << ",\n    \"frames\": " << poses.frames
    << ",\n    \"ok\": " << poses.ok
    << ",\n    \"translation_mm\": " << jstats(poses.translation_mm)
    << ",\n    \"rotation_deg\": " << jstats(poses.rotation_deg) << ",\n    \"drift\": {"
    << "\"translation_mm_per_frame\": " << jnum(poses.drift_translation_mm_per_frame)
    << ", \"rotation_deg_per_frame\": " << jnum(poses.drift_rotation_deg_per_frame)
    << ", \"translation_end_minus_start_mm\": " << jnum(poses.drift_translation_end_minus_start_mm)
    << ", \"rotation_end_minus_start_deg\": " << jnum(poses.drift_rotation_end_minus_start_deg)
    << "},\n    \"per_frame\": [";
  for (std::size_t i = 0; i < poses.per_frame.size(); ++i) {
    const PoseError& e = poses.per_frame[i];
    s << (i ? ",\n      " : "\n      ") << "{\"frame\": " << e.frame
      << ", \"status\": " << jstr(e.status);
    if (e.status == "ok") {
      s << ", \"translation_mm\": " << jnum(e.translation_mm)
        << ", \"rotation_deg\": " << jnum(e.rotation_deg) << ", \"dt_m\": ["
        << jnum(e.translation_error_m.x()) << ", " << jnum(e.translation_error_m.y()) << ", "
        << jnum(e.translation_error_m.z()) << "]}";
    } else {
      s << ", \"translation_mm\": null, \"rotation_deg\": null, \"dt_m\": null}";
    }
  }
  s << (poses.per_frame.empty() ? "]\n  },\n" : "\n    ]\n  },\n");
  s << "  \"points\": {\n    \"estimates\": " << points.estimates << ",\n    \"ok\": " << points.ok
    << ",\n    \"error_mm\": " << jstats(points.error_mm)
    << ",\n    \"mean_nees\": " << jnum(points.mean_nees) << ",\n    \"per_point\": [";
  for (std::size_t i = 0; i < points.per_point.size(); ++i) {
    const PointError& e = points.per_point[i];
    s << (i ? ",\n      " : "\n      ") << "{\"frame\": " << e.frame
      << ", \"name\": " << jstr(e.name) << ", \"error_mm\": " << jnum(e.error_mm)
      << ", \"nees\": " << jnum(e.nees) << "}";
  }
  s << (points.per_point.empty() ? "]\n  },\n" : "\n    ]\n  },\n");
  s << "  \"motion_commands\": null\n}\n";
  return s.str();
}

}  // namespace linework::datasets
