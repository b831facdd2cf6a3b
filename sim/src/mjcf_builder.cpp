// MJCF generation from the Robot DB and the Environment DB. The modelling choices (contact
// parameters, servo gains, hole rings, bolt tip) are stated in mjcf_builder.hpp.
#include "mjcf_builder.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <set>
#include <sstream>
#include <stdexcept>

#include <linework/models/errors.hpp>
#include <linework/models/markup_text.hpp>
#include <linework/models/pose.hpp>

namespace linework::sim::detail {
namespace {

// ---------------------------------------------------------------------------------------
// Text helpers. Numbers are written with 17 significant digits: MuJoCo reads them back to
// the same double, so the simulated frames equal the DB's to the last bit of the input.

std::string num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::string vec(const Eigen::Vector3d& v) {
  return num(v.x()) + " " + num(v.y()) + " " + num(v.z());
}

std::string attr(const char* key, const std::string& value) {
  return std::string(" ") + key + "=\"" + models::escapeMarkup(value) + "\"";
}

/// pos="..." quat="w x y z" of a pose.
std::string poseAttrs(const Eigen::Isometry3d& T) {
  Eigen::Quaterniond q(T.linear());
  q.normalize();
  if (q.w() < 0) q.coeffs() = -q.coeffs();  // the same rotation; a stable text
  return attr("pos", vec(T.translation())) +
         attr("quat", num(q.w()) + " " + num(q.x()) + " " + num(q.y()) + " " + num(q.z()));
}

std::string rgba(const Eigen::Vector4d& c) {
  return num(c[0]) + " " + num(c[1]) + " " + num(c[2]) + " " + num(c[3]);
}

std::string meshAsset(const std::string& name, const models::Mesh& mesh, bool with_faces) {
  std::ostringstream s;
  s << "    <mesh" << attr("name", name) << " vertex=\"";
  for (std::size_t i = 0; i < mesh.vertices_m.size(); ++i) {
    s << (i ? " " : "") << vec(mesh.vertices_m[i]);
  }
  s << "\"";
  if (with_faces) {
    s << " face=\"";
    for (std::size_t i = 0; i < mesh.triangles.size(); ++i) {
      const auto& t = mesh.triangles[i];
      s << (i ? " " : "") << t[0] << " " << t[1] << " " << t[2];
    }
    s << "\"";
  }
  s << "/>\n";
  return s.str();
}

// ---------------------------------------------------------------------------------------
// Geometry.

/// Second moment of volume of a primitive about its own centre, in its own axes
/// (integral of x^2 etc.), and its volume.
struct PrimitiveMoments {
  double volume = 0.0;
  Eigen::Vector3d diag_second_moment = Eigen::Vector3d::Zero();
};

PrimitiveMoments primitiveMoments(const models::LinkShape& s) {
  PrimitiveMoments m;
  switch (s.type) {
    case models::ShapeType::box: {
      const Eigen::Vector3d e = s.box_size_m;
      m.volume = e.prod();
      // integral of x^2 over [-a/2, a/2] x ... = V a^2 / 12.
      m.diag_second_moment = m.volume / 12.0 * e.cwiseProduct(e);
      break;
    }
    case models::ShapeType::cylinder: {
      const double r = s.radius_m, l = s.length_m;
      m.volume = M_PI * r * r * l;
      // Disc: integral of x^2 = V r^2 / 4; along the axis V l^2 / 12.
      m.diag_second_moment =
          Eigen::Vector3d(m.volume * r * r / 4.0, m.volume * r * r / 4.0, m.volume * l * l / 12.0);
      break;
    }
    case models::ShapeType::sphere: {
      const double r = s.radius_m;
      m.volume = 4.0 / 3.0 * M_PI * r * r * r;
      m.diag_second_moment = Eigen::Vector3d::Constant(m.volume * r * r / 5.0);
      break;
    }
    case models::ShapeType::mesh:
      break;
  }
  return m;
}

/// A mesh shape of a link as a models::Mesh in the link frame (scale and origin applied).
/// Files are read through assimp (~50 ms for the bolt) once per process and file
/// version: World::build generates the MJCF twice, and tests build many worlds.
class MeshCache {
 public:
  const models::Mesh& shapeMesh(const models::LinkShape& s) {
    std::error_code ec;
    const auto stamp = std::filesystem::last_write_time(s.mesh_path, ec);
    const auto size = std::filesystem::file_size(s.mesh_path, ec);
    const std::string key = s.mesh_path + "|" + std::to_string(stamp.time_since_epoch().count()) +
                            "|" + std::to_string(size);
    std::lock_guard<std::mutex> lock(mutex());
    auto& files = cache();
    auto it = files.find(key);
    if (it == files.end()) {
      models::MeshImportOptions options;
      options.merge = true;
      std::vector<models::Mesh> meshes;
      try {
        meshes = models::importMeshes(s.mesh_path, options);
      } catch (const std::exception& e) {
        throw std::invalid_argument(std::string("cannot read the mesh of a link: ") + e.what());
      }
      if (meshes.empty()) throw std::invalid_argument("mesh file '" + s.mesh_path + "' is empty");
      it = files.emplace(key, meshes.front()).first;
    }
    return it->second;  // entries are never erased: the reference stays valid
  }
  models::Mesh inLink(const models::LinkShape& s) {
    models::Mesh m = shapeMesh(s);
    for (Eigen::Vector3d& v : m.vertices_m) v = s.T_link_shape * v.cwiseProduct(s.mesh_scale);
    return m;
  }

