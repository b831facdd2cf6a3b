// Forward kinematics and Jacobians on orocos-kdl (KDL 1.5). KDL stays in this file.
//
// Each joint of robot.hpp becomes two KDL segments: a fixed one carrying
// T_parent_joint (named "<child>#origin") and one whose joint moves about or along
// the axis through its own origin, with an identity tip. That keeps the
// composition exactly T_parent_joint * motion(axis, q) without relying on how
// KDL's Joint(origin, axis) form places its origin. Named frames and sensor frames
// are fixed segments below their link. '#' cannot appear in a model name, so the
// helper segments never collide with one.
#include <algorithm>
#include <cmath>
#include <kdl/chain.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <kdl/jacobian.hpp>
#include <kdl/jntarray.hpp>
#include <kdl/tree.hpp>
#include <map>
#include <mutex>
#include <set>
#include <stdexcept>

#include <linework/models/kinematics.hpp>

namespace linework::models {

namespace {

KDL::Frame toKdl(const Eigen::Isometry3d& T) {
  const Eigen::Matrix3d& R = T.linear();
  return KDL::Frame(KDL::Rotation(R(0, 0), R(0, 1), R(0, 2), R(1, 0), R(1, 1), R(1, 2), R(2, 0),
                                  R(2, 1), R(2, 2)),
                    KDL::Vector(T.translation().x(), T.translation().y(), T.translation().z()));
}

Eigen::Isometry3d toEigen(const KDL::Frame& F) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) T.linear()(r, c) = F.M(r, c);
    T.translation()(r) = F.p(r);
  }
  return T;
}

/// Which entry of which q vector drives a chain joint.
struct QIndex {
  bool platform;  // false: arm
  int index;
};

struct FrameChain {
  KDL::Chain chain;
  std::vector<QIndex> q;  // one per chain joint (KDL's getNrOfJoints order)
};

FrameChain makeChain(const KDL::Tree& tree, const std::string& root, const std::string& tip,
                     const std::map<std::string, QIndex>& joint_index) {
  FrameChain fc;
  if (!tree.getChain(root, tip, fc.chain)) {
    throw std::logic_error("Kinematics: KDL found no chain " + root + " -> " + tip);
  }
  for (const KDL::Segment& seg : fc.chain.segments) {
    if (seg.getJoint().getType() == KDL::Joint::None) continue;
    fc.q.push_back(joint_index.at(seg.getJoint().getName()));
  }
  return fc;
}

}  // namespace

struct Kinematics::Impl {
  RobotModel model;
  KDL::Tree tree;
  std::vector<std::string> arm_names, platform_names;
  std::vector<std::string> frame_order;  // tree order from the root
  std::map<std::string, QIndex> joint_index;
  /// Chain root -> frame for every frame.
  std::map<std::string, FrameChain> from_root;
  /// Chain base -> frame for frames at or below the arm base.
  std::map<std::string, FrameChain> from_base;
  /// T_base_frame for frames rigidly attached to the base's body but not below it.
  std::map<std::string, Eigen::Isometry3d> rigid_to_base;
  /// Why fk() cannot answer for the other frames.
  std::map<std::string, std::string> moves_with_platform;
  /// KDL joints cache their last pose in mutable members, so two threads must not
  /// run solvers on the same chains at once.
  mutable std::mutex kdl_mutex;

