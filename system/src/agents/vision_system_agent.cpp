// The VisionSystem (system.hpp): Find on the stereo camera of the hardware seam. Auto:
// the object that owns the hole is refined on the frame (vision::refineObjectPoseInWorld)
// and vision::findHole measures the hole; Manual: the operator's clicks (ImagePointPicker)
// are triangulated (vision::findHoleManual). The result goes into every agent's
// Environment DB by the one update path (UpdateEnvironmentDB, this agent's included) and
// is published as a TrackedPose with its covariance.
#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>

#include <linework/agents/bus_dispatcher.hpp>
#include <linework/agents/relay.hpp>
#include <linework/models/kinematics.hpp>
#include <linework/models/mesh.hpp>
#include <linework/vision/find.hpp>
#include <linework/vision/pose_refinement.hpp>
#include <linework/vision/tracker_model.hpp>

#include "../pictures.hpp"
#include "../run_recorder.hpp"
#include "../util.hpp"
#include "agent_dbs.hpp"
#include "hosted_agent.hpp"

namespace linework::system {
namespace {

using agents::Message;
using tasks::CommandResult;

/// The tracker models (.cao) of the objects that own holes, written once into a folder of
/// this agent's, removed with it.
class TrackerModels {
 public:
  TrackerModels()
      : dir_(std::filesystem::temp_directory_path() /
             ("linework-vision-" + std::to_string(::getpid()) + "-" +
              std::to_string(reinterpret_cast<std::uintptr_t>(this)))) {}
  ~TrackerModels() {
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  const std::string& of(const models::Environment& env, const std::string& object) {
    auto it = files_.find(object);
    if (it != files_.end()) return it->second;
    std::filesystem::create_directories(dir_);
    const std::string path = (dir_ / (object + ".cao")).string();
    models::writeCao(path, vision::assemblyTrackerModel(env, object));
    return files_.emplace(object, path).first->second;
  }

 private:
  std::filesystem::path dir_;
  std::map<std::string, std::string> files_;
};

class VisionSystemAgent final : public HostedAgent {
 public:
  explicit VisionSystemAgent(const AgentEnv& env)
      : HostedAgent(env),
        registry_(env.registry),
        dbs_(env.robot, env.environment),
        hw_(*env.hardware) {}

  void serve(agents::Agent& agent) override {
    dbs_.serve(agent);
    registry_.bind("Find", [this, &agent](const tasks::CommandLine& line,
                                          const tasks::CancelToken&) { return find(agent, line); });
    agents::serveCommands(agent, registry_, dbs_.context);
  }

 private:
  static constexpr const char* kName = "VisionSystem";

  /// A frame from the stereo camera (a few grabs while a latency pipeline fills).
  models::DeviceStatus grab(models::StereoFrame& frame) {
    models::DeviceStatus st = models::DeviceStatus::kNoData;
    for (int attempt = 0; attempt < 8 && st == models::DeviceStatus::kNoData; ++attempt)
      st = hw_.stereo->grab(frame);
    return st;
  }

  vision::FindResult findAuto(const models::StereoFrame& frame, const std::string& hole,
                              const Eigen::Isometry3d& T_world_left, std::string& object_report) {
    // The object that owns the hole (the crossarm) is measured first on the same frame
    // (pose_refinement.hpp), from its Environment DB pose; Find then takes the hole's axis
    // from it. Refused, Find keeps the Environment DB's axis.
    const models::Object* owner = nullptr;
    std::optional<vision::WorldPoseRefinementResult> object;
    if (dbs_.env.findFeature(hole, &owner) && owner) {
      static const vision::PoseRefinementOptions refinement;
      object = vision::refineObjectPoseInWorld(*env_.rig, frame, models_.of(dbs_.env, owner->name),
                                               T_world_left, dbs_.env.worldPose(owner->name),
                                               refinement);
      object_report = owner->name + " " + object->summary.report();
    }
    return vision::findHole(*env_.rig, frame.left, frame.right, dbs_.env, hole, T_world_left, {},
                            object && object->ok() ? &object->pose : nullptr);
  }

