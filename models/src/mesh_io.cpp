// Meshes: primitive builders, assimp import, .obj/.stl/.cao writers, .cao reader,
// importCad. See linework/models/mesh.hpp for the conventions and formats.
#include <assimp/config.h>
#include <assimp/material.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <algorithm>
#include <assimp/Importer.hpp>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>
#include <unordered_map>

#include <linework/models/errors.hpp>
#include <linework/models/mesh.hpp>

namespace linework::models {

namespace fs = std::filesystem;

namespace {

// Shortest decimal text that reads back to exactly the same double.
std::string num(double v) {
  if (v == 0.0) return "0";  // also turns -0 into 0
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof(buf), v);
  return std::string(buf, r.ptr);
}

// Six significant digits, for values computed in messages.
std::string num6(double v) {
  std::ostringstream s;
  s << std::setprecision(6) << v;
  return s.str();
}

std::uint64_t edgeKey(int a, int b) {
  return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(a)) << 32) |
         static_cast<std::uint32_t>(b);
}

void requirePositive(double v, const std::string& what) {
  if (!(v > 0.0) || !std::isfinite(v)) {
    throw std::invalid_argument(what + " must be positive and finite, got " + num(v));
  }
}

std::ofstream openForWrite(const std::string& path, bool binary = false) {
  std::ofstream out(path, binary ? std::ios::binary | std::ios::trunc : std::ios::trunc);
  if (!out) throw std::runtime_error(path + ": cannot open for writing");
  return out;
}

void finishWrite(std::ofstream& out, const std::string& path) {
  out.flush();
  if (!out) throw std::runtime_error(path + ": write failed");
}

}  // namespace

// ---------------------------------------------------------------------------
// Mesh measures.

BoundingBox boundingBox(const Mesh& mesh) {
  BoundingBox box;
  if (mesh.vertices_m.empty()) return box;
  box.min_m = box.max_m = mesh.vertices_m.front();
  for (const auto& v : mesh.vertices_m) {
    box.min_m = box.min_m.cwiseMin(v);
    box.max_m = box.max_m.cwiseMax(v);
  }
  return box;
}

double surfaceArea(const Mesh& mesh) {
  double area = 0.0;
  for (const auto& t : mesh.triangles) {
    const auto& a = mesh.vertices_m[t[0]];
    const auto& b = mesh.vertices_m[t[1]];
    const auto& c = mesh.vertices_m[t[2]];
    area += 0.5 * (b - a).cross(c - a).norm();
  }
  return area;
}

double signedVolume(const Mesh& mesh) {
  double six_v = 0.0;
  for (const auto& t : mesh.triangles) {
    six_v += mesh.vertices_m[t[0]].dot(mesh.vertices_m[t[1]].cross(mesh.vertices_m[t[2]]));
  }
  return six_v / 6.0;
}

bool isClosed(const Mesh& mesh) {
  if (mesh.triangles.empty()) return false;
  std::unordered_map<std::uint64_t, int> directed;
  for (const auto& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k) {
      const int a = t[k], b = t[(k + 1) % 3];
      if (a == b) return false;
      if (++directed[edgeKey(a, b)] > 1) return false;
    }
  }
  for (const auto& [key, count] : directed) {
    const int a = static_cast<int>(key >> 32), b = static_cast<int>(key & 0xffffffffu);
    const auto it = directed.find(edgeKey(b, a));
    if (it == directed.end() || it->second != 1) return false;
  }
  return true;
}

Mesh transformed(const Mesh& mesh, const Eigen::Isometry3d& T_new_old) {
  Mesh out = mesh;
  for (auto& v : out.vertices_m) v = T_new_old * v;
  return out;
}

Mesh mergeMeshes(std::span<const Mesh> meshes, const std::string& name) {
  Mesh out;
  out.name = name;
  for (const auto& m : meshes) {
    const int offset = static_cast<int>(out.vertices_m.size());
    out.vertices_m.insert(out.vertices_m.end(), m.vertices_m.begin(), m.vertices_m.end());
    for (const auto& t : m.triangles) {
      out.triangles.push_back({t[0] + offset, t[1] + offset, t[2] + offset});
    }
    if (!out.colour_rgb && m.colour_rgb) out.colour_rgb = m.colour_rgb;
  }
  return out;
}

Mesh weldVertices(const Mesh& mesh) {
  struct Less {
    bool operator()(const Eigen::Vector3d& a, const Eigen::Vector3d& b) const {
      return std::lexicographical_compare(a.data(), a.data() + 3, b.data(), b.data() + 3);
    }
  };
  Mesh out;
  out.name = mesh.name;
  out.colour_rgb = mesh.colour_rgb;
  std::map<Eigen::Vector3d, int, Less> index;
  std::vector<int> remap(mesh.vertices_m.size(), -1);
  auto idOf = [&](int old) {
    if (remap[old] >= 0) return remap[old];
    const auto [it, inserted] =
        index.emplace(mesh.vertices_m[old], static_cast<int>(out.vertices_m.size()));
    if (inserted) out.vertices_m.push_back(mesh.vertices_m[old]);
    return remap[old] = it->second;
  };
  for (const auto& t : mesh.triangles) {
    const std::array<int, 3> n{idOf(t[0]), idOf(t[1]), idOf(t[2])};
    if (n[0] == n[1] || n[1] == n[2] || n[0] == n[2]) continue;
    out.triangles.push_back(n);
  }
  return out;
}

// ---------------------------------------------------------------------------
// Primitives.

Mesh makeFrustum(double bottom_radius_m, double top_radius_m, double length_m, int segments) {
  requirePositive(bottom_radius_m, "frustum bottom radius");
  requirePositive(top_radius_m, "frustum top radius");
  requirePositive(length_m, "frustum length");
  if (segments < 3) {
    throw std::invalid_argument("frustum needs at least 3 segments, got " +
                                std::to_string(segments));
  }
  Mesh m;
  const int n = segments;
  m.vertices_m.emplace_back(0.0, 0.0, 0.0);       // 0: bottom centre
  m.vertices_m.emplace_back(0.0, 0.0, length_m);  // 1: top centre
  for (int k = 0; k < n; ++k) {                   // 2..n+1: bottom ring
    const double a = 2.0 * M_PI * k / n;
    m.vertices_m.emplace_back(bottom_radius_m * std::cos(a), bottom_radius_m * std::sin(a), 0.0);
  }
  for (int k = 0; k < n; ++k) {  // n+2..2n+1: top ring
    const double a = 2.0 * M_PI * k / n;
    m.vertices_m.emplace_back(top_radius_m * std::cos(a), top_radius_m * std::sin(a), length_m);
  }
  auto B = [&](int k) { return 2 + (k % n); };
  auto T = [&](int k) { return 2 + n + (k % n); };
  for (int k = 0; k < n; ++k) {
    m.triangles.push_back({0, B(k + 1), B(k)});  // bottom cap, normal -z
    m.triangles.push_back({1, T(k), T(k + 1)});  // top cap, normal +z
    m.triangles.push_back({B(k), B(k + 1), T(k + 1)});
    m.triangles.push_back({B(k), T(k + 1), T(k)});
  }
  return m;
}