  explicit Impl(const RobotModel& m) : model(m), tree(m.rootLink()) {
    validate(model);
    arm_names = model.armJointNames();
    platform_names = model.platformJointNames();
    for (size_t i = 0; i < arm_names.size(); ++i) {
      joint_index[arm_names[i]] = {false, static_cast<int>(i)};
    }
    for (size_t i = 0; i < platform_names.size(); ++i) {
      joint_index[platform_names[i]] = {true, static_cast<int>(i)};
    }

    // Links in tree order (parents before children), with the joint above each.
    const std::string& root = model.rootLink();
    std::map<std::string, std::vector<const JointSpec*>> below;
    std::map<std::string, const JointSpec*> parent_joint;
    for (const JointSpec* j : model.allJoints()) {
      below[j->parent_link].push_back(j);
      parent_joint[j->child_link] = j;
    }
    std::vector<std::string> links{root};
    for (size_t i = 0; i < links.size(); ++i) {
      for (const JointSpec* j : below[links[i]]) {
        links.push_back(j->child_link);
        if (j->movable()) {
          const std::string origin = j->child_link + "#origin";
          tree.addSegment(KDL::Segment(origin, KDL::Joint(j->name + "#origin", KDL::Joint::None),
                                       toKdl(j->T_parent_joint)),
                          j->parent_link);
          const KDL::Vector axis(j->axis.x(), j->axis.y(), j->axis.z());
          const auto type =
              j->type == JointType::revolute ? KDL::Joint::RotAxis : KDL::Joint::TransAxis;
          tree.addSegment(
              KDL::Segment(j->child_link, KDL::Joint(j->name, KDL::Vector::Zero(), axis, type),
                           KDL::Frame::Identity()),
              origin);
        } else {
          tree.addSegment(KDL::Segment(j->child_link, KDL::Joint(j->name, KDL::Joint::None),
                                       toKdl(j->T_parent_joint)),
                          j->parent_link);
        }
      }
    }
    // Fixed frames: named frames, then the sensor frames.
    std::vector<std::pair<std::string, std::string>> frame_link;  // frame, link
    const auto addFrame = [&](const std::string& name, const std::string& link,
                              const Eigen::Isometry3d& T_link_frame) {
      tree.addSegment(
          KDL::Segment(name, KDL::Joint(name + "#fixed", KDL::Joint::None), toKdl(T_link_frame)),
          link);
      frame_link.emplace_back(name, link);
    };
    for (const FrameSpec& f : model.frames) addFrame(f.name, f.link, f.T_link_frame);
    if (model.stereo) addFrame(model.stereo->frame, model.stereo->link, model.stereo->T_link_left);
    if (model.ft) addFrame(model.ft->frame, model.ft->link, model.ft->T_link_sensor);

    // Classify every frame relative to the arm base.
    const std::string& base = model.arm.base_link;
    const auto isAtOrBelow = [&](std::string link, const std::string& ancestor) {
      while (true) {
        if (link == ancestor) return true;
        const auto it = parent_joint.find(link);
        if (it == parent_joint.end()) return false;
        link = it->second->parent_link;
      }
    };
    // The body of the base: links joined to it by fixed joints only, up or down.
    std::set<std::string> base_body{base};
    for (bool grew = true; grew;) {
      grew = false;
      for (const JointSpec* j : model.allJoints()) {
        if (j->movable()) continue;
        const bool p = base_body.count(j->parent_link) > 0, c = base_body.count(j->child_link) > 0;
        if (p != c) {
          base_body.insert(p ? j->child_link : j->parent_link);
          grew = true;
        }
      }
    }
    // Every frame with the link it hangs on, in tree order: a link, then its frames.
    std::vector<std::pair<std::string, std::string>> all;
    for (const std::string& l : links) {
      all.emplace_back(l, l);
      for (const auto& fl : frame_link) {
        if (fl.second == l) all.push_back(fl);
      }
    }
    const FrameChain root_to_base = makeChain(tree, root, base, joint_index);
    for (const auto& [name, link] : all) {
      frame_order.push_back(name);
      from_root.emplace(name, makeChain(tree, root, name, joint_index));
      if (isAtOrBelow(link, base)) {
        from_base.emplace(name, makeChain(tree, base, name, joint_index));
      } else if (base_body.count(link)) {
        // Constant: any platform configuration gives the same T_base_frame; use 0.
        KDL::Frame F_root_base, F_root_frame;
        const FrameChain& to_frame = from_root.at(name);
        KDL::ChainFkSolverPos_recursive(root_to_base.chain)
            .JntToCart(KDL::JntArray(root_to_base.chain.getNrOfJoints()), F_root_base);
        KDL::ChainFkSolverPos_recursive(to_frame.chain)
            .JntToCart(KDL::JntArray(to_frame.chain.getNrOfJoints()), F_root_frame);
        rigid_to_base[name] = toEigen(F_root_base.Inverse() * F_root_frame);
      } else {
        moves_with_platform[name] = "frame '" + name +
                                    "' moves relative to the arm base with the platform "
                                    "joints; use fkWorld()";
      }
    }
  }

