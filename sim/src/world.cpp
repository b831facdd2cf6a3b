// The MuJoCo world: loading (from the DBs through mjcf_builder, or from MJCF), stepping
// with the joint servos, and the ground-truth queries.
#include <mujoco/mujoco.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <mutex>
#include <optional>
#include <sstream>
#include <stdexcept>

#include <linework/models/errors.hpp>
#include <linework/sim/world.hpp>

#include "mjcf_builder.hpp"
#include "world_impl.hpp"

namespace linework::sim {
namespace {

// MuJoCo 2.2's XML parser keeps global state (the "last XML" it can save): one load at a
// time.
std::mutex g_load_mutex;

struct ModelDeleter {
  void operator()(mjModel* m) const {
    if (m) mj_deleteModel(m);
  }
};
using ModelPtr = std::unique_ptr<mjModel, ModelDeleter>;

ModelPtr loadText(const std::string& text) {
  // The text goes into MuJoCo's virtual file system under a fixed name (mjVFS is ~2 MB:
  // on the heap).
  static const char* kName = "linework_world.xml";
  auto vfs = std::make_unique<mjVFS>();
  char error[1024] = "";
  std::lock_guard<std::mutex> lock(g_load_mutex);
  mj_defaultVFS(vfs.get());
  if (mj_makeEmptyFileVFS(vfs.get(), kName, int(text.size())) != 0) {
    throw std::invalid_argument("World: the MJCF text does not fit MuJoCo's virtual file system");
  }
  const int index = mj_findFileVFS(vfs.get(), kName);
  std::memcpy(vfs->filedata[index], text.data(), text.size());
  ModelPtr model(mj_loadXML(kName, vfs.get(), error, sizeof error));
  mj_deleteVFS(vfs.get());
  if (!model)
    throw std::invalid_argument(std::string("World: MuJoCo cannot load the MJCF: ") + error);
  return model;
}

ModelPtr loadFile(const std::string& path) {
  char error[1024] = "";
  std::lock_guard<std::mutex> lock(g_load_mutex);
  ModelPtr model(mj_loadXML(path.c_str(), nullptr, error, sizeof error));
  if (!model) {
    throw std::invalid_argument("World: MuJoCo cannot load '" + path + "': " + error);
  }
  return model;
}

std::string customText(const mjModel* m, const std::string& name) {
  const int id = mj_name2id(m, mjOBJ_TEXT, name.c_str());
  if (id < 0) return {};
  return std::string(m->text_data + m->text_adr[id]);
}

std::optional<double> customNumeric(const mjModel* m, const std::string& name) {
  const int id = mj_name2id(m, mjOBJ_NUMERIC, name.c_str());
  if (id < 0 || m->numeric_size[id] < 1) return std::nullopt;
  return m->numeric_data[m->numeric_adr[id]];
}

std::vector<std::string> words(const std::string& text) {
  std::istringstream in(text);
  std::vector<std::string> out;
  for (std::string w; in >> w;) out.push_back(w);
  return out;
}

/// The servo of a joint as build() writes it (see mjcf_builder.hpp).
detail::JointServo servoOf(const mjModel* m, const std::string& name) {
  const std::string where = "World: joint '" + name + "' of the <custom> joint list: ";
  detail::JointServo j;
  j.name = name;
  const int jid = mj_name2id(m, mjOBJ_JOINT, name.c_str());
  if (jid < 0) throw std::invalid_argument(where + "no such joint");
  if (m->jnt_type[jid] != mjJNT_HINGE && m->jnt_type[jid] != mjJNT_SLIDE) {
    throw std::invalid_argument(where + "must be a hinge or slide joint");
  }
  j.revolute = m->jnt_type[jid] == mjJNT_HINGE;
  j.qpos_adr = m->jnt_qposadr[jid];
  j.dof_adr = m->jnt_dofadr[jid];
  const std::string actuator = "servo:" + name;
  j.actuator = mj_name2id(m, mjOBJ_ACTUATOR, actuator.c_str());
  const int a = j.actuator;
  if (a < 0 || m->actuator_trntype[a] != mjTRN_JOINT || m->actuator_trnid[2 * a] != jid ||
      m->actuator_gaintype[a] != mjGAIN_FIXED || m->actuator_biastype[a] != mjBIAS_AFFINE ||
      m->actuator_gear[6 * a] != 1.0) {
    throw std::invalid_argument(where + "needs a <general> actuator '" + actuator +
                                "' on it with gaintype fixed, biastype affine and gear 1");
  }
  j.kp = m->actuator_gainprm[a * mjNGAIN];
  j.kv = -m->actuator_biasprm[a * mjNBIAS + 2];
  constexpr double inf = std::numeric_limits<double>::infinity();
  j.effort_limit = m->actuator_forcelimited[a]
                       ? std::min(-m->actuator_forcerange[2 * a], m->actuator_forcerange[2 * a + 1])
                       : inf;
  j.lower = m->jnt_limited[jid] ? m->jnt_range[2 * jid] : -inf;
  j.upper = m->jnt_limited[jid] ? m->jnt_range[2 * jid + 1] : inf;
  j.velocity_limit = customNumeric(m, "linework:velocity_limit:" + name).value_or(inf);
  if (!(j.velocity_limit > 0)) throw std::invalid_argument(where + "velocity limit must be > 0");
  return j;
}

}  // namespace

std::string WorldOptions::validate() const {
  if (!std::isfinite(timestep_s) || !(timestep_s > 0) || timestep_s > detail::kMaxTimestep_s) {
    return "WorldOptions: timestep_s must be in (0, " + std::to_string(detail::kMaxTimestep_s) +
           "] s (the contact time constant is " + std::to_string(detail::kContactTimeConstant_s) +
           " s and needs two steps), got " + std::to_string(timestep_s);
  }
  if (!std::isfinite(gravity_mps2) || gravity_mps2 < 0) {
    return "WorldOptions: gravity_mps2 must be finite and >= 0";
  }
  if (!ft_bias.allFinite()) return "WorldOptions: ft_bias must be finite";
  if (!std::isfinite(ft_noise_force_N) || ft_noise_force_N < 0 ||
      !std::isfinite(ft_noise_torque_Nm) || ft_noise_torque_Nm < 0) {
    return "WorldOptions: the F/T noise standard deviations must be finite and >= 0";
  }
  return {};
}

World::World(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
World::~World() = default;
World::World(World&&) noexcept = default;
World& World::operator=(World&&) noexcept = default;

namespace {

std::unique_ptr<World::Impl> makeImpl(ModelPtr model, std::string mjcf,
                                      const WorldOptions& options) {
  auto impl = std::make_unique<World::Impl>();
  impl->mjcf = std::move(mjcf);
  impl->options = options;
  impl->model = model.release();
  mjModel* m = impl->model;
  // The options that WorldOptions owns override the MJCF's (a plain scene has its own).
  m->opt.timestep = options.timestep_s;
  m->opt.gravity[0] = 0;
  m->opt.gravity[1] = 0;
  m->opt.gravity[2] = -options.gravity_mps2;
  impl->data = mj_makeData(m);
  if (!impl->data) throw std::runtime_error("World: MuJoCo could not allocate its data");
  mjData* d = impl->data;

  // Frames: every named body and site, except the generated helpers whose names have a
  // ':' (collision parts; DB names cannot contain one).
  auto frameName = [](const char* name) { return name && *name && !std::strchr(name, ':'); };
  for (int i = 1; i < m->nbody; ++i) {
    const char* name = mj_id2name(m, mjOBJ_BODY, i);
    if (frameName(name)) impl->body_of_frame[name] = i;
  }
  for (int i = 0; i < m->nsite; ++i) {
    const char* name = mj_id2name(m, mjOBJ_SITE, i);
    if (frameName(name)) impl->site_of_frame[name] = i;
  }

  auto group = [&](const char* key, const char* device) {
    std::vector<detail::JointServo> joints;
    for (const std::string& name : words(customText(m, key))) joints.push_back(servoOf(m, name));
    return std::make_unique<detail::SimJointGroup>(device, std::move(joints), m, d);
  };
  impl->arm = group("linework:arm_joints", "arm");
  impl->platform = group("linework:platform_joints", "platform");

  auto sensorAdr = [&](const char* name, int type) {
    const int id = mj_name2id(m, mjOBJ_SENSOR, name);
    if (id < 0) return -1;
    if (m->sensor_type[id] != type || m->sensor_dim[id] != 3) {
      throw std::invalid_argument(std::string("World: sensor '") + name + "' must be a " +
                                  (type == mjSENS_FORCE ? "force" : "torque") + " sensor");
    }
    return m->sensor_adr[id];
  };
  impl->ft = std::make_unique<detail::SimForceTorque>(
      d, sensorAdr("ft:force", mjSENS_FORCE), sensorAdr("ft:torque", mjSENS_TORQUE),
      options.ft_bias, options.ft_noise_force_N, options.ft_noise_torque_Nm, options.seed);

  const std::vector<std::string> bolt = words(customText(m, "linework:bolt"));
  if (!bolt.empty()) {
    impl->bolt_body = mj_name2id(m, mjOBJ_BODY, bolt[0].c_str());
    if (impl->bolt_body < 0) {
      throw std::invalid_argument("World: the <custom> bolt body '" + bolt[0] + "' does not exist");
    }
    if (bolt.size() > 1) impl->bolt_tip_site = mj_name2id(m, mjOBJ_SITE, bolt[1].c_str());
  }
  impl->initial_key = mj_name2id(m, mjOBJ_KEY, "linework:initial");
  return impl;
}

}  // namespace

World World::fromMjcf(const std::string& mjcf, const WorldOptions& options) {
  if (const std::string why = options.validate(); !why.empty()) throw std::invalid_argument(why);
  World world(makeImpl(loadText(mjcf), mjcf, options));
  world.reset();
  return world;
}

World World::fromMjcfFile(const std::string& path, const WorldOptions& options) {
  if (const std::string why = options.validate(); !why.empty()) throw std::invalid_argument(why);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::invalid_argument("World: cannot read '" + path + "'");
  std::ostringstream text;
  text << in.rdbuf();
  World world(makeImpl(loadFile(path), text.str(), options));
  world.reset();
  return world;
}

World World::build(const models::RobotModel& robot, const models::Environment& environment,
                   const WorldOptions& options) {
  if (const std::string why = options.validate(); !why.empty()) {
    throw std::invalid_argument("World::build: " + why);
  }
  try {
    models::validate(robot);
  } catch (const models::ParseError& e) {
    throw std::invalid_argument(std::string("World::build: the robot model is invalid: ") +
                                e.what());
  }
  auto generate = [&](const std::map<std::string, detail::ServoGains>& gains) {
    try {
      return detail::buildMjcf(robot, environment, options, gains);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(std::string("World::build: ") + e.what());
    }
  };
  // Two passes: the servo gains follow the joint-space inertia at the initial state
  // (kp = M_ii omega^2, see mjcf_builder.hpp), which MuJoCo computes from the first model.
  std::map<std::string, detail::ServoGains> gains;
  {
    const World probe = fromMjcf(generate({}), options);
    const mjModel* m = probe.impl_->model;
    const mjData* d = probe.impl_->data;
    for (const auto* group : {probe.impl_->platform.get(), probe.impl_->arm.get()}) {
      const bool platform = group == probe.impl_->platform.get();
      for (const detail::JointServo& j : group->joints()) {
        const double inertia = d->qM[m->dof_Madr[j.dof_adr]];
        gains[j.name] = detail::servoGains(*robot.findJoint(j.name), inertia, platform);
      }
    }
  }
  return fromMjcf(generate(gains), options);
}

const std::string& World::mjcf() const { return impl_->mjcf; }

void World::writeMjcf(const std::string& path) const {
  std::ofstream out(path, std::ios::binary);
  out << impl_->mjcf;
  out.close();
  if (!out) throw std::runtime_error("World::writeMjcf: cannot write '" + path + "'");
}

double World::time_s() const { return impl_->data->time; }

void World::reset() {
  Impl& im = *impl_;
  const mjModel* m = im.model;
  mjData* d = im.data;
  if (im.initial_key >= 0) {
    mj_resetDataKeyframe(m, d, im.initial_key);
  } else {
    mj_resetData(m, d);
  }
  im.arm->holdPresentPosition();
  im.platform->holdPresentPosition();
  // Start in equilibrium: the servos' references at the present positions and the
  // gravity feed-forward evaluated there, so that qacc = 0 and the F/T sensor reads the
  // tool's weight from t = 0.
  mj_forward(m, d);
  im.arm->applyServo(0.0);
  im.platform->applyServo(0.0);
  mj_forward(m, d);
  im.ft->reseed(im.options.seed);
  im.warning_count = d->warning[mjWARN_BADQACC].number + d->warning[mjWARN_CONTACTFULL].number +
                     d->warning[mjWARN_CNSTRFULL].number;
}

void World::step(int n) {
  Impl& im = *impl_;
  const mjModel* m = im.model;
  mjData* d = im.data;
  const double dt = m->opt.timestep;
  for (int i = 0; i < n; ++i) {
    mj_step1(m, d);  // positions, velocities, contacts, bias forces at the present state
    im.arm->applyServo(dt);
    im.platform->applyServo(dt);
    mj_step2(m, d);  // actuation, constraint forces, acceleration sensors, integration
    const int warnings = d->warning[mjWARN_BADQACC].number + d->warning[mjWARN_CONTACTFULL].number +
                         d->warning[mjWARN_CNSTRFULL].number;
    if (warnings != im.warning_count) {
      // MuJoCo reset the state after a non-finite acceleration, or dropped contacts: report
      // it, do not hide it.
      im.warning_count = warnings;
      const std::string why =
          d->warning[mjWARN_BADQACC].number > 0
              ? "the simulation diverged (non-finite acceleration) at t = " +
                    std::to_string(d->time) + " s; reset() the world"
              : "the simulation dropped contacts (more than nconmax/njmax) at t = " +
                    std::to_string(d->time) + " s; reset() the world";
      im.arm->setFault(why);
      im.platform->setFault(why);
      im.ft->setFault(why);
    }
  }
  // Kinematics of the integrated state, so that poses (and the renderer) see the present
  // qpos; contacts and sensors stay those of the last solved step.
  mj_kinematics(m, d);
  mj_comPos(m, d);
  mj_camlight(m, d);
}

models::Arm& World::arm() { return *impl_->arm; }
models::Arm& World::platform() { return *impl_->platform; }
models::ForceTorqueSensor& World::forceTorque() { return *impl_->ft; }

Eigen::Isometry3d World::trueWorldPose(const std::string& frame) const {
  const Impl& im = *impl_;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  if (frame == "world") return T;
  if (auto it = im.site_of_frame.find(frame); it != im.site_of_frame.end()) {
    const int i = it->second;
    T.linear() =
        Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(im.data->site_xmat + 9 * i);
    T.translation() = Eigen::Map<const Eigen::Vector3d>(im.data->site_xpos + 3 * i);
    return T;
  }
  if (auto it = im.body_of_frame.find(frame); it != im.body_of_frame.end()) {
    const int i = it->second;
    const mjtNum* q = im.data->xquat + 4 * i;
    T.linear() = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized().toRotationMatrix();
    T.translation() = Eigen::Map<const Eigen::Vector3d>(im.data->xpos + 3 * i);
    return T;
  }
  throw std::out_of_range("World::trueWorldPose: unknown frame '" + frame + "'");
}

std::vector<BoltContact> World::trueBoltContacts() const {
  const Impl& im = *impl_;
  const mjModel* m = im.model;
  const mjData* d = im.data;
  std::vector<BoltContact> out;
  if (im.bolt_body < 0) return out;
  for (int i = 0; i < d->ncon; ++i) {
    const mjContact& c = d->contact[i];
    const int b1 = m->geom_bodyid[c.geom1], b2 = m->geom_bodyid[c.geom2];
    if ((b1 != im.bolt_body && b2 != im.bolt_body) || c.efc_address < 0) continue;
    // mj_contactForce gives the force in the contact frame (rows of c.frame: normal,
    // tangents); the normal points from geom1 to geom2 and a positive normal force
    // pushes geom2 along it, so the force on the bolt is +f when it is geom2, -f else.
    mjtNum f[6];
    mj_contactForce(m, d, i, f);
    const double sign = b2 == im.bolt_body ? 1.0 : -1.0;
    const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> frame(c.frame);
    BoltContact bc;
    const char* other = mj_id2name(m, mjOBJ_BODY, sign > 0 ? b1 : b2);
    bc.object = other ? other : "world";
    bc.position_world_m = Eigen::Map<const Eigen::Vector3d>(c.pos);
    bc.normal_world = sign * frame.row(0).transpose();
    bc.penetration_m = -c.dist;
    bc.force_world_N = sign * (frame.transpose() * Eigen::Vector3d(f[0], f[1], f[2]));
    out.push_back(bc);
  }
  return out;
}

models::Wrench World::trueBoltContactWrench() const {
  const Impl& im = *impl_;
  models::Wrench w;
  w.stamp_s = im.data->time;
  if (im.bolt_body < 0) return w;
  const Eigen::Vector3d p_ref =
      im.bolt_tip_site >= 0
          ? Eigen::Vector3d(
                Eigen::Map<const Eigen::Vector3d>(im.data->site_xpos + 3 * im.bolt_tip_site))
          : Eigen::Vector3d(Eigen::Map<const Eigen::Vector3d>(im.data->xpos + 3 * im.bolt_body));
  for (const BoltContact& c : trueBoltContacts()) {
    w.force_N += c.force_world_N;
    w.torque_Nm += (c.position_world_m - p_ref).cross(c.force_world_N);
  }
  return w;
}

}  // namespace linework::sim
