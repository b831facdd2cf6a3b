// Mesh builders, assimp import, .obj/.stl/.cao writers, .cao reader and importCad.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <support/files.hpp>

#include <linework/models/environment.hpp>
#include <linework/models/errors.hpp>
#include <linework/models/mesh.hpp>

namespace lm = linework::models;
namespace fs = std::filesystem;

namespace {

// A fresh folder per test under the system temp folder.
fs::path tempDir() { return linework::testing::testTempDir(); }
using linework::testing::readText;
using linework::testing::writeText;

// Area of the regular n-gon inscribed in a circle of radius r.
double polygonArea(int n, double r) { return 0.5 * n * r * r * std::sin(2.0 * M_PI / n); }

void expectVectorNear(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double tol) {
  EXPECT_LE((a - b).norm(), tol) << "got [" << a.transpose() << "] expected [" << b.transpose()
                                 << "]";
}

}  // namespace

// ---------------------------------------------------------------------------
// Primitives.

TEST(MeshPrimitives, BoxIsClosedWithExactVolume) {
  const lm::Mesh box = lm::makeBox({0.1, 0.2, 0.3});
  EXPECT_EQ(box.vertices_m.size(), 8u);
  EXPECT_EQ(box.triangles.size(), 12u);
  EXPECT_TRUE(lm::isClosed(box));
  EXPECT_NEAR(lm::signedVolume(box), 0.1 * 0.2 * 0.3, 1e-15);
  EXPECT_NEAR(lm::surfaceArea(box), 2 * (0.02 + 0.03 + 0.06), 1e-15);
  const lm::BoundingBox bb = lm::boundingBox(box);
  expectVectorNear(bb.min_m, {-0.05, -0.1, -0.15}, 1e-15);
  expectVectorNear(bb.max_m, {0.05, 0.1, 0.15}, 1e-15);
}

TEST(MeshPrimitives, FrustumIsClosedWithPyramidFrustumVolume) {
  for (int n : {3, 8, 48}) {
    const double r0 = 0.175, r1 = 0.095, length = 12.0;
    const lm::Mesh m = lm::makeFrustum(r0, r1, length, n);
    EXPECT_EQ(m.vertices_m.size(), static_cast<size_t>(2 * n + 2));
    EXPECT_EQ(m.triangles.size(), static_cast<size_t>(4 * n));
    EXPECT_TRUE(lm::isClosed(m)) << n;
    // Frustum of a pyramid with similar n-gon ends: V = L/3 (B0 + B1 + sqrt(B0 B1)), exact.
    const double b0 = polygonArea(n, r0), b1 = polygonArea(n, r1);
    EXPECT_NEAR(lm::signedVolume(m), length / 3.0 * (b0 + b1 + std::sqrt(b0 * b1)), 1e-12) << n;
  }
  EXPECT_THROW(lm::makeCylinder(0.1, 1.0, 2), std::invalid_argument);
  EXPECT_THROW(lm::makeCylinder(0.0, 1.0, 8), std::invalid_argument);
}

// The crossarm primitive: closed, and its volume is the box minus the inscribed
// polygonal prism exactly; against the analytic box minus cylinder it errs by
// L r^2 (pi - (n/2) sin(2 pi / n)) <= L r^2 2 pi^3 / (3 n^2), always on the large side.
TEST(MeshPrimitives, BoxWithHoleIsClosedAndVolumeMatchesBoxMinusCylinder) {
  const Eigen::Vector3d size(0.075, 0.075, 0.075);
  const double d = 0.018, r = d / 2, L = size.z();
  for (int n : {8, 16, 32, 64}) {
    const lm::Mesh m = lm::makeBoxWithHole(size, d, n);
    EXPECT_TRUE(lm::isClosed(m)) << n;
    const double box = size.prod();
    const double exact_polygonal = box - polygonArea(n, r) * L;
    EXPECT_NEAR(lm::signedVolume(m), exact_polygonal, 1e-15) << n;
    const double analytic = box - M_PI * r * r * L;
    const double bound = L * r * r * 2.0 * std::pow(M_PI, 3) / (3.0 * n * n);
    const double error = lm::signedVolume(m) - analytic;
    EXPECT_GE(error, 0.0) << n;
    EXPECT_LE(error, bound) << n;
  }
}

