// Triangle meshes: primitive builders, CAD import (assimp) and the mesh formats of
// the Environment DB (Wavefront .obj, binary/ASCII .stl, ViSP .cao).
//
// Conventions
// - Vertices are in metres, in the frame of the object the mesh belongs to.
// - Triangles are counter-clockwise seen from outside: for a triangle (a, b, c) the
//   outward normal is (b - a) x (c - a) (right-hand rule). A closed mesh built this
//   way has a positive signed volume.
// - "Closed" means every undirected edge is used by exactly two triangles, once in
//   each direction (an oriented 2-manifold without boundary).
//
// The ViSP .cao format (as read by vpMbTracker::loadCAOModel, version "V1"): a text
// file with, in this order, a header line "V1", then six sections, each a count line
// followed by that many records, one record per line:
//   1. 3D points        "X Y Z"                  (metres, object frame; index from 0)
//   2. 3D lines         "i j [name=...]"         (indices of two points)
//   3. faces from lines "n l0 l1 ... [name=...]" (n indices of lines)
//   4. faces from points "n p0 p1 ... [name=...]" (n point indices, counter-clockwise
//                                                 seen from outside: ViSP takes the
//                                                 Newell normal as the outward normal)
//   5. cylinders        "i j radius [name=...]"  (two points on the axis, radius in m)
//   6. circles          "radius c p q [name=...]"(centre c, and p, q two more points of
//                                                 the circle's plane)
// Lines starting with '#' are comments. ViSP reads its comments only between records,
// and text after the numbers of a point record is ignored.
//
// Includes (ViSP 3.5's loadCAOModel): right after the header, any number of lines
//   load("part.cao"[, t=[x; y; z]][, tu=[a; b; c]])
// each load a part (path relative to the including file's folder, or absolute) whose
// points are mapped into the including file's frame by T = (translation t in metres,
// rotation vector tu in radians, or degrees with a "deg" suffix). The including file
// still needs its own six sections (counts of 0 are fine). readCao flattens a model
// the way ViSP builds it: depth first, a file's includes before its own primitives,
// and a file loaded once already anywhere in the model is not loaded again (ViSP
// skips it with a warning; so a part cannot be instanced twice). An include cycle is
// an error here (ViSP only warns), naming the load line and the chain of files.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace linework::models {

/// A triangle mesh in metres.
struct Mesh {
  std::string name;                           ///< Optional (CAD node or file name).
  std::vector<Eigen::Vector3d> vertices_m;    ///< Positions in the mesh's frame [m].
  std::vector<std::array<int, 3>> triangles;  ///< Vertex indices, CCW seen from outside.
  std::optional<Eigen::Vector3d> colour_rgb;  ///< Diffuse colour, each in [0, 1].
};

struct BoundingBox {
  Eigen::Vector3d min_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d max_m = Eigen::Vector3d::Zero();
};

/// Axis-aligned bounding box of the vertices (both corners zero for an empty mesh).
BoundingBox boundingBox(const Mesh& mesh);
/// Sum of the triangle areas [m^2].
double surfaceArea(const Mesh& mesh);
/// Signed volume by the divergence theorem, sum over triangles of a.(b x c) / 6 [m^3].
/// Exact for a closed mesh (independent of the origin); positive when outward-oriented.
double signedVolume(const Mesh& mesh);
/// True when every undirected edge is used by exactly two triangles, in opposite
/// directions. Empty meshes are not closed.
bool isClosed(const Mesh& mesh);
/// The mesh with every vertex mapped by T_new_old (p_new = T_new_old * p_old).
Mesh transformed(const Mesh& mesh, const Eigen::Isometry3d& T_new_old);
/// One mesh holding all triangles of `meshes` (vertex indices offset, names dropped,
/// colour of the first mesh that has one).
Mesh mergeMeshes(std::span<const Mesh> meshes, const std::string& name = "");
/// Merges vertices at exactly the same position and drops the vertices no triangle
/// uses and triangles that use one vertex twice. Keeps triangle order.
Mesh weldVertices(const Mesh& mesh);

