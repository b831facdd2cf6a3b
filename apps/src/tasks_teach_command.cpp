// `linework tasks teach`: the paper's Task teaching editor with the simulated arm. The
// operator jogs the arm's TCP (the Robot DB's tool.tcp_frame) in small Cartesian steps —
// given with --jog for scripts, or typed one per line with --interactive — and records
// the present pose as a MoveP line in the frame of an Environment DB object or feature.
//
// Each jog runs in the simulation: the World is built from the Robot DB (at its present
// state) and the Environment DB, and the TCP is streamed to the jog's goal through
// servo::PoseStreamer (the arm's own IK and limits) at the jog speed, then held until the
// arm settles. A jog the arm refuses (limit, reach) stops there with the reason; nothing
// is recorded.
//
// Recording: the pose is the model FK of the MEASURED joints (what an encoder-based
// teach pendant records), T_frame_tcp = T_world_frame^-1 * T_world_tcp, written as the
// paper's MoveP line (rotation to 6 decimals, translation in cm to 4 decimals). The line
// is checked (TpMakeCommandTable, reachability by the IK) before it is printed or
// appended; --append adds it to a sheet only when the whole new sheet still checks, by
// writing a temporary file and renaming it over the sheet (the old sheet is never left
// half-written).
//
// Jog syntax: <axis><sign><amount><unit>, comma separated in --jog, one per line in
// --interactive: axis x, y, z (unit mm, cm or m) or rx, ry, rz (unit deg), e.g.
// "z+2cm,rx-5deg". --jog-frame tool (default) moves along and about the TCP's own axes;
// base moves along the arm base's axes (rotations still about the TCP's origin).
// Interactive words: `pose` prints the pose, `record` prints (and appends) the MoveP line,
// `quit` ends.
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>

#include <linework/models/environment.hpp>
#include <linework/models/errors.hpp>
#include <linework/models/kinematics.hpp>
#include <linework/models/robot.hpp>
#include <linework/servo/pose_streamer.hpp>
#include <linework/sim/world.hpp>
#include <linework/system/system.hpp>
#include <linework/tasks/registry.hpp>
#include <linework/tasks/sheet.hpp>

#include "command_set.hpp"
#include "data_paths.hpp"

namespace linework::apps {
namespace {

constexpr double kDeg = M_PI / 180.0;

struct TeachArgs {
  std::string robot_file;
  std::string scene_file;
  std::string frame = "Hole_RoadSide_CrossArm";
  std::string jog;
  std::string jog_frame = "tool";
  bool interactive = false;
  double velocity_cmps = 5.0;
  double angular_velocity_degps = 10.0;
  int sampling_ms = 100;
  std::string append;
};

struct Jog {
  int axis = 0;         // 0..2 translation x y z, 3..5 rotation about x y z
  double amount = 0.0;  // m or rad
};

Jog parseJog(const std::string& token) {
  const auto bad = [&](const std::string& why) {
    return std::invalid_argument("jog '" + token + "': " + why);
  };
  std::size_t i = 0;
  std::string axis;
  while (i < token.size() && std::isalpha(static_cast<unsigned char>(token[i]))) axis += token[i++];
  static const char* names[] = {"x", "y", "z", "rx", "ry", "rz"};
  Jog j;
  j.axis = -1;
  for (int k = 0; k < 6; ++k)
    if (axis == names[k]) j.axis = k;
  if (j.axis < 0) throw bad("unknown axis '" + axis + "' (x, y, z, rx, ry, rz)");
  if (i >= token.size() || (token[i] != '+' && token[i] != '-'))
    throw bad("a sign (+ or -) must follow the axis");
  std::size_t used = 0;
  double v = 0.0;
  try {
    v = std::stod(token.substr(i), &used);
  } catch (const std::exception&) {
    throw bad("no number after the sign");
  }
  const std::string unit = token.substr(i + used);
  if (j.axis < 3) {
    if (unit == "mm")
      v *= 1e-3;
    else if (unit == "cm")
      v *= 1e-2;
    else if (unit != "m")
      throw bad("a translation needs a unit mm, cm or m (got '" + unit + "')");
    if (std::abs(v) > 0.5) throw bad("one jog moves at most 50 cm");
  } else {
    if (unit != "deg") throw bad("a rotation needs the unit deg (got '" + unit + "')");
    v *= kDeg;
    if (std::abs(v) > 90 * kDeg) throw bad("one jog turns at most 90 deg");
  }
  j.amount = v;
  return j;
}

std::vector<std::string> splitJogs(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream s(text);
  std::string t;
  while (std::getline(s, t, ',')) {
    t.erase(0, t.find_first_not_of(" \t"));
    t.erase(t.find_last_not_of(" \t\r") + 1);
    if (!t.empty()) out.push_back(t);
  }
  return out;
}

std::string fixed(double v, int decimals) {
  if (std::abs(v) < 0.5 * std::pow(10.0, -decimals)) v = 0.0;  // no "-0.000000"
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", decimals, v);
  std::string s = b;
  // Trim trailing zeros (keep at least one digit after the point removed entirely).
  if (s.find('.') != std::string::npos) {
    s.erase(s.find_last_not_of('0') + 1);
    if (s.back() == '.') s.pop_back();
  }
  return s;
}

class Teacher {
 public:
  explicit Teacher(const TeachArgs& args)
      : args_(args),
        robot_(models::loadRobot(args.robot_file)),
        scene_(models::Environment::load(args.scene_file)),
        world_(sim::World::build(robot_, scene_)),
        kinematics_(robot_) {
    if (robot_.tool.tcp_frame.empty())
      throw std::invalid_argument(args.robot_file + ": the robot has no tool.tcp_frame to teach");
    if (args.frame != "world" && !scene_.hasFrame(args.frame))
      throw std::invalid_argument("--frame '" + args.frame + "' is not an object or feature of " +
                                  args.scene_file);
    if (args.jog_frame != "tool" && args.jog_frame != "base")
      throw std::invalid_argument("--jog-frame must be tool or base (got '" + args.jog_frame +
                                  "')");
    servo::PoseStreamerOptions o;
    o.period_s = 0.01;
    o.max_linear_mps = args.velocity_cmps * 1e-2;
    o.max_angular_radps = args.angular_velocity_degps * kDeg;
    streamer_ =
        std::make_unique<servo::PoseStreamer>(robot_, world_.arm(), robot_.tool.tcp_frame, o);
    if (streamer_->start() != servo::StreamStatus::kOk)
      throw std::runtime_error("the simulated arm did not answer: " + streamer_->lastError());
    q_platform_ = kinematics_.platformPositions(robot_.state);
  }