TEST(MeshPrimitives, BoxWithHolesAlongSeveralAxesIsClosed) {
  // The default crossarm: two horizontal holes along x, three vertical along z.
  const Eigen::Vector3d size(0.075, 1.8, 0.075);
  std::vector<lm::BoxHole> holes = {{0, {-0.84, 0.0}, 0.018, "h0"},
                                    {0, {0.84, 0.0}, 0.018, "h1"},
                                    {2, {0.0, -0.75}, 0.018, "v0"},
                                    {2, {0.0, 0.3}, 0.018, "v1"},
                                    {2, {0.0, 0.75}, 0.018, "v2"}};
  const int n = 32;
  const lm::Mesh m = lm::makeBoxWithHoles(size, holes, n);
  EXPECT_TRUE(lm::isClosed(m));
  double expected = size.prod();
  for (const auto& h : holes) expected -= polygonArea(n, h.diameter_m / 2) * size[h.axis];
  EXPECT_NEAR(lm::signedVolume(m), expected, 1e-15);

  // One hole along each axis of a cube, passing each other.
  const Eigen::Vector3d cube(0.3, 0.3, 0.3);
  const std::vector<lm::BoxHole> three = {
      {0, {-0.08, -0.08}, 0.02, "x"}, {1, {0.08, 0.08}, 0.02, "y"}, {2, {-0.08, 0.08}, 0.02, "z"}};
  const lm::Mesh c = lm::makeBoxWithHoles(cube, three, 16);
  EXPECT_TRUE(lm::isClosed(c));
  EXPECT_NEAR(lm::signedVolume(c), cube.prod() - 3 * polygonArea(16, 0.01) * 0.3, 1e-15);

  // Bad layouts are refused with the reason.
  try {
    lm::makeBoxWithHoles(size, {{0, {0.895, 0.0}, 0.018, "edge"}}, n);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()),
              "hole 'edge' (diameter 0.018 m at 0.895, 0) is too close to the face border: needs "
              "0.0140625 m of material around its centre, has 0.005");
  }
  EXPECT_THROW(
      lm::makeBoxWithHoles(size, {{2, {0, 0.3}, 0.018, "a"}, {2, {0, 0.31}, 0.018, "b"}}, n),
      std::invalid_argument);
  EXPECT_THROW(
      lm::makeBoxWithHoles(size, {{0, {0.3, 0}, 0.018, "a"}, {2, {0, 0.305}, 0.018, "b"}}, n),
      std::invalid_argument);
  EXPECT_THROW(lm::makeBoxWithHole(size, 0.018, 30), std::invalid_argument);
}

TEST(MeshPrimitives, OpenMeshIsNotClosed) {
  lm::Mesh m = lm::makeBox({1, 1, 1});
  m.triangles.pop_back();
  EXPECT_FALSE(lm::isClosed(m));
  EXPECT_FALSE(lm::isClosed(lm::Mesh{}));
}

// ---------------------------------------------------------------------------
// assimp import of files we write.

TEST(MeshImport, ObjWrittenByUsReadsBackThroughAssimp) {
  const fs::path dir = tempDir();
  lm::Mesh box = lm::makeBox({0.075, 1.8, 0.075});
  box.name = "crossarm";
  box.colour_rgb = Eigen::Vector3d(0.25, 0.5, 0.75);
  lm::writeObj((dir / "crossarm.obj").string(), box);
  EXPECT_TRUE(fs::exists(dir / "crossarm.mtl"));

  const auto meshes = lm::importMeshes((dir / "crossarm.obj").string());
  ASSERT_EQ(meshes.size(), 1u);
  const lm::Mesh& m = meshes[0];
  EXPECT_EQ(m.name, "crossarm");
  EXPECT_EQ(m.vertices_m.size(), 8u);
  EXPECT_EQ(m.triangles.size(), 12u);
  EXPECT_TRUE(lm::isClosed(m));
  const lm::BoundingBox bb = lm::boundingBox(m);
  // assimp stores single-precision floats.
  expectVectorNear(bb.min_m, {-0.0375, -0.9, -0.0375}, 1e-6);
  expectVectorNear(bb.max_m, {0.0375, 0.9, 0.0375}, 1e-6);
  EXPECT_NEAR(lm::signedVolume(m), 0.075 * 1.8 * 0.075, 1e-8);
  ASSERT_TRUE(m.colour_rgb.has_value());
  expectVectorNear(*m.colour_rgb, {0.25, 0.5, 0.75}, 1e-6);
}

