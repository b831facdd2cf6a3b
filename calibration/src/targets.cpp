// Calibration targets: specs, points, detection (OpenCV chessboard with an adaptive
// sub-pixel window or the sector-based detector, libapriltag tag36h11 AprilGrids, OpenCV
// contrib ChArUco) and the per-image detection cache. Conventions: targets.hpp.
#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <opencv2/aruco.hpp>
#include <opencv2/aruco/charuco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <stdexcept>

#include <linework/calibration/targets.hpp>

namespace linework::calibration {

namespace fs = std::filesystem;

namespace {

bool finitePositive(double v) { return std::isfinite(v) && v > 0; }

std::string num(double v) {
  std::ostringstream s;
  s.precision(12);
  s << v;
  return s.str();
}

cv::Mat grayMat(const models::Image& image, const char* who) {
  if (image.empty() || image.width <= 0 || image.height <= 0 ||
      (image.channels != 1 && image.channels != 3) ||
      image.data.size() != static_cast<size_t>(image.width) * image.height * image.channels) {
    throw std::invalid_argument(std::string(who) +
                                ": the image must be a 1- or 3-channel 8-bit image with "
                                "width * height * channels bytes");
  }
  cv::Mat m(image.height, image.width, CV_8UC1);
  if (image.channels == 1) {
    std::copy(image.data.begin(), image.data.end(), m.data);
  } else {
    for (size_t i = 0, n = static_cast<size_t>(image.width) * image.height; i < n; ++i) {
      const int sum = image.data[3 * i] + image.data[3 * i + 1] + image.data[3 * i + 2];
      m.data[i] = static_cast<std::uint8_t>((sum + 1) / 3);
    }
  }
  return m;
}

struct Family {
  apriltag_family_t* f = tag36h11_create();
  ~Family() { tag36h11_destroy(f); }
  Family() = default;
  Family(const Family&) = delete;
  Family& operator=(const Family&) = delete;
};

// Kalibr grid point (gc, gr) of an AprilGrid.
Eigen::Vector3d gridPoint(const TargetSpec& s, int gc, int gr) {
  const double step = s.size_m * (1.0 + s.spacing);
  return {(gc / 2) * step + (gc % 2) * s.size_m, (gr / 2) * step + (gr % 2) * s.size_m, 0.0};
}

cv::Ptr<cv::aruco::Dictionary> charucoDictionary(const std::string& name) {
  static const std::map<std::string, cv::aruco::PREDEFINED_DICTIONARY_NAME> names = {
      {"DICT_4X4_50", cv::aruco::DICT_4X4_50},
      {"DICT_4X4_100", cv::aruco::DICT_4X4_100},
      {"DICT_4X4_250", cv::aruco::DICT_4X4_250},
      {"DICT_4X4_1000", cv::aruco::DICT_4X4_1000},
      {"DICT_5X5_50", cv::aruco::DICT_5X5_50},
      {"DICT_5X5_100", cv::aruco::DICT_5X5_100},
      {"DICT_5X5_250", cv::aruco::DICT_5X5_250},
      {"DICT_5X5_1000", cv::aruco::DICT_5X5_1000},
      {"DICT_6X6_50", cv::aruco::DICT_6X6_50},
      {"DICT_6X6_100", cv::aruco::DICT_6X6_100},
      {"DICT_6X6_250", cv::aruco::DICT_6X6_250},
      {"DICT_6X6_1000", cv::aruco::DICT_6X6_1000},
      {"DICT_7X7_50", cv::aruco::DICT_7X7_50},
      {"DICT_7X7_100", cv::aruco::DICT_7X7_100},
      {"DICT_7X7_250", cv::aruco::DICT_7X7_250},
      {"DICT_7X7_1000", cv::aruco::DICT_7X7_1000},
      {"DICT_ARUCO_ORIGINAL", cv::aruco::DICT_ARUCO_ORIGINAL}};
  const auto it = names.find(name);
  if (it == names.end()) return nullptr;
  return cv::aruco::getPredefinedDictionary(it->second);
}

cv::Ptr<cv::aruco::CharucoBoard> charucoBoard(const TargetSpec& s) {
  return cv::aruco::CharucoBoard::create(s.cols, s.rows, static_cast<float>(s.size_m),
                                         static_cast<float>(s.spacing),
                                         charucoDictionary(s.charuco_dictionary));
}

int parseInt(const std::string& text, const std::string& field, const std::string& whole) {
  size_t used = 0;
  int v = 0;
  try {
    v = std::stoi(field, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != field.size()) {
    throw std::invalid_argument("target '" + whole + "': " + text + " '" + field +
                                "' is not an integer");
  }
  return v;
}

double parseDouble(const std::string& text, const std::string& field, const std::string& whole) {
  size_t used = 0;
  double v = 0;
  try {
    v = std::stod(field, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != field.size() || !std::isfinite(v)) {
    throw std::invalid_argument("target '" + whole + "': " + text + " '" + field +
                                "' is not a number");
  }
  return v;
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : s) {
    if (c == sep) {
      out.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}

// Grid points in OpenCV's row-major order -> Linework ids (see targets.hpp): a
// right-handed order, then the chessboard colour test when `colour_test` (a
// colour-asymmetric board), else corner 0 nearest the image's bottom-left.
void assignGridIds(const cv::Mat& gray, const std::vector<cv::Point2f>& cv_corners, int cols,
                   int rows, bool colour_test, TargetDetection& out) {
  auto P = [&](int c, int r) {
    const cv::Point2f& p = cv_corners[static_cast<size_t>(r) * cols + c];
    return Eigen::Vector2d(p.x, p.y);
  };
  struct Candidate {
    bool flip_c, flip_r;
  };
  std::vector<Candidate> good;
  for (int fc = 0; fc < 2; ++fc) {
    for (int fr = 0; fr < 2; ++fr) {
      // Board (c, r) = OpenCV (c', r') with optional flips.
      auto B = [&](int c, int r) { return P(fc ? cols - 1 - c : c, fr ? rows - 1 - r : r); };
      const Eigen::Vector2d dx = B(1, 0) - B(0, 0), dy = B(0, 1) - B(0, 0);
      const double cross = dx.x() * dy.y() - dx.y() * dy.x();
      if (cross < 0) good.push_back({fc != 0, fr != 0});
    }
  }
  auto sample = [&](const Eigen::Vector2d& p) {
    const int u = std::clamp(static_cast<int>(std::lround(p.x())), 0, gray.cols - 1);
    const int v = std::clamp(static_cast<int>(std::lround(p.y())), 0, gray.rows - 1);
    return static_cast<double>(gray.at<std::uint8_t>(v, u));
  };
  auto score = [&](const Candidate& k) {
    auto B = [&](int c, int r) {
      return P(k.flip_c ? cols - 1 - c : c, k.flip_r ? rows - 1 - r : r);
    };
    if (colour_test) {
      // Darkness of the outer square at corner 0 minus that at the last corner.
      const Eigen::Vector2d o0 = B(0, 0) - 0.5 * (B(1, 0) - B(0, 0)) - 0.5 * (B(0, 1) - B(0, 0));
      const Eigen::Vector2d oN = B(cols - 1, rows - 1) +
                                 0.5 * (B(cols - 1, rows - 1) - B(cols - 2, rows - 1)) +
                                 0.5 * (B(cols - 1, rows - 1) - B(cols - 1, rows - 2));
      return sample(oN) - sample(o0);
    }
    const Eigen::Vector2d p0 = B(0, 0);
    return p0.y() - p0.x();  // bottom-left: large v, small u
  };
  Candidate best{false, false};
  if (!good.empty()) {
    best = good[0];
    for (const Candidate& k : good) {
      if (score(k) > score(best)) best = k;
    }
  }
  out.ids.clear();
  out.pixels.clear();
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      out.ids.push_back(r * cols + c);
      out.pixels.push_back(P(best.flip_c ? cols - 1 - c : c, best.flip_r ? rows - 1 - r : r));
    }
  }
}

TargetDetection detectChessboard(const cv::Mat& gray, const TargetSpec& spec,
                                 const DetectOptions& options) {
  TargetDetection out;
  const cv::Size pattern(spec.cols, spec.rows);
  std::vector<cv::Point2f> corners;
  if (options.sector_based) {
    if (!cv::findChessboardCornersSB(
            gray, pattern, corners,
            cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_EXHAUSTIVE | cv::CALIB_CB_ACCURACY)) {
      out.message = "chessboard not found (sector-based detector)";
      return out;
    }
    out.message = "chessboard found (sector-based detector)";
  } else {
    if (!cv::findChessboardCorners(gray, pattern, corners,
                                   cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE)) {
      if (options.sector_fallback &&
          cv::findChessboardCornersSB(gray, pattern, corners,
                                      cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_ACCURACY)) {
        assignGridIds(gray, corners, spec.cols, spec.rows, (spec.cols + spec.rows) % 2 == 1, out);
        out.found = true;
        out.message = "chessboard found by the sector-based detector (the classic one failed)";
        return out;
      }
      out.message = "chessboard not found";
      return out;
    }
    int h = options.subpix_half_window_px;
    if (h <= 0) {
      double d = 1e9;
      for (int r = 0; r < spec.rows; ++r) {
        for (int c = 0; c < spec.cols; ++c) {
          const cv::Point2f& p = corners[static_cast<size_t>(r) * spec.cols + c];
          if (c + 1 < spec.cols)
            d = std::min(d, cv::norm(p - corners[static_cast<size_t>(r) * spec.cols + c + 1]));
          if (r + 1 < spec.rows)
            d = std::min(d, cv::norm(p - corners[static_cast<size_t>(r + 1) * spec.cols + c]));
        }
      }
      h = std::clamp(static_cast<int>(std::floor(0.4 * d)), 2, 15);
    }
    cv::cornerSubPix(gray, corners, cv::Size(h, h), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 100, 1e-4));
    out.subpix_half_window_px = h;
    out.message = "chessboard found, cornerSubPix window " + std::to_string(2 * h + 1) + " px";
  }
  assignGridIds(gray, corners, spec.cols, spec.rows, (spec.cols + spec.rows) % 2 == 1, out);
  out.found = true;
  return out;
}

// OpenCV's asymmetric grid order -> Linework ids: as given when right-handed (x along a
// row, y two rows up), rows reversed when the row count is odd (that keeps each row's
// half-period shift), else refused.
bool assignAsymmetricIds(const std::vector<cv::Point2f>& centres, int cols, int rows,
                         TargetDetection& out) {
  auto P = [&](int c, int r) {
    const cv::Point2f& p = centres[static_cast<size_t>(r) * cols + c];
    return Eigen::Vector2d(p.x, p.y);
  };
  const Eigen::Vector2d dx = P(1, 0) - P(0, 0), dy = P(0, 2) - P(0, 0);
  const bool right_handed = dx.x() * dy.y() - dx.y() * dy.x() < 0;
  if (!right_handed && rows % 2 == 0) {
    out.message =
        "asymmetric circle grid found in a mirrored order that an even row count "
        "cannot relabel";
    return false;
  }
  out.ids.clear();
  out.pixels.clear();
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      out.ids.push_back(r * cols + c);
      out.pixels.push_back(P(c, right_handed ? r : rows - 1 - r));
    }
  }
  return true;
}