  /// Runs one jog; false (and the reason printed) when the arm refuses it.
  bool jog(const Jog& j) {
    Eigen::Isometry3d goal = streamer_->commandedPose();
    const Eigen::Vector3d unit = Eigen::Vector3d::Unit(j.axis % 3);
    const Eigen::Matrix3d R = goal.linear();
    const bool tool = args_.jog_frame == "tool";
    if (j.axis < 3) {
      goal.translation() += (tool ? R * unit : unit) * j.amount;
    } else {
      const Eigen::Vector3d axis = tool ? R * unit : unit;
      goal.linear() = (Eigen::AngleAxisd(j.amount, axis) * R).matrix();
    }
    for (int k = 0; k < 100000; ++k) {
      const servo::StreamStatus s = streamer_->commandPose(goal);
      if (!servo::commanded(s)) {
        std::cerr << "jog refused (" << servo::toString(s) << "): " << streamer_->lastError()
                  << "\n";
        streamer_->hold();
        return false;
      }
      world_.step(10);
      if (s == servo::StreamStatus::kOk) break;
    }
    // Hold until the servo settles (10 Hz position loop: 1 s is ten time constants).
    for (int k = 0; k < 100; ++k) {
      streamer_->commandPose(goal);
      world_.step(10);
    }
    streamer_->read();
    return true;
  }

  Eigen::Isometry3d T_frame_tcp() const {
    const Eigen::Isometry3d T_world_tcp =
        kinematics_.worldBase(q_platform_) * streamer_->measuredPose();
    const Eigen::Isometry3d T_world_frame =
        args_.frame == "world" ? Eigen::Isometry3d::Identity() : scene_.worldPose(args_.frame);
    return T_world_frame.inverse() * T_world_tcp;
  }

  std::string pose() const {
    const Eigen::Isometry3d T = T_frame_tcp();
    const Eigen::Vector3d t = T.translation() * 100.0;
    char b[200];
    std::snprintf(b, sizeof b, "%s in %s: (%.2f, %.2f, %.2f) cm", robot_.tool.tcp_frame.c_str(),
                  args_.frame.c_str(), t.x(), t.y(), t.z());
    return b;
  }

  /// The MoveP line of the present pose (file comment), checked against the DBs.
  std::string moveP() const {
    const Eigen::Isometry3d T = T_frame_tcp();
    std::string line = "MoveP/RobotArm/" + args_.frame + "/" + fixed(args_.velocity_cmps, 4) + "/" +
                       fixed(args_.angular_velocity_degps, 4) + "/" +
                       std::to_string(args_.sampling_ms) + "/Position";
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) {
        const double v = T.matrix()(r, c);
        line += "/" + (r < 3 && c == 3 ? fixed(v * 100.0, 4) : fixed(v, 6));
      }
    line += "/FALSE";
    return line;
  }

  const TeachArgs& args() const { return args_; }