 private:
  static std::mutex& mutex() {
    static std::mutex m;
    return m;
  }
  static std::map<std::string, models::Mesh>& cache() {
    static std::map<std::string, models::Mesh> c;
    return c;
  }
};

}  // namespace

VolumeMoments meshVolumeMoments(const models::Mesh& mesh) {
  // Each triangle (a, b, c) and the origin span a tetrahedron of signed volume
  // det[a b c] / 6, first moment det/24 (a + b + c) and second moment
  // det/120 (a a^T + b b^T + c c^T + (a + b + c)(a + b + c)^T); their sums over a closed
  // outward-oriented surface are the solid's (the divergence theorem).
  VolumeMoments out;
  Eigen::Vector3d first = Eigen::Vector3d::Zero();
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3d& a = mesh.vertices_m[t[0]];
    const Eigen::Vector3d& b = mesh.vertices_m[t[1]];
    const Eigen::Vector3d& c = mesh.vertices_m[t[2]];
    const double det = a.dot(b.cross(c));
    const Eigen::Vector3d s = a + b + c;
    out.volume_m3 += det / 6.0;
    first += det / 24.0 * s;
    out.second_moment_m5 +=
        det / 120.0 *
        (a * a.transpose() + b * b.transpose() + c * c.transpose() + s * s.transpose());
  }
  if (out.volume_m3 > 0) out.centroid_m = first / out.volume_m3;
  return out;
}

MassProperties linkMassProperties(const models::LinkSpec& link) {
  // Sum the volume, first and second moments of the shapes in the link frame, then
  // I_origin = rho (tr(C) 1 - C), shifted to the centre of mass by the parallel-axis rule
  // I_com = I_origin - m (|c|^2 1 - c c^T).
  MeshCache meshes;
  double volume = 0.0;
  Eigen::Vector3d first = Eigen::Vector3d::Zero();
  Eigen::Matrix3d second = Eigen::Matrix3d::Zero();
  for (const models::LinkShape& s : link.shapes) {
    if (s.type == models::ShapeType::mesh) {
      const VolumeMoments vm = meshVolumeMoments(meshes.inLink(s));
      if (!(vm.volume_m3 > 0)) continue;  // an open or inverted mesh carries no volume
      volume += vm.volume_m3;
      first += vm.volume_m3 * vm.centroid_m;
      second += vm.second_moment_m5;
      continue;
    }
    const PrimitiveMoments pm = primitiveMoments(s);
    const Eigen::Matrix3d R = s.T_link_shape.linear();
    const Eigen::Vector3d p = s.T_link_shape.translation();
    volume += pm.volume;
    first += pm.volume * p;
    second +=
        R * pm.diag_second_moment.asDiagonal() * R.transpose() + pm.volume * p * p.transpose();
  }
  MassProperties mp;
  if (!(volume > 0)) {
    if (link.mass_kg) {
      mp.mass_kg = *link.mass_kg;
      mp.inertia_com_kgm2 = 0.4 * mp.mass_kg * 0.05 * 0.05 * Eigen::Matrix3d::Identity();
    }
    return mp;
  }
  const double rho = link.mass_kg ? *link.mass_kg / volume : kDefaultDensity_kgm3;
  mp.mass_kg = rho * volume;
  mp.com_link_m = first / volume;
  const Eigen::Matrix3d I_origin = rho * (second.trace() * Eigen::Matrix3d::Identity() - second);
  const Eigen::Vector3d& c = mp.com_link_m;
  mp.inertia_com_kgm2 =
      I_origin - mp.mass_kg * (c.squaredNorm() * Eigen::Matrix3d::Identity() - c * c.transpose());
  mp.inertia_com_kgm2 = 0.5 * (mp.inertia_com_kgm2 + mp.inertia_com_kgm2.transpose()).eval();
  return mp;
}