// ---------------------------------------------------------------------------
// Primitive builders (all closed, outward-oriented).

/// Box of size_m = (x, y, z) centred on the origin, edges along the axes: 8 vertices,
/// 12 triangles. Throws std::invalid_argument for a non-positive size.
Mesh makeBox(const Eigen::Vector3d& size_m);

/// Truncated cone with its axis on z, bottom disc of radius bottom_radius_m at z = 0,
/// top disc of radius top_radius_m at z = length_m, sides approximated by `segments`
/// planar quads (vertices on the true circles at angles 2 pi k / segments from +x).
/// 2 * segments + 2 vertices (disc centres included), 4 * segments triangles.
/// Throws std::invalid_argument for segments < 3 or non-positive dimensions.
Mesh makeFrustum(double bottom_radius_m, double top_radius_m, double length_m, int segments);
/// makeFrustum(radius_m, radius_m, length_m, segments).
Mesh makeCylinder(double radius_m, double length_m, int segments);

/// A round hole drilled straight through a box along one of its axes.
struct BoxHole {
  int axis = 2;                                        ///< 0 = x, 1 = y, 2 = z.
  Eigen::Vector2d centre_m = Eigen::Vector2d::Zero();  ///< In the two other axes, in
                                                       ///< increasing order ((y, z) for
                                                       ///< axis x, (x, z) for y, (x, y) for z).
  double diameter_m = 0.0;
  std::string name;  ///< Used in error messages; "hole <index>" when empty.
};

/// Box of size_m centred on the origin with round through-holes, each approximated
/// by a regular `segments`-gon inscribed in the true circle (segments a multiple of 4,
/// at least 8).
///
/// Construction: the four faces along the box's longest axis L are cut into columns
/// across L. Each hole through one of them gets a square "cell" of half-width
/// h = min(1.5 d, 0.8 * distance from its centre to the face borders), which must be at
/// least 0.625 d, inside a column (a band of half-width 1.5 h along L spanning the face);
/// the band minus the cell is four trapezoids and the cell minus the hole polygon is
/// fanned from the polygon to the four cell corners. Other columns are two triangles.
/// The end faces (normal to L) are whole, or framed the same way around at most one
/// hole along L. The hole wall is `segments` quads. The result is closed, with no
/// T-junctions. Bands of different holes must not overlap along L (holes through the
/// long faces must be about 3 d apart along L), whatever face they go through.
///
/// Exact enclosed volume: V = sx*sy*sz - sum over holes of A_n(r) * L, where L is the
/// box extent along the hole axis and A_n(r) = (n/2) r^2 sin(2 pi / n) is the area
/// of the inscribed n-gon. It differs from the analytic box-minus-cylinders volume by
/// sum of L r^2 (pi - (n/2) sin(2 pi/n)) <= sum of L r^2 (2 pi^3 / (3 n^2)) (the hole
/// is slightly too small, so the mesh volume is slightly too large).
///
/// Throws std::invalid_argument (with the reason) when a hole is too close to a face
/// border, two bands overlap, holes along different axes meet inside the box, more
/// than one hole runs along L, or a dimension is not positive.
Mesh makeBoxWithHoles(const Eigen::Vector3d& size_m, const std::vector<BoxHole>& holes,
                      int segments = 32);
/// One hole of diameter_m through the centre of the box along z.
Mesh makeBoxWithHole(const Eigen::Vector3d& size_m, double diameter_m, int segments = 32);

// ---------------------------------------------------------------------------
// CAD import through assimp and the DB mesh formats.