Mesh makeCylinder(double radius_m, double length_m, int segments) {
  return makeFrustum(radius_m, radius_m, length_m, segments);
}

namespace {

// The two in-plane axes of a face normal to `axis`, in increasing order.
std::array<int, 2> planeAxes(int axis) {
  if (axis == 0) return {1, 2};
  if (axis == 1) return {0, 2};
  return {0, 1};
}

std::string holeId(const std::vector<BoxHole>& holes, size_t i) {
  return holes[i].name.empty() ? "hole " + std::to_string(i) : "hole '" + holes[i].name + "'";
}

}  // namespace

Mesh makeBoxWithHoles(const Eigen::Vector3d& size_m, const std::vector<BoxHole>& holes,
                      int segments) {
  for (int i = 0; i < 3; ++i) requirePositive(size_m[i], "box size");
  if (!holes.empty() && (segments < 8 || segments % 4 != 0)) {
    throw std::invalid_argument("box hole segments must be a multiple of 4 and at least 8, got " +
                                std::to_string(segments));
  }
  const Eigen::Vector3d half = 0.5 * size_m;
  const int n = segments;
  int L = 0;  // the longest axis: faces along it are cut into columns across it
  for (int a = 1; a < 3; ++a) {
    if (size_m[a] > size_m[L]) L = a;
  }

  // A cell: the square of half-width h around a hole on its two faces, in the face's
  // (u, v) axes (u = L on the four long faces), framed by a column [c0, c1] along u
  // that spans the whole face along v.
  struct Cell {
    int axis, u, v;
    double cu, cv, r, h, c0, c1;
  };
  std::vector<Cell> cells;
  std::vector<double> breaks{-half[L], half[L]};
  int end_holes = 0;
  for (size_t i = 0; i < holes.size(); ++i) {
    const BoxHole& hole = holes[i];
    const std::string id = holeId(holes, i);
    if (hole.axis < 0 || hole.axis > 2)
      throw std::invalid_argument(id + ": axis must be 0, 1 or 2");
    requirePositive(hole.diameter_m, id + " diameter");
    const auto pq = planeAxes(hole.axis);
    Cell c{};
    c.axis = hole.axis;
    c.r = 0.5 * hole.diameter_m;
    const bool swap = hole.axis != L && pq[1] == L;
    c.u = swap ? pq[1] : pq[0];
    c.v = swap ? pq[0] : pq[1];
    c.cu = swap ? hole.centre_m[1] : hole.centre_m[0];
    c.cv = swap ? hole.centre_m[0] : hole.centre_m[1];
    const double du = half[c.u] - std::abs(c.cu), dv = half[c.v] - std::abs(c.cv);
    c.h = std::min({3.0 * c.r, 0.8 * du, 0.8 * dv});
    if (c.h < 1.25 * c.r) {
      throw std::invalid_argument(
          id + " (diameter " + num(hole.diameter_m) + " m at " + num(hole.centre_m[0]) + ", " +
          num(hole.centre_m[1]) + ") is too close to the face border: needs " + num6(1.5625 * c.r) +
          " m of material around its centre, has " + num6(std::min(du, dv)));
    }
    if (hole.axis == L) {
      if (++end_holes > 1) {
        throw std::invalid_argument(id +
                                    ": only one hole along the box's longest axis is supported");
      }
      c.c0 = -half[c.u];
      c.c1 = half[c.u];
    } else {
      c.c0 = std::max(c.cu - 1.5 * c.h, -half[L]);
      c.c1 = std::min(c.cu + 1.5 * c.h, half[L]);
      breaks.push_back(c.c0);
      breaks.push_back(c.c1);
    }
    cells.push_back(c);
  }
  // Sorted, with breakpoints closer than 1e-12 m merged and the bands snapped to them
  // (no sliver columns).
  std::sort(breaks.begin(), breaks.end());
  {
    std::vector<double> merged;
    for (double b : breaks) {
      if (merged.empty() || b - merged.back() > 1e-12) merged.push_back(b);
    }
    breaks = merged;
    auto snap = [&](double x) {
      return *std::min_element(breaks.begin(), breaks.end(), [&](double a, double b) {
        return std::abs(a - x) < std::abs(b - x);
      });
    };
    for (Cell& c : cells) {
      if (c.axis == L) continue;
      c.c0 = snap(c.c0);
      c.c1 = snap(c.c1);
    }
  }
  for (size_t i = 0; i < cells.size(); ++i) {
    for (size_t j = 0; j < i; ++j) {
      const Cell& a = cells[j];
      const Cell& b = cells[i];
      if (a.axis != L && b.axis != L && a.c0 < b.c1 && b.c0 < a.c1) {
        throw std::invalid_argument(holeId(holes, j) + " and " + holeId(holes, i) +
                                    " are too close along the box: the bands [" + num6(a.c0) +
                                    ", " + num6(a.c1) + "] and [" + num6(b.c0) + ", " + num6(b.c1) +
                                    "] m around them overlap");
      }
      if (a.axis != b.axis) {
        // Perpendicular axes: they meet unless separated along the third axis.
        const int third = 3 - a.axis - b.axis;
        const double ca = a.u == third ? a.cu : a.cv;
        const double cb = b.u == third ? b.cu : b.cv;
        if (std::abs(ca - cb) < a.r + b.r) {
          throw std::invalid_argument(holeId(holes, j) + " and " + holeId(holes, i) +
                                      " meet inside the box");
        }
      }
    }
  }

  Mesh m;
  struct Less {
    bool operator()(const Eigen::Vector3d& a, const Eigen::Vector3d& b) const {
      return std::lexicographical_compare(a.data(), a.data() + 3, b.data(), b.data() + 3);
    }
  };
  // Surface vertices are shared by exact position (all are computed from the same
  // breakpoints and half sizes, so equal points are bit-identical).
  std::map<Eigen::Vector3d, int, Less> ids;
  auto vertex = [&](const Eigen::Vector3d& p) {
    const auto [it, inserted] = ids.emplace(p, static_cast<int>(m.vertices_m.size()));
    if (inserted) m.vertices_m.push_back(p);
    return it->second;
  };
  // A point of the face normal to `axis` on `side`, from its (u, v) coordinates.
  auto at = [&](int axis, int side, int u, int v, double pu, double pv) {
    Eigen::Vector3d p;
    p[axis] = side == 0 ? -half[axis] : half[axis];
    p[u] = pu;
    p[v] = pv;
    return p;
  };
  // Ring vertices: cell i, side s (0 = -axis face, 1 = +axis face), k (angle 2 pi k / n
  // from +u towards +v).
  std::vector<std::array<int, 2>> ring_base(cells.size());
  for (size_t i = 0; i < cells.size(); ++i) {
    const Cell& c = cells[i];
    for (int s = 0; s < 2; ++s) {
      ring_base[i][s] = static_cast<int>(m.vertices_m.size());
      for (int k = 0; k < n; ++k) {
        const double a = 2.0 * M_PI * k / n;
        m.vertices_m.push_back(
            at(c.axis, s, c.u, c.v, c.cu + c.r * std::cos(a), c.cv + c.r * std::sin(a)));
      }
    }
  }
  auto ring = [&](size_t i, int s, int k) { return ring_base[i][s] + (k % n); };
  auto rightHanded = [](int u, int v, int axis) {
    return Eigen::Vector3d::Unit(u).cross(Eigen::Vector3d::Unit(v))[axis] > 0;
  };
  // Adds a triangle given counter-clockwise in the (u, v) plane of a face, flipped when
  // needed so that its normal is the face's outward normal.
  auto addFaceTriangle = [&](bool flip, int a, int b, int c) {
    if (flip) {
      m.triangles.push_back({a, c, b});
    } else {
      m.triangles.push_back({a, b, c});
    }
  };
  // The region [u0, u1] x [v0, v1] of a face minus cell `ci`: four trapezoids around
  // the cell square, then the corner fans to the ring.
  auto framedCell = [&](int axis, int side, int u, int v, double u0, double u1, double v0,
                        double v1, size_t ci, bool flip) {
    const Cell& c = cells[ci];
    auto P = [&](double pu, double pv) { return vertex(at(axis, side, u, v, pu, pv)); };
    const int c00 = P(u0, v0), c10 = P(u1, v0), c11 = P(u1, v1), c01 = P(u0, v1);
    const int k0 = P(c.cu + c.h, c.cv + c.h), k1 = P(c.cu - c.h, c.cv + c.h),
              k2 = P(c.cu - c.h, c.cv - c.h), k3 = P(c.cu + c.h, c.cv - c.h);
    addFaceTriangle(flip, c00, c10, k3);
    addFaceTriangle(flip, c00, k3, k2);
    addFaceTriangle(flip, c10, c11, k0);
    addFaceTriangle(flip, c10, k0, k3);
    addFaceTriangle(flip, c11, c01, k1);
    addFaceTriangle(flip, c11, k1, k0);
    addFaceTriangle(flip, c01, c00, k2);
    addFaceTriangle(flip, c01, k2, k1);
    // Corners K0..K3 at 45, 135, 225, 315 degrees; quadrant q fans ring vertices
    // q n/4 .. (q+1) n/4 to K_q, and a gap triangle joins K_q, K_{q+1} and the ring
    // vertex between them.
    const std::array<int, 4> K{k0, k1, k2, k3};
    const int q4 = n / 4;
    for (int q = 0; q < 4; ++q) {
      for (int k = q * q4; k < (q + 1) * q4; ++k) {
        addFaceTriangle(flip, ring(ci, side, k), K[q], ring(ci, side, k + 1));
      }
      addFaceTriangle(flip, K[q], K[(q + 1) % 4], ring(ci, side, (q + 1) * q4));
    }
  };

  for (int axis = 0; axis < 3; ++axis) {
    for (int side = 0; side < 2; ++side) {
      if (axis == L) {
        // End face: whole, or framed around its one hole.
        const auto pq = planeAxes(axis);
        const bool flip = rightHanded(pq[0], pq[1], axis) != (side == 1);
        int hole = -1;
        for (size_t i = 0; i < cells.size(); ++i) {
          if (cells[i].axis == L) hole = static_cast<int>(i);
        }
        if (hole >= 0) {
          framedCell(axis, side, pq[0], pq[1], -half[pq[0]], half[pq[0]], -half[pq[1]], half[pq[1]],
                     hole, flip);
        } else {
          auto P = [&](double pu, double pv) {
            return vertex(at(axis, side, pq[0], pq[1], pu, pv));
          };
          const int a = P(-half[pq[0]], -half[pq[1]]), b = P(half[pq[0]], -half[pq[1]]),
                    c = P(half[pq[0]], half[pq[1]]), d = P(-half[pq[0]], half[pq[1]]);
          addFaceTriangle(flip, a, b, c);
          addFaceTriangle(flip, a, c, d);
        }
        continue;
      }
      // Long face: columns along L between consecutive breakpoints.
      const int u = L, v = 3 - L - axis;
      const bool flip = rightHanded(u, v, axis) != (side == 1);
      for (size_t b = 0; b + 1 < breaks.size(); ++b) {
        const double u0 = breaks[b], u1 = breaks[b + 1];
        int hole = -1;
        for (size_t i = 0; i < cells.size(); ++i) {
          if (cells[i].axis == axis && cells[i].c0 == u0 && cells[i].c1 == u1) {
            hole = static_cast<int>(i);
          }
        }
        if (hole >= 0) {
          framedCell(axis, side, u, v, u0, u1, -half[v], half[v], hole, flip);
          continue;
        }
        auto P = [&](double pu, double pv) { return vertex(at(axis, side, u, v, pu, pv)); };
        const int p00 = P(u0, -half[v]), p10 = P(u1, -half[v]), p11 = P(u1, half[v]),
                  p01 = P(u0, half[v]);
        addFaceTriangle(flip, p00, p10, p11);
        addFaceTriangle(flip, p00, p11, p01);
      }
    }
  }
  // Hole walls, facing the hole axis.
  for (size_t i = 0; i < cells.size(); ++i) {
    const bool right = rightHanded(cells[i].u, cells[i].v, cells[i].axis);
    for (int k = 0; k < n; ++k) {
      const int lo0 = ring(i, 0, k), lo1 = ring(i, 0, k + 1), hi0 = ring(i, 1, k),
                hi1 = ring(i, 1, k + 1);
      if (right) {
        m.triangles.push_back({lo0, hi0, hi1});
        m.triangles.push_back({lo0, hi1, lo1});
      } else {
        m.triangles.push_back({lo0, hi1, hi0});
        m.triangles.push_back({lo0, lo1, hi1});
      }
    }
  }
  return m;
}