std::vector<CollisionBox> drilledBoxCollision(const Eigen::Vector3d& size_m,
                                              const std::vector<models::BoxHole>& holes,
                                              int ring_segments) {
  if (ring_segments < 8) throw std::invalid_argument("hole rings need at least 8 segments");
  const Eigen::Vector3d half = 0.5 * size_m;
  std::array<double, 3> sorted = {size_m[0], size_m[1], size_m[2]};
  std::sort(sorted.begin(), sorted.end());
  const double max_extent_m = kMaxBoxAspect * sorted[1];
  constexpr double kTol = 1e-12;

  struct Cell {
    int axis, u, v;
    Eigen::Vector2d centre;
    double radius, half_width;
    std::string name;
    Eigen::Vector3d lo, hi;  // the cell prism in the box frame
  };
  std::vector<Cell> cells;
  for (std::size_t i = 0; i < holes.size(); ++i) {
    const models::BoxHole& h = holes[i];
    Cell c;
    c.axis = h.axis;
    c.u = h.axis == 0 ? 1 : 0;
    c.v = h.axis == 2 ? 1 : 2;
    c.centre = h.centre_m;
    c.radius = 0.5 * h.diameter_m;
    c.half_width = c.radius + kHoleCellWall_m;
    c.name = h.name.empty() ? "hole " + std::to_string(i) : h.name;
    if (h.axis < 0 || h.axis > 2 || !(c.radius > 0)) {
      throw std::invalid_argument(c.name + ": bad hole axis or diameter");
    }
    c.lo = -half;
    c.hi = half;
    c.lo[c.u] = c.centre[0] - c.half_width;
    c.hi[c.u] = c.centre[0] + c.half_width;
    c.lo[c.v] = c.centre[1] - c.half_width;
    c.hi[c.v] = c.centre[1] + c.half_width;
    if (c.lo[c.u] < -half[c.u] + kTol || c.hi[c.u] > half[c.u] - kTol ||
        c.lo[c.v] < -half[c.v] + kTol || c.hi[c.v] > half[c.v] - kTol) {
      throw std::invalid_argument(c.name +
                                  ": too close to a face of the box for its collision ring (the "
                                  "ring needs a wall of " +
                                  num(kHoleCellWall_m) + " m around the hole)");
    }
    cells.push_back(c);
  }
  auto overlaps = [](const Eigen::Vector3d& lo1, const Eigen::Vector3d& hi1,
                     const Eigen::Vector3d& lo2, const Eigen::Vector3d& hi2) {
    for (int k = 0; k < 3; ++k) {
      if (hi1[k] <= lo2[k] + 1e-12 || hi2[k] <= lo1[k] + 1e-12) return false;
    }
    return true;
  };
  for (std::size_t i = 0; i < cells.size(); ++i) {
    for (std::size_t j = i + 1; j < cells.size(); ++j) {
      if (overlaps(cells[i].lo, cells[i].hi, cells[j].lo, cells[j].hi)) {
        throw std::invalid_argument(cells[i].name + " and " + cells[j].name +
                                    " are too close for their collision rings");
      }
    }
  }

  std::vector<CollisionBox> boxes;

  // 1. The solid part outside the hole cells: a rectilinear grid whose planes are the box
  //    faces and the cell faces; a grid cell is solid unless it lies in a hole cell. Solid
  //    grid cells are merged greedily into boxes, longest box axis first.
  std::array<std::vector<double>, 3> planes;
  for (int k = 0; k < 3; ++k) planes[k] = {-half[k], half[k]};
  for (const Cell& c : cells) {
    for (int k : {c.u, c.v}) {
      planes[k].push_back(c.lo[k]);
      planes[k].push_back(c.hi[k]);
    }
  }
  for (auto& p : planes) {
    std::sort(p.begin(), p.end());
    p.erase(
        std::unique(p.begin(), p.end(), [](double a, double b) { return std::abs(a - b) < 1e-12; }),
        p.end());
    // No interval longer than max_extent_m: subdivide evenly.
    std::vector<double> fine = {p.front()};
    for (std::size_t i = 1; i < p.size(); ++i) {
      const int pieces = std::max(1, int(std::ceil((p[i] - p[i - 1]) / max_extent_m - 1e-9)));
      for (int k = 1; k <= pieces; ++k) fine.push_back(p[i - 1] + (p[i] - p[i - 1]) * k / pieces);
    }
    fine.back() = p.back();
    p = fine;
  }
  const int n0 = int(planes[0].size()) - 1, n1 = int(planes[1].size()) - 1,
            n2 = int(planes[2].size()) - 1;
  auto index = [&](int i, int j, int k) { return (i * n1 + j) * n2 + k; };
  std::vector<char> solid(std::size_t(n0) * n1 * n2, 0), used(solid.size(), 0);
  for (int i = 0; i < n0; ++i) {
    for (int j = 0; j < n1; ++j) {
      for (int k = 0; k < n2; ++k) {
        const Eigen::Vector3d mid(0.5 * (planes[0][i] + planes[0][i + 1]),
                                  0.5 * (planes[1][j] + planes[1][j + 1]),
                                  0.5 * (planes[2][k] + planes[2][k + 1]));
        bool in_hole = false;
        for (const Cell& c : cells) {
          if ((mid.array() > c.lo.array()).all() && (mid.array() < c.hi.array()).all()) {
            in_hole = true;
          }
        }
        solid[index(i, j, k)] = in_hole ? 0 : 1;
      }
    }
  }
  // Axis order for growing boxes: longest box axis first.
  std::array<int, 3> order = {0, 1, 2};
  std::sort(order.begin(), order.end(), [&](int a, int b) { return size_m[a] > size_m[b]; });
  const std::array<int, 3> n = {n0, n1, n2};
  auto free = [&](const std::array<int, 3>& lo, const std::array<int, 3>& hi) {
    for (int i = lo[0]; i < hi[0]; ++i) {
      for (int j = lo[1]; j < hi[1]; ++j) {
        for (int k = lo[2]; k < hi[2]; ++k) {
          if (!solid[index(i, j, k)] || used[index(i, j, k)]) return false;
        }
      }
    }
    return true;
  };
  for (int i = 0; i < n0; ++i) {
    for (int j = 0; j < n1; ++j) {
      for (int k = 0; k < n2; ++k) {
        if (!solid[index(i, j, k)] || used[index(i, j, k)]) continue;
        std::array<int, 3> lo = {i, j, k}, hi = {i + 1, j + 1, k + 1};
        for (int a : order) {
          while (hi[a] < n[a] && planes[a][hi[a] + 1] - planes[a][lo[a]] <= max_extent_m + 1e-12) {
            std::array<int, 3> lo2 = lo, hi2 = hi;
            lo2[a] = hi[a];
            hi2[a] = hi[a] + 1;
            if (!free(lo2, hi2)) break;
            ++hi[a];
          }
        }
        for (int a = lo[0]; a < hi[0]; ++a) {
          for (int b = lo[1]; b < hi[1]; ++b) {
            for (int c = lo[2]; c < hi[2]; ++c) used[index(a, b, c)] = 1;
          }
        }
        CollisionBox box;
        Eigen::Vector3d p_lo, p_hi;
        for (int a = 0; a < 3; ++a) {
          p_lo[a] = planes[a][lo[a]];
          p_hi[a] = planes[a][hi[a]];
        }
        box.T_obj_box.translation() = 0.5 * (p_lo + p_hi);
        box.half_size_m = 0.5 * (p_hi - p_lo);
        boxes.push_back(box);
      }
    }
  }

  // 2. A ring of boxes in each hole cell. Box k faces the direction at angle
  //    theta_k = 2 pi k / N in the (u, v) plane: its inner face is the tangent of the hole
  //    circle there (so the hole is the N-gon circumscribed about the true circle) and it
  //    spans its angular sector [theta_k - pi/N, theta_k + pi/N] out to the cell's square
  //    border. The sector's part of the cell outside the polygon is the convex polygon
  //    spanned by the two polygon corners on the sector rays, the two points where the
  //    rays leave the square and the square's corners inside the sector; the box is the
  //    smallest one with that orientation containing those points.
  const int N = ring_segments;
  const double half_angle = M_PI / N;
  for (const Cell& c : cells) {
    Eigen::Vector3d e_u = Eigen::Vector3d::Zero(), e_v = Eigen::Vector3d::Zero(),
                    e_a = Eigen::Vector3d::Zero();
    e_u[c.u] = 1;
    e_v[c.v] = 1;
    e_a[c.axis] = 1;
    const double h = c.half_width, r = c.radius;
    for (int k = 0; k < N; ++k) {
      const double theta = 2.0 * M_PI * k / N;
      const Eigen::Vector2d n2(std::cos(theta), std::sin(theta)), t2(-n2.y(), n2.x());
      std::vector<Eigen::Vector2d> pts;
      for (double s : {-1.0, 1.0}) {
        const Eigen::Vector2d d(std::cos(theta + s * half_angle), std::sin(theta + s * half_angle));
        pts.push_back(d * r / std::cos(half_angle));                        // polygon corner
        pts.push_back(d * h / std::max(std::abs(d.x()), std::abs(d.y())));  // leaves the square
      }
      for (double su : {-1.0, 1.0}) {
        for (double sv : {-1.0, 1.0}) {
          const Eigen::Vector2d corner(su * h, sv * h);
          const double diff = std::remainder(std::atan2(corner.y(), corner.x()) - theta, 2 * M_PI);
          if (std::abs(diff) <= half_angle) pts.push_back(corner);
        }
      }
      double R = r, W = 0.0;
      for (const Eigen::Vector2d& p : pts) {
        R = std::max(R, p.dot(n2));
        W = std::max(W, std::abs(p.dot(t2)));
      }
      const Eigen::Vector3d n3 = n2.x() * e_u + n2.y() * e_v;
      const Eigen::Vector3d t3 = e_a.cross(n3);
      CollisionBox box;
      box.T_obj_box.linear().col(0) = n3;
      box.T_obj_box.linear().col(1) = t3;
      box.T_obj_box.linear().col(2) = e_a;
      const Eigen::Vector2d centre2 = c.centre + 0.5 * (r + R) * n2;
      box.T_obj_box.translation() = centre2.x() * e_u + centre2.y() * e_v;
      box.half_size_m = Eigen::Vector3d(0.5 * (R - r), W, half[c.axis]);
      // The box must stay inside the object and out of every other hole's cell.
      Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
      for (double s1 : {-1.0, 1.0}) {
        for (double s2 : {-1.0, 1.0}) {
          for (double s3 : {-1.0, 1.0}) {
            const Eigen::Vector3d corner =
                box.T_obj_box * Eigen::Vector3d(s1, s2, s3).cwiseProduct(box.half_size_m);
            lo = lo.cwiseMin(corner);
            hi = hi.cwiseMax(corner);
          }
        }
      }
      if ((lo.array() < -half.array() - 1e-9).any() || (hi.array() > half.array() + 1e-9).any()) {
        throw std::invalid_argument(c.name +
                                    ": too close to a face of the box for its collision ring");
      }
      for (const Cell& other : cells) {
        if (&other == &c) continue;
        if (overlaps(lo, hi, other.lo, other.hi)) {
          throw std::invalid_argument(c.name + " and " + other.name +
                                      " are too close for their collision rings");
        }
      }
      boxes.push_back(box);
    }
  }
  return boxes;
}