  CommandResult find(agents::Agent& agent, const tasks::CommandLine& line) {
    if (line.word("kind") != "Hole")
      return CommandResult::failure("Find/" + line.word("kind") +
                                    ": the vision system finds holes only");
    if (!hw_.stereo) return CommandResult::failure("Find: " + hw_.name + " has no stereo camera");
    if (!env_.rig) return CommandResult::failure("Find: no stereo calibration");
    const std::string hole = line.word("target");
    const std::string mode = line.word("mode");
    if (mode != "Auto" && !hw_.picker)
      return CommandResult::failure("Find " + hole + "/" + mode + ": " + hw_.name +
                                    " has no operator to click the hole");
    models::StereoFrame frame;
    if (const models::DeviceStatus st = grab(frame); st != models::DeviceStatus::kOk)
      return CommandResult::failure("Find: no stereo frame: " + hw_.stereo->lastError());
    const models::Kinematics kin(dbs_.robot);
    const Eigen::Isometry3d T_world_left = kin.fkWorld(dbs_.robot.state, dbs_.robot.stereo->frame);
    vision::FindResult result;
    std::string object_report;
    if (mode == "Auto") {
      result = findAuto(frame, hole, T_world_left, object_report);
    } else {
      Eigen::Vector2d pl, pr;
      if (hw_.picker->pick(frame, hole, pl, pr) != models::DeviceStatus::kOk)
        return CommandResult::failure("Find: the hole is not in view of both cameras (" +
                                      hw_.picker->lastError() + ")");
      result = vision::findHoleManual(*env_.rig, pl, pr, dbs_.env, hole, T_world_left);
    }
    if (env_.recorder) env_.recorder->recordFind(frame, hole, result, dbs_.robot);
    if (!result.ok())
      return CommandResult::failure(
          detail::oneLine("Find " + hole + ": " + result.summary.message +
                          (object_report.empty() ? "" : "; " + object_report)));
    const Eigen::Vector3d db_before = dbs_.env.worldPose(hole).translation();
    const std::string what = update(agent, hole, result, frame.stamp_s);
    if (!env_.config.out_dir.empty() && env_.config.pictures) {
      const models::Feature* feat = dbs_.env.findFeature(hole);
      writeFindPictures(env_.config.out_dir, frame.left, env_.rig->left, result,
                        feat ? feat->diameter_m : 0.018);
    }
    CommandResult r = CommandResult::success(
        detail::oneLine(result.summary.report() + "; " +
                        (object_report.empty() ? "" : object_report + "; ") + what));
    const Eigen::Vector3d sd = result.centre_world.covariance_m2.diagonal().cwiseSqrt();
    r.values.emplace_back("mode", mode);
    detail::addValue(r, "sigma_mm", 1e3 * sd.norm(), 3);
    detail::addValue(r, "db_correction_mm", 1e3 * (result.centre_world.p_m - db_before).norm(), 2);
    detail::addValue(r, "residual_px", result.centre_world.residual_px, 3);
    r.values.emplace_back("left_px", detail::fixed(result.summary.left.measured_px.x(), 2) + "," +
                                         detail::fixed(result.summary.left.measured_px.y(), 2));
    r.values.emplace_back("centre_world_m", detail::vectorText(result.centre_world.p_m));
    r.values.emplace_back("axis_world",
                          detail::vectorText(result.hole_world.T_frame_obj.linear().col(2)));
    return r;
  }

  /// The found hole into every agent's Environment DB (this one's first, from the message
  /// as it travels) and onto the "tracked_pose" topic. Returns what was updated here.
  std::string update(agents::Agent& agent, const std::string& hole,
                     const vision::FindResult& result, double stamp_s) {
    EnvironmentUpdate u;
    u.feature = hole;
    u.T_world_feature = result.hole_world.T_frame_obj;
    u.covariance = result.hole_world.covariance;
    u.source = "Find";
    const std::vector<std::string> fields = encode(u);
    const std::string what =
        dbs_.applyEnvironmentUpdate(decodeEnvironmentUpdate(fields, dbs_.context, kName));
    agents::notify(agent, dbAgents(), "UpdateEnvironmentDB", fields);
    TrackedPoseMessage t;
    t.object = hole;
    t.frame = "world";
    t.T_frame_object = result.hole_world.T_frame_obj;
    t.covariance = u.covariance;
    t.stamp_s = stamp_s;
    t.residual_px = result.centre_world.residual_px;
    t.status = std::string(vision::toString(result.summary.status));
    agent.link().publish("tracked_pose", Message{kName, "TrackedPose", encode(t)});
    return what;
  }

  tasks::CommandRegistry registry_;
  AgentDbs dbs_;
  models::HardwareSet& hw_;
  TrackerModels models_;
};

}  // namespace

std::unique_ptr<HostedAgent> makeVisionSystem(const AgentEnv& env) {
  return std::make_unique<VisionSystemAgent>(env);
}

}  // namespace linework::system
