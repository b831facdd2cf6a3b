// Calibration targets with known truth: a chessboard, a Kalibr-style AprilGrid
// (tag36h11) and OpenCV's circle grids, as texture images, as 3D corner coordinates, along
// generated sweeps of camera-to-target poses, and rendered by the simulator, so that calibration
// can be tested against the truth that made the images.
//
// ## The target frame (both targets)
//
// The pattern lies in the plane z = 0 of the target frame. Seen from the front (the
// printed side), x points right, y points up and z = x cross y points out of the board
// towards the viewer. So a camera looking at the front face sees the target's z axis
// pointing back at it; a fronto-parallel camera (x right, y down, z forward) has
// R_cam_target = diag(1, -1, -1). Units are metres.
//
// Chessboard (inner_cols x inner_rows inner corners, squares of square_m): the origin is
// the bottom-left inner corner; inner corner (c, r) (c = 0..inner_cols-1 along x,
// r = 0..inner_rows-1 along y) is at (c, r, 0) * square_m and has id r * inner_cols + c.
// The squares span x in [-1, inner_cols] * square_m, y in [-1, inner_rows] * square_m;
// square (i, j) (i, j from 0 at the bottom-left) is black when i + j is even, so the
// bottom-left square is black. A white margin of margin_m surrounds them.
//
// AprilGrid (the layout of Kalibr's kalibr_create_target_pdf and its
// GridCalibrationTargetAprilgrid): tag_cols x tag_rows tags of edge tag_size_m S (the
// black square, edge to edge), gaps g = tag_spacing * S between them. The origin is the
// bottom-left corner of the bottom-left tag; tag (tc, tr) occupies
// [tc (S + g), tc (S + g) + S] x [tr (S + g), tr (S + g) + S] and has id
// first_id + tr * tag_cols + tc (ids increase along x, then up). Each tag is drawn upright
// in this view (its top edge towards +y): the tag36h11 bitmap of libapriltag (the same
// family images that Kalibr and the AprilTag papers use), with border_bits black bits
// around the 6 x 6 data bits (Kalibr: 2; libapriltag's own images: 1), so one bit is
// S / (6 + 2 border_bits). With corner_squares, black squares of side g fill the gaps at
// every tag corner (Kalibr's "symmetric corners"). The corners are Kalibr's grid points:
// point (gc, gr), gc in 0..2 tag_cols - 1, gr in 0..2 tag_rows - 1, at
//   x = floor(gc / 2) (S + g) + (gc mod 2) S,   y = floor(gr / 2) (S + g) + (gr mod 2) S
// with id gr * 2 tag_cols + gc; tag (tc, tr)'s corners are, in libapriltag's order
// (bottom-left, bottom-right, top-right, top-left as seen from the front), the points
// (2tc, 2tr), (2tc+1, 2tr), (2tc+1, 2tr+1), (2tc, 2tr+1).
//
// ## Texture images
//
// An 8-bit gray image (255 white, 0 black) of the whole board at pixels_per_m. Its
// pixel (u, v) (u right, v down, (0, 0) the CENTRE of the top-left pixel as everywhere in
// Linework) shows the target point
//   x = x_min + (u + 0.5) / ppm,   y = y_max - (v + 0.5) / ppm
// with (x_min, y_max) the top-left corner of the board; the image is ceil(width * ppm)
// x ceil(height * ppm) pixels (the last column/row may extend a fraction of a pixel of
// white beyond the board; TargetTexture::area is exact). Each pixel's gray level is
// 255 (1 - c) rounded, c being the exact fraction of the pixel's area covered by black
// (box-filter antialiasing), so edges and corners sit at their true sub-pixel positions
// at any scale.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <linework/models/camera.hpp>
#include <linework/models/hardware.hpp>
#include <linework/sim/renderer.hpp>