struct MeshImportOptions {
  /// Multiplies every coordinate: 1 for files in metres, 0.001 for millimetres,
  /// 0.0254 for inches. Must be positive and finite.
  double unit_scale = 1.0;
  /// True: one mesh for the whole file (named after the file stem). False: one mesh
  /// per mesh instance of the file's node tree (named after the assimp mesh or node).
  bool merge = false;
  /// Empty when the options are usable, else the reason.
  std::string validate() const;
};

/// Reads a CAD or mesh file through Assimp::Importer (any format assimp 5.2 reads:
/// .3ds, .obj, .stl, .dae, .ply, .fbx, ...), with triangulation, joining of identical
/// vertices (by position only: normals and texture coordinates are dropped first) and
/// removal of degenerate triangles. Node transforms are applied, so every mesh is in
/// the file's root frame, then scaled by unit_scale. Points and lines are dropped.
/// Colour: the material's diffuse colour when it has one.
/// Throws ParseError naming the file (with assimp's message) when assimp cannot read
/// it or it holds no triangles, std::invalid_argument for bad options.
std::vector<Mesh> importMeshes(const std::string& path, const MeshImportOptions& options = {});

/// Wavefront .obj: "o <name>", "v x y z" lines, "f i j k" (1-based). When the mesh
/// has a colour, a material file <stem>.mtl is written beside it (Kd = colour) and
/// referenced with mtllib/usemtl. Numbers are written with the shortest text that
/// reads back exactly. Throws std::runtime_error when the file cannot be written.
void writeObj(const std::string& path, const Mesh& mesh);

enum class StlEncoding { Binary, Ascii };
/// STL, binary (80-byte header that does not start with "solid", uint32 count, per
/// triangle 12 little-endian floats and a uint16 0) or ASCII ("solid <name>" ...).
/// STL stores single-precision floats without sharing: readers get 3 vertices per
/// triangle, which importMeshes joins again. Throws std::runtime_error on write errors.
void writeStl(const std::string& path, const Mesh& mesh,
              StlEncoding encoding = StlEncoding::Binary);

/// The content of a ViSP .cao file (see the format at the top of this header).
struct CaoModel {
  struct Line {
    int a = 0, b = 0;
    std::string name;
  };
  struct Face {
    std::vector<int> indices;  ///< Point indices (faces from points) or line indices.
    std::string name;
  };
  struct Cylinder {
    int axis_a = 0, axis_b = 0;  ///< Two points on the axis, limiting the height.
    double radius_m = 0.0;
    std::string name;
  };
  struct Circle {
    double radius_m = 0.0;
    int centre = 0;
    int plane_a = 0, plane_b = 0;  ///< (a - c) x (b - c) is the outward normal.
    std::string name;
  };
  std::string name;  ///< Written as a comment; not part of ViSP's format.
  std::vector<Eigen::Vector3d> points_m;
  std::vector<Line> lines;
  std::vector<Face> faces_from_lines;
  std::vector<Face> faces_from_points;
  std::vector<Cylinder> cylinders;
  std::vector<Circle> circles;
};

struct CaoExportOptions {
  /// Merge adjacent coplanar triangles greedily into convex polygons (a box gives 6
  /// quads, a cylinder cap one polygon). False writes one face per triangle.
  bool merge_coplanar = true;
  /// Triangles are coplanar when their normals differ by less than this angle ...
  double coplanar_angle_deg = 0.01;
  /// ... and the vertex lies this close to the polygon's plane.
  double coplanar_distance_m = 1e-6;
};

/// The mesh as points and faces from points. With merge_coplanar, each face is a
/// convex union of coplanar triangles with its collinear vertices removed; coplanar
/// regions that are not convex (e.g. a face with a hole) stay cut into several convex
/// faces, whose shared edges ViSP will try to track although they are not visible
/// edges. The face count is reported by the faces_from_points size.
CaoModel toCao(const Mesh& mesh, const CaoExportOptions& options = {});
/// Triangles of the faces (faces from points and faces from lines, by ear clipping in
/// the face's plane). Lines, cylinders and circles carry no surface and are skipped.
Mesh toMesh(const CaoModel& cao);