TEST(MeshImport, BinaryAndAsciiStlJoinVerticesAgain) {
  const fs::path dir = tempDir();
  const lm::Mesh hole = lm::makeBoxWithHole({0.075, 0.075, 0.075}, 0.018, 16);
  for (auto encoding : {lm::StlEncoding::Binary, lm::StlEncoding::Ascii}) {
    const std::string path =
        (dir / (encoding == lm::StlEncoding::Binary ? "b.stl" : "a.stl")).string();
    lm::writeStl(path, hole, encoding);
    const auto meshes = lm::importMeshes(path);
    ASSERT_EQ(meshes.size(), 1u) << path;
    const lm::Mesh& m = meshes[0];
    // STL repeats every vertex per triangle; importMeshes joins them again.
    EXPECT_EQ(m.vertices_m.size(), hole.vertices_m.size()) << path;
    EXPECT_EQ(m.triangles.size(), hole.triangles.size()) << path;
    EXPECT_TRUE(lm::isClosed(m)) << path;
    const lm::BoundingBox bb = lm::boundingBox(m);
    expectVectorNear(bb.min_m, Eigen::Vector3d::Constant(-0.0375), 1e-6);
    expectVectorNear(bb.max_m, Eigen::Vector3d::Constant(0.0375), 1e-6);
    EXPECT_NEAR(lm::signedVolume(m), lm::signedVolume(hole), 1e-9) << path;
  }
  // Binary STL header must not start with "solid" (readers would take it for ASCII).
  EXPECT_NE(readText(dir / "b.stl").rfind("solid", 0), 0u);
}

TEST(MeshImport, UnitScaleNodesAndMerge) {
  const fs::path dir = tempDir();
  // Two objects in millimetres.
  writeText(dir / "two.obj",
            "o first\n"
            "v 0 0 0\nv 1000 0 0\nv 0 1000 0\n"
            "f 1 2 3\n"
            "o second\n"
            "v 0 0 500\nv 2000 0 500\nv 0 2000 500\nv 2000 2000 500\n"
            "f 4 5 7\nf 5 6 7\n");
  lm::MeshImportOptions mm;
  mm.unit_scale = 0.001;
  const auto parts = lm::importMeshes((dir / "two.obj").string(), mm);
  ASSERT_EQ(parts.size(), 2u);
  EXPECT_EQ(parts[0].name, "first");
  EXPECT_EQ(parts[1].name, "second");
  EXPECT_EQ(parts[1].triangles.size(), 2u);
  expectVectorNear(lm::boundingBox(parts[1]).max_m, {2.0, 2.0, 0.5}, 1e-9);
  mm.merge = true;
  const auto merged = lm::importMeshes((dir / "two.obj").string(), mm);
  ASSERT_EQ(merged.size(), 1u);
  EXPECT_EQ(merged[0].name, "two");
  EXPECT_EQ(merged[0].vertices_m.size(), 7u);
  EXPECT_EQ(merged[0].triangles.size(), 3u);

  lm::MeshImportOptions bad;
  bad.unit_scale = 0.0;
  EXPECT_EQ(bad.validate(), "unit_scale must be positive and finite, got 0");
  EXPECT_THROW(lm::importMeshes((dir / "two.obj").string(), bad), std::invalid_argument);
}

TEST(MeshImport, ErrorsNameTheFile) {
  const fs::path dir = tempDir();
  const std::string missing = (dir / "missing.stl").string();
  try {
    lm::importMeshes(missing);
    FAIL() << "expected ParseError";
  } catch (const lm::ParseError& e) {
    EXPECT_EQ(std::string(e.what()), missing + ": cannot open file: no such file");
  }
  // A binary STL that claims 1000 triangles but holds none.
  std::string truncated(80, 'x');
  truncated += std::string("\xe8\x03\x00\x00", 4);
  writeText(dir / "truncated.stl", truncated);
  const std::string path = (dir / "truncated.stl").string();
  try {
    lm::importMeshes(path);
    FAIL() << "expected ParseError";
  } catch (const lm::ParseError& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.rfind(path + ": assimp cannot read the file: ", 0), 0u) << what;
    EXPECT_EQ(e.where().file, path);
  }
}