Mesh makeBox(const Eigen::Vector3d& size_m) { return makeBoxWithHoles(size_m, {}, 32); }

Mesh makeBoxWithHole(const Eigen::Vector3d& size_m, double diameter_m, int segments) {
  return makeBoxWithHoles(size_m, {BoxHole{2, Eigen::Vector2d::Zero(), diameter_m, ""}}, segments);
}

// ---------------------------------------------------------------------------
// assimp import.

std::string MeshImportOptions::validate() const {
  if (!(unit_scale > 0.0) || !std::isfinite(unit_scale)) {
    return "unit_scale must be positive and finite, got " + num(unit_scale);
  }
  return "";
}

namespace {

void collectNode(const aiScene* scene, const aiNode* node, const aiMatrix4x4& T_root_parent,
                 double scale, std::vector<Mesh>& out) {
  const aiMatrix4x4 T_root_node = T_root_parent * node->mTransformation;
  for (unsigned i = 0; i < node->mNumMeshes; ++i) {
    const aiMesh* am = scene->mMeshes[node->mMeshes[i]];
    if (!(am->mPrimitiveTypes & aiPrimitiveType_TRIANGLE)) continue;
    Mesh m;
    m.name = am->mName.length > 0 ? am->mName.C_Str() : node->mName.C_Str();
    m.vertices_m.reserve(am->mNumVertices);
    for (unsigned v = 0; v < am->mNumVertices; ++v) {
      const aiVector3D p = T_root_node * am->mVertices[v];
      m.vertices_m.emplace_back(scale * p.x, scale * p.y, scale * p.z);
    }
    for (unsigned f = 0; f < am->mNumFaces; ++f) {
      const aiFace& face = am->mFaces[f];
      if (face.mNumIndices != 3) continue;
      m.triangles.push_back({static_cast<int>(face.mIndices[0]), static_cast<int>(face.mIndices[1]),
                             static_cast<int>(face.mIndices[2])});
    }
    // A mirroring node transform flips the winding: restore outward orientation.
    if (T_root_node.Determinant() < 0) {
      for (auto& t : m.triangles) std::swap(t[1], t[2]);
    }
    if (am->mMaterialIndex < scene->mNumMaterials) {
      aiColor4D diffuse;
      if (scene->mMaterials[am->mMaterialIndex]->Get(AI_MATKEY_COLOR_DIFFUSE, diffuse) ==
          aiReturn_SUCCESS) {
        m.colour_rgb = Eigen::Vector3d(diffuse.r, diffuse.g, diffuse.b).cwiseMax(0.0).cwiseMin(1.0);
      }
    }
    m = weldVertices(m);
    if (!m.triangles.empty()) out.push_back(std::move(m));
  }
  for (unsigned c = 0; c < node->mNumChildren; ++c) {
    collectNode(scene, node->mChildren[c], T_root_node, scale, out);
  }
}

}  // namespace