 private:
  TeachArgs args_;
  models::RobotModel robot_;
  models::Environment scene_;
  sim::World world_;
  models::Kinematics kinematics_;
  std::unique_ptr<servo::PoseStreamer> streamer_;
  Eigen::VectorXd q_platform_;
};

// The TaskPlanner's sheet check (with IK reachability).
tasks::SheetContext teachContext(const TeachArgs& args) {
  return system::checkedContext(args.robot_file, args.scene_file);
}

/// Checks `text` as a sheet; the diagnostics text when it has errors, else "".
std::string checkSheet(const std::string& text, const std::string& file,
                       const tasks::SheetContext& context) {
  const tasks::CommandRegistry registry = tasks::CommandRegistry::withBuiltins();
  const tasks::CommandTable t = tasks::buildCommandTable(text, file, registry, context);
  return t.ok() ? std::string() : t.diagnosticsText();
}

int record(const Teacher& teacher, const tasks::SheetContext& context) {
  const std::string line = teacher.moveP();
  if (const std::string why = checkSheet(line + "\n", "(taught line)", context); !why.empty()) {
    std::cerr << why << "the taught pose does not make a valid MoveP line; nothing recorded\n";
    return 1;
  }
  std::cout << line << "\n";
  const std::string& sheet = teacher.args().append;
  if (sheet.empty()) return 0;
  std::string text;
  if (std::filesystem::exists(sheet)) {
    std::ifstream in(sheet, std::ios::binary);
    if (!in) throw std::invalid_argument(sheet + ": cannot be read");
    text.assign(std::istreambuf_iterator<char>(in), {});
    if (!text.empty() && text.back() != '\n') text += '\n';
  }
  text += "# taught by linework tasks teach\n" + line + "\n";
  if (const std::string why = checkSheet(text, sheet, context); !why.empty()) {
    std::cerr << why << sheet
              << ": the sheet would not check with the taught line; left unchanged\n";
    return 2;
  }
  const std::string tmp = sheet + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out << text;
    out.flush();
    if (!out) throw std::runtime_error(tmp + ": cannot be written");
  }
  std::filesystem::rename(tmp, sheet);
  std::cerr << "appended to " << sheet << "\n";
  return 0;
}

int teach(const TeachArgs& args) {
  // Parse every jog before anything moves.
  std::vector<Jog> jogs;
  for (const auto& t : splitJogs(args.jog)) jogs.push_back(parseJog(t));
  if (!(args.velocity_cmps > 0 && args.velocity_cmps <= 100))
    throw std::invalid_argument("--velocity must be in (0, 100] cm/s");
  if (!(args.angular_velocity_degps > 0 && args.angular_velocity_degps <= 180))
    throw std::invalid_argument("--angular-velocity must be in (0, 180] deg/s");
  if (args.sampling_ms < 1 || args.sampling_ms > 1000)
    throw std::invalid_argument("--sampling must be in [1, 1000] ms");
  const tasks::SheetContext context = teachContext(args);
  Teacher teacher(args);
  std::cerr << "start: " << teacher.pose() << "\n";
  for (const Jog& j : jogs) {
    if (!teacher.jog(j)) return 1;
  }
  if (!jogs.empty()) std::cerr << "after " << jogs.size() << " jogs: " << teacher.pose() << "\n";
  if (!args.interactive) return record(teacher, context);

  std::cerr << "jog (e.g. z+1cm, rx-5deg), pose, record, quit\n";
  std::string line;
  int status = 0;
  while (std::cerr << "teach> " && std::getline(std::cin, line)) {
    line.erase(0, line.find_first_not_of(" \t"));
    line.erase(line.find_last_not_of(" \t\r") + 1);
    if (line.empty()) continue;
    if (line == "quit" || line == "exit") break;
    if (line == "pose") {
      std::cout << teacher.pose() << "\n";
      continue;
    }
    if (line == "record") {
      status = record(teacher, context);
      continue;
    }
    try {
      if (teacher.jog(parseJog(line))) std::cout << teacher.pose() << "\n";
    } catch (const std::invalid_argument& e) {
      std::cerr << e.what() << "\n";
    }
  }
  return status;
}

}  // namespace

void addTasksTeachCommand(CLI::App& tasks_cmd, CommandSet& commands) {
  auto args = std::make_shared<TeachArgs>();
  CLI::App* teach_cmd = tasks_cmd.add_subcommand(
      "teach", "Jog the simulated arm and record a MoveP line from the present pose");
  addRobotAndScene(teach_cmd, args->robot_file, args->scene_file);
  teach_cmd->add_option("--frame", args->frame, "Instruction frame of the MoveP line")
      ->capture_default_str();
  teach_cmd->add_option("--jog", args->jog, "Jogs, e.g. 'z+2cm,rx-5deg' (axes x y z rx ry rz)");
  teach_cmd->add_option("--jog-frame", args->jog_frame, "tool or base")->capture_default_str();
  teach_cmd->add_flag("--interactive", args->interactive, "Read jogs and words from stdin");
  teach_cmd->add_option("--velocity", args->velocity_cmps, "Jog and MoveP speed, cm/s")
      ->capture_default_str();
  teach_cmd
      ->add_option("--angular-velocity", args->angular_velocity_degps,
                   "Jog and MoveP angular speed, deg/s")
      ->capture_default_str();
  teach_cmd->add_option("--sampling", args->sampling_ms, "MoveP sampling time, ms")
      ->capture_default_str();
  teach_cmd->add_option("--append", args->append,
                        "Sheet to append the line to (only if the whole sheet still checks)");
  commands.add(teach_cmd, [args] { return teach(*args); });
}

}  // namespace linework::apps