// ---------------------------------------------------------------------------
// ViSP .cao.

TEST(Cao, BoxMergesToSixQuadsAndRoundTrips) {
  lm::Mesh box = lm::makeBox({0.075, 1.8, 0.075});
  box.name = "CrossArm";
  const lm::CaoModel cao = lm::toCao(box);
  EXPECT_EQ(cao.points_m.size(), 8u);
  ASSERT_EQ(cao.faces_from_points.size(), 6u);
  for (const auto& f : cao.faces_from_points) EXPECT_EQ(f.indices.size(), 4u);

  const std::string text = lm::caoText(cao);
  EXPECT_EQ(text.rfind("V1\n", 0), 0u);
  const lm::CaoModel back = lm::parseCao(text, "box.cao");
  ASSERT_EQ(back.points_m.size(), cao.points_m.size());
  for (size_t i = 0; i < cao.points_m.size(); ++i) {
    EXPECT_EQ(back.points_m[i], cao.points_m[i]);  // exact: shortest round-trip numbers
  }
  ASSERT_EQ(back.faces_from_points.size(), 6u);
  for (size_t i = 0; i < 6; ++i) {
    EXPECT_EQ(back.faces_from_points[i].indices, cao.faces_from_points[i].indices);
  }
  const lm::Mesh m = lm::toMesh(back);
  EXPECT_TRUE(lm::isClosed(m));
  EXPECT_NEAR(lm::signedVolume(m), 0.075 * 1.8 * 0.075, 1e-15);

  // Outward orientation as ViSP expects: Newell normal of each face points away from
  // the centre (the box is centred on the origin).
  for (const auto& f : back.faces_from_points) {
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero(), normal = Eigen::Vector3d::Zero();
    for (size_t k = 0; k < f.indices.size(); ++k) {
      const auto& p = back.points_m[f.indices[k]];
      const auto& q = back.points_m[f.indices[(k + 1) % f.indices.size()]];
      centroid += p / f.indices.size();
      normal += p.cross(q);
    }
    EXPECT_GT(normal.dot(centroid), 0.0);
  }
}

TEST(Cao, WriteReadRoundTripOfFileWithAllSections) {
  const fs::path dir = tempDir();
  lm::CaoModel cao = lm::caoBox({0.075, 1.8, 0.075}, {{0, {-0.84, 0.0}, 0.018, ""}});
  const lm::CaoModel pole = lm::caoFrustum(0.175, 0.095, 12.0);
  EXPECT_EQ(pole.cylinders.size(), 40u);  // ceil(0.08 / 0.002)
  EXPECT_EQ(pole.circles.size(), 2u);
  cao.lines.push_back({0, 1, "an edge"});
  cao.faces_from_lines.push_back({{0}, "one line face"});
  cao.cylinders.push_back({0, 1, 0.01, "rod"});
  cao.faces_from_points[0].name = "front";
  const std::string path = (dir / "all.cao").string();
  lm::writeCao(path, cao);
  const lm::CaoModel back = lm::readCao(path);
  EXPECT_EQ(back.points_m, cao.points_m);
  ASSERT_EQ(back.lines.size(), 1u);
  EXPECT_EQ(back.lines[0].b, 1);
  EXPECT_EQ(back.lines[0].name, "an edge");
  ASSERT_EQ(back.faces_from_lines.size(), 1u);
  EXPECT_EQ(back.faces_from_lines[0].name, "one line face");
  EXPECT_EQ(back.faces_from_points.size(), 6u);
  EXPECT_EQ(back.faces_from_points[0].name, "front");
  ASSERT_EQ(back.cylinders.size(), 1u);
  EXPECT_EQ(back.cylinders[0].radius_m, 0.01);
  EXPECT_EQ(back.cylinders[0].name, "rod");
  ASSERT_EQ(back.circles.size(), 2u);
  EXPECT_EQ(back.circles[0].radius_m, 0.009);
  EXPECT_EQ(back.circles[1].name, "hole0_plus_x");
  // The circle's (a - c) x (b - c) is the outward normal: -x face first, then +x.
  for (int i = 0; i < 2; ++i) {
    const auto& c = back.circles[i];
    const Eigen::Vector3d n = (back.points_m[c.plane_a] - back.points_m[c.centre])
                                  .cross(back.points_m[c.plane_b] - back.points_m[c.centre]);
    EXPECT_GT(n.x() * (i == 0 ? -1.0 : 1.0), 0.0);
  }
}