TargetDetection detectCircleGrid(const cv::Mat& gray, const TargetSpec& spec) {
  TargetDetection out;
  std::vector<cv::Point2f> centres;
  const int flags = spec.asymmetric ? cv::CALIB_CB_ASYMMETRIC_GRID : cv::CALIB_CB_SYMMETRIC_GRID;
  if (!cv::findCirclesGrid(gray, cv::Size(spec.cols, spec.rows), centres, flags)) {
    out.message =
        std::string(spec.asymmetric ? "asymmetric" : "symmetric") + " circle grid not found";
    return out;
  }
  if (spec.asymmetric) {
    if (!assignAsymmetricIds(centres, spec.cols, spec.rows, out)) return out;
  } else {
    assignGridIds(gray, centres, spec.cols, spec.rows, false, out);
  }
  out.found = true;
  out.message = "circle grid found (blob centroids)";
  return out;
}

TargetDetection detectAprilGrid(const models::Image& image, const TargetSpec& spec,
                                const DetectOptions& options) {
  TargetDetection out;
  AprilTagDetectOptions o = options.apriltag;
  o.border_bits = spec.border_bits;
  const auto tags = detectAprilTags(image, o);
  std::vector<std::pair<int, Eigen::Vector2d>> points;
  int used = 0;
  const int cols = 2 * spec.cols;
  for (const AprilTagDetection& t : tags) {
    const int k = t.id - spec.first_id;
    if (k < 0 || k >= spec.cols * spec.rows) continue;  // not this grid's tag
    const int tc = k % spec.cols, tr = k / spec.cols;
    const std::array<std::array<int, 2>, 4> grid = {
        {{2 * tc, 2 * tr}, {2 * tc + 1, 2 * tr}, {2 * tc + 1, 2 * tr + 1}, {2 * tc, 2 * tr + 1}}};
    for (int c = 0; c < 4; ++c)
      points.emplace_back(grid[c][1] * cols + grid[c][0], t.corners_px[c]);
    ++used;
  }
  std::sort(points.begin(), points.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  if (used < options.min_tags) {
    out.message = "AprilGrid not found: " + std::to_string(used) + " of its tags decoded (" +
                  std::to_string(options.min_tags) + " needed)";
    return out;
  }
  for (const auto& [id, px] : points) {
    out.ids.push_back(id);
    out.pixels.push_back(px);
  }
  out.found = true;
  out.message = "AprilGrid found: " + std::to_string(used) + " of " +
                std::to_string(spec.cols * spec.rows) + " tags";
  return out;
}

TargetDetection detectCharuco(const cv::Mat& gray, const TargetSpec& spec) {
  TargetDetection out;
  const auto board = charucoBoard(spec);
  std::vector<std::vector<cv::Point2f>> marker_corners;
  std::vector<int> marker_ids;
  cv::aruco::detectMarkers(gray, board->dictionary, marker_corners, marker_ids);
  if (marker_ids.empty()) {
    out.message = "ChArUco board not found: no marker decoded";
    return out;
  }
  std::vector<cv::Point2f> corners;
  std::vector<int> ids;
  cv::aruco::interpolateCornersCharuco(marker_corners, marker_ids, gray, board, corners, ids);
  if (ids.size() < 6) {
    out.message = "ChArUco board not found: " + std::to_string(ids.size()) + " corners";
    return out;
  }
  std::vector<std::pair<int, Eigen::Vector2d>> points;
  for (size_t i = 0; i < ids.size(); ++i)
    points.emplace_back(ids[i], Eigen::Vector2d(corners[i].x, corners[i].y));
  std::sort(points.begin(), points.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  for (const auto& [id, px] : points) {
    out.ids.push_back(id);
    out.pixels.push_back(px);
  }
  out.found = true;
  out.message = "ChArUco board found: " + std::to_string(ids.size()) + " corners";
  return out;
}

}  // namespace

// ---------------------------------------------------------------------------
// AprilTags.

std::vector<AprilTagDetection> detectAprilTags(const models::Image& image,
                                               const AprilTagDetectOptions& options) {
  if (options.border_bits != 1 && options.border_bits != 2) {
    throw std::invalid_argument("detectAprilTags: border_bits must be 1 or 2, got " +
                                std::to_string(options.border_bits));
  }
  if (!(options.quad_decimate >= 1.0) || !std::isfinite(options.quad_decimate)) {
    throw std::invalid_argument("detectAprilTags: quad_decimate must be >= 1, got " +
                                num(options.quad_decimate));
  }
  cv::Mat gray = grayMat(image, "detectAprilTags");
  image_u8_t im{gray.cols, gray.rows, static_cast<int32_t>(gray.step), gray.data};
  const Family family;
  // For a 2-bit border: the same codes, the data bits one bit further in, a 10-bit quad.
  apriltag_family_t wide = *family.f;
  std::vector<std::uint32_t> bit_x(family.f->nbits), bit_y(family.f->nbits);
  apriltag_family_t* used = family.f;
  if (options.border_bits == 2) {
    for (std::uint32_t i = 0; i < family.f->nbits; ++i) {
      bit_x[i] = family.f->bit_x[i] + 1;
      bit_y[i] = family.f->bit_y[i] + 1;
    }
    wide.bit_x = bit_x.data();
    wide.bit_y = bit_y.data();
    wide.width_at_border = family.f->width_at_border + 2;
    wide.total_width = family.f->total_width + 2;
    wide.impl = nullptr;
    used = &wide;
  }
  apriltag_detector_t* td = apriltag_detector_create();
  apriltag_detector_add_family_bits(td, used, std::clamp(options.max_hamming, 0, 3));
  td->quad_decimate = static_cast<float>(options.quad_decimate);
  td->quad_sigma = static_cast<float>(options.quad_sigma);
  td->refine_edges = options.refine_edges;
  td->nthreads = std::max(1, options.threads);
  zarray_t* detections = apriltag_detector_detect(td, &im);
  std::vector<AprilTagDetection> out;
  for (int i = 0; i < zarray_size(detections); ++i) {
    apriltag_detection_t* d = nullptr;
    zarray_get(detections, i, &d);
    if (d->hamming > options.max_hamming) continue;
    AprilTagDetection t;
    t.id = d->id;
    t.hamming = d->hamming;
    t.decision_margin = d->decision_margin;
    t.centre_px = Eigen::Vector2d(d->c[0] - 0.5, d->c[1] - 0.5);
    for (int k = 0; k < 4; ++k)
      t.corners_px[k] = Eigen::Vector2d(d->p[k][0] - 0.5, d->p[k][1] - 0.5);
    out.push_back(t);
  }
  apriltag_detections_destroy(detections);
  apriltag_detector_destroy(td);  // also frees the family's decode table
  std::sort(out.begin(), out.end(),
            [](const AprilTagDetection& a, const AprilTagDetection& b) { return a.id < b.id; });
  return out;
}

// ---------------------------------------------------------------------------
// Specs.

std::string TargetSpec::validate() const {
  switch (kind) {
    case TargetKind::kChessboard:
      if (cols < 2 || rows < 2)
        return "chessboard: at least 2x2 inner corners, got " + std::to_string(cols) + "x" +
               std::to_string(rows);
      if (!finitePositive(size_m))
        return "chessboard: square size must be > 0 m, got " + num(size_m);
      return {};
    case TargetKind::kAprilGrid:
      if (cols < 1 || rows < 1)
        return "aprilgrid: at least 1x1 tags, got " + std::to_string(cols) + "x" +
               std::to_string(rows);
      if (first_id < 0 || first_id + cols * rows > 587)
        return "aprilgrid: ids " + std::to_string(first_id) + ".." +
               std::to_string(first_id + cols * rows - 1) + " are not all tag36h11 codes (0..586)";
      if (!finitePositive(size_m)) return "aprilgrid: tag size must be > 0 m, got " + num(size_m);
      if (!std::isfinite(spacing) || spacing <= 0 || spacing > 1)
        return "aprilgrid: spacing (gap / tag size) must be in (0, 1], got " + num(spacing);
      if (border_bits != 1 && border_bits != 2)
        return "aprilgrid: border_bits must be 1 or 2, got " + std::to_string(border_bits);
      return {};
    case TargetKind::kCharuco:
      if (cols < 2 || rows < 2)
        return "charuco: at least 2x2 squares, got " + std::to_string(cols) + "x" +
               std::to_string(rows);
      if (!finitePositive(size_m)) return "charuco: square size must be > 0 m, got " + num(size_m);
      if (!finitePositive(spacing) || spacing >= size_m)
        return "charuco: marker size must be > 0 and smaller than the square (" + num(size_m) +
               " m), got " + num(spacing);
      if (!charucoDictionary(charuco_dictionary))
        return "charuco: unknown dictionary '" + charuco_dictionary +
               "' (expected an OpenCV name such as DICT_4X4_250)";
      if ((cols * rows) / 2 > charucoDictionary(charuco_dictionary)->bytesList.rows)
        return "charuco: " + charuco_dictionary + " has too few markers for " +
               std::to_string(cols) + "x" + std::to_string(rows) + " squares";
      return {};
    case TargetKind::kCircleGrid: {
      if (cols < 2 || rows < (asymmetric ? 3 : 2))
        return std::string("circles: at least ") + (asymmetric ? "2x3" : "2x2") + " circles, got " +
               std::to_string(cols) + "x" + std::to_string(rows);
      if (!finitePositive(size_m)) return "circles: spacing must be > 0 m, got " + num(size_m);
      const double nearest = asymmetric ? std::sqrt(2.0) * size_m : size_m;
      if (!finitePositive(spacing) || spacing >= nearest)
        return "circles: diameter must be > 0 and below the nearest centre distance (" +
               num(nearest) + " m), got " + num(spacing);
      return {};
    }
  }
  return "unknown target kind";
}

std::string TargetSpec::toString() const {
  const std::string size = std::to_string(cols) + "x" + std::to_string(rows);
  switch (kind) {
    case TargetKind::kChessboard:
      return "chessboard:" + size + ":" + num(size_m);
    case TargetKind::kAprilGrid:
      return "aprilgrid:" + size + ":" + num(size_m) + ":" + num(spacing);
    case TargetKind::kCharuco:
      return "charuco:" + size + ":" + num(size_m) + ":" + num(spacing) + ":" + charuco_dictionary;
    case TargetKind::kCircleGrid:
      return "circles:" + size + ":" + num(size_m) + ":" + num(spacing) +
             (asymmetric ? ":asymmetric" : "");
  }
  return {};
}

std::string TargetSpec::describe() const {
  const std::string size = std::to_string(cols) + "x" + std::to_string(rows);
  switch (kind) {
    case TargetKind::kChessboard:
      return "chessboard " + size + " inner corners, " + num(size_m * 1e3) + " mm squares";
    case TargetKind::kAprilGrid:
      return "AprilGrid " + size + " tag36h11, " + num(size_m * 1e3) + " mm tags, spacing " +
             num(spacing);
    case TargetKind::kCharuco:
      return "ChArUco " + size + " squares of " + num(size_m * 1e3) + " mm, markers " +
             num(spacing * 1e3) + " mm, " + charuco_dictionary;
    case TargetKind::kCircleGrid:
      return std::string(asymmetric ? "asymmetric" : "symmetric") + " circle grid " + size + ", " +
             num(size_m * 1e3) + " mm spacing, " + num(spacing * 1e3) + " mm circles";
  }
  return {};
}

TargetSpec parseTargetSpec(const std::string& text) {
  const std::vector<std::string> f = split(text, ':');
  TargetSpec s;
  const std::string& kind = f[0];
  size_t expected = 0;
  if (kind == "chessboard") {
    s.kind = TargetKind::kChessboard;
    expected = 3;
    if (f.size() != 3)
      throw std::invalid_argument("target '" + text +
                                  "': expected chessboard:COLSxROWS:SQUARE_M (inner corners, "
                                  "square edge in metres), e.g. chessboard:9x6:0.030");
  } else if (kind == "aprilgrid") {
    s.kind = TargetKind::kAprilGrid;
    expected = 4;
    if (f.size() != 4)
      throw std::invalid_argument("target '" + text +
                                  "': expected aprilgrid:COLSxROWS:TAG_M:SPACING (tags, tag "
                                  "edge in metres, gap / tag edge), e.g. aprilgrid:6x6:0.04:0.3");
  } else if (kind == "charuco") {
    s.kind = TargetKind::kCharuco;
    expected = 4;
    if (f.size() != 4 && f.size() != 5)
      throw std::invalid_argument("target '" + text +
                                  "': expected charuco:COLSxROWS:SQUARE_M:MARKER_M[:DICT] "
                                  "(squares, metres), e.g. charuco:5x7:0.04:0.03:DICT_4X4_250");
  } else if (kind == "circles") {
    s.kind = TargetKind::kCircleGrid;
    if ((f.size() != 4 && f.size() != 5) || (f.size() == 5 && f[4] != "asymmetric"))
      throw std::invalid_argument("target '" + text +
                                  "': expected circles:COLSxROWS:SPACING_M:DIAMETER_M[:asymmetric]"
                                  " (circles, metres), e.g. circles:7x6:0.03:0.015");
    s.asymmetric = f.size() == 5;
  } else {
    throw std::invalid_argument("target '" + text + "': unknown kind '" + kind +
                                "' (expected chessboard, aprilgrid, charuco or circles)");
  }
  (void)expected;
  const std::vector<std::string> size = split(f[1], 'x');
  if (size.size() != 2)
    throw std::invalid_argument("target '" + text + "': size '" + f[1] +
                                "' must be COLSxROWS, e.g. 9x6");
  s.cols = parseInt("columns", size[0], text);
  s.rows = parseInt("rows", size[1], text);
  const bool circles = s.kind == TargetKind::kCircleGrid;
  s.size_m = parseDouble(s.kind == TargetKind::kAprilGrid ? "tag size"
                         : circles                        ? "spacing"
                                                          : "square size",
                         f[2], text);
  if (s.kind != TargetKind::kChessboard)
    s.spacing = parseDouble(s.kind == TargetKind::kAprilGrid ? "spacing"
                            : circles                        ? "diameter"
                                                             : "marker size",
                            f[3], text);
  if (s.kind == TargetKind::kCharuco && f.size() == 5) s.charuco_dictionary = f[4];
  if (s.kind == TargetKind::kChessboard || s.kind == TargetKind::kAprilGrid || circles) {
    if (s.size_m > 1.0)
      throw std::invalid_argument("target '" + text + "': size " + f[2] +
                                  " m is larger than 1 m; sizes are in metres (0.030 = 30 mm)");
  }
  const std::string why = s.validate();
  if (!why.empty()) throw std::invalid_argument("target '" + text + "': " + why);
  return s;
}

std::vector<Eigen::Vector3d> targetPoints(const TargetSpec& spec) {
  const std::string why = spec.validate();
  if (!why.empty()) throw std::invalid_argument("targetPoints: " + why);
  std::vector<Eigen::Vector3d> p;
  switch (spec.kind) {
    case TargetKind::kChessboard:
      for (int r = 0; r < spec.rows; ++r)
        for (int c = 0; c < spec.cols; ++c) p.emplace_back(c * spec.size_m, r * spec.size_m, 0.0);
      break;
    case TargetKind::kAprilGrid:
      for (int gr = 0; gr < 2 * spec.rows; ++gr)
        for (int gc = 0; gc < 2 * spec.cols; ++gc) p.push_back(gridPoint(spec, gc, gr));
      break;
    case TargetKind::kCharuco: {
      // Keep the board alive: a range-for over a member of a temporary would dangle.
      const auto board = charucoBoard(spec);
      for (const cv::Point3f& q : board->chessboardCorners) p.emplace_back(q.x, q.y, q.z);
      break;
    }
    case TargetKind::kCircleGrid:
      for (int r = 0; r < spec.rows; ++r)
        for (int c = 0; c < spec.cols; ++c)
          p.emplace_back((spec.asymmetric ? 2 * c + r % 2 : c) * spec.size_m, r * spec.size_m, 0.0);
      break;
  }
  return p;
}

// ---------------------------------------------------------------------------
// Detection.

TargetDetection detectTarget(const models::Image& image, const TargetSpec& spec,
                             const DetectOptions& options) {
  const std::string why = spec.validate();
  if (!why.empty()) throw std::invalid_argument("detectTarget: " + why);
  if (options.subpix_half_window_px < 0)
    throw std::invalid_argument("detectTarget: subpix_half_window_px must be >= 0 (0: automatic)");
  const cv::Mat gray = grayMat(image, "detectTarget");
  TargetDetection d;
  switch (spec.kind) {
    case TargetKind::kChessboard:
      d = detectChessboard(gray, spec, options);
      break;
    case TargetKind::kAprilGrid:
      d = detectAprilGrid(image, spec, options);
      break;
    case TargetKind::kCharuco:
      d = detectCharuco(gray, spec);
      break;
    case TargetKind::kCircleGrid:
      d = detectCircleGrid(gray, spec);
      break;
  }
  d.image_width = image.width;
  d.image_height = image.height;
  return d;
}

models::Image readGrayImage(const std::string& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec))
    throw std::invalid_argument("cannot read image '" + path + "': no such file");
  cv::Mat m;
  try {
    m = cv::imread(path, cv::IMREAD_GRAYSCALE);
  } catch (const cv::Exception&) {
    m.release();
  }
  if (m.empty() || m.depth() != CV_8U)
    throw std::invalid_argument("cannot read image '" + path +
                                "': not a decodable 8-bit image (PNG, JPEG, ...)");
  models::Image img;
  img.width = m.cols;
  img.height = m.rows;
  img.channels = 1;
  img.data.resize(static_cast<size_t>(m.cols) * m.rows);
  for (int r = 0; r < m.rows; ++r)
    std::copy(m.ptr<std::uint8_t>(r), m.ptr<std::uint8_t>(r) + m.cols,
              img.data.data() + static_cast<size_t>(r) * m.cols);
  return img;
}