  void checkQ(const Eigen::VectorXd& q, const std::vector<std::string>& names,
              const std::string& what, const std::string& fn) const {
    if (q.size() != static_cast<Eigen::Index>(names.size())) {
      std::string list;
      for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
      throw std::invalid_argument(fn + ": " + what + " has " + std::to_string(q.size()) +
                                  " entries; robot '" + model.name + "' has " +
                                  std::to_string(names.size()) + " (" + list + ")");
    }
    for (Eigen::Index i = 0; i < q.size(); ++i) {
      if (!std::isfinite(q[i])) {
        throw std::invalid_argument(fn + ": " + what + "[" + std::to_string(i) + "] (" +
                                    names[static_cast<size_t>(i)] + ") is not finite");
      }
    }
  }

  void checkFrame(const std::string& frame, const std::string& fn) const {
    if (from_root.count(frame)) return;
    std::string list;
    for (const auto& n : frame_order) list += (list.empty() ? "" : ", ") + n;
    throw std::invalid_argument(fn + ": unknown frame '" + frame + "' (known: " + list + ")");
  }

  static KDL::JntArray jointsOf(const FrameChain& fc, const Eigen::VectorXd* q_platform,
                                const Eigen::VectorXd& q_arm) {
    KDL::JntArray q(fc.chain.getNrOfJoints());
    for (size_t i = 0; i < fc.q.size(); ++i) {
      q(i) = fc.q[i].platform ? (*q_platform)[fc.q[i].index] : q_arm[fc.q[i].index];
    }
    return q;
  }

  Eigen::Isometry3d fkChain(const FrameChain& fc, const Eigen::VectorXd* q_platform,
                            const Eigen::VectorXd& q_arm) const {
    KDL::Frame F;
    const std::lock_guard<std::mutex> lock(kdl_mutex);
    KDL::ChainFkSolverPos_recursive solver(fc.chain);
    if (solver.JntToCart(jointsOf(fc, q_platform, q_arm), F) < 0) {
      throw std::logic_error("Kinematics: KDL forward kinematics failed");
    }
    return toEigen(F);
  }
};

Kinematics::Kinematics(const RobotModel& model) : impl_(std::make_unique<Impl>(model)) {}
Kinematics::~Kinematics() = default;
Kinematics::Kinematics(const Kinematics& other) : impl_(std::make_unique<Impl>(other.model())) {}
Kinematics& Kinematics::operator=(const Kinematics& other) {
  if (this != &other) impl_ = std::make_unique<Impl>(other.model());
  return *this;
}
Kinematics::Kinematics(Kinematics&&) noexcept = default;
Kinematics& Kinematics::operator=(Kinematics&&) noexcept = default;

const RobotModel& Kinematics::model() const { return impl_->model; }
int Kinematics::armDof() const { return static_cast<int>(impl_->arm_names.size()); }
int Kinematics::platformDof() const { return static_cast<int>(impl_->platform_names.size()); }
const std::vector<std::string>& Kinematics::armJointNames() const { return impl_->arm_names; }
const std::vector<std::string>& Kinematics::platformJointNames() const {
  return impl_->platform_names;
}
std::vector<std::string> Kinematics::frameNames() const { return impl_->frame_order; }
bool Kinematics::hasFrame(const std::string& frame) const {
  return impl_->from_root.count(frame) > 0;
}