/// The .cao text (V1). Names of lines, faces, cylinders and circles are written as
/// name="..." parameters. Numbers round-trip exactly.
std::string caoText(const CaoModel& cao);
/// Writes caoText(cao). Throws std::runtime_error when the file cannot be written.
void writeCao(const std::string& path, const CaoModel& cao);
/// Reads a V1 (or V2: the image coordinates after each point are skipped) .cao file,
/// its load(...) includes flattened into one model (see the top of this header).
/// Errors (bad header, count, index out of range, missing section, a bad load(...)
/// line, an included file that cannot be opened, an include cycle) throw ParseError
/// with the file:line where the problem is (inside an included file: that file).
CaoModel readCao(const std::string& path);
/// Same on in-memory text; `name` is the file name used in messages and the folder
/// that relative includes start from.
CaoModel parseCao(const std::string& text, const std::string& name);

/// Tracker model of a box of size_m centred on the origin: 8 points and 6 quads, plus
/// a circle for each end of each hole in `holes` (the rims are edges the tracker can
/// follow; the holes are not cut from the faces, which are only visibility masks).
CaoModel caoBox(const Eigen::Vector3d& size_m, const std::vector<BoxHole>& holes = {});
/// Tracker model of makeFrustum(...): ViSP cylinders along z (the limbs) and a circle
/// at each end. A cone is cut into k stacked cylinders, k = ceil(|r_top - r_bottom| /
/// (2 * radius_tolerance_m)) capped at 64, each with the mean radius of its slice, so
/// the limbs are within radius_tolerance_m of the cone (a true cylinder uses k = 1).
CaoModel caoFrustum(double bottom_radius_m, double top_radius_m, double length_m,
                    double radius_tolerance_m = 0.001);

// ---------------------------------------------------------------------------
// CAD import to DB files (the library part of `linework models import`).

struct CadImportOptions {
  MeshImportOptions mesh;  ///< Units and merging.
  StlEncoding stl_encoding = StlEncoding::Binary;
  CaoExportOptions cao;
  bool overwrite = false;  ///< Replace existing files in the output folder.
  /// Empty when usable, else the reason.
  std::string validate() const;
};

struct ImportedMeshFiles {
  std::string name;      ///< Mesh name, made safe for file names (A-Z a-z 0-9 _ -).
  std::string obj_file;  ///< Paths as written (outDir / name + extension).
  std::string stl_file;
  std::string cao_file;
  int vertices = 0;
  int triangles = 0;
  int cao_faces = 0;  ///< Polygons in the .cao after coplanar merging.
  BoundingBox bounds;
};

struct ImportSummary {
  std::string input;    ///< The file read.
  std::string out_dir;  ///< The folder written.
  std::vector<ImportedMeshFiles> meshes;
  int total_vertices = 0;
  int total_triangles = 0;
  int total_cao_faces = 0;
  std::string environment_yaml_file;  ///< outDir/environment_snippet.yaml.
  std::string environment_yaml;       ///< Its text: one DB object per mesh.
  std::string message;                ///< One line for people: "imported 3 meshes ...".
};

/// Imports `input` with importMeshes and writes, per mesh, <name>.obj, <name>.stl and
/// <name>.cao into out_dir (created if needed), plus environment_snippet.yaml listing
/// them as Environment DB objects (parent world, identity pose, mesh file .obj,
/// tracker_model .cao, colour when known) ready to paste under `objects:`.
/// Names are made unique (suffix _2, _3, ...). Throws ParseError for unreadable input,
/// std::runtime_error when a file exists and overwrite is false or cannot be written,
/// std::invalid_argument for bad options.
ImportSummary importCad(const std::string& input, const std::string& out_dir,
                        const CadImportOptions& options = {});

}  // namespace linework::models