ServoGains servoGains(const models::JointSpec& joint, double inertia_ii, bool platform_joint) {
  const double omega =
      2.0 * M_PI * (platform_joint ? kPlatformServoBandwidth_Hz : kArmServoBandwidth_Hz);
  ServoGains g;
  g.kp = inertia_ii * omega * omega;
  g.kv = 2.0 * kServoDampingRatio * inertia_ii * omega;
  g.effort = joint.effort_limit > 0
                 ? joint.effort_limit
                 : g.kp * (kDefaultEffortMargin + 2.0 * joint.velocity_limit / omega);
  return g;
}

// ---------------------------------------------------------------------------------------
// The MJCF document.

namespace {

class MjcfWriter {
 public:
  MjcfWriter(const models::RobotModel& robot, const models::Environment& env,
             const WorldOptions& options, const std::map<std::string, ServoGains>& gains)
      : robot_(robot), env_(env), options_(options), gains_(gains) {}

  std::string write() {
    checkNames();
    std::ostringstream body;
    writeRobot(body);
    writeEnvironment(body);

    std::ostringstream s;
    s << "<!-- Generated by linework::sim::World::build from the Robot DB '"
      << models::escapeMarkup(robot_.name) << "' and the Environment DB '"
      << models::escapeMarkup(env_.name())
      << "'. Do not edit: regenerate from the DBs. Modelling choices: "
         "sim/src/mjcf_builder.hpp. -->\n";
    s << "<mujoco" << attr("model", robot_.name + "+" + env_.name()) << ">\n";
    s << "  <compiler angle=\"radian\" inertiafromgeom=\"false\" autolimits=\"false\"/>\n";
    s << "  <option" << attr("timestep", num(options_.timestep_s))
      << attr("gravity", "0 0 " + num(-options_.gravity_mps2))
      << " integrator=\"Euler\" cone=\"pyramidal\" solver=\"Newton\" iterations=\"100\" "
         "tolerance=\"1e-10\"/>\n";
    // Room for the contacts of a bolt in a hole ring (a few dozen) with margin. MuJoCo
    // 2.2 allocates njmax^2 doubles (efc_AR): 600 is 2.9 MB and loads in ms, 2000 takes
    // 32 MB and 130 ms. World::step reports overflowing contact lists as a fault.
    s << "  <size nconmax=\"150\" njmax=\"600\"/>\n";
    s << "  <default>\n"
      << "    <geom condim=\"3\"" << attr("friction", num(kFriction) + " 0.005 0.0001")
      << attr("solref", num(kContactTimeConstant_s) + " " + num(kContactDampingRatio))
      << attr("solimp",
              num(kSolimpDmin) + " " + num(kSolimpDmax) + " " + num(kSolimpWidth_m) + " 0.5 2")
      << "/>\n"
      << "    <site" << attr("group", std::to_string(kGroupSites))
      << " size=\"0.005\" rgba=\"1 0 0 1\"/>\n"
      << "  </default>\n";
    s << "  <asset>\n" << assets_.str() << "  </asset>\n";
    s << "  <worldbody>\n";
    s << "    <light name=\"linework:sun\" directional=\"true\" castshadow=\"false\" "
         "pos=\"0 0 20\" dir=\"0.3 0.2 -1\" diffuse=\"0.6 0.6 0.6\" specular=\"0.1 0.1 0.1\"/>\n";
    s << ground_;
    s << body.str();
    s << "  </worldbody>\n";
    s << "  <actuator>\n" << actuators_.str() << "  </actuator>\n";
    if (!sensors_.str().empty()) s << "  <sensor>\n" << sensors_.str() << "  </sensor>\n";
    s << "  <custom>\n" << custom_.str() << "  </custom>\n";
    s << "  <keyframe>\n    <key name=\"linework:initial\" time=\"0\"";
    if (!key_qpos_.empty()) s << attr("qpos", join(key_qpos_));
    if (!key_ctrl_.empty()) s << attr("ctrl", join(key_ctrl_));
    s << "/>\n  </keyframe>\n";
    s << "</mujoco>\n";
    return s.str();
  }