std::vector<Mesh> importMeshes(const std::string& path, const MeshImportOptions& options) {
  if (const std::string why = options.validate(); !why.empty()) {
    throw std::invalid_argument("mesh import options: " + why);
  }
  if (!fs::exists(path)) throw ParseError({path, 0, 0}, "cannot open file: no such file");
  Assimp::Importer importer;
  importer.SetPropertyInteger(AI_CONFIG_PP_RVC_FLAGS,
                              aiComponent_NORMALS | aiComponent_TANGENTS_AND_BITANGENTS |
                                  aiComponent_COLORS | aiComponent_TEXCOORDS |
                                  aiComponent_BONEWEIGHTS | aiComponent_ANIMATIONS |
                                  aiComponent_TEXTURES | aiComponent_LIGHTS | aiComponent_CAMERAS);
  importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE,
                              aiPrimitiveType_POINT | aiPrimitiveType_LINE);
  const unsigned flags = aiProcess_Triangulate | aiProcess_RemoveComponent |
                         aiProcess_JoinIdenticalVertices | aiProcess_SortByPType;
  const aiScene* scene = importer.ReadFile(path, flags);
  if (scene == nullptr || scene->mRootNode == nullptr) {
    std::string why = importer.GetErrorString();
    if (why.empty()) why = "unknown error";
    throw ParseError({path, 0, 0}, "assimp cannot read the file: " + why);
  }
  std::vector<Mesh> meshes;
  collectNode(scene, scene->mRootNode, aiMatrix4x4(), options.unit_scale, meshes);
  if (meshes.empty()) throw ParseError({path, 0, 0}, "the file holds no triangles");
  const std::string stem = fs::path(path).stem().string();
  for (size_t i = 0; i < meshes.size(); ++i) {
    if (meshes[i].name.empty()) meshes[i].name = stem + "_" + std::to_string(i + 1);
  }
  if (options.merge) {
    Mesh all = weldVertices(mergeMeshes(meshes, stem));
    return {all};
  }
  return meshes;
}

// ---------------------------------------------------------------------------
// .obj and .stl writers.

void writeObj(const std::string& path, const Mesh& mesh) {
  const fs::path p(path);
  const std::string material = mesh.name.empty() ? "material" : mesh.name;
  std::ofstream out = openForWrite(path);
  out << "# Wavefront OBJ written by Linework (linework::models::writeObj); units: metres\n";
  if (mesh.colour_rgb) {
    const std::string mtl = p.stem().string() + ".mtl";
    std::ofstream m = openForWrite((p.parent_path() / mtl).string());
    m << "# Material of " << p.filename().string() << ", written by Linework\n";
    m << "newmtl " << material << "\n";
    m << "Kd " << num((*mesh.colour_rgb)[0]) << " " << num((*mesh.colour_rgb)[1]) << " "
      << num((*mesh.colour_rgb)[2]) << "\n";
    finishWrite(m, (p.parent_path() / mtl).string());
    out << "mtllib " << mtl << "\n";
  }
  out << "o " << (mesh.name.empty() ? p.stem().string() : mesh.name) << "\n";
  for (const auto& v : mesh.vertices_m) {
    out << "v " << num(v[0]) << " " << num(v[1]) << " " << num(v[2]) << "\n";
  }
  if (mesh.colour_rgb) out << "usemtl " << material << "\n";
  for (const auto& t : mesh.triangles) {
    out << "f " << t[0] + 1 << " " << t[1] + 1 << " " << t[2] + 1 << "\n";
  }
  finishWrite(out, path);
}

