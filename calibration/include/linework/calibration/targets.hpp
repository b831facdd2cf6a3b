// Calibration targets for the calibration module: their specification (parsed from the
// command line's "chessboard:9x6:0.030" / "aprilgrid:6x6:0.04:0.3" /
// "charuco:5x7:0.04:0.03"), their 3D points, and their detection in images (OpenCV
// chessboard with a sub-pixel window sized to the squares, OpenCV's sector-based
// detector, libapriltag tag36h11 for Kalibr AprilGrids, OpenCV contrib ChArUco), with a
// per-image detection cache.
//
// ## Target frames and point ids
//
// The same as linework::sim's targets (sim/targets.hpp), so rendered targets can be
// checked against the truth: the pattern lies in the plane z = 0; seen from the printed
// side x points right, y up, z towards the viewer; metres.
//
// Chessboard (cols x rows INNER corners, square edge s): inner corner (c, r) is at
// (c s, r s, 0), id r cols + c; the origin is the bottom-left inner corner and the square
// diagonally outside it (bottom-left square of the board) is black. OpenCV returns the
// corners of a chessboard in one of several orders (the pattern has 180 degree, and for
// square patterns 90 degree, symmetries). Linework fixes the ids as follows: among the
// orders OpenCV's grid allows, keep those with the right handedness (x and y of the
// board, seen from the front, turn clockwise in the image, whose v axis points down),
// then, when cols + rows is odd (e.g. 9x6: the board is not colour-symmetric), the one
// whose corner 0 has the black outer square; when cols + rows is even (colour-symmetric,
// e.g. 8x6), the one whose corner 0 is nearest the bottom-left of the image. So for
// colour-symmetric boards the ids depend on the view (harmless for mono calibration;
// for stereo the two cameras see the board alike and agree), and the sim's rendered
// boards (black bottom-left square) get the sim's ids.
//
// AprilGrid (Kalibr's layout, tag36h11): tag_cols x tag_rows tags of edge S (black square
// edge to edge), gaps tag_spacing S, tag (tc, tr) with id first_id + tr tag_cols + tc at
// the bottom-left corner (tc (S + g), tr (S + g)); grid point (gc, gr),
// gc in 0..2 tag_cols - 1, gr in 0..2 tag_rows - 1, at
//   x = floor(gc / 2) (S + g) + (gc mod 2) S,   y = floor(gr / 2) (S + g) + (gr mod 2) S
// with id gr * 2 tag_cols + gc. A tag's corners (libapriltag order: bottom-left,
// bottom-right, top-right, top-left, seen from the front) are the points (2tc, 2tr),
// (2tc+1, 2tr), (2tc+1, 2tr+1), (2tc, 2tr+1). Partly seen grids are fine (the ids say
// which corners were found).
//
// ChArUco (OpenCV contrib's cv::aruco::CharucoBoard, squares_x x squares_y squares of
// edge s, markers of edge m, a predefined dictionary): OpenCV's ChArUco corner ids and
// its board frame as they are (CharucoBoard::chessboardCorners); partly seen boards are
// fine.
//
// Circle grids (OpenCV's cv::findCirclesGrid patterns, black circles on white; the
// layout of sim/targets.hpp's CircleGridSpec): symmetric, centre (c, r) at (c s, r s, 0);
// asymmetric, at ((2c + r mod 2) s, r s, 0); id r cols + c, s the centre spacing. The
// point is the centre of the CIRCLE; a detector measures the centre of the imaged
// ellipse (the blob's centroid), which is not the image of the circle's centre under
// perspective: for a circle of radius R at depth Z whose plane is tilted by theta from
// fronto-parallel, the two differ by f (R / Z)^2 sin(theta) cos(theta) px to first order
// (the midpoint of the images of the near and far rim points; e.g. f = 1100 px, R = 10
// mm, Z = 0.6 m, theta = 40 deg: 0.15 px). Stereo calibration corrects it (see
// stereo_calibration.hpp, step 3b). Symmetric grids are labelled like colour-symmetric
// chessboards (right-handed, corner 0 nearest the image's bottom-left); asymmetric ones in
// OpenCV's order, made right-handed by reversing the rows when that keeps the layout
// (odd row counts), else refused as "not found" with the reason.
//
// ## Pixels
//
// Linework's convention everywhere: pixel (0, 0) is the centre of the top-left pixel.
// libapriltag's pixel centres are at +0.5; detectAprilTags subtracts 0.5.
#pragma once