 private:
  static std::string join(const std::vector<double>& v) {
    std::string out;
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (i) out += ' ';
      out += num(v[i]);
    }
    return out;
  }

  void checkNames() {
    std::set<std::string> robot_names;
    for (const auto& l : robot_.links) robot_names.insert(l.name);
    for (const auto& f : robot_.frames) robot_names.insert(f.name);
    if (robot_.stereo) robot_names.insert(robot_.stereo->frame);
    if (robot_.ft) robot_names.insert(robot_.ft->frame);
    for (const auto& o : env_.objects()) {
      std::vector<std::string> names = {o.name};
      for (const auto& f : o.features) names.push_back(f.name);
      for (const auto& n : names) {
        if (robot_names.count(n)) {
          throw std::invalid_argument("'" + n +
                                      "' names both a robot frame and an environment frame; the "
                                      "simulated world needs one namespace");
        }
      }
    }
    if (robot_names.count("world") || env_.findObject("world")) {
      throw std::invalid_argument("'world' is reserved for the world frame");
    }
  }

  // --- Robot --------------------------------------------------------------------------

  void writeRobot(std::ostringstream& out) {
    const std::string& root = robot_.rootLink();
    const Eigen::Isometry3d T_world_root = robot_.platform.root_link.empty()
                                               ? Eigen::Isometry3d::Identity()
                                               : robot_.platform.T_world_vehicle;
    // Where the F/T site goes: on the tool-side body when the sensor link has exactly
    // one child and it is welded to it (then MuJoCo's force sensor measures exactly what
    // is distal of the sensor); else on the sensor link itself.
    if (robot_.ft) {
      std::vector<const models::JointSpec*> children;
      for (const models::JointSpec* j : robot_.allJoints()) {
        if (j->parent_link == robot_.ft->link) children.push_back(j);
      }
      ft_body_ = robot_.ft->link;
      T_body_ft_ = robot_.ft->T_link_sensor;
      if (children.size() == 1 && !children[0]->movable()) {
        ft_body_ = children[0]->child_link;
        T_body_ft_ = models::inverse(children[0]->T_parent_joint) * robot_.ft->T_link_sensor;
      }
    }
    if (robot_.tool.held_object && robot_.tool.held_object->shank_diameter_m > 0 &&
        robot_.tool.held_object->length_m > 0) {
      const models::HeldObjectSpec& h = *robot_.tool.held_object;
      const models::FrameSpec* tip = robot_.findFrame(h.tip_frame);
      if (!tip || tip->link != h.link) {
        throw std::invalid_argument("held object on link '" + h.link + "': its tip frame '" +
                                    h.tip_frame + "' must be a frame of that link");
      }
      bolt_link_ = h.link;
      custom_ << "    <text name=\"linework:bolt\"" << attr("data", h.link + " " + h.tip_frame)
              << "/>\n";
    }
    if (!robot_.platform.root_link.empty() && !robot_.platform.joints.empty()) {
      // Ground: a visual plane at the vehicle's feet (the root link stands on the ground).
      ground_ = "    <geom name=\"ground\" type=\"plane\" size=\"60 60 0.1\"" +
                poseAttrs(T_world_root) +
                " rgba=\"0.45 0.47 0.42 1\" contype=\"0\" conaffinity=\"0\"" +
                attr("group", std::to_string(kGroupVisual)) + "/>\n";
    }
    writeLink(out, root, T_world_root, nullptr, 2);

    auto group = [&](const char* key, const std::vector<std::string>& names) {
      if (names.empty()) return;
      std::string data;
      for (const auto& n : names) {
        if (!data.empty()) data += ' ';
        data += n;
      }
      custom_ << "    <text" << attr("name", key) << attr("data", data) << "/>\n";
    };
    group("linework:platform_joints", robot_.platformJointNames());
    group("linework:arm_joints", robot_.armJointNames());
    auto servo = [&](const std::string& name) {
      const models::JointSpec* j = robot_.findJoint(name);
      auto it = gains_.find(name);
      const ServoGains g = it != gains_.end() ? it->second : ServoGains{1.0, 0.0, 1e9};
      actuators_ << "    <general" << attr("name", "servo:" + name) << attr("joint", name)
                 << " gaintype=\"fixed\" biastype=\"affine\"" << attr("gainprm", num(g.kp))
                 << attr("biasprm", "0 " + num(-g.kp) + " " + num(-g.kv)) << " ctrllimited=\"true\""
                 << attr("ctrlrange", num(j->position_lower) + " " + num(j->position_upper))
                 << " forcelimited=\"true\""
                 << attr("forcerange", num(-g.effort) + " " + num(g.effort)) << "/>\n";
      custom_ << "    <numeric" << attr("name", "linework:velocity_limit:" + name) << " size=\"1\""
              << attr("data", num(j->velocity_limit)) << "/>\n";
      key_ctrl_.push_back(initialPosition(*j));
    };
    for (const auto& n : robot_.platformJointNames()) servo(n);
    for (const auto& n : robot_.armJointNames()) servo(n);
    if (robot_.ft) {
      sensors_ << "    <force name=\"ft:force\"" << attr("site", robot_.ft->frame) << "/>\n"
               << "    <torque name=\"ft:torque\"" << attr("site", robot_.ft->frame) << "/>\n";
    }
  }

  double initialPosition(const models::JointSpec& j) const {
    auto it = robot_.state.positions.find(j.name);
    return it != robot_.state.positions.end() ? it->second : 0.0;
  }

