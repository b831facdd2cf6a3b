#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iomanip>
#include <numeric>
#include <sstream>
#include <stdexcept>

#include <linework/datasets/evaluation.hpp>
#include <linework/models/number_text.hpp>
#include <linework/models/pose.hpp>

#include "csv.hpp"

namespace linework::datasets {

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
  options.rpe.validate();
  // First the ok frames' estimated and true poses, then the alignment, then the errors
  // of the aligned estimates.
  std::vector<TrajectorySample> samples;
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
      TrajectorySample sample;
      sample.frame = p.frame;
      sample.T_ref_obj_est = p.T_ref_obj;
      sample.T_ref_obj_true =
          p.ref == "world" ? T_world_obj : truthPose(ds, p.frame, camera).inverse() * T_world_obj;
      samples.push_back(sample);
    }
    pe.per_frame.push_back(err);
  }
  std::sort(samples.begin(), samples.end(),
            [](const TrajectorySample& a, const TrajectorySample& b) { return a.frame < b.frame; });
  for (std::size_t k = 1; k < samples.size(); ++k) {
    if (samples[k].frame == samples[k - 1].frame) {
      throw std::invalid_argument("frame " + std::to_string(samples[k].frame) +
                                  ": two ok pose estimates of '" + object + "'");
    }
  }
  pe.alignment = alignTrajectory(samples, options.align, object);
  if (pe.alignment.method != AlignmentMethod::kNone) {
    for (TrajectorySample& sample : samples) {
      sample.T_ref_obj_est = pe.alignment.apply(sample.T_ref_obj_est);
    }
  }
  std::vector<double> et, er, frames_ok;
  for (PoseError& err : pe.per_frame) {
    if (err.status != "ok") continue;
    const auto it =
        std::lower_bound(samples.begin(), samples.end(), err.frame,
                         [](const TrajectorySample& a, std::int64_t f) { return a.frame < f; });
    const Eigen::Isometry3d& P = it->T_ref_obj_est;
    const Eigen::Isometry3d& Q = it->T_ref_obj_true;
    err.translation_error_m = P.translation() - Q.translation();
    err.translation_mm = err.translation_error_m.norm() * 1e3;
    // Equal rotations give exactly 0 (R^T R may differ from I in the last bit).
    err.rotation_deg = P.linear() == Q.linear()
                           ? 0.0
                           : models::rotationDistance(P.linear(), Q.linear()) * 180.0 / M_PI;
    ++pe.ok;
    et.push_back(err.translation_mm);
    er.push_back(err.rotation_deg);
    frames_ok.push_back(static_cast<double>(err.frame));
  }
  pe.translation_mm = errorStats(et);
  pe.rotation_deg = errorStats(er);
  pe.drift_translation_mm_per_frame = slope(frames_ok, et);
  pe.drift_rotation_deg_per_frame = slope(frames_ok, er);
  pe.drift_translation_end_minus_start_mm = endMinusStart(et);
  pe.drift_rotation_end_minus_start_deg = endMinusStart(er);
  pe.rpe = relativePoseError(samples, options.rpe);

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
  if (nees_n > 0) {
    pt.mean_nees = nees_sum / nees_n;
    pt.nees_band = neesBand(pt.mean_nees, nees_n);
  }
  if (pe.frames == 0 && pt.estimates == 0) {
    throw std::invalid_argument("nothing to evaluate: no pose estimate of '" + object +
                                "' and no point estimate");
  }
  return ev;
}