#include <Eigen/Core>
#include <array>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <linework/models/hardware.hpp>

namespace linework::calibration {

// ---------------------------------------------------------------------------
// AprilTag detection (tag36h11, libapriltag).

/// A detected tag. corners_px in libapriltag's order: for a tag seen upright from the
/// front, bottom-left, bottom-right, top-right, top-left (counter-clockwise as seen in a
/// y-up view, clockwise in the image whose v points down). Linework pixel convention.
/// libapriltag's corners are intersections of lines fitted to the thresholded quad's
/// edges: on sharp images biased by ~0.1-0.2 px (AprilRobotics/apriltag issue 334).
struct AprilTagDetection {
  int id = 0;
  std::array<Eigen::Vector2d, 4> corners_px;
  Eigen::Vector2d centre_px = Eigen::Vector2d::Zero();
  int hamming = 0;               ///< Bits corrected.
  double decision_margin = 0.0;  ///< libapriltag's confidence (higher is better).
};

struct AprilTagDetectOptions {
  /// Black border of the tags in bits: 1 for libapriltag's standard tag36h11 prints, 2
  /// for Kalibr's AprilGrids (decoded with a copy of tag36h11 whose data bits are moved
  /// in by one bit and whose quad is 10 bits wide).
  int border_bits = 2;
  double quad_decimate = 1.0;  ///< libapriltag's; 1 for sub-pixel accurate corners.
  double quad_sigma = 0.0;     ///< Gaussian blur before segmentation (0: none).
  bool refine_edges = true;
  int threads = 1;
  /// Detections with more corrected bits are dropped (tag36h11 has minimum Hamming
  /// distance 11, so 2 is safe).
  int max_hamming = 2;
};

/// Detects tag36h11 tags in an 8-bit gray or RGB image (RGB: mean of the channels).
/// Sorted by id. Throws std::invalid_argument for an image that is not 1- or 3-channel
/// 8-bit with consistent size, or bad options (border_bits not 1/2, decimate < 1).
std::vector<AprilTagDetection> detectAprilTags(const models::Image& image,
                                               const AprilTagDetectOptions& options = {});

// ---------------------------------------------------------------------------
// Target specifications.

enum class TargetKind { kChessboard, kAprilGrid, kCharuco, kCircleGrid };

struct TargetSpec {
  TargetKind kind = TargetKind::kChessboard;
  /// Chessboard: inner corners along x and y. AprilGrid: tags along x and y. ChArUco:
  /// squares along x and y. Circle grid: circles along x (per row) and y.
  int cols = 9;
  int rows = 6;
  /// Chessboard / ChArUco: square edge. AprilGrid: tag edge (black square). Circle
  /// grid: centre spacing (OpenCV's squareSize). Metres.
  double size_m = 0.03;
  /// AprilGrid: gap / tag edge (Kalibr tagSpacing). ChArUco: marker edge in metres.
  /// Circle grid: circle diameter in metres.
  double spacing = 0.3;
  bool asymmetric = false;  ///< Circle grid: OpenCV's asymmetric (acircles) layout.
  int first_id = 0;         ///< AprilGrid: id of the bottom-left tag.
  int border_bits = 2;      ///< AprilGrid: black border of the tags in bits (Kalibr: 2).
  std::string charuco_dictionary = "DICT_4X4_250";  ///< ChArUco: OpenCV dictionary name.