void writeStl(const std::string& path, const Mesh& mesh, StlEncoding encoding) {
  auto normalOf = [&](const std::array<int, 3>& t) {
    const auto& a = mesh.vertices_m[t[0]];
    Eigen::Vector3d n = (mesh.vertices_m[t[1]] - a).cross(mesh.vertices_m[t[2]] - a);
    const double len = n.norm();
    return len > 0 ? Eigen::Vector3d(n / len) : Eigen::Vector3d::Zero();
  };
  const std::string name = mesh.name.empty() ? fs::path(path).stem().string() : mesh.name;
  if (encoding == StlEncoding::Ascii) {
    std::ofstream out = openForWrite(path);
    out << "solid " << name << "\n";
    for (const auto& t : mesh.triangles) {
      const Eigen::Vector3d n = normalOf(t);
      out << "  facet normal " << num(n[0]) << " " << num(n[1]) << " " << num(n[2]) << "\n";
      out << "    outer loop\n";
      for (int k = 0; k < 3; ++k) {
        const auto& v = mesh.vertices_m[t[k]];
        out << "      vertex " << num(v[0]) << " " << num(v[1]) << " " << num(v[2]) << "\n";
      }
      out << "    endloop\n  endfacet\n";
    }
    out << "endsolid " << name << "\n";
    finishWrite(out, path);
    return;
  }
  std::ofstream out = openForWrite(path, true);
  char header[80] = {};
  const std::string text = "Linework binary STL, metres: " + name;
  std::memcpy(header, text.data(), std::min<size_t>(text.size(), sizeof(header)));
  out.write(header, sizeof(header));
  auto putU32 = [&](std::uint32_t v) {
    const unsigned char b[4] = {static_cast<unsigned char>(v), static_cast<unsigned char>(v >> 8),
                                static_cast<unsigned char>(v >> 16),
                                static_cast<unsigned char>(v >> 24)};
    out.write(reinterpret_cast<const char*>(b), 4);
  };
  auto putF32 = [&](double d) {
    const float f = static_cast<float>(d);
    std::uint32_t u = 0;
    std::memcpy(&u, &f, 4);
    putU32(u);
  };
  putU32(static_cast<std::uint32_t>(mesh.triangles.size()));
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3d n = normalOf(t);
    for (int i = 0; i < 3; ++i) putF32(n[i]);
    for (int k = 0; k < 3; ++k) {
      for (int i = 0; i < 3; ++i) putF32(mesh.vertices_m[t[k]][i]);
    }
    const char attr[2] = {0, 0};
    out.write(attr, 2);
  }
  finishWrite(out, path);
}

// ---------------------------------------------------------------------------
// .cao export.

namespace {

// Turn of the path a -> b -> c about the normal n (positive: left, convex for CCW).
double turn(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
            const Eigen::Vector3d& n) {
  return (b - a).cross(c - b).dot(n);
}

// Newell normal of a polygon (not normalised).
Eigen::Vector3d newellNormal(const std::vector<Eigen::Vector3d>& pts) {
  Eigen::Vector3d n = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < pts.size(); ++i) {
    const auto& c = pts[i];
    const auto& d = pts[(i + 1) % pts.size()];
    n += Eigen::Vector3d((c.y() - d.y()) * (c.z() + d.z()), (c.z() - d.z()) * (c.x() + d.x()),
                         (c.x() - d.x()) * (c.y() + d.y()));
  }
  return n;
}

}  // namespace

namespace {

// Removes vertices where the loop goes straight on (180 degrees).
void dropCollinear(std::vector<int>& loop, const std::vector<Eigen::Vector3d>& V) {
  bool removed = true;
  while (removed && loop.size() > 3) {
    removed = false;
    for (size_t i = 0; i < loop.size() && loop.size() > 3; ++i) {
      const size_t m = loop.size();
      const auto& a = V[loop[(i + m - 1) % m]];
      const auto& b = V[loop[i]];
      const auto& c = V[loop[(i + 1) % m]];
      const double scale = (b - a).norm() * (c - b).norm();
      if ((b - a).cross(c - b).norm() <= 1e-9 * scale && (b - a).dot(c - b) > 0) {
        loop.erase(loop.begin() + static_cast<long>(i));
        removed = true;
      }
    }
  }
}

// True when the loop turns left (about n) at every vertex and once around in total.
bool isConvexLoop(const std::vector<int>& loop, const std::vector<Eigen::Vector3d>& V,
                  const Eigen::Vector3d& n) {
  const size_t m = loop.size();
  if (m < 3) return false;
  double total = 0.0;
  for (size_t i = 0; i < m; ++i) {
    const auto& a = V[loop[(i + m - 1) % m]];
    const auto& b = V[loop[i]];
    const auto& c = V[loop[(i + 1) % m]];
    const Eigen::Vector3d e1 = b - a, e2 = c - b;
    const double t = e1.cross(e2).dot(n);
    if (t < -1e-12 * e1.norm() * e2.norm()) return false;
    total += std::atan2(t, e1.dot(e2));
  }
  return std::abs(total - 2.0 * M_PI) < 1e-6;
}

}  // namespace

