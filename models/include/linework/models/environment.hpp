// Environment DB: the work objects around the robot (pole, crossarm, insulators...),
// their poses, shapes and named features (holes, points, edges), read from and written
// to a YAML text file (DESIGN.md section 5; the paper's "Environment database").
//
// Frames. Every object has a pose T_parent_obj in its parent (another object, or the
// world when `parent` is "world" or absent). World poses compose along the chain:
//   T_world_obj = T_world_p1 * T_p1_p2 * ... * T_pn_obj.
// Every feature has a pose T_obj_feature in its object, so
//   T_world_feature = T_world_obj * T_obj_feature.
// - hole:  origin at the centre of the entry circle, z along the hole axis pointing
//          into the material (the direction a bolt is inserted), x and y in the entry
//          plane. diameter_m, and depth_m measured along +z (the full material thickness
//          for a through-hole).
// - point: origin at the point (orientation free, usually identity).
// - edge:  origin at the first end, x along the edge, length_m to the second end.
//          The YAML gives the two ends (from_m, to_m) in the object frame instead.
//
// File format (all lengths in metres, angles in degrees; unknown keys are errors):
//
//   format: linework-environment-db       # required, with version: 1
//   version: 1
//   name: pole_crossarm                    # optional
//   description: free text                 # optional, kept on write
//   T_world_robot_base: {xyz: [0, 0, 0], rpy_deg: [0, 0, 0]}   # optional: where the
//                                          # robot arm's base frame is assumed to be
//   objects:
//     - name: CrossArm                     # unique among objects and features
//       parent: Pole                       # an object above in any order, or world
//       pose: {xyz: [x, y, z], rpy_deg: [r, p, y]}   # T_parent_obj (or quat_wxyz)
//       mesh: {file: crossarm.obj}         # .obj, .stl or .cao beside the DB file, or
//       mesh: {primitive: box, size_m: [x, y, z], drill_holes: true, segments: 32}
//       mesh: {primitive: cylinder, radius_m: r, length_m: l, top_radius_m: r2, segments: 32}
//       tracker_model: crossarm.cao        # optional ViSP model for the tracker
//       colour_rgb: [0.6, 0.6, 0.6]        # optional, each in [0, 1]
//       note: free text                    # optional, kept on write
//       features:
//         - {name: Hole_X, type: hole, pose: {...}, diameter_m: 0.018, depth_m: 0.075}
//         - {name: P, type: point, pose: {xyz: [...]}}
//         - {name: E, type: edge, from_m: [...], to_m: [...]}
//
// Primitives (in the object frame): `box` is centred on the origin with its edges
// along the axes; with `drill_holes: true` every hole feature of the object is cut
// through it: each hole's axis must be within 10 degrees of a box axis, its origin
// within 10 mm of the entry face and its depth_m equal to the box extent along that
// axis; the mesh hole runs along the box axis through the point where the hole's axis
// meets the entry face (so a hole updated from a measurement stays drillable).
// `cylinder` stands on the origin: its axis is +z, radius_m at z = 0 and top_radius_m
// (default radius_m; a truncated cone otherwise) at z = length_m. `segments` is the
// number of flat sides of round surfaces (default 32; a multiple of 4 for drilled
// holes).
//
// Validation on load: required keys, numbers, positive dimensions, unique names,
// parents that exist, no parent cycles, mesh and tracker files that exist, drillable
// holes. Every error is a ParseError whose what() is "file:line:column: message".
#pragma once

#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

#include <linework/models/errors.hpp>
#include <linework/models/mesh.hpp>

namespace linework::models {

enum class FeatureType { Hole, Point, Edge };

/// "hole", "point", "edge".
std::string toString(FeatureType type);

struct Feature {
  std::string name;
  FeatureType type = FeatureType::Point;
  Eigen::Isometry3d T_obj_feature = Eigen::Isometry3d::Identity();
  double diameter_m = 0.0;  ///< Hole only.
  double depth_m = 0.0;     ///< Hole only, along the feature's +z.
  double length_m = 0.0;    ///< Edge only, along the feature's +x.
  std::string note;
  SourceLocation defined_at;  ///< Where the DB file defines it (empty when built in code).
};

/// What the DB says about an object's shape.
struct ObjectShape {
  enum class Kind { None, File, Box, Cylinder };
  Kind kind = Kind::None;
  std::string file;  ///< Kind::File: absolute or as-resolved path of the mesh file.
  Eigen::Vector3d size_m = Eigen::Vector3d::Zero();  ///< Box.
  bool drill_holes = false;   ///< Box: cut the object's hole features through it.
  double radius_m = 0.0;      ///< Cylinder, at z = 0.
  double top_radius_m = 0.0;  ///< Cylinder, at z = length_m.
  double length_m = 0.0;      ///< Cylinder.
  int segments = 32;          ///< Round surfaces (cylinder sides, holes).
  SourceLocation defined_at;  ///< Where the DB file gives the mesh.
};

struct Object {
  std::string name;
  std::string parent;  ///< Name of the parent object; empty for the world.
  Eigen::Isometry3d T_parent_obj = Eigen::Isometry3d::Identity();
  ObjectShape shape;
  std::string tracker_model;  ///< Path of a ViSP .cao file; empty when none is given.
  std::optional<Eigen::Vector3d> colour_rgb;
  std::vector<Feature> features;
  std::string note;
  SourceLocation defined_at;         ///< The object's entry in the DB file.
  SourceLocation parent_defined_at;  ///< Its `parent` value (empty when absent).
};

class Environment {
 public:
  /// Reads and validates a DB file (see the format above). Paths inside it are
  /// resolved against the file's folder. Throws ParseError "file:line:col: message".
  static Environment load(const std::string& path);
  /// Same on in-memory text; `name` is used as the file name in messages and relative
  /// paths are resolved against its folder.
  static Environment parse(const std::string& yaml_text, const std::string& name);
  /// Validates objects built in code (same rules as load; locations are empty unless
  /// the objects carry defined_at). Throws ParseError.
  static Environment fromObjects(
      std::vector<Object> objects,
      const Eigen::Isometry3d& T_world_robot_base = Eigen::Isometry3d::Identity());