  /// Empty when usable, else why not.
  std::string validate() const;
  /// The canonical text form, e.g. "chessboard:9x6:0.03" (parseTargetSpec reads it back).
  std::string toString() const;
  /// E.g. "chessboard 9x6 inner corners, 30 mm squares".
  std::string describe() const;
};

/// Parses "chessboard:COLSxROWS:SQUARE_M" (inner corners), "aprilgrid:COLSxROWS:TAG_M:SPACING"
/// (tags; SPACING = gap / tag edge, Kalibr's tagSpacing) or
/// "charuco:COLSxROWS:SQUARE_M:MARKER_M[:DICT]" (squares) or
/// "circles:COLSxROWS:SPACING_M:DIAMETER_M[:asymmetric]". Throws std::invalid_argument
/// quoting the text and saying which field is wrong and what is expected.
TargetSpec parseTargetSpec(const std::string& text);

/// The target's points in its frame (see the file comment), indexed by id (every id from 0
/// to size() - 1 is a point).
std::vector<Eigen::Vector3d> targetPoints(const TargetSpec& spec);

// ---------------------------------------------------------------------------
// Detection.

struct DetectOptions {
  /// Chessboard: use cv::findChessboardCornersSB (sector-based; more robust to blur and
  /// lighting, accurate without cornerSubPix) instead of cv::findChessboardCorners +
  /// cornerSubPix.
  bool sector_based = false;
  /// Chessboard: when the classic detector fails (strong tilt, blur), try the sector-based
  /// one before reporting "not found" (slow: seconds per failed 1 Mpx image).
  bool sector_fallback = false;
  /// Chessboard: cornerSubPix half window in pixels. 0 = sized to the squares: h =
  /// clamp(floor(0.4 d), 2, 15) with d the smallest distance between neighbouring corners
  /// in the image, so that the (2h + 1)^2 window never reaches the next corner (a fixed
  /// 11 x 11 window over-smooths squares smaller than ~12 px and mixes in neighbours).
  int subpix_half_window_px = 0;
  AprilTagDetectOptions apriltag;
  /// AprilGrid: fewer tags than this and the board counts as not found.
  int min_tags = 4;
};

/// The corners of one target found in one image.
struct TargetDetection {
  bool found = false;
  int image_width = 0;
  int image_height = 0;
  std::vector<int> ids;                 ///< Point ids (see the file comment), ascending.
  std::vector<Eigen::Vector2d> pixels;  ///< Same order as ids.
  /// Chessboard: the cornerSubPix half window used. 0 otherwise.
  int subpix_half_window_px = 0;
  /// Why not found / how found, one line.
  std::string message;
};

/// Detects the target in an 8-bit gray or RGB image. Not found is not an error
/// (found = false, message says why); throws std::invalid_argument for a bad image or a
/// bad spec.
TargetDetection detectTarget(const models::Image& image, const TargetSpec& spec,
                             const DetectOptions& options = {});

/// Reads an image file as 8-bit gray (OpenCV imread). Throws std::invalid_argument
/// "cannot read image 'PATH' ..." when the file is missing or not a decodable image.
models::Image readGrayImage(const std::string& path);

/// Detections cached per image file. The key is the file's absolute path, size and
/// modification time, the target spec's text and the detector options, so an edited
/// image or another target is detected again. In memory always; on disk in `folder`
/// (one small text file per image and target) when given, so a second run of the CLI
/// does not detect again. Thread-safe.
class DetectionCache {
 public:
  explicit DetectionCache(std::string folder = {});
  /// The detection of `path` (readGrayImage + detectTarget), from the cache when known.
  /// Throws as readGrayImage / detectTarget.
  TargetDetection detect(const std::string& path, const TargetSpec& spec,
                         const DetectOptions& options = {});
  int hits() const { return hits_; }
  int misses() const { return misses_; }

 private:
  std::string folder_;
  std::map<std::string, TargetDetection> memory_;
  std::mutex mutex_;
  int hits_ = 0;
  int misses_ = 0;
};

}  // namespace linework::calibration