CaoModel toCao(const Mesh& mesh, const CaoExportOptions& options) {
  CaoModel cao;
  cao.name = mesh.name;
  const auto& V = mesh.vertices_m;
  const size_t nt = mesh.triangles.size();
  std::vector<Eigen::Vector3d> normal(nt, Eigen::Vector3d::Zero());
  std::vector<bool> degenerate(nt, false);
  std::unordered_map<std::uint64_t, int> edge_tri;
  for (size_t i = 0; i < nt; ++i) {
    const auto& t = mesh.triangles[i];
    const Eigen::Vector3d n = (V[t[1]] - V[t[0]]).cross(V[t[2]] - V[t[0]]);
    if (n.norm() <= 0.0 || t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) {
      degenerate[i] = true;  // no face
      continue;
    }
    normal[i] = n.normalized();
    for (int k = 0; k < 3; ++k)
      edge_tri.emplace(edgeKey(t[k], t[(k + 1) % 3]), static_cast<int>(i));
  }
  const double cos_tol = std::cos(options.coplanar_angle_deg * M_PI / 180.0);
  auto thirdVertex = [&](int t, int u, int v) {
    for (int k = 0; k < 3; ++k) {
      const int w = mesh.triangles[t][k];
      if (w != u && w != v) return w;
    }
    return -1;
  };
  // Neighbour of triangle t across its directed edge (u, v) when coplanar with the
  // plane (n, d), else -1.
  auto coplanarNeighbour = [&](int u, int v, const Eigen::Vector3d& n, double d) {
    const auto it = edge_tri.find(edgeKey(v, u));
    if (it == edge_tri.end()) return -1;
    const int t = it->second;
    if (normal[t].dot(n) < cos_tol) return -1;
    const int w = thirdVertex(t, u, v);
    if (w < 0 || std::abs(n.dot(V[w]) - d) > options.coplanar_distance_m) return -1;
    return t;
  };

  std::vector<std::vector<int>> polygons;
  std::vector<bool> in_region(nt, false);
  for (size_t seed = 0; seed < nt; ++seed) {
    if (degenerate[seed] || in_region[seed]) continue;
    const Eigen::Vector3d n = normal[seed];
    const double d = n.dot(V[mesh.triangles[seed][0]]);
    // 1. The connected coplanar region of the seed.
    std::vector<int> region{static_cast<int>(seed)};
    in_region[seed] = true;
    if (options.merge_coplanar) {
      for (size_t q = 0; q < region.size(); ++q) {
        const auto& t = mesh.triangles[region[q]];
        for (int k = 0; k < 3; ++k) {
          const int nb = coplanarNeighbour(t[k], t[(k + 1) % 3], n, d);
          if (nb >= 0 && !in_region[nb] && !degenerate[nb]) {
            in_region[nb] = true;
            region.push_back(nb);
          }
        }
      }
    }
    // 2. A region bounded by one convex loop is one face (a fan's centre drops out).
    if (region.size() > 1) {
      std::set<std::uint64_t> inner;
      for (int t : region) {
        for (int k = 0; k < 3; ++k) {
          inner.insert(edgeKey(mesh.triangles[t][k], mesh.triangles[t][(k + 1) % 3]));
        }
      }
      std::unordered_map<int, int> next;
      bool pinched = false;
      for (int t : region) {
        for (int k = 0; k < 3; ++k) {
          const int a = mesh.triangles[t][k], b = mesh.triangles[t][(k + 1) % 3];
          if (inner.count(edgeKey(b, a))) continue;
          if (!next.emplace(a, b).second) pinched = true;
        }
      }
      if (!pinched && !next.empty()) {
        std::vector<int> loop{next.begin()->first};
        while (loop.size() <= next.size()) {
          const auto it = next.find(loop.back());
          if (it == next.end() || it->second == loop.front()) break;
          loop.push_back(it->second);
        }
        if (loop.size() == next.size()) {  // a single loop holds every boundary edge
          dropCollinear(loop, V);
          if (isConvexLoop(loop, V, n)) {
            polygons.push_back(std::move(loop));
            continue;
          }
        }
      }
    }
    // 3. Otherwise grow convex polygons greedily inside the region.
    std::vector<bool> taken(nt, true);
    for (int t : region) taken[t] = false;
    for (int start : region) {
      if (taken[start]) continue;
      taken[start] = true;
      const auto& ts = mesh.triangles[start];
      std::vector<int> loop{ts[0], ts[1], ts[2]};
      bool grown = options.merge_coplanar;
      while (grown) {
        grown = false;
        for (size_t i = 0; i < loop.size(); ++i) {
          const size_t m = loop.size();
          const int u = loop[i], v = loop[(i + 1) % m];
          const int t = coplanarNeighbour(u, v, n, d);
          if (t < 0 || taken[t]) continue;
          const int w = thirdVertex(t, u, v);
          if (std::find(loop.begin(), loop.end(), w) != loop.end()) continue;
          const int prev = loop[(i + m - 1) % m], next_v = loop[(i + 2) % m];
          auto convex = [&](int a, int b, int c) {
            const double scale = (V[b] - V[a]).norm() * (V[c] - V[b]).norm();
            return turn(V[a], V[b], V[c], n) >= -1e-12 * scale;
          };
          if (!convex(prev, u, w) || !convex(u, w, v) || !convex(w, v, next_v)) continue;
          loop.insert(loop.begin() + static_cast<long>(i) + 1, w);
          taken[t] = true;
          grown = true;
        }
      }
      dropCollinear(loop, V);
      polygons.push_back(std::move(loop));
    }
  }
  // Keep only the points the faces use, in first-use order.
  std::vector<int> remap(V.size(), -1);
  for (const auto& poly : polygons) {
    CaoModel::Face face;
    for (int vi : poly) {
      if (remap[vi] < 0) {
        remap[vi] = static_cast<int>(cao.points_m.size());
        cao.points_m.push_back(V[vi]);
      }
      face.indices.push_back(remap[vi]);
    }
    cao.faces_from_points.push_back(std::move(face));
  }
  return cao;
}

namespace {

// Ear clipping of a planar polygon given by points; returns triangles as indices into
// `idx`. Falls back to a fan for what is left when no ear is found.
void triangulatePolygon(const std::vector<Eigen::Vector3d>& pts, const std::vector<int>& idx,
                        std::vector<std::array<int, 3>>& out) {
  if (idx.size() < 3) return;
  std::vector<Eigen::Vector3d> poly;
  for (int i : idx) poly.push_back(pts[i]);
  const Eigen::Vector3d n = newellNormal(poly);
  std::vector<int> rest(idx.size());
  for (size_t i = 0; i < rest.size(); ++i) rest[i] = static_cast<int>(i);
  auto P = [&](int i) -> const Eigen::Vector3d& { return poly[i]; };
  auto inside = [&](const Eigen::Vector3d& p, int a, int b, int c) {
    return turn(P(a), P(b), p, n) > 0 && turn(P(b), P(c), p, n) > 0 && turn(P(c), P(a), p, n) > 0;
  };
  while (rest.size() > 3) {
    bool clipped = false;
    const size_t m = rest.size();
    for (size_t i = 0; i < m; ++i) {
      const int a = rest[(i + m - 1) % m], b = rest[i], c = rest[(i + 1) % m];
      if (turn(P(a), P(b), P(c), n) <= 0) continue;
      bool ear = true;
      for (int j : rest) {
        if (j != a && j != b && j != c && inside(P(j), a, b, c)) {
          ear = false;
          break;
        }
      }
      if (!ear) continue;
      out.push_back({idx[a], idx[b], idx[c]});
      rest.erase(rest.begin() + static_cast<long>(i));
      clipped = true;
      break;
    }
    if (!clipped) break;
  }
  for (size_t i = 1; i + 1 < rest.size(); ++i) {
    out.push_back({idx[rest[0]], idx[rest[i]], idx[rest[i + 1]]});
  }
}

}  // namespace