  void writeLink(std::ostringstream& out, const std::string& name,
                 const Eigen::Isometry3d& T_parent_link, const models::JointSpec* joint,
                 int indent) {
    const std::string pad(2 * indent, ' ');
    const models::LinkSpec* link = robot_.findLink(name);
    out << pad << "<body" << attr("name", name) << poseAttrs(T_parent_link) << ">\n";
    if (joint && joint->movable()) {
      const bool revolute = joint->type == models::JointType::revolute;
      out << pad << "  <joint" << attr("name", joint->name)
          << attr("type", revolute ? "hinge" : "slide") << " pos=\"0 0 0\""
          << attr("axis", vec(joint->axis)) << " limited=\"true\""
          << attr("range", num(joint->position_lower) + " " + num(joint->position_upper))
          << attr("armature", num(revolute ? kRevoluteArmature_kgm2 : kPrismaticArmature_kg))
          << "/>\n";
      key_qpos_.push_back(initialPosition(*joint));
    }
    if (link) {
      const MassProperties mp = linkMassProperties(*link);
      const Eigen::Matrix3d& I = mp.inertia_com_kgm2;
      if (mp.mass_kg > 0) {
        out << pad << "  <inertial" << attr("pos", vec(mp.com_link_m))
            << attr("mass", num(mp.mass_kg))
            << attr("fullinertia", num(I(0, 0)) + " " + num(I(1, 1)) + " " + num(I(2, 2)) + " " +
                                       num(I(0, 1)) + " " + num(I(0, 2)) + " " + num(I(1, 2)))
            << "/>\n";
      } else if (joint && joint->movable()) {
        // MuJoCo needs mass on a body with a joint: 1 g, negligible next to the drive's
        // armature.
        out << pad << "  <inertial pos=\"0 0 0\" mass=\"0.001\" diaginertia=\"1e-7 1e-7 1e-7\"/>\n";
      }
      writeLinkGeoms(out, *link, pad + "  ");
    }
    // Sites: named frames, sensor frames.
    for (const models::FrameSpec& f : robot_.frames) {
      if (f.link == name)
        out << pad << "  <site" << attr("name", f.name) << poseAttrs(f.T_link_frame) << "/>\n";
    }
    if (robot_.stereo && robot_.stereo->link == name) {
      out << pad << "  <site" << attr("name", robot_.stereo->frame)
          << poseAttrs(robot_.stereo->T_link_left) << "/>\n";
    }
    if (robot_.ft && ft_body_ == name) {
      out << pad << "  <site" << attr("name", robot_.ft->frame) << poseAttrs(T_body_ft_) << "/>\n";
    }
    for (const models::JointSpec* j : robot_.allJoints()) {
      if (j->parent_link == name) writeLink(out, j->child_link, j->T_parent_joint, j, indent + 1);
    }
    out << pad << "</body>\n";
  }

  void writeLinkGeoms(std::ostringstream& out, const models::LinkSpec& link,
                      const std::string& pad) {
    const bool held = link.name == bolt_link_;
    // Robot geoms collide with the environment only; the held bolt's drawn shapes are
    // visual and its collision shapes are generated below.
    const std::string contact =
        held ? " contype=\"0\" conaffinity=\"0\""
             : " contype=\"0\"" + attr("conaffinity", std::to_string(kConaffinityRobot));
    for (std::size_t i = 0; i < link.shapes.size(); ++i) {
      const models::LinkShape& s = link.shapes[i];
      const std::string name = link.name + ":visual:" + std::to_string(i);
      out << pad << "<geom" << attr("name", name);
      switch (s.type) {
        case models::ShapeType::box:
          out << " type=\"box\"" << attr("size", vec(0.5 * s.box_size_m))
              << poseAttrs(s.T_link_shape);
          break;
        case models::ShapeType::cylinder:
          out << " type=\"cylinder\"" << attr("size", num(s.radius_m) + " " + num(0.5 * s.length_m))
              << poseAttrs(s.T_link_shape);
          break;
        case models::ShapeType::sphere:
          out << " type=\"sphere\"" << attr("size", num(s.radius_m)) << poseAttrs(s.T_link_shape);
          break;
        case models::ShapeType::mesh: {
          // Vertices in the mesh's own frame (scaled); the geom carries the origin.
          models::Mesh m = meshes_.shapeMesh(s);
          for (Eigen::Vector3d& v : m.vertices_m) v = v.cwiseProduct(s.mesh_scale);
          assets_ << meshAsset(name, m, true);
          out << " type=\"mesh\"" << attr("mesh", name) << poseAttrs(s.T_link_shape);
          break;
        }
      }
      out << attr("rgba", rgba(link.colour_rgba)) << attr("group", std::to_string(kGroupVisual))
          << contact << "/>\n";
    }
    if (held) writeBoltCollision(out, link, pad);
  }

