// The agents' typed messages (messages.hpp).
#include "messages.hpp"

#include <limits>

#include <linework/tasks/key_values.hpp>

namespace linework::system {
namespace {

using tasks::FieldKind;
using tasks::FieldSpec;
using tasks::Range;

constexpr double kBig = std::numeric_limits<double>::max();

FieldSpec optional(FieldSpec f) {
  f.optional = true;
  return f;
}

FieldSpec positionCovarianceField() {
  return optional(FieldSpec::vector("position_covariance", 9, "m^2", 1.0,
                                    "3x3 covariance of the position, row major"));
}

FieldSpec rotationCovarianceField() {
  return optional(FieldSpec::vector("rotation_covariance", 9, "rad^2", 1.0,
                                    "3x3 covariance of the rotation vector, row major"));
}

const tasks::CommandSchema& controlMovePSchema() {
  static const tasks::CommandSchema s = [] {
    tasks::CommandSchema c;
    c.name = "ControlMoveP";
    c.agent = "ArmController";
    c.summary = "a move planned by the MotionPlanner";
    c.fields = {
        FieldSpec::of("frame", FieldKind::Frame, "the sheet's instruction frame"),
        FieldSpec::of("robot_frame", FieldKind::Frame, "the moved robot frame"),
        FieldSpec::of("start", FieldKind::Pose, "planned start of robot_frame, arm base"),
        FieldSpec::of("goal", FieldKind::Pose, "goal of robot_frame, arm base"),
        FieldSpec::number("velocity_cmps", "cm/s", 1.0, Range::leftOpen(0, kBig), "average speed"),
        FieldSpec::number("angular_velocity_degps", "deg/s", 1.0, Range::leftOpen(0, kBig),
                          "average angular speed"),
        FieldSpec::number("sampling_ms", "ms", 1.0, Range::leftOpen(0, kBig),
                          "period of the position table"),
        FieldSpec::number("control_period_s", "s", 1.0, Range::leftOpen(0, 1.0),
                          "the arm controller's period"),
    };
    return c;
  }();
  return s;
}

const tasks::CommandSchema& environmentUpdateSchema() {
  static const tasks::CommandSchema s = [] {
    tasks::CommandSchema c;
    c.name = "UpdateEnvironmentDB";
    c.agent = "any";
    c.summary = "a feature's measured world pose";
    c.fields = {
        FieldSpec::feature("feature", std::nullopt, "the Environment DB feature"),
        FieldSpec::of("pose", FieldKind::Pose, "T_world_feature"),
        positionCovarianceField(),
        rotationCovarianceField(),
        FieldSpec::choice("source", {"Find", "MoveVF"}, "what measured it"),
    };
    return c;
  }();
  return s;
}

const tasks::CommandSchema& trackedPoseSchema() {
  static const tasks::CommandSchema s = [] {
    tasks::CommandSchema c;
    c.name = "TrackedPose";
    c.agent = "any";
    c.summary = "a tracked pose with its covariance";
    c.fields = {
        FieldSpec::of("object", FieldKind::Name, "object or feature"),
        FieldSpec::choice("frame", {"world", "left_camera"}, "frame of the pose"),
        FieldSpec::of("pose", FieldKind::Pose, "T_frame_object"),
        positionCovarianceField(),
        rotationCovarianceField(),
        FieldSpec::number("stamp_s", "s", 1.0, Range::closed(-kBig, kBig), "when measured"),
        FieldSpec::number("residual_px", "px", 1.0, Range::closed(0, kBig), "reprojection RMS"),
        FieldSpec::of("status", FieldKind::Name, "vision's TrackStatus"),
    };
    return c;
  }();
  return s;
}

std::vector<double> flat(const Eigen::Matrix3d& c) {
  std::vector<double> v(9);
  for (int i = 0; i < 9; ++i) v[std::size_t(i)] = c(i / 3, i % 3);
  return v;
}

/// The known blocks of a covariance (vision's convention: NaN where unknown, e.g. the
/// rotation of a hole whose axis came from the DB) as the two optional fields.
void writeCovariance(tasks::KeyValueWriter& w, const std::optional<Covariance6>& c) {
  if (!c) return;
  const Eigen::Matrix3d p = c->topLeftCorner<3, 3>(), r = c->bottomRightCorner<3, 3>();
  if (p.allFinite()) w.vector("position_covariance", flat(p));
  if (r.allFinite()) w.vector("rotation_covariance", flat(r));
}

/// Back to 6x6: NaN where a block is absent; the cross terms are 0 when both are there
/// (Find's blocks come from independent measurements) and NaN otherwise.
std::optional<Covariance6> covarianceOf(const tasks::CommandLine& line) {
  const bool p = line.has("position_covariance"), r = line.has("rotation_covariance");
  if (!p && !r) return std::nullopt;
  Covariance6 c = Covariance6::Constant(std::numeric_limits<double>::quiet_NaN());
  const auto block = [&](const char* name, int at) {
    const auto& v = line.field(name).numbers;
    for (int i = 0; i < 9; ++i) c(at + i / 3, at + i % 3) = v[std::size_t(i)];
  };
  if (p) block("position_covariance", 0);
  if (r) block("rotation_covariance", 3);
  if (p && r) {
    c.topRightCorner<3, 3>().setZero();
    c.bottomLeftCorner<3, 3>().setZero();
  }
  return c;
}

tasks::CommandLine typed(const std::vector<std::string>& fields, const tasks::CommandSchema& s,
                         const tasks::SheetContext& context, const std::string& sender) {
  tasks::Diagnostics d;
  const models::SourceLocation where{"<" + s.name + " from " + sender + ">", 1, 0};
  std::optional<tasks::CommandLine> line = tasks::typeKeyValues(fields, s, context, where, d);
  if (!line) {
    // The first error, and how many more (one line for the log and the rejection).
    std::string text;
    std::size_t more = 0;
    for (const auto& x : d.all()) {
      if (x.severity != tasks::Severity::Error) continue;
      if (text.empty())
        text = x.str();
      else
        ++more;
    }
    if (more) text += " (and " + std::to_string(more) + " more)";
    throw std::invalid_argument(text.empty() ? s.name + ": malformed" : text);
  }
  return *line;
}

}  // namespace

std::vector<std::string> encode(const ControlMoveP& m) {
  tasks::KeyValueWriter w(controlMovePSchema());
  w.word("frame", m.frame)
      .word("robot_frame", m.robot_frame)
      .pose("start", m.T_base_start)
      .pose("goal", m.T_base_goal)
      .number("velocity_cmps", m.velocity_cmps)
      .number("angular_velocity_degps", m.angular_velocity_degps)
      .number("sampling_ms", m.sampling_ms)
      .number("control_period_s", m.control_period_s);
  return w.fields();
}

std::vector<std::string> encode(const EnvironmentUpdate& m) {
  tasks::KeyValueWriter w(environmentUpdateSchema());
  w.word("feature", m.feature).pose("pose", m.T_world_feature);
  writeCovariance(w, m.covariance);
  w.word("source", m.source);
  return w.fields();
}

std::vector<std::string> encode(const TrackedPoseMessage& m) {
  tasks::KeyValueWriter w(trackedPoseSchema());
  w.word("object", m.object).word("frame", m.frame).pose("pose", m.T_frame_object);
  writeCovariance(w, m.covariance);
  w.number("stamp_s", m.stamp_s)
      .number("residual_px", std::isfinite(m.residual_px) ? m.residual_px : 0.0)
      .word("status", m.status);
  return w.fields();
}

ControlMoveP decodeControlMoveP(const std::vector<std::string>& fields,
                                const tasks::SheetContext& context, const std::string& sender) {
  const tasks::CommandLine l = typed(fields, controlMovePSchema(), context, sender);
  ControlMoveP m;
  m.frame = l.word("frame");
  m.robot_frame = l.word("robot_frame");
  m.T_base_start = l.pose("start");
  m.T_base_goal = l.pose("goal");
  m.velocity_cmps = l.number("velocity_cmps");
  m.angular_velocity_degps = l.number("angular_velocity_degps");
  m.sampling_ms = l.number("sampling_ms");
  m.control_period_s = l.number("control_period_s");
  return m;
}

EnvironmentUpdate decodeEnvironmentUpdate(const std::vector<std::string>& fields,
                                          const tasks::SheetContext& context,
                                          const std::string& sender) {
  const tasks::CommandLine l = typed(fields, environmentUpdateSchema(), context, sender);
  EnvironmentUpdate m;
  m.feature = l.word("feature");
  m.T_world_feature = l.pose("pose");
  m.covariance = covarianceOf(l);
  m.source = l.word("source");
  return m;
}

TrackedPoseMessage decodeTrackedPose(const std::vector<std::string>& fields,
                                     const tasks::SheetContext& context,
                                     const std::string& sender) {
  const tasks::CommandLine l = typed(fields, trackedPoseSchema(), context, sender);
  TrackedPoseMessage m;
  m.object = l.word("object");
  m.frame = l.word("frame");
  m.T_frame_object = l.pose("pose");
  m.covariance = covarianceOf(l);
  m.stamp_s = l.number("stamp_s");
  m.residual_px = l.number("residual_px");
  m.status = l.word("status");
  return m;
}

}  // namespace linework::system