  /// The DB as YAML text in the format load() reads: header comment, block style, one
  /// flow map per pose, numbers at full precision. Mesh and tracker paths are written
  /// relative to the folder of `target_file` (absolute when that is not possible).
  std::string toYaml(const std::string& target_file) const;
  /// Writes toYaml(path) to path. Throws std::runtime_error when it cannot.
  void save(const std::string& path) const;

  const std::string& name() const { return name_; }
  const std::string& description() const { return description_; }
  const std::string& sourceFile() const { return source_file_; }
  const std::vector<Object>& objects() const { return objects_; }
  const Eigen::Isometry3d& T_world_robot_base() const { return T_world_robot_base_; }

  /// nullptr when there is no object of that name.
  const Object* findObject(const std::string& name) const;
  /// nullptr when there is no feature of that name; `owner` receives its object.
  const Feature* findFeature(const std::string& name, const Object** owner = nullptr) const;
  /// True for "world" and for any object or feature name.
  bool hasFrame(const std::string& name) const;

  /// T_world_x of an object or feature ("world" gives the identity). Throws
  /// std::out_of_range naming the unknown frame.
  Eigen::Isometry3d worldPose(const std::string& name) const;
  /// T_a_b = inverse(T_world_a) * T_world_b between any two frames.
  Eigen::Isometry3d relativePose(const std::string& frame_a, const std::string& frame_b) const;

  /// Update from a tracked pose: sets the object's T_parent_obj (or the feature's
  /// T_obj_feature) so that worldPose(name) == T_world_x; i.e.
  ///   T_parent_obj = inverse(T_world_parent) * T_world_x.
  /// Children and features are stored relative to it and follow. Throws
  /// std::out_of_range for an unknown name, std::invalid_argument for "world" and for
  /// a hole of a drilled box that would no longer be drillable (more than 10 degrees
  /// off its axis or 10 mm off its face: update the object instead); the DB is then
  /// left unchanged.
  void setWorldPose(const std::string& name, const Eigen::Isometry3d& T_world_x);
  /// Sets an object's pose in its parent directly.
  void setPoseInParent(const std::string& object, const Eigen::Isometry3d& T_parent_obj);

  /// The object's triangle mesh in its own frame: the primitive built by the mesh
  /// builders (drilled box, cylinder), or the mesh file read (.obj/.stl through
  /// assimp, .cao by readCao). Colour from colour_rgb. Empty mesh for Kind::None.
  Mesh mesh(const Object& object) const;
  /// The ViSP tracker model for the object: the tracker_model file when given, else
  /// generateTrackerModel(object).
  CaoModel trackerModel(const Object& object) const;
  /// Generated from the shape: caoBox (with a circle at both ends of every drilled
  /// hole), caoFrustum, or toCao(mesh) for mesh files.
  CaoModel generateTrackerModel(const Object& object) const;
  /// The BoxHole list that a drilled box cuts (hole features converted to the box's
  /// axes). Throws ParseError at the feature when a hole cannot be drilled.
  std::vector<BoxHole> drilledHoles(const Object& object) const;

 private:
  void validate();
  const Object& objectOrThrow(const std::string& name) const;
  std::string name_;
  std::string description_;
  std::string source_file_;
  Eigen::Isometry3d T_world_robot_base_ = Eigen::Isometry3d::Identity();
  std::vector<Object> objects_;
};

/// A readable multi-line summary: the DB name and file, the robot base, then the
/// object tree (indented under parents), each object with its parent, shape and world
/// pose (position in mm, roll-pitch-yaw in deg), each feature with its world position
/// in mm (holes: axis direction in world, diameter and depth in mm; edges: length).
std::string describe(const Environment& environment);

}  // namespace linework::models