namespace {

std::string alignmentText(const TrajectoryAlignment& a) {
  std::ostringstream s;
  s.precision(4);
  const Eigen::AngleAxisd r(a.R);
  s << "aligned (" << toString(a.method) << ", Umeyama on " << a.frames << " frames): rotation "
    << r.angle() * 180.0 / M_PI << " deg, translation (" << a.t_m.x() * 1e3 << ", "
    << a.t_m.y() * 1e3 << ", " << a.t_m.z() * 1e3 << ") mm";
  if (a.method == AlignmentMethod::kSim3) s << ", scale " << std::setprecision(7) << a.scale;
  s << std::setprecision(3) << "; fit residual " << a.residual_rms_m * 1e3 << " mm RMS";
  if (a.poorlyConditioned()) {
    s << "; warning: the true positions barely spread across their main axis ("
      << a.spread_m(0) * 1e3 << ", " << a.spread_m(1) * 1e3 << ", " << a.spread_m(2) * 1e3
      << " mm RMS along the principal axes): the rotation is fitted to noise";
  }
  return s.str();
}

std::string rpeText(const RelativePoseError& r) {
  std::ostringstream s;
  s.precision(4);
  s << "RPE at " << r.options.describe() << (r.options.all_pairs ? " (all pairs)" : "") << ": ";
  if (r.pairs.empty()) {
    s << "no pair of ok frames at that delta";
    return s.str();
  }
  s << r.pairs.size() << (r.pairs.size() == 1 ? " pair" : " pairs") << "; translation mean "
    << r.translation_mm.mean << " mm, median " << r.translation_mm.median << ", RMSE "
    << r.translation_mm.rmse << ", max " << r.translation_mm.max << " mm; rotation mean "
    << r.rotation_deg.mean << " deg, RMSE " << r.rotation_deg.rmse << ", max " << r.rotation_deg.max
    << " deg";
  return s.str();
}

std::string jalignment(const TrajectoryAlignment& a) {
  std::ostringstream s;
  s << "{\"method\": " << jstr(toString(a.method));
  if (a.method != AlignmentMethod::kNone) {
    s << ", \"frames\": " << a.frames << ", \"scale\": " << jnum(a.scale)
      << ", \"rotation_deg\": " << jnum(Eigen::AngleAxisd(a.R).angle() * 180.0 / M_PI)
      << ", \"R\": [";
    for (int r = 0; r < 3; ++r) {
      s << (r ? ", [" : "[") << jnum(a.R(r, 0)) << ", " << jnum(a.R(r, 1)) << ", "
        << jnum(a.R(r, 2)) << "]";
    }
    s << "], \"t_m\": [" << jnum(a.t_m.x()) << ", " << jnum(a.t_m.y()) << ", " << jnum(a.t_m.z())
      << "], \"spread_m\": [" << jnum(a.spread_m(0)) << ", " << jnum(a.spread_m(1)) << ", "
      << jnum(a.spread_m(2)) << "], \"residual_rms_m\": " << jnum(a.residual_rms_m)
      << ", \"poorly_conditioned\": " << (a.poorlyConditioned() ? "true" : "false");
  }
  return s.str() + "}";
}

std::string jrpe(const RelativePoseError& r, const std::string& indent) {
  std::ostringstream s;
  s << "{\"delta\": "
    << (r.options.delta_m ? jnum(*r.options.delta_m) : std::to_string(r.options.delta_frames))
    << ", \"delta_unit\": " << (r.options.delta_m ? "\"m\"" : "\"frames\"")
    << ", \"all_pairs\": " << (r.options.all_pairs ? "true" : "false")
    << ", \"pairs\": " << r.pairs.size() << ",\n"
    << indent << "  \"translation_mm\": " << jstats(r.translation_mm) << ",\n"
    << indent << "  \"rotation_deg\": " << jstats(r.rotation_deg) << ",\n"
    << indent << "  \"per_pair\": [";
  for (std::size_t i = 0; i < r.pairs.size(); ++i) {
    const RelativePosePair& p = r.pairs[i];
    s << (i ? ", " : "") << "{\"first\": " << p.first_frame << ", \"second\": " << p.second_frame
      << ", \"translation_mm\": " << jnum(p.translation_mm)
      << ", \"rotation_deg\": " << jnum(p.rotation_deg) << "}";
  }
  s << "]}";
  return s.str();
}

std::string jnees(const std::optional<NeesBand>& b) {
  if (!b) return "null";
  std::ostringstream s;
  s << "{\"points\": " << b->samples << ", \"dof\": " << b->dof
    << ", \"confidence\": " << jnum(b->confidence) << ", \"lower\": " << jnum(b->lower)
    << ", \"upper\": " << jnum(b->upper) << ", \"verdict\": " << jstr(b->verdictName())
    << ", \"warning\": "
    << (b->verdict == NeesBand::Verdict::kInside ? std::string("null") : jstr(b->text())) << "}";
  return s.str();
}

// The keys of one run's report after "dataset", at two spaces of indent per level below
// `indent`.
void writeRunJson(std::ostream& s, const Evaluation& ev, const std::string& estimates_dir,
                  const std::string& in) {
  const PoseEvaluation& poses = ev.poses;
  const PointEvaluation& points = ev.points;
  s << in << "\"estimates\": " << jstr(estimates_dir) << ",\n";
  s << in << "\"poses\": {\n"
    << in << "  \"object\": " << jstr(poses.object) << ",\n"
    << in << "  \"ref\": " << jstr(poses.ref) << ",\n"
    << in << "  \"frames\": " << poses.frames << ",\n"
    << in << "  \"ok\": " << poses.ok << ",\n"
    << in << "  \"alignment\": " << jalignment(poses.alignment) << ",\n"
    << in << "  \"translation_mm\": " << jstats(poses.translation_mm) << ",\n"
    << in << "  \"rotation_deg\": " << jstats(poses.rotation_deg) << ",\n"
    << in << "  \"drift\": {"
    << "\"translation_mm_per_frame\": " << jnum(poses.drift_translation_mm_per_frame)
    << ", \"rotation_deg_per_frame\": " << jnum(poses.drift_rotation_deg_per_frame)
    << ", \"translation_end_minus_start_mm\": " << jnum(poses.drift_translation_end_minus_start_mm)
    << ", \"rotation_end_minus_start_deg\": " << jnum(poses.drift_rotation_end_minus_start_deg)
    << "},\n"
    << in << "  \"rpe\": " << jrpe(poses.rpe, in + "  ") << ",\n"
    << in << "  \"per_frame\": [";
  for (std::size_t i = 0; i < poses.per_frame.size(); ++i) {
    const PoseError& e = poses.per_frame[i];
    s << (i ? ",\n" : "\n") << in << "    {\"frame\": " << e.frame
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
  s << (poses.per_frame.empty() ? "]\n" : "\n" + in + "  ]\n") << in << "},\n";
  s << in << "\"points\": {\n"
    << in << "  \"estimates\": " << points.estimates << ",\n"
    << in << "  \"ok\": " << points.ok << ",\n"
    << in << "  \"error_mm\": " << jstats(points.error_mm) << ",\n"
    << in << "  \"mean_nees\": " << jnum(points.mean_nees) << ",\n"
    << in << "  \"nees_band\": " << jnees(points.nees_band) << ",\n"
    << in << "  \"per_point\": [";
  for (std::size_t i = 0; i < points.per_point.size(); ++i) {
    const PointError& e = points.per_point[i];
    s << (i ? ",\n" : "\n") << in << "    {\"frame\": " << e.frame << ", \"name\": " << jstr(e.name)
      << ", \"error_mm\": " << jnum(e.error_mm) << ", \"nees\": " << jnum(e.nees) << "}";
  }
  s << (points.per_point.empty() ? "]\n" : "\n" + in + "  ]\n") << in << "},\n";
  s << in << "\"motion_commands\": null\n";
}

}  // namespace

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
    if (poses.alignment.method != AlignmentMethod::kNone)
      s << "  " << alignmentText(poses.alignment) << "\n";
    if (poses.ok > 0) s << "  " << rpeText(poses.rpe) << "\n";
  }
  if (points.estimates > 0) {
    s << "points: " << points.ok << " of " << points.estimates << " ok; error mean "
      << points.error_mm.mean << " mm, median " << points.error_mm.median << ", RMSE "
      << points.error_mm.rmse << ", max " << points.error_mm.max << " mm";
    if (points.nees_band) {
      s << (points.nees_band->verdict == NeesBand::Verdict::kInside ? "; " : "; warning: ")
        << points.nees_band->text();
    }
    s << "\n";
  }
  return s.str();
}