TEST(Cao, CoplanarMergeKeepsAreaAndVolumeOfRoundMeshes) {
  const lm::Mesh cyl = lm::makeCylinder(0.065, 0.18, 32);
  const lm::CaoModel cao = lm::toCao(cyl);
  EXPECT_EQ(cao.faces_from_points.size(), 32u + 2u);  // side quads and two 32-gon caps
  EXPECT_EQ(cao.points_m.size(), 64u);                // the cap centres are dropped
  const lm::Mesh back = lm::toMesh(lm::parseCao(lm::caoText(cao), "cyl.cao"));
  EXPECT_TRUE(lm::isClosed(back));
  EXPECT_NEAR(lm::signedVolume(back), lm::signedVolume(cyl), 1e-15);

  // A face with a hole is not convex: it stays cut into convex pieces (the arcs are
  // reflex, so each hole segment keeps a face of its own); the 4 other box faces are
  // quads and the wall 32 quads.
  const lm::Mesh holed = lm::makeBoxWithHole({0.075, 0.075, 0.075}, 0.018, 32);
  const lm::CaoModel holed_cao = lm::toCao(holed);
  size_t quads = 0;
  for (const auto& f : holed_cao.faces_from_points) quads += f.indices.size() == 4 ? 1 : 0;
  EXPECT_GE(quads, 4u + 32u);
  EXPECT_LT(holed_cao.faces_from_points.size(), holed.triangles.size());
  EXPECT_GE(holed_cao.faces_from_points.size(), 2u * 32u + 4u + 32u);
  const lm::Mesh holed_back = lm::toMesh(lm::parseCao(lm::caoText(holed_cao), "h.cao"));
  EXPECT_NEAR(lm::signedVolume(holed_back), lm::signedVolume(holed), 1e-15);
  EXPECT_NEAR(lm::surfaceArea(holed_back), lm::surfaceArea(holed), 1e-15);

  lm::CaoExportOptions no_merge;
  no_merge.merge_coplanar = false;
  EXPECT_EQ(lm::toCao(cyl, no_merge).faces_from_points.size(), cyl.triangles.size());
}