namespace linework::sim {

/// An axis-aligned rectangle of the target plane z = 0, metres.
struct TargetRect {
  double x_min_m = 0.0, y_min_m = 0.0, x_max_m = 0.0, y_max_m = 0.0;
  double width_m() const { return x_max_m - x_min_m; }
  double height_m() const { return y_max_m - y_min_m; }
};

struct ChessboardSpec {
  int inner_cols = 9;      ///< Inner corners along x (OpenCV's patternSize.width).
  int inner_rows = 6;      ///< Inner corners along y (patternSize.height).
  double square_m = 0.04;  ///< Edge of one square.
  double margin_m = 0.04;  ///< White border around the squares (OpenCV wants >= 1 square).
  /// Empty when usable (at least 2 x 2 inner corners, square_m > 0, margin_m >= 0).
  std::string validate() const;
};

struct AprilGridSpec {
  int tag_cols = 6;           ///< Kalibr tagCols.
  int tag_rows = 6;           ///< Kalibr tagRows.
  double tag_size_m = 0.088;  ///< Kalibr tagSize: the black square, edge to edge.
  double tag_spacing = 0.3;   ///< Kalibr tagSpacing: gap between tags / tag_size_m.
  int first_id = 0;           ///< Id of the bottom-left tag.
  int border_bits = 2;        ///< Black border in bits (Kalibr 2; libapriltag's images 1).
  /// Kalibr's black squares in the gaps at the tag corners. Off by default: libapriltag
  /// (the UMich detector that Linework uses) needs an unbroken white ring around each
  /// tag and misses tags when the squares touch them (AprilRobotics/apriltag issue 141;
  /// measured here: 31-35 of 36 tags on sharp textures). Turn on to reproduce a Kalibr
  /// PDF for Kalibr's own detector.
  bool corner_squares = false;
  double margin_m = 0.02;  ///< White border beyond the corner squares (or tags).
  /// Empty when usable: >= 1 tag each way, ids within tag36h11's 587 codes, sizes > 0,
  /// tag_spacing in (0, 1] (Kalibr's range; > 0 so that tags do not touch), border_bits
  /// 1 or 2, margin_m >= 0.
  std::string validate() const;
};

/// A grid of black circles on white (OpenCV's cv::findCirclesGrid patterns).
/// Symmetric: cols x rows circles, centre (c, r) at (c, r, 0) * spacing_m, id r cols + c.
/// Asymmetric (OpenCV's acircles pattern, patternSize (cols, rows)): row r is shifted by
/// half a period on odd rows, centre (c, r) at ((2 c + r mod 2), r, 0) * spacing_m, id
/// r cols + c; so neighbours in a row are 2 spacing_m apart, and spacing_m is OpenCV's
/// squareSize in its sample's object points. The origin is the bottom-left centre.
struct CircleGridSpec {
  int cols = 7;
  int rows = 6;
  double spacing_m = 0.03;
  double diameter_m = 0.015;
  bool asymmetric = false;
  double margin_m = 0.03;  ///< White border beyond the outermost circles' edges.
  /// Empty when usable: >= 2 x 2 (asymmetric: >= 2 x 3), sizes > 0, circles that do not
  /// touch (diameter below the nearest-neighbour distance), margin_m >= 0.
  std::string validate() const;
};

/// A corner a detector finds, with its coordinates in the target frame (z = 0).
struct TargetPoint {
  int id = 0;  ///< As documented in the file comment (chessboard or Kalibr grid id).
  Eigen::Vector3d p_target_m = Eigen::Vector3d::Zero();
};

/// What the sweep generator and the renderer need to know about a target.
struct TargetGeometry {
  std::string description;          ///< E.g. "chessboard 9x6, 40 mm squares".
  std::vector<TargetPoint> points;  ///< Ordered by id.
  TargetRect pattern;               ///< The black parts' bounding rectangle.
  TargetRect board;                 ///< The whole board: pattern plus margin.
};

/// Throw std::invalid_argument with validate()'s reason for a bad spec.
TargetGeometry chessboardGeometry(const ChessboardSpec& spec);
TargetGeometry aprilGridGeometry(const AprilGridSpec& spec);
TargetGeometry circleGridGeometry(const CircleGridSpec& spec);

/// One tag of an AprilGrid and its four corners in libapriltag's order (bottom-left,
/// bottom-right, top-right, top-left, seen from the front), target frame.
struct AprilGridTag {
  int id = 0;
  std::array<Eigen::Vector3d, 4> corners_target_m;
  std::array<int, 4> corner_point_ids{};  ///< The same corners as TargetPoint ids.
};
/// Tags in id order. Throws std::invalid_argument for a bad spec.
std::vector<AprilGridTag> aprilGridTags(const AprilGridSpec& spec);

/// A target's image (see "Texture images" in the file comment).
struct TargetTexture {
  models::Image image;  ///< 1 channel, 8-bit gray.
  double pixels_per_m = 0.0;
  /// The target-plane area the image covers: (x_min, y_max) is the top-left corner of
  /// pixel (0, 0); width = image.width / ppm, height = image.height / ppm.
  TargetRect area;