std::string Evaluation::toJson(const std::string& dataset_dir,
                               const std::string& estimates_dir) const {
  std::ostringstream s;
  s << "{\n  \"format\": \"linework-eval\",\n  \"version\": 1,\n";
  s << "  \"dataset\": " << jstr(dataset_dir) << ",\n";
  writeRunJson(s, *this, estimates_dir, "  ");
  s << "}\n";
  return s.str();
}

std::string comparisonJson(const std::string& dataset_dir, const std::vector<EvaluatedRun>& runs) {
  std::ostringstream s;
  s << "{\n  \"format\": \"linework-eval\",\n  \"version\": 1,\n";
  s << "  \"dataset\": " << jstr(dataset_dir) << ",\n  \"runs\": [";
  for (std::size_t i = 0; i < runs.size(); ++i) {
    s << (i ? ",\n    {\n" : "\n    {\n");
    writeRunJson(s, runs[i].evaluation, runs[i].label, "      ");
    s << "    }";
  }
  s << (runs.empty() ? "]\n}\n" : "\n  ]\n}\n");
  return s.str();
}

ComparisonCells comparisonCells(const std::vector<EvaluatedRun>& runs) {
  ComparisonCells cells;
  cells.header = {"run",        "ok",        "t mean mm",     "t RMSE mm",      "t max mm",
                  "r mean deg", "r max deg", "RPE t RMSE mm", "RPE r RMSE deg", "mean NEES"};
  const auto num = [](double v) { return models::significantText(v, 4); };
  for (const EvaluatedRun& run : runs) {
    const PoseEvaluation& p = run.evaluation.poses;
    const PointEvaluation& q = run.evaluation.points;
    std::vector<std::string> row = {run.label};
    if (p.frames > 0) {
      row.push_back(std::to_string(p.ok) + "/" + std::to_string(p.frames));
      for (double v : {p.translation_mm.mean, p.translation_mm.rmse, p.translation_mm.max,
                       p.rotation_deg.mean, p.rotation_deg.max})
        row.push_back(p.ok > 0 ? num(v) : "-");
      row.push_back(p.rpe.pairs.empty() ? "-" : num(p.rpe.translation_mm.rmse));
      row.push_back(p.rpe.pairs.empty() ? "-" : num(p.rpe.rotation_deg.rmse));
    } else {
      row.insert(row.end(), 8, "-");
    }
    if (q.nees_band) {
      row.push_back(num(q.mean_nees) + (q.nees_band->verdict == NeesBand::Verdict::kInside
                                            ? ""
                                            : " (" + q.nees_band->verdictName() + ")"));
    } else {
      row.push_back("-");
    }
    cells.rows.push_back(row);
  }
  return cells;
}

std::string comparisonTable(const std::vector<EvaluatedRun>& runs) {
  const ComparisonCells cells = comparisonCells(runs);
  const std::vector<std::string>& head = cells.header;
  const std::vector<std::vector<std::string>>& rows = cells.rows;
  std::vector<std::size_t> width(head.size());
  for (std::size_t c = 0; c < head.size(); ++c) {
    width[c] = head[c].size();
    for (const auto& row : rows) width[c] = std::max(width[c], row[c].size());
  }
  std::ostringstream s;
  const auto line = [&](const std::vector<std::string>& row) {
    std::string text;
    for (std::size_t c = 0; c < row.size(); ++c) {
      const std::string pad(width[c] - row[c].size(), ' ');
      // The run name left-aligned, the figures right-aligned.
      text += c == 0 ? row[c] + pad : "  " + pad + row[c];
    }
    while (!text.empty() && text.back() == ' ') text.pop_back();
    s << text << "\n";
  };
  line(head);
  for (const auto& row : rows) line(row);
  return s.str();
}

}  // namespace linework::datasets