TEST(Cao, ReaderErrorsNameFileAndLine) {
  auto message = [](const std::string& text) {
    try {
      lm::parseCao(text, "bad.cao");
    } catch (const lm::ParseError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(message("V3\n0\n"), "bad.cao:1: bad .cao header 'V3', expected V1 or V2");
  EXPECT_EQ(message("V1\n# points\n2\n0 0 0\n1 0 0\n# lines\n1\n0 2\n"),
            "bad.cao:8: line point index 2 is out of range (2 defined)");
  EXPECT_EQ(message("V1\n1\n0 0 x\n"), "bad.cao:3: point coordinate must be a number, got 'x'");
  EXPECT_EQ(message("V1\n1\n0 0 0\n0\n"),
            "bad.cao:4: unexpected end of file, expected count of faces from lines");
  // Old files without the cylinder and circle sections are fine, as in ViSP.
  EXPECT_EQ(message("V1\n1\n0 0 0\n0\n0\n0\n"), "no error");
}

// ViSP's load(...) includes: nested, relative to the including file, with the part's
// pose t=[...], tu=[...] (ViSP 3.5's syntax); a file loaded twice is taken once, as ViSP
// does. Exact: the flattened points are the part's points mapped by T, compared with
// the same map done here (Eigen, the same operations in the same order).
TEST(CaoIncludes, NestedRelativeIncludesFlattenInViSPsOrder) {
  const fs::path dir = tempDir();
  fs::create_directories(dir / "parts" / "deep");
  const lm::CaoModel box = lm::caoBox({0.1, 0.2, 0.3});
  const lm::CaoModel rod = lm::caoFrustum(0.01, 0.01, 0.5);  // a cylinder and two circles
  lm::writeCao((dir / "parts" / "deep" / "rod.cao").string(), rod);
  writeText(dir / "parts" / "box.cao",
            "V1\n# the rod, 1 m along x and turned 90 deg about z\n"
            "load(\"deep/rod.cao\", t=[1; 0; 0], tu=[0; 0; 90deg])\n" +
                lm::caoText(box).substr(3));
  writeText(dir / "main.cao",
            "V1\nload(\"parts/box.cao\")\n  load(\"parts/deep/rod.cao\")\n"
            "1\n0 0 2\n0\n0\n0\n0\n1\n0.05 0 0 0\n");
  const lm::CaoModel m = lm::readCao((dir / "main.cao").string());
  EXPECT_EQ(m.name, "main");
  // The rod (through box.cao), then the box, then main's own point; the second load of
  // rod.cao is skipped.
  const size_t nr = rod.points_m.size(), nb = box.points_m.size();
  ASSERT_EQ(m.points_m.size(), nr + nb + 1);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(1, 0, 0);
  T.linear() = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  for (size_t i = 0; i < nr; ++i) EXPECT_EQ(m.points_m[i], T * rod.points_m[i]) << i;
  for (size_t i = 0; i < nb; ++i) EXPECT_EQ(m.points_m[nr + i], box.points_m[i]) << i;
  EXPECT_EQ(m.points_m.back(), Eigen::Vector3d(0, 0, 2));
  ASSERT_EQ(m.cylinders.size(), rod.cylinders.size());
  EXPECT_EQ(m.cylinders[0].axis_a, rod.cylinders[0].axis_a);
  EXPECT_EQ(m.cylinders[0].radius_m, rod.cylinders[0].radius_m);
  ASSERT_EQ(m.faces_from_points.size(), box.faces_from_points.size());
  for (size_t f = 0; f < box.faces_from_points.size(); ++f) {
    for (size_t k = 0; k < box.faces_from_points[f].indices.size(); ++k) {
      EXPECT_EQ(m.faces_from_points[f].indices[k],
                box.faces_from_points[f].indices[k] + static_cast<int>(nr));
    }
  }
  ASSERT_EQ(m.circles.size(), rod.circles.size() + 1);
  EXPECT_EQ(m.circles.back().centre, static_cast<int>(nr + nb));  // main's own point
  EXPECT_EQ(m.circles.back().radius_m, 0.05);
}

TEST(CaoIncludes, RefusesCyclesMissingFilesAndBadParametersNamingThePlace) {
  const fs::path dir = tempDir();
  auto message = [&](const fs::path& file) {
    try {
      lm::readCao(file.string());
    } catch (const lm::ParseError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string a = (dir / "a.cao").string(), b = (dir / "b.cao").string();
  writeText(a, "V1\nload(\"b.cao\")\n0\n0\n0\n0\n");
  writeText(b, "V1\n# back to a\nload(\"a.cao\")\n0\n0\n0\n0\n");
  EXPECT_EQ(message(a),
            b + ":3: load(\"a.cao\") is an include cycle: " + a + " -> " + b + " -> " + a);
  writeText(a, "V1\nload(\"a.cao\")\n");
  EXPECT_EQ(message(a), a + ":2: load(\"a.cao\") is an include cycle: " + a + " -> " + a);
  writeText(a, "V1\nload(\"sub/none.cao\")\n");
  EXPECT_EQ(message(a),
            a + ":2: cannot open the included file '" + (dir / "sub/none.cao").string() + "'");
  writeText(a, "V1\nload(\"b.cao\", s=[1; 2; 3])\n");
  EXPECT_EQ(message(a), a + ":2: load(...): unknown parameter 's=[1; 2; 3]', expected "
                            "t=[x; y; z] (m) or tu=[a; b; c] (rad or deg)");
  writeText(a, "V1\nload(\"b.cao\", t=[1; 2])\n");
  EXPECT_EQ(message(a), a + ":2: load(...): t=[...] needs 3 numbers separated by ';', got '1; 2'");
  writeText(a, "V1\nload(b.cao)\n");
  EXPECT_EQ(message(a), a + ":2: load(...) needs a quoted file name, as in load(\"part.cao\")");
  // A file of includes only still needs its sections, as ViSP reads it.
  writeText(b, "V1\n0\n0\n0\n0\n");
  writeText(a, "V1\nload(\"b.cao\")\n");
  EXPECT_EQ(message(a), a + ":2: missing the 3D points section");
  // An error inside an included file names that file and its line.
  writeText(b, "V1\n1\n0 0 x\n");
  writeText(a, "V1\nload(\"b.cao\")\n");
  EXPECT_EQ(message(a), b + ":3: point coordinate must be a number, got 'x'");
}

// ---------------------------------------------------------------------------
// importCad.

TEST(ImportCad, WritesMeshesTrackerModelsAndDbSnippet) {
  const fs::path dir = tempDir();
  const fs::path input = dir / "cad" / "assembly.obj";
  fs::create_directories(input.parent_path());
  // Two parts in millimetres, one a box and one a box with a hole.
  {
    lm::Mesh a = lm::makeBox({75, 1800, 75});
    lm::Mesh b = lm::transformed(lm::makeBoxWithHole({75, 75, 75}, 18, 16),
                                 Eigen::Isometry3d(Eigen::Translation3d(0, 0, 500)));
    std::ofstream out(input);
    out << "o Cross-Arm.1\n";
    for (const auto& v : a.vertices_m) out << "v " << v.x() << " " << v.y() << " " << v.z() << "\n";
    for (const auto& t : a.triangles)
      out << "f " << t[0] + 1 << " " << t[1] + 1 << " " << t[2] + 1 << "\n";
    out << "o Block\n";
    const int off = static_cast<int>(a.vertices_m.size());
    for (const auto& v : b.vertices_m) out << "v " << v.x() << " " << v.y() << " " << v.z() << "\n";
    for (const auto& t : b.triangles) {
      out << "f " << t[0] + 1 + off << " " << t[1] + 1 + off << " " << t[2] + 1 + off << "\n";
    }
  }
  lm::CadImportOptions options;
  options.mesh.unit_scale = 0.001;
  const fs::path out_dir = dir / "db";
  const lm::ImportSummary s = lm::importCad(input.string(), out_dir.string(), options);
  ASSERT_EQ(s.meshes.size(), 2u);
  EXPECT_EQ(s.meshes[0].name, "Cross-Arm_1");
  EXPECT_EQ(s.meshes[1].name, "Block");
  EXPECT_EQ(s.meshes[0].vertices, 8);
  EXPECT_EQ(s.meshes[0].triangles, 12);
  EXPECT_EQ(s.meshes[0].cao_faces, 6);
  EXPECT_EQ(s.total_triangles,
            12 + static_cast<int>(lm::makeBoxWithHole({75, 75, 75}, 18, 16).triangles.size()));
  expectVectorNear(s.meshes[0].bounds.max_m, {0.0375, 0.9, 0.0375}, 1e-6);
  for (const auto& f : s.meshes) {
    EXPECT_TRUE(fs::exists(f.obj_file)) << f.obj_file;
    EXPECT_TRUE(fs::exists(f.stl_file)) << f.stl_file;
    EXPECT_TRUE(fs::exists(f.cao_file)) << f.cao_file;
    EXPECT_EQ(lm::readCao(f.cao_file).faces_from_points.size(), static_cast<size_t>(f.cao_faces));
  }
  EXPECT_EQ(s.message, "imported 2 meshes (" + std::to_string(s.total_vertices) + " vertices, " +
                           std::to_string(s.total_triangles) + " triangles, " +
                           std::to_string(s.total_cao_faces) + " .cao faces) from " +
                           input.string() + " into " + out_dir.string());
  EXPECT_EQ(readText(s.environment_yaml_file), s.environment_yaml);

  // The snippet is valid DB text: paste it under objects: and the DB loads.
  std::string db = "format: linework-environment-db\nversion: 1\nobjects:\n";
  std::istringstream lines(s.environment_yaml);
  for (std::string line; std::getline(lines, line);) db += "  " + line + "\n";
  writeText(out_dir / "environment.yaml", db);
  const lm::Environment env = lm::Environment::load((out_dir / "environment.yaml").string());
  ASSERT_EQ(env.objects().size(), 2u);
  const lm::Mesh block = env.mesh(env.objects()[1]);
  EXPECT_TRUE(lm::isClosed(block));
  EXPECT_NEAR(lm::boundingBox(block).min_m.z(), 0.4625, 1e-6);

  // Existing files are not replaced unless asked.
  EXPECT_THROW(lm::importCad(input.string(), out_dir.string(), options), std::runtime_error);
  options.overwrite = true;
  EXPECT_NO_THROW(lm::importCad(input.string(), out_dir.string(), options));
}