DetectionCache::DetectionCache(std::string folder) : folder_(std::move(folder)) {}

TargetDetection DetectionCache::detect(const std::string& path, const TargetSpec& spec,
                                       const DetectOptions& options) {
  std::error_code ec;
  const fs::path abs = fs::absolute(path, ec);
  const auto size = fs::file_size(path, ec);
  const auto mtime = fs::last_write_time(path, ec).time_since_epoch().count();
  std::ostringstream key;
  key << abs.string() << '|' << size << '|' << mtime << '|' << spec.toString() << '|'
      << spec.first_id << '|' << spec.border_bits << '|' << options.sector_based << '|'
      << options.sector_fallback << '|' << options.subpix_half_window_px << '|' << options.min_tags
      << '|' << options.apriltag.quad_decimate << '|' << options.apriltag.quad_sigma << '|'
      << options.apriltag.refine_edges << '|' << options.apriltag.max_hamming << "|v1";
  const std::string k = key.str();
  {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto it = memory_.find(k);
    if (it != memory_.end()) {
      ++hits_;
      return it->second;
    }
  }
  const std::string file =
      folder_.empty()
          ? std::string()
          : (fs::path(folder_) / (std::to_string(std::hash<std::string>{}(k)) + ".det")).string();
  if (!file.empty()) {
    std::ifstream in(file);
    std::string stored_key;
    if (in && std::getline(in, stored_key) && stored_key == k) {
      TargetDetection d;
      int found = 0;
      size_t n = 0;
      in >> found >> d.image_width >> d.image_height >> d.subpix_half_window_px >> n;
      d.found = found != 0;
      bool ok = static_cast<bool>(in);
      for (size_t i = 0; ok && i < n; ++i) {
        int id = 0;
        double u = 0, v = 0;
        in >> id >> u >> v;
        ok = static_cast<bool>(in);
        d.ids.push_back(id);
        d.pixels.emplace_back(u, v);
      }
      in >> std::ws;
      std::getline(in, d.message);
      if (ok) {
        std::lock_guard<std::mutex> lock(mutex_);
        ++hits_;
        memory_[k] = d;
        return d;
      }
    }
  }
  TargetDetection d = detectTarget(readGrayImage(path), spec, options);
  if (!file.empty()) {
    fs::create_directories(folder_, ec);
    const std::string tmp = file + ".tmp" + std::to_string(::getpid());
    {
      std::ofstream out(tmp);
      out.precision(17);
      out << k << '\n'
          << (d.found ? 1 : 0) << ' ' << d.image_width << ' ' << d.image_height << ' '
          << d.subpix_half_window_px << ' ' << d.ids.size() << '\n';
      for (size_t i = 0; i < d.ids.size(); ++i)
        out << d.ids[i] << ' ' << d.pixels[i].x() << ' ' << d.pixels[i].y() << '\n';
      out << d.message << '\n';
    }
    fs::rename(tmp, file, ec);
  }
  std::lock_guard<std::mutex> lock(mutex_);
  ++misses_;
  memory_[k] = d;
  return d;
}

}  // namespace linework::calibration