  // The bolt's collision shapes, in its tip frame (z out of the tip, the shank on -z):
  // - shank: a cylinder of the shank diameter from under the head (z = -length) to the
  //   start of the chamfer (z = -chamfer); MuJoCo's cylinder is exact (no facets), so the
  //   clearance in an 18 mm hole is exactly 1 mm radially;
  // - chamfer: the 45 deg frustum from r = d/2 at z = -chamfer to r = d/2 - chamfer at the
  //   tip face z = 0, a convex mesh of 32 facets (MuJoCo has no cone primitive; a capsule
  //   tip would be a hemisphere of 8 mm, 6.5 mm longer than the real chamfer and much
  //   rounder, which would centre the bolt from offsets the real one does not forgive);
  // - head: the convex hull of the drawn mesh's vertices behind the shank (z <= -length),
  //   the hex head, so that a fully inserted bolt seats on the crossarm's face.
  void writeBoltCollision(std::ostringstream& out, const models::LinkSpec& link,
                          const std::string& pad) {
    const models::HeldObjectSpec& h = *robot_.tool.held_object;
    const Eigen::Isometry3d T_link_tip = robot_.findFrame(h.tip_frame)->T_link_frame;
    const double r = 0.5 * h.shank_diameter_m;
    const double chamfer = std::clamp(h.chamfer_m, 0.0, std::min(h.length_m, r) * 0.999);
    const std::string contact =
        " contype=\"0\"" + attr("conaffinity", std::to_string(kConaffinityRobot)) +
        attr("group", std::to_string(kGroupCollisionOnly)) + attr("rgba", rgba(link.colour_rgba));
    Eigen::Isometry3d T_tip_shank = Eigen::Isometry3d::Identity();
    T_tip_shank.translation().z() = -0.5 * (h.length_m + chamfer);
    out << pad << "<geom" << attr("name", link.name + ":collision:shank") << " type=\"cylinder\""
        << attr("size", num(r) + " " + num(0.5 * (h.length_m - chamfer)))
        << poseAttrs(T_link_tip * T_tip_shank) << contact << "/>\n";
    if (chamfer > 0) {
      const std::string name = link.name + ":collision:chamfer";
      assets_ << meshAsset(name, models::makeFrustum(r, r - chamfer, chamfer, 32), true);
      Eigen::Isometry3d T_tip_chamfer = Eigen::Isometry3d::Identity();
      T_tip_chamfer.translation().z() = -chamfer;
      out << pad << "<geom" << attr("name", name) << " type=\"mesh\"" << attr("mesh", name)
          << poseAttrs(T_link_tip * T_tip_chamfer) << contact << "/>\n";
    }
    models::Mesh head;
    const Eigen::Isometry3d T_tip_link = models::inverse(T_link_tip);
    for (const models::LinkShape& s : link.shapes) {
      if (s.type != models::ShapeType::mesh) continue;
      for (const Eigen::Vector3d& v : meshes_.inLink(s).vertices_m) {
        if ((T_tip_link * v).z() <= -h.length_m + 1e-6) head.vertices_m.push_back(T_tip_link * v);
      }
    }
    if (head.vertices_m.size() >= 4) {
      const std::string name = link.name + ":collision:head";
      assets_ << meshAsset(name, head, false);  // MuJoCo takes the convex hull
      out << pad << "<geom" << attr("name", name) << " type=\"mesh\"" << attr("mesh", name)
          << poseAttrs(T_link_tip) << contact << "/>\n";
    }
  }

  // --- Environment ----------------------------------------------------------------------

  /// The frame of a feature's site in its object: the feature's pose, except for a hole
  /// drilled through a box. Environment::drilledHoles drills such a hole along the box
  /// axis nearest to the hole's z, through the point where the hole's axis meets the
  /// entry face (the DB allows a hole axis up to kDrillAxisToleranceDeg off a box axis,
  /// and a perturbed hole is tilted: 0.4 deg is typical of the default perturbation).
  /// The drawn mesh and the collision ring are that bore, so the site, which is the
  /// ground truth of the hole (World::trueWorldPose), is put on it: origin at the entry
  /// point, z along the box axis into the material, x the feature's x made orthogonal
  /// to z. Otherwise Find would see, and MoveFC would feel, a hole up to 0.5 mm (the
  /// tilt over the 75 mm bore) and 0.4 deg away from the true hole MoveVF is scored
  /// against.
  Eigen::Isometry3d siteFrame(const models::Object& o, const models::Feature& f) const {
    if (f.type != models::FeatureType::Hole || o.shape.kind != models::ObjectShape::Kind::Box ||
        !o.shape.drill_holes)
      return f.T_obj_feature;
    for (const models::BoxHole& h : env_.drilledHoles(o)) {
      if (h.name != f.name) continue;
      const Eigen::Vector3d z_feature = f.T_obj_feature.linear().col(2);
      Eigen::Vector3d z = Eigen::Vector3d::Zero();
      z[h.axis] = z_feature[h.axis] > 0 ? 1.0 : -1.0;
      const double face = -0.5 * o.shape.size_m[h.axis] * z[h.axis];
      const int u = h.axis == 0 ? 1 : 0, v = h.axis == 2 ? 1 : 2;
      Eigen::Vector3d entry;
      entry[h.axis] = face;
      entry[u] = h.centre_m.x();
      entry[v] = h.centre_m.y();
      Eigen::Vector3d x = f.T_obj_feature.linear().col(0);
      x = (x - z * z.dot(x)).normalized();  // |x.z| <= sin(tolerance): well defined
      Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
      T.linear() << x, z.cross(x), z;
      T.translation() = entry;
      return T;
    }
    return f.T_obj_feature;
  }