namespace {
Eigen::VectorXd positions(const JointState& state, const std::vector<std::string>& names) {
  Eigen::VectorXd q = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(names.size()));
  for (size_t i = 0; i < names.size(); ++i) {
    const auto it = state.positions.find(names[i]);
    if (it != state.positions.end()) q[static_cast<Eigen::Index>(i)] = it->second;
  }
  return q;
}
}  // namespace

Eigen::VectorXd Kinematics::armPositions(const JointState& state) const {
  return positions(state, impl_->arm_names);
}
Eigen::VectorXd Kinematics::platformPositions(const JointState& state) const {
  return positions(state, impl_->platform_names);
}

Eigen::Isometry3d Kinematics::fk(const Eigen::VectorXd& q_arm, const std::string& frame) const {
  impl_->checkFrame(frame, "fk");
  impl_->checkQ(q_arm, impl_->arm_names, "q_arm", "fk");
  if (const auto it = impl_->from_base.find(frame); it != impl_->from_base.end()) {
    return impl_->fkChain(it->second, nullptr, q_arm);
  }
  if (const auto it = impl_->rigid_to_base.find(frame); it != impl_->rigid_to_base.end()) {
    return it->second;
  }
  throw std::invalid_argument("fk: " + impl_->moves_with_platform.at(frame));
}

Eigen::Isometry3d Kinematics::worldBase(const Eigen::VectorXd& q_platform) const {
  impl_->checkQ(q_platform, impl_->platform_names, "q_platform", "worldBase");
  const Eigen::VectorXd no_arm = Eigen::VectorXd::Zero(armDof());
  return impl_->model.platform.T_world_vehicle *
         impl_->fkChain(impl_->from_root.at(impl_->model.arm.base_link), &q_platform, no_arm);
}

Eigen::Isometry3d Kinematics::fkWorld(const Eigen::VectorXd& q_platform,
                                      const Eigen::VectorXd& q_arm,
                                      const std::string& frame) const {
  impl_->checkFrame(frame, "fkWorld");
  impl_->checkQ(q_platform, impl_->platform_names, "q_platform", "fkWorld");
  impl_->checkQ(q_arm, impl_->arm_names, "q_arm", "fkWorld");
  return impl_->model.platform.T_world_vehicle *
         impl_->fkChain(impl_->from_root.at(frame), &q_platform, q_arm);
}

Eigen::Isometry3d Kinematics::fkWorld(const JointState& state, const std::string& frame) const {
  return fkWorld(platformPositions(state), armPositions(state), frame);
}

Eigen::Matrix<double, 6, Eigen::Dynamic> Kinematics::jacobian(const Eigen::VectorXd& q_arm,
                                                              const std::string& frame) const {
  impl_->checkFrame(frame, "jacobian");
  impl_->checkQ(q_arm, impl_->arm_names, "q_arm", "jacobian");
  Eigen::Matrix<double, 6, Eigen::Dynamic> J =
      Eigen::Matrix<double, 6, Eigen::Dynamic>::Zero(6, armDof());
  if (impl_->rigid_to_base.count(frame)) return J;
  const auto it = impl_->from_base.find(frame);
  if (it == impl_->from_base.end()) {
    throw std::invalid_argument("jacobian: " + impl_->moves_with_platform.at(frame));
  }
  const FrameChain& fc = it->second;
  if (fc.q.empty()) return J;
  KDL::Jacobian jac(fc.chain.getNrOfJoints());
  KDL::ChainJntToJacSolver solver(fc.chain);
  const std::lock_guard<std::mutex> lock(impl_->kdl_mutex);
  if (solver.JntToJac(Impl::jointsOf(fc, nullptr, q_arm), jac) < 0) {
    throw std::logic_error("Kinematics: KDL Jacobian failed");
  }
  // KDL: column i is the twist of the chain tip for unit qdot_i, reference point the
  // tip origin, expressed in the chain root (the base): rows vx vy vz wx wy wz.
  for (size_t i = 0; i < fc.q.size(); ++i)
    J.col(fc.q[i].index) = jac.data.col(static_cast<Eigen::Index>(i));
  return J;
}

}  // namespace linework::models