  /// Texture pixel (centre convention) where a target point appears:
  /// u = (x - x_min) ppm - 0.5, v = (y_max - y) ppm - 0.5.
  Eigen::Vector2d pixelOf(const Eigen::Vector3d& p_target_m) const;
};

/// Texture of the board at pixels_per_m (> 0; the image must stay below 16384 px a
/// side). Throw std::invalid_argument for a bad spec or scale.
TargetTexture chessboardTexture(const ChessboardSpec& spec, double pixels_per_m);
TargetTexture aprilGridTexture(const AprilGridSpec& spec, double pixels_per_m);
/// The discs' pixels are covered exactly where a pixel lies wholly inside or outside a
/// circle, and by 16 x 16 point sampling on the rim (coverage error below 1/256 of a
/// pixel, symmetric about the centre, so the blob's centroid is unbiased).
TargetTexture circleGridTexture(const CircleGridSpec& spec, double pixels_per_m);

// ---------------------------------------------------------------------------
// Sweeps: poses of the target in front of a camera.

struct SweepOptions {
  int count = 27;  ///< Poses to generate.
  /// The image is cut into grid_cols x grid_rows regions; pose k puts the board's centre
  /// in region k mod (grid_cols grid_rows) (row-major from the top-left), at a uniformly
  /// drawn pixel of it, so the poses cover the whole image in turn.
  int grid_cols = 3;
  int grid_rows = 3;
  /// Range of the board centre's depth (z in the camera frame). 0 and 0: from the
  /// camera and the board, the depths at which the board's larger side L spans 75% and
  /// 35% of the image's smaller side S (d = f L / (s S), f the smaller focal length).
  double min_distance_m = 0.0;
  double max_distance_m = 0.0;
  /// Tilt = angle between the board's normal and the camera's -z (optical axis
  /// reversed), uniform in [0, max_tilt_deg], about an axis of the board plane in a
  /// uniform direction; then a roll about the normal uniform in +-max_roll_deg.
  double max_tilt_deg = 45.0;
  double max_roll_deg = 30.0;
  /// Every sample of the board's outline (its four edges, 16 samples each) and every
  /// TargetPoint must project at least this far inside the image.
  double border_px = 4.0;
  /// Draws per pose before the region is given up (see SweepSummary::message).
  int max_attempts_per_pose = 2000;
  std::uint64_t seed = 1;  ///< Seeds the std::mt19937_64 of all draws.
  std::string validate() const;
};

struct SweepPose {
  Eigen::Isometry3d T_cam_target = Eigen::Isometry3d::Identity();
  int region = 0;         ///< The image region of its centre.
  double tilt_deg = 0.0;  ///< As drawn.
  double roll_deg = 0.0;
  double distance_m = 0.0;  ///< Depth of the board's centre.
};

struct SweepSummary {
  std::vector<SweepPose> poses;  ///< In generation order; fewer than count on failure.
  int attempts = 0;              ///< Draws made in total.
  bool complete = false;         ///< poses.size() == count.
  std::string message;           ///< One line: what was made, or which region failed.
};

/// True when the whole board (outline samples and points, SweepOptions::border_px
/// inside the image) is in view, in front of the camera, seen from its front side, and
/// where the lens model is invertible (PinholeCamera::isDistortionInvertibleAt), so that
/// a point of the folded part of a distortion polynomial never counts as in view.
bool targetInView(const TargetGeometry& target, const models::PinholeCamera& camera,
                  const Eigen::Isometry3d& T_cam_target, double border_px = 4.0);

/// Generates options.count poses T_cam_target with the whole target in view (see
/// SweepOptions for the distributions). Deterministic for a seed. Throws
/// std::invalid_argument for invalid options.
SweepSummary generateSweep(const TargetGeometry& target, const models::PinholeCamera& camera,
                           const SweepOptions& options = {});

// ---------------------------------------------------------------------------
// Rendering.

struct TargetRenderOptions {
  int max_width_px = 2048;  ///< The largest image (with distortion: the ideal render).
  int max_height_px = 2048;
  double thickness_m = 0.005;  ///< The board is a box behind the z = 0 plane.
  int multisamples = 4;        ///< RendererOptions::multisamples.
  /// Gray level (1..255) of a uniform background behind the board, or 0: none (black).
  /// The background is a large plane 5 m behind the board; with it the headlight is off,
  /// and its material has emission 0.7, because MuJoCo 2.2's fixed-function lighting
  /// still adds 0.3 rgba (measured: emission 1 rendered 110 as 143; 0.7 renders 30, 110,
  /// 200 exactly); the board's emissive texture is unchanged (white 255, black 0). A mid-gray
  /// background is what OpenCV's classic chessboard detector needs with CALIB_CB_NORMALIZE_IMAGE:
  /// its histogram equalisation stretches the noise of a black background into spurious quads
  /// (measured: most close-up views of a 9x6 board missed on black, 1 DN noise).
  int background_gray = 0;
  std::string validate() const;
};

/// Renders a target texture as a camera sees it, through the simulator's renderer.
///
/// The board is a MuJoCo box geom (front face at z = 0 of the target, which is the
/// world frame of its tiny MJCF) with a 2D texture (the texture image written as PNG to
/// a temporary folder) on an emissive material: emission 1, no specular, so the
/// rendered gray is the texture's whatever the lighting (white 255, black 0), on a black
/// background. MuJoCo maps a 2D texture on a box through object-linear texture
/// coordinates s = (x + 1) / 2, t = (1 - y) / 2 of the unit box: once across the front
/// face, upright (image row 0 at +y).
///
/// An ideal render (Renderer::renderPinhole) comes first. With lens distortion it is a
/// larger ideal render (principal point shifted so it contains every undistorted ray
/// of the output, plus 2 px) resampled bilinearly through the distortion map (each output
/// pixel p_d samples the ideal image where camera.undistort(p_d) projects); output
/// pixels without a preimage are black (background_gray when set).
class TargetRenderer {
 public:
  /// Builds the world and the renderer. Throws std::invalid_argument for bad options or
  /// an empty texture, std::runtime_error when the texture cannot be written or MuJoCo /
  /// EGL fail (the message says which).
  explicit TargetRenderer(const TargetTexture& texture, const TargetRenderOptions& options = {});
  ~TargetRenderer();
  TargetRenderer(const TargetRenderer&) = delete;
  TargetRenderer& operator=(const TargetRenderer&) = delete;

  /// 1-channel gray image of the camera (distortion included) at T_cam_target.
  /// kInvalidInput (see lastError()) for a non-rigid pose or an image too large for the
  /// buffer.
  RenderStatus render(const models::PinholeCamera& camera, const Eigen::Isometry3d& T_cam_target,
                      models::Image& gray);

  const std::string& mjcf() const;
  std::string lastError() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Detection of these targets in images (chessboard, AprilGrid) belongs to the calibration
// module: see linework/calibration/targets.hpp (detectTarget, detectAprilTags), whose
// target frames and point ids are the ones documented here.

}  // namespace linework::sim