  void writeEnvironment(std::ostringstream& out) {
    for (const models::Object& o : env_.objects()) {
      const std::string pad = "    ";
      out << pad << "<body" << attr("name", o.name) << poseAttrs(env_.worldPose(o.name)) << ">\n";
      const Eigen::Vector3d colour = o.colour_rgb.value_or(Eigen::Vector3d(0.7, 0.7, 0.7));
      const std::string rgba_text =
          attr("rgba", rgba(Eigen::Vector4d(colour.x(), colour.y(), colour.z(), 1)));
      const std::string collide =
          attr("contype", std::to_string(kContypeEnvironment)) + " conaffinity=\"0\"";
      const std::string visual_only = " contype=\"0\" conaffinity=\"0\"";
      const std::string g_visual = attr("group", std::to_string(kGroupVisual));
      const std::string g_collision = attr("group", std::to_string(kGroupCollisionOnly));
      const models::ObjectShape& s = o.shape;
      switch (s.kind) {
        case models::ObjectShape::Kind::None:
          break;
        case models::ObjectShape::Kind::Box: {
          const std::vector<models::BoxHole> holes =
              s.drill_holes ? env_.drilledHoles(o) : std::vector<models::BoxHole>{};
          std::vector<CollisionBox> boxes;
          try {
            boxes = drilledBoxCollision(s.size_m, holes);
          } catch (const std::invalid_argument& e) {
            throw std::invalid_argument("object '" + o.name + "': " + e.what());
          }
          if (boxes.size() == 1) {
            out << pad << "  <geom" << attr("name", o.name + ":visual") << " type=\"box\""
                << attr("size", vec(0.5 * s.size_m)) << rgba_text << g_visual << collide << "/>\n";
            break;
          }
          // Drawn: the box, or the drilled mesh. Collides: short boxes, open holes.
          const std::string visual_name = o.name + ":visual";
          if (holes.empty()) {
            out << pad << "  <geom" << attr("name", visual_name) << " type=\"box\""
                << attr("size", vec(0.5 * s.size_m)) << rgba_text << g_visual << visual_only
                << "/>\n";
          } else {
            assets_ << meshAsset(visual_name, env_.mesh(o), true);
            out << pad << "  <geom" << attr("name", visual_name) << " type=\"mesh\""
                << attr("mesh", visual_name) << rgba_text << g_visual << visual_only << "/>\n";
          }
          // Clustered into parts along the box's longest axis, one static body each (see
          // kMaxBoxAspect: MuJoCo's broad phase prunes bodies, then tests every geom pair of
          // two close bodies).
          int long_axis = 0;
          for (int a = 1; a < 3; ++a) {
            if (s.size_m[a] > s.size_m[long_axis]) long_axis = a;
          }
          std::array<double, 3> sorted = {s.size_m[0], s.size_m[1], s.size_m[2]};
          std::sort(sorted.begin(), sorted.end());
          const double bin = kMaxBoxAspect * sorted[1];
          std::map<int, std::vector<std::string>> parts;
          for (std::size_t i = 0; i < boxes.size(); ++i) {
            const double c =
                boxes[i].T_obj_box.translation()[long_axis] + 0.5 * s.size_m[long_axis];
            std::ostringstream g;
            g << "<geom" << attr("name", o.name + ":collision:" + std::to_string(i))
              << " type=\"box\"" << attr("size", vec(boxes[i].half_size_m))
              << poseAttrs(boxes[i].T_obj_box) << rgba_text << g_collision << collide << "/>";
            parts[int(std::floor(c / bin))].push_back(g.str());
          }
          for (const auto& [k, geoms] : parts) {
            out << pad << "  <body" << attr("name", o.name + ":part:" + std::to_string(k)) << ">\n";
            for (const std::string& g : geoms) out << pad << "    " << g << "\n";
            out << pad << "  </body>\n";
          }
          break;
        }
        case models::ObjectShape::Kind::Cylinder: {
          // Drawn whole; collides in pieces at most kMaxCylinderAspect diameters long (a
          // 12 m pole in 0.7 m pieces): MuJoCo's cylinder where the radius is constant,
          // else convex frustum meshes on the visual mesh's facets.
          const bool cone = std::abs(s.top_radius_m - s.radius_m) > 1e-12;
          const double d_max = 2.0 * std::max(s.radius_m, s.top_radius_m);
          const int pieces =
              std::max(1, int(std::ceil(s.length_m / (kMaxCylinderAspect * d_max) - 1e-9)));
          const std::string visual_name = o.name + ":visual";
          const std::string visual_contact = pieces == 1 ? collide : visual_only;
          if (cone) {
            assets_ << meshAsset(visual_name, env_.mesh(o), true);
            out << pad << "  <geom" << attr("name", visual_name) << " type=\"mesh\""
                << attr("mesh", visual_name) << rgba_text << g_visual << visual_contact << "/>\n";
          } else {
            Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
            T.translation().z() = 0.5 * s.length_m;
            out << pad << "  <geom" << attr("name", visual_name) << " type=\"cylinder\""
                << attr("size", num(s.radius_m) + " " + num(0.5 * s.length_m)) << poseAttrs(T)
                << rgba_text << g_visual << visual_contact << "/>\n";
          }
          if (pieces == 1) break;
          const double dl = s.length_m / pieces;
          for (int i = 0; i < pieces; ++i) {
            const std::string name = o.name + ":collision:" + std::to_string(i);
            const double r0 = s.radius_m + (s.top_radius_m - s.radius_m) * i / pieces;
            const double r1 = s.radius_m + (s.top_radius_m - s.radius_m) * (i + 1) / pieces;
            Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
            out << pad << "  <body" << attr("name", o.name + ":part:" + std::to_string(i)) << ">\n";
            if (cone) {
              T.translation().z() = i * dl;
              assets_ << meshAsset(name, models::makeFrustum(r0, r1, dl, s.segments), true);
              out << pad << "    <geom" << attr("name", name) << " type=\"mesh\""
                  << attr("mesh", name) << poseAttrs(T) << rgba_text << g_collision << collide
                  << "/>\n";
            } else {
              T.translation().z() = (i + 0.5) * dl;
              out << pad << "    <geom" << attr("name", name) << " type=\"cylinder\""
                  << attr("size", num(r0) + " " + num(0.5 * dl)) << poseAttrs(T) << rgba_text
                  << g_collision << collide << "/>\n";
            }
            out << pad << "  </body>\n";
          }
          break;
        }
        case models::ObjectShape::Kind::File: {
          // A CAD mesh draws as it is and collides as its convex hull (MuJoCo's rule for
          // meshes): a non-convex part with holes needs a box decomposition in the DB.
          const std::string mesh_name = o.name + ":visual";
          models::Mesh m;
          try {
            m = env_.mesh(o);
          } catch (const std::exception& e) {
            throw std::invalid_argument("object '" + o.name + "': " + e.what());
          }
          assets_ << meshAsset(mesh_name, m, true);
          out << pad << "  <geom" << attr("name", mesh_name) << " type=\"mesh\""
              << attr("mesh", mesh_name) << rgba_text << g_visual << collide << "/>\n";
          break;
        }
      }
      for (const models::Feature& f : o.features) {
        out << pad << "  <site" << attr("name", f.name) << poseAttrs(siteFrame(o, f)) << "/>\n";
      }
      out << pad << "</body>\n";
    }
  }

  const models::RobotModel& robot_;
  const models::Environment& env_;
  const WorldOptions& options_;
  const std::map<std::string, ServoGains>& gains_;
  MeshCache meshes_;
  std::ostringstream assets_, actuators_, sensors_, custom_;
  std::string ground_;
  std::vector<double> key_qpos_, key_ctrl_;
  std::string ft_body_;
  Eigen::Isometry3d T_body_ft_ = Eigen::Isometry3d::Identity();
  std::string bolt_link_;
};

}  // namespace

std::string buildMjcf(const models::RobotModel& robot, const models::Environment& environment,
                      const WorldOptions& options, const std::map<std::string, ServoGains>& gains) {
  return MjcfWriter(robot, environment, options, gains).write();
}

}  // namespace linework::sim::detail