Mesh toMesh(const CaoModel& cao) {
  Mesh m;
  m.name = cao.name;
  m.vertices_m = cao.points_m;
  for (const auto& f : cao.faces_from_points)
    triangulatePolygon(cao.points_m, f.indices, m.triangles);
  for (const auto& f : cao.faces_from_lines) {
    // The polygon corners are the first points of the lines, in order.
    std::vector<int> corners;
    for (int li : f.indices) corners.push_back(cao.lines[li].a);
    triangulatePolygon(cao.points_m, corners, m.triangles);
  }
  return m;
}

// ---------------------------------------------------------------------------
// .cao text.

namespace {

// ViSP reads a name up to the next quote and a comment line up to 256 characters:
// names lose quotes and line breaks, the comment is cut short.
std::string caoSafe(const std::string& text, size_t max_size) {
  std::string s;
  for (char c : text) s += (c == '"' || c == '\n' || c == '\r') ? '_' : c;
  return s.substr(0, max_size);
}

std::string caoParam(const std::string& name) {
  if (name.empty()) return "";
  return " name=\"" + caoSafe(name, 200) + "\"";
}

}  // namespace

std::string caoText(const CaoModel& cao) {
  std::ostringstream s;
  s << "V1\n";
  s << "# ViSP CAD model (.cao) written by Linework (linework::models::caoText)";
  if (!cao.name.empty()) s << ": " << caoSafe(cao.name, 160);
  s << "\n# Units: metres, in the object's frame.\n";
  s << "# 3D points\n" << cao.points_m.size() << "\n";
  for (const auto& p : cao.points_m) s << num(p[0]) << " " << num(p[1]) << " " << num(p[2]) << "\n";
  s << "# 3D lines\n" << cao.lines.size() << "\n";
  for (const auto& l : cao.lines) s << l.a << " " << l.b << caoParam(l.name) << "\n";
  s << "# Faces from 3D lines\n" << cao.faces_from_lines.size() << "\n";
  for (const auto& f : cao.faces_from_lines) {
    s << f.indices.size();
    for (int i : f.indices) s << " " << i;
    s << caoParam(f.name) << "\n";
  }
  s << "# Faces from 3D points\n" << cao.faces_from_points.size() << "\n";
  for (const auto& f : cao.faces_from_points) {
    s << f.indices.size();
    for (int i : f.indices) s << " " << i;
    s << caoParam(f.name) << "\n";
  }
  s << "# 3D cylinders (axis point, axis point, radius)\n" << cao.cylinders.size() << "\n";
  for (const auto& c : cao.cylinders) {
    s << c.axis_a << " " << c.axis_b << " " << num(c.radius_m) << caoParam(c.name) << "\n";
  }
  s << "# 3D circles (radius, centre, two more points of the circle's plane)\n"
    << cao.circles.size() << "\n";
  for (const auto& c : cao.circles) {
    s << num(c.radius_m) << " " << c.centre << " " << c.plane_a << " " << c.plane_b
      << caoParam(c.name) << "\n";
  }
  return s.str();
}

void writeCao(const std::string& path, const CaoModel& cao) {
  std::ofstream out = openForWrite(path);
  out << caoText(cao);
  finishWrite(out, path);
}

// ---------------------------------------------------------------------------
// Primitive tracker models.

CaoModel caoBox(const Eigen::Vector3d& size_m, const std::vector<BoxHole>& holes) {
  for (int i = 0; i < 3; ++i) requirePositive(size_m[i], "box size");
  // Reuse the mesh builder for the corner layout and orientation: 8 points, 6 quads.
  CaoModel cao = toCao(makeBox(size_m));
  const Eigen::Vector3d half = 0.5 * size_m;
  int index = 0;
  for (const BoxHole& h : holes) {
    requirePositive(h.diameter_m, "hole diameter");
    const auto uv = planeAxes(h.axis);
    for (int side = 0; side < 2; ++side) {
      const double sign = side == 0 ? -1.0 : 1.0;
      Eigen::Vector3d centre;
      centre[h.axis] = sign * half[h.axis];
      centre[uv[0]] = h.centre_m[0];
      centre[uv[1]] = h.centre_m[1];
      const double r = 0.5 * h.diameter_m;
      // Two points on the plane, so that (a - c) x (b - c) is the outward normal.
      Eigen::Vector3d a = centre, b = centre;
      a[uv[0]] += r;
      b[uv[1]] += r;
      const Eigen::Vector3d outward = sign * Eigen::Vector3d::Unit(h.axis);
      if ((a - centre).cross(b - centre).dot(outward) < 0) std::swap(a, b);
      const int c0 = static_cast<int>(cao.points_m.size());
      cao.points_m.push_back(centre);
      cao.points_m.push_back(a);
      cao.points_m.push_back(b);
      CaoModel::Circle circle;
      circle.radius_m = r;
      circle.centre = c0;
      circle.plane_a = c0 + 1;
      circle.plane_b = c0 + 2;
      circle.name = (h.name.empty() ? "hole" + std::to_string(index) : h.name) +
                    (side == 0 ? "_minus_" : "_plus_") + "xyz"[h.axis];
      cao.circles.push_back(circle);
    }
    ++index;
  }
  return cao;
}

CaoModel caoFrustum(double bottom_radius_m, double top_radius_m, double length_m,
                    double radius_tolerance_m) {
  requirePositive(bottom_radius_m, "frustum bottom radius");
  requirePositive(top_radius_m, "frustum top radius");
  requirePositive(length_m, "frustum length");
  requirePositive(radius_tolerance_m, "radius tolerance");
  CaoModel cao;
  const double dr = std::abs(top_radius_m - bottom_radius_m);
  const int k =
      std::clamp(static_cast<int>(std::ceil(dr / (2.0 * radius_tolerance_m) - 1e-12)), 1, 64);
  for (int i = 0; i <= k; ++i) cao.points_m.emplace_back(0.0, 0.0, length_m * i / k);
  for (int i = 0; i < k; ++i) {
    const double s = (i + 0.5) / k;
    CaoModel::Cylinder c;
    c.axis_a = i;
    c.axis_b = i + 1;
    // Rounded to 1e-9 m so that the file reads well; far below the tolerance.
    c.radius_m = std::round((bottom_radius_m + s * (top_radius_m - bottom_radius_m)) * 1e9) / 1e9;
    c.name = k == 1 ? "side" : "side" + std::to_string(i);
    cao.cylinders.push_back(c);
  }
  // End circles: bottom faces -z, top faces +z.
  const int nb = static_cast<int>(cao.points_m.size());
  cao.points_m.emplace_back(0.0, bottom_radius_m, 0.0);
  cao.points_m.emplace_back(bottom_radius_m, 0.0, 0.0);
  cao.points_m.emplace_back(top_radius_m, 0.0, length_m);
  cao.points_m.emplace_back(0.0, top_radius_m, length_m);
  cao.circles.push_back({bottom_radius_m, 0, nb, nb + 1, "bottom"});
  cao.circles.push_back({top_radius_m, k, nb + 2, nb + 3, "top"});
  return cao;
}

// ---------------------------------------------------------------------------
// importCad.

std::string CadImportOptions::validate() const {
  if (std::string why = mesh.validate(); !why.empty()) return why;
  if (!(cao.coplanar_angle_deg >= 0.0) || !(cao.coplanar_distance_m >= 0.0)) {
    return "coplanar tolerances must be non-negative";
  }
  return "";
}

namespace {

std::string safeName(const std::string& raw) {
  std::string s;
  for (char c : raw) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '_' || c == '-';
    s += ok ? c : '_';
  }
  if (s.empty()) s = "mesh";
  return s;
}

}  // namespace

ImportSummary importCad(const std::string& input, const std::string& out_dir,
                        const CadImportOptions& options) {
  if (const std::string why = options.validate(); !why.empty()) {
    throw std::invalid_argument("CAD import options: " + why);
  }
  std::vector<Mesh> meshes = importMeshes(input, options.mesh);
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) throw std::runtime_error(out_dir + ": cannot create folder: " + ec.message());

  ImportSummary summary;
  summary.input = input;
  summary.out_dir = out_dir;
  std::set<std::string> taken;
  std::vector<CaoModel> caos;
  for (auto& mesh : meshes) {
    std::string base = safeName(mesh.name);
    std::string name = base;
    for (int i = 2; taken.count(name); ++i) name = base + "_" + std::to_string(i);
    taken.insert(name);
    mesh.name = name;
    ImportedMeshFiles files;
    files.name = name;
    files.obj_file = (fs::path(out_dir) / (name + ".obj")).string();
    files.stl_file = (fs::path(out_dir) / (name + ".stl")).string();
    files.cao_file = (fs::path(out_dir) / (name + ".cao")).string();
    summary.meshes.push_back(files);
  }
  summary.environment_yaml_file = (fs::path(out_dir) / "environment_snippet.yaml").string();
  if (!options.overwrite) {
    for (const auto& f : summary.meshes) {
      for (const auto& p : {f.obj_file, f.stl_file, f.cao_file}) {
        if (fs::exists(p)) throw std::runtime_error(p + ": exists (use overwrite to replace it)");
      }
    }
    if (fs::exists(summary.environment_yaml_file)) {
      throw std::runtime_error(summary.environment_yaml_file +
                               ": exists (use overwrite to replace it)");
    }
  }

  std::ostringstream yaml;
  yaml << "# Environment DB objects imported by Linework from "
       << fs::path(input).filename().string() << " (unit_scale " << num(options.mesh.unit_scale)
       << ").\n"
       << "# Paste under `objects:` of an environment.yaml in this folder and set parent and "
          "pose.\n";
  for (size_t i = 0; i < meshes.size(); ++i) {
    const Mesh& mesh = meshes[i];
    ImportedMeshFiles& f = summary.meshes[i];
    writeObj(f.obj_file, mesh);
    writeStl(f.stl_file, mesh, options.stl_encoding);
    const CaoModel cao = toCao(mesh, options.cao);
    writeCao(f.cao_file, cao);
    f.vertices = static_cast<int>(mesh.vertices_m.size());
    f.triangles = static_cast<int>(mesh.triangles.size());
    f.cao_faces = static_cast<int>(cao.faces_from_points.size());
    f.bounds = boundingBox(mesh);
    summary.total_vertices += f.vertices;
    summary.total_triangles += f.triangles;
    summary.total_cao_faces += f.cao_faces;
    const Eigen::Vector3d size = f.bounds.max_m - f.bounds.min_m;
    yaml << "- name: " << f.name << "\n"
         << "  parent: world\n"
         << "  pose: {xyz: [0, 0, 0], rpy_deg: [0, 0, 0]}\n"
         << "  mesh: {file: " << f.name << ".obj}\n"
         << "  tracker_model: " << f.name << ".cao\n";
    if (mesh.colour_rgb) {
      yaml << "  colour_rgb: [" << num((*mesh.colour_rgb)[0]) << ", " << num((*mesh.colour_rgb)[1])
           << ", " << num((*mesh.colour_rgb)[2]) << "]\n";
    }
    yaml << "  note: \"" << f.vertices << " vertices, " << f.triangles << " triangles, "
         << f.cao_faces << " .cao faces; bounding box " << num(size[0]) << " x " << num(size[1])
         << " x " << num(size[2]) << " m\"\n";
  }
  summary.environment_yaml = yaml.str();
  std::ofstream out = openForWrite(summary.environment_yaml_file);
  out << summary.environment_yaml;
  finishWrite(out, summary.environment_yaml_file);
  std::ostringstream msg;
  msg << "imported " << meshes.size() << (meshes.size() == 1 ? " mesh" : " meshes") << " ("
      << summary.total_vertices << " vertices, " << summary.total_triangles << " triangles, "
      << summary.total_cao_faces << " .cao faces) from " << input << " into " << out_dir;
  summary.message = msg.str();
  return summary;
}

}  // namespace linework::models
