// Calibration targets: geometry, textures (exact box-filtered rasterisation, tag36h11
// bitmaps from libapriltag), sweeps, rendering through the simulator. Conventions: targets.hpp.
#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <random>
#include <sstream>
#include <stdexcept>

#include <linework/models/pose.hpp>
#include <linework/sim/targets.hpp>
#include <linework/sim/world.hpp>

namespace linework::sim {

namespace fs = std::filesystem;

namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr int kMaxTexturePx = 16384;

bool finitePositive(double v) { return std::isfinite(v) && v > 0; }

std::string mm(double metres) {
  std::ostringstream s;
  s << metres * 1e3;
  return s.str();
}

// ---------------------------------------------------------------------------
// tag36h11 through libapriltag.

struct Family {
  apriltag_family_t* f = tag36h11_create();
  ~Family() { tag36h11_destroy(f); }
  Family() = default;
  Family(const Family&) = delete;
  Family& operator=(const Family&) = delete;
};

/// The 6 x 6 data bits of tag `id`, row-major from the top-left as the tag is seen
/// upright; true = white. Built exactly as apriltag_to_image() does: bit i of the code
/// (most significant first) is the cell (bit_x[i], bit_y[i]) of the tag's
/// width_at_border grid, whose outer ring (0 and width_at_border - 1) is the black border.
std::array<bool, 36> tagDataBits(const apriltag_family_t* family, int id) {
  std::array<bool, 36> white{};
  const std::uint64_t code = family->codes[id];
  for (std::uint32_t i = 0; i < family->nbits; ++i) {
    const int x = static_cast<int>(family->bit_x[i]) - 1;
    const int y = static_cast<int>(family->bit_y[i]) - 1;
    white[y * 6 + x] = (code >> (family->nbits - i - 1)) & 1U;
  }
  return white;
}

// ---------------------------------------------------------------------------
// Rasterisation: black axis-aligned rectangles, disjoint, exact area coverage.

struct BlackRect {
  double x0, y0, x1, y1;  // target frame, x0 < x1, y0 < y1
};

TargetTexture rasterise(const std::vector<BlackRect>& rects, const TargetRect& board, double ppm) {
  if (!finitePositive(ppm)) {
    throw std::invalid_argument("target texture: pixels_per_m must be finite and > 0, got " +
                                std::to_string(ppm));
  }
  const double w_px = board.width_m() * ppm, h_px = board.height_m() * ppm;
  if (w_px > kMaxTexturePx || h_px > kMaxTexturePx) {
    throw std::invalid_argument("target texture: " + std::to_string(w_px) + " x " +
                                std::to_string(h_px) + " px is larger than " +
                                std::to_string(kMaxTexturePx) + " px a side; lower pixels_per_m");
  }
  // A board edge within 1e-9 px of a pixel edge does not add a column of white.
  const int width = std::max(1, static_cast<int>(std::ceil(w_px - 1e-9)));
  const int height = std::max(1, static_cast<int>(std::ceil(h_px - 1e-9)));
  TargetTexture t;
  t.pixels_per_m = ppm;
  t.area = {board.x_min_m, board.y_max_m - height / ppm, board.x_min_m + width / ppm,
            board.y_max_m};
  std::vector<double> cover(static_cast<size_t>(width) * height, 0.0);
  for (const BlackRect& r : rects) {
    // Pixel-edge coordinates: X right, Y down, pixel (u, v) spans [u, u+1] x [v, v+1].
    const double X0 = (r.x0 - board.x_min_m) * ppm, X1 = (r.x1 - board.x_min_m) * ppm;
    const double Y0 = (board.y_max_m - r.y1) * ppm, Y1 = (board.y_max_m - r.y0) * ppm;
    const int u0 = std::max(0, static_cast<int>(std::floor(X0)));
    const int u1 = std::min(width - 1, static_cast<int>(std::ceil(X1)) - 1);
    const int v0 = std::max(0, static_cast<int>(std::floor(Y0)));
    const int v1 = std::min(height - 1, static_cast<int>(std::ceil(Y1)) - 1);
    for (int v = v0; v <= v1; ++v) {
      const double cy = std::min<double>(v + 1, Y1) - std::max<double>(v, Y0);
      if (cy <= 0) continue;
      for (int u = u0; u <= u1; ++u) {
        const double cx = std::min<double>(u + 1, X1) - std::max<double>(u, X0);
        if (cx > 0) cover[static_cast<size_t>(v) * width + u] += cx * cy;
      }
    }
  }
  t.image.width = width;
  t.image.height = height;
  t.image.channels = 1;
  t.image.data.resize(cover.size());
  for (size_t i = 0; i < cover.size(); ++i) {
    const double c = std::clamp(cover[i], 0.0, 1.0);
    t.image.data[i] = static_cast<std::uint8_t>(std::lround(255.0 * (1.0 - c)));
  }
  return t;
}

struct Disc {
  double x, y, r;  // target frame
};

// Black discs (disjoint) on white: exact coverage away from the rims, 16 x 16 samples
// on them.
TargetTexture rasteriseDiscs(const std::vector<Disc>& discs, const TargetRect& board, double ppm) {
  TargetTexture t = rasterise({}, board, ppm);  // white, with the size checks
  const int width = t.image.width, height = t.image.height;
  constexpr int kSub = 16;
  for (const Disc& d : discs) {
    const double X = (d.x - board.x_min_m) * ppm, Y = (board.y_max_m - d.y) * ppm, R = d.r * ppm;
    const int u0 = std::max(0, static_cast<int>(std::floor(X - R)));
    const int u1 = std::min(width - 1, static_cast<int>(std::ceil(X + R)));
    const int v0 = std::max(0, static_cast<int>(std::floor(Y - R)));
    const int v1 = std::min(height - 1, static_cast<int>(std::ceil(Y + R)));
    for (int v = v0; v <= v1; ++v) {
      for (int u = u0; u <= u1; ++u) {
        // Nearest and farthest points of pixel [u, u+1] x [v, v+1] from the centre.
        const double nx = std::clamp(X, double(u), u + 1.0) - X,
                     ny = std::clamp(Y, double(v), v + 1.0) - Y;
        const double fx = std::max(std::abs(u - X), std::abs(u + 1 - X));
        const double fy = std::max(std::abs(v - Y), std::abs(v + 1 - Y));
        double cover = 0;
        if (fx * fx + fy * fy <= R * R) {
          cover = 1;
        } else if (nx * nx + ny * ny < R * R) {
          int in = 0;
          for (int j = 0; j < kSub; ++j) {
            for (int i = 0; i < kSub; ++i) {
              const double px = u + (i + 0.5) / kSub - X, py = v + (j + 0.5) / kSub - Y;
              in += px * px + py * py <= R * R ? 1 : 0;
            }
          }
          cover = static_cast<double>(in) / (kSub * kSub);
        }
        std::uint8_t& g = t.image.data[static_cast<size_t>(v) * width + u];
        g = static_cast<std::uint8_t>(std::min<long>(g, std::lround(255.0 * (1.0 - cover))));
      }
    }
  }
  return t;
}

void requireValid(const std::string& why) {
  if (!why.empty()) throw std::invalid_argument(why);
}

// Kalibr grid point (gc, gr) of an AprilGrid.
Eigen::Vector3d gridPoint(const AprilGridSpec& s, int gc, int gr) {
  const double step = s.tag_size_m * (1.0 + s.tag_spacing);
  return {(gc / 2) * step + (gc % 2) * s.tag_size_m, (gr / 2) * step + (gr % 2) * s.tag_size_m,
          0.0};
}

TargetRect aprilPattern(const AprilGridSpec& s) {
  const double step = s.tag_size_m * (1.0 + s.tag_spacing);
  const double x_max = (s.tag_cols - 1) * step + s.tag_size_m;
  const double y_max = (s.tag_rows - 1) * step + s.tag_size_m;
  if (!s.corner_squares) return {0.0, 0.0, x_max, y_max};
  const double gap = s.tag_spacing * s.tag_size_m;
  return {-gap, -gap, x_max + gap, y_max + gap};
}

TargetRect grow(const TargetRect& r, double by) {
  return {r.x_min_m - by, r.y_min_m - by, r.x_max_m + by, r.y_max_m + by};
}

}  // namespace

// ---------------------------------------------------------------------------
// Specs and geometry.

std::string ChessboardSpec::validate() const {
  if (inner_cols < 2 || inner_rows < 2) {
    return "ChessboardSpec: at least 2 x 2 inner corners, got " + std::to_string(inner_cols) +
           " x " + std::to_string(inner_rows);
  }
  if (!finitePositive(square_m)) {
    return "ChessboardSpec: square_m must be finite and > 0, got " + std::to_string(square_m);
  }
  if (!std::isfinite(margin_m) || margin_m < 0) {
    return "ChessboardSpec: margin_m must be finite and >= 0, got " + std::to_string(margin_m);
  }
  return {};
}

std::string AprilGridSpec::validate() const {
  if (tag_cols < 1 || tag_rows < 1) {
    return "AprilGridSpec: at least 1 x 1 tags, got " + std::to_string(tag_cols) + " x " +
           std::to_string(tag_rows);
  }
  if (first_id < 0 || first_id + tag_cols * tag_rows > 587) {
    return "AprilGridSpec: ids " + std::to_string(first_id) + ".." +
           std::to_string(first_id + tag_cols * tag_rows - 1) +
           " are not all tag36h11 codes (0..586)";
  }
  if (!finitePositive(tag_size_m)) {
    return "AprilGridSpec: tag_size_m must be finite and > 0, got " + std::to_string(tag_size_m);
  }
  if (!std::isfinite(tag_spacing) || tag_spacing <= 0 || tag_spacing > 1) {
    return "AprilGridSpec: tag_spacing (gap / tag size) must be in (0, 1], got " +
           std::to_string(tag_spacing);
  }
  if (border_bits != 1 && border_bits != 2) {
    return "AprilGridSpec: border_bits must be 1 or 2, got " + std::to_string(border_bits);
  }
  if (!std::isfinite(margin_m) || margin_m < 0) {
    return "AprilGridSpec: margin_m must be finite and >= 0, got " + std::to_string(margin_m);
  }
  return {};
}

TargetGeometry chessboardGeometry(const ChessboardSpec& spec) {
  requireValid(spec.validate());
  TargetGeometry g;
  g.description = "chessboard " + std::to_string(spec.inner_cols) + "x" +
                  std::to_string(spec.inner_rows) + " inner corners, " + mm(spec.square_m) +
                  " mm squares";
  for (int r = 0; r < spec.inner_rows; ++r) {
    for (int c = 0; c < spec.inner_cols; ++c) {
      g.points.push_back(
          {r * spec.inner_cols + c, Eigen::Vector3d(c * spec.square_m, r * spec.square_m, 0.0)});
    }
  }
  g.pattern = {-spec.square_m, -spec.square_m, spec.inner_cols * spec.square_m,
               spec.inner_rows * spec.square_m};
  g.board = grow(g.pattern, spec.margin_m);
  return g;
}

TargetGeometry aprilGridGeometry(const AprilGridSpec& spec) {
  requireValid(spec.validate());
  TargetGeometry g;
  g.description = "AprilGrid " + std::to_string(spec.tag_cols) + "x" +
                  std::to_string(spec.tag_rows) + " tag36h11, " + mm(spec.tag_size_m) +
                  " mm tags, spacing " + std::to_string(spec.tag_spacing).substr(0, 5) +
                  ", ids from " + std::to_string(spec.first_id);
  const int cols = 2 * spec.tag_cols;
  for (int gr = 0; gr < 2 * spec.tag_rows; ++gr) {
    for (int gc = 0; gc < cols; ++gc) g.points.push_back({gr * cols + gc, gridPoint(spec, gc, gr)});
  }
  g.pattern = aprilPattern(spec);
  g.board = grow(g.pattern, spec.margin_m);
  return g;
}

std::string CircleGridSpec::validate() const {
  if (cols < 2 || rows < (asymmetric ? 3 : 2)) {
    return std::string("CircleGridSpec: at least ") + (asymmetric ? "2 x 3" : "2 x 2") +
           " circles, got " + std::to_string(cols) + " x " + std::to_string(rows);
  }
  if (!finitePositive(spacing_m) || !finitePositive(diameter_m)) {
    return "CircleGridSpec: spacing_m and diameter_m must be finite and > 0, got " +
           std::to_string(spacing_m) + " and " + std::to_string(diameter_m);
  }
  const double nearest = asymmetric ? std::sqrt(2.0) * spacing_m : spacing_m;
  if (diameter_m >= nearest) {
    return "CircleGridSpec: circles of " + mm(diameter_m) + " mm touch their neighbours " +
           mm(nearest) + " mm away";
  }
  if (!std::isfinite(margin_m) || margin_m < 0) {
    return "CircleGridSpec: margin_m must be finite and >= 0, got " + std::to_string(margin_m);
  }
  return {};
}

TargetGeometry circleGridGeometry(const CircleGridSpec& spec) {
  requireValid(spec.validate());
  TargetGeometry g;
  g.description = std::string(spec.asymmetric ? "asymmetric" : "symmetric") + " circle grid " +
                  std::to_string(spec.cols) + "x" + std::to_string(spec.rows) + ", " +
                  mm(spec.spacing_m) + " mm spacing, " + mm(spec.diameter_m) + " mm circles";
  double x_max = 0;
  for (int r = 0; r < spec.rows; ++r) {
    for (int c = 0; c < spec.cols; ++c) {
      const double x = (spec.asymmetric ? 2 * c + r % 2 : c) * spec.spacing_m;
      x_max = std::max(x_max, x);
      g.points.push_back({r * spec.cols + c, Eigen::Vector3d(x, r * spec.spacing_m, 0.0)});
    }
  }
  const double radius = spec.diameter_m / 2;
  g.pattern = {-radius, -radius, x_max + radius, (spec.rows - 1) * spec.spacing_m + radius};
  g.board = grow(g.pattern, spec.margin_m);
  return g;
}

TargetTexture circleGridTexture(const CircleGridSpec& spec, double pixels_per_m) {
  const TargetGeometry g = circleGridGeometry(spec);
  std::vector<Disc> discs;
  for (const TargetPoint& p : g.points)
    discs.push_back({p.p_target_m.x(), p.p_target_m.y(), spec.diameter_m / 2});
  return rasteriseDiscs(discs, g.board, pixels_per_m);
}

std::vector<AprilGridTag> aprilGridTags(const AprilGridSpec& spec) {
  requireValid(spec.validate());
  std::vector<AprilGridTag> tags;
  const int cols = 2 * spec.tag_cols;
  for (int tr = 0; tr < spec.tag_rows; ++tr) {
    for (int tc = 0; tc < spec.tag_cols; ++tc) {
      AprilGridTag t;
      t.id = spec.first_id + tr * spec.tag_cols + tc;
      const std::array<std::array<int, 2>, 4> grid = {
          {{2 * tc, 2 * tr}, {2 * tc + 1, 2 * tr}, {2 * tc + 1, 2 * tr + 1}, {2 * tc, 2 * tr + 1}}};
      for (int k = 0; k < 4; ++k) {
        t.corners_target_m[k] = gridPoint(spec, grid[k][0], grid[k][1]);
        t.corner_point_ids[k] = grid[k][1] * cols + grid[k][0];
      }
      tags.push_back(t);
    }
  }
  return tags;
}

Eigen::Vector2d TargetTexture::pixelOf(const Eigen::Vector3d& p_target_m) const {
  return {(p_target_m.x() - area.x_min_m) * pixels_per_m - 0.5,
          (area.y_max_m - p_target_m.y()) * pixels_per_m - 0.5};
}

TargetTexture chessboardTexture(const ChessboardSpec& spec, double pixels_per_m) {
  const TargetGeometry g = chessboardGeometry(spec);
  std::vector<BlackRect> rects;
  const double s = spec.square_m;
  for (int j = 0; j <= spec.inner_rows; ++j) {
    for (int i = 0; i <= spec.inner_cols; ++i) {
      if ((i + j) % 2 == 0) rects.push_back({(i - 1) * s, (j - 1) * s, i * s, j * s});
    }
  }
  return rasterise(rects, g.board, pixels_per_m);
}

TargetTexture aprilGridTexture(const AprilGridSpec& spec, double pixels_per_m) {
  const TargetGeometry g = aprilGridGeometry(spec);
  const Family family;
  const int n = 6 + 2 * spec.border_bits;  // bits across a tag
  const double bit = spec.tag_size_m / n;
  const double gap = spec.tag_spacing * spec.tag_size_m;
  std::vector<BlackRect> rects;
  for (const AprilGridTag& tag : aprilGridTags(spec)) {
    const double x0 = tag.corners_target_m[0].x(), y0 = tag.corners_target_m[0].y();
    const std::array<bool, 36> white = tagDataBits(family.f, tag.id);
    // Cell (bx, by): column bx from the left, row by from the TOP of the tag.
    for (int by = 0; by < n; ++by) {
      for (int bx = 0; bx < n; ++bx) {
        const int dx = bx - spec.border_bits, dy = by - spec.border_bits;
        const bool data = dx >= 0 && dx < 6 && dy >= 0 && dy < 6;
        if (data && white[dy * 6 + dx]) continue;
        rects.push_back({x0 + bx * bit, y0 + spec.tag_size_m - (by + 1) * bit, x0 + (bx + 1) * bit,
                         y0 + spec.tag_size_m - by * bit});
      }
    }
  }
  if (spec.corner_squares) {
    // One square at every crossing of the gaps (the four corners of every tag); squares
    // shared by neighbouring tags are drawn once.
    const double step = spec.tag_size_m + gap;
    for (int j = 0; j <= spec.tag_rows; ++j) {
      for (int i = 0; i <= spec.tag_cols; ++i) {
        const double x = i * step - gap, y = j * step - gap;
        rects.push_back({x, y, x + gap, y + gap});
      }
    }
  }
  return rasterise(rects, g.board, pixels_per_m);
}

// ---------------------------------------------------------------------------
// Sweeps.

std::string SweepOptions::validate() const {
  if (count < 1) return "SweepOptions: count must be >= 1, got " + std::to_string(count);
  if (grid_cols < 1 || grid_rows < 1) {
    return "SweepOptions: grid_cols and grid_rows must be >= 1, got " + std::to_string(grid_cols) +
           " x " + std::to_string(grid_rows);
  }
  const bool automatic = min_distance_m == 0.0 && max_distance_m == 0.0;
  if (!automatic && !(finitePositive(min_distance_m) && std::isfinite(max_distance_m) &&
                      max_distance_m >= min_distance_m)) {
    return "SweepOptions: distances must satisfy 0 < min_distance_m <= max_distance_m (or both "
           "0 for automatic), got " +
           std::to_string(min_distance_m) + " and " + std::to_string(max_distance_m);
  }
  if (!std::isfinite(max_tilt_deg) || max_tilt_deg < 0 || max_tilt_deg >= 90) {
    return "SweepOptions: max_tilt_deg must be in [0, 90), got " + std::to_string(max_tilt_deg);
  }
  if (!std::isfinite(max_roll_deg) || max_roll_deg < 0 || max_roll_deg > 180) {
    return "SweepOptions: max_roll_deg must be in [0, 180], got " + std::to_string(max_roll_deg);
  }
  if (!std::isfinite(border_px) || border_px < 0) {
    return "SweepOptions: border_px must be finite and >= 0, got " + std::to_string(border_px);
  }
  if (max_attempts_per_pose < 1) {
    return "SweepOptions: max_attempts_per_pose must be >= 1, got " +
           std::to_string(max_attempts_per_pose);
  }
  return {};
}

bool targetInView(const TargetGeometry& target, const models::PinholeCamera& camera,
                  const Eigen::Isometry3d& T_cam_target, double border_px) {
  if (!T_cam_target.matrix().allFinite()) return false;
  // Seen from the front: the camera centre lies on the +z side of the board.
  const Eigen::Vector3d camera_in_target = models::inverse(T_cam_target).translation();
  if (camera_in_target.z() <= 0) return false;
  auto visible = [&](const Eigen::Vector3d& p_target) {
    const Eigen::Vector3d p = T_cam_target * p_target;
    if (!(p.z() > 0)) return false;
    if (!camera.isDistortionInvertibleAt(Eigen::Vector2d(p.x() / p.z(), p.y() / p.z()))) {
      return false;
    }
    const auto px = camera.project(p);
    return px && px->x() >= border_px - 0.5 && px->x() <= camera.width() - 0.5 - border_px &&
           px->y() >= border_px - 0.5 && px->y() <= camera.height() - 0.5 - border_px;
  };
  const TargetRect& b = target.board;
  const std::array<Eigen::Vector3d, 4> corners = {
      Eigen::Vector3d(b.x_min_m, b.y_min_m, 0), Eigen::Vector3d(b.x_max_m, b.y_min_m, 0),
      Eigen::Vector3d(b.x_max_m, b.y_max_m, 0), Eigen::Vector3d(b.x_min_m, b.y_max_m, 0)};
  constexpr int kSamples = 16;
  for (int e = 0; e < 4; ++e) {
    for (int k = 0; k < kSamples; ++k) {
      const double s = static_cast<double>(k) / kSamples;
      if (!visible((1 - s) * corners[e] + s * corners[(e + 1) % 4])) return false;
    }
  }
  for (const TargetPoint& p : target.points) {
    if (!visible(p.p_target_m)) return false;
  }
  return true;
}

SweepSummary generateSweep(const TargetGeometry& target, const models::PinholeCamera& camera,
                           const SweepOptions& options) {
  requireValid(options.validate());
  const TargetRect& b = target.board;
  if (!(b.width_m() > 0 && b.height_m() > 0)) {
    throw std::invalid_argument("generateSweep: the target's board is empty");
  }
  double d_min = options.min_distance_m, d_max = options.max_distance_m;
  if (d_min == 0.0 && d_max == 0.0) {
    const double L = std::max(b.width_m(), b.height_m());
    const double S = std::min(camera.width(), camera.height());
    const double f = std::min(camera.fx(), camera.fy());
    d_min = f * L / (0.75 * S);
    d_max = f * L / (0.35 * S);
  }
  const Eigen::Vector3d centre_target(0.5 * (b.x_min_m + b.x_max_m), 0.5 * (b.y_min_m + b.y_max_m),
                                      0.0);
  // Facing the camera: target x = camera x, target y = camera -y, target z = camera -z.
  const Eigen::Matrix3d R0 = Eigen::Vector3d(1, -1, -1).asDiagonal();
  std::mt19937_64 rng(options.seed);
  auto uniform = [&rng]() { return static_cast<double>(rng() >> 11) * 0x1.0p-53; };

  SweepSummary summary;
  const int regions = options.grid_cols * options.grid_rows;
  std::vector<int> failed;
  for (int k = 0; k < options.count; ++k) {
    const int region = k % regions;
    const int col = region % options.grid_cols, row = region / options.grid_cols;
    const double cell_w = static_cast<double>(camera.width()) / options.grid_cols;
    const double cell_h = static_cast<double>(camera.height()) / options.grid_rows;
    bool found = false;
    for (int attempt = 0; attempt < options.max_attempts_per_pose && !found; ++attempt) {
      ++summary.attempts;
      // Draw order per attempt (fixed, so that a seed gives the same sweep): u, v,
      // distance, tilt, tilt axis direction, roll.
      const double u = (col + uniform()) * cell_w - 0.5;
      const double v = (row + uniform()) * cell_h - 0.5;
      const double distance = d_min + (d_max - d_min) * uniform();
      const double tilt = options.max_tilt_deg * kDeg * uniform();
      const double azimuth = 2.0 * M_PI * uniform();
      const double roll = options.max_roll_deg * kDeg * (2.0 * uniform() - 1.0);
      const auto ray = camera.undistort(Eigen::Vector2d(u, v));
      if (!ray.summary.converged()) continue;
      const Eigen::Matrix3d R =
          R0 *
          Eigen::AngleAxisd(tilt, Eigen::Vector3d(std::cos(azimuth), std::sin(azimuth), 0))
              .toRotationMatrix() *
          Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()).toRotationMatrix();
      const Eigen::Vector3d p_centre =
          distance * Eigen::Vector3d(ray.normalized.x(), ray.normalized.y(), 1.0);
      Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
      T.linear() = R;
      T.translation() = p_centre - R * centre_target;
      if (!targetInView(target, camera, T, options.border_px)) continue;
      summary.poses.push_back({T, region, tilt / kDeg, roll / kDeg, distance});
      found = true;
    }
    if (!found) failed.push_back(region);
  }
  summary.complete = static_cast<int>(summary.poses.size()) == options.count;
  std::ostringstream msg;
  msg << summary.poses.size() << " of " << options.count << " poses of the " << target.description
      << " in view at " << d_min << " .. " << d_max << " m, tilt <= " << options.max_tilt_deg
      << " deg, " << summary.attempts << " draws";
  if (!failed.empty()) {
    msg << "; no pose found within " << options.max_attempts_per_pose << " draws for region(s)";
    for (int r : failed) msg << " " << r;
    msg << " (try a smaller board, larger distances or smaller tilts)";
  }
  summary.message = msg.str();
  return summary;
}

// ---------------------------------------------------------------------------
// Rendering.

std::string TargetRenderOptions::validate() const {
  if (max_width_px < 1 || max_height_px < 1 || max_width_px > 16384 || max_height_px > 16384) {
    return "TargetRenderOptions: max_width_px and max_height_px must be in [1, 16384], got " +
           std::to_string(max_width_px) + " x " + std::to_string(max_height_px);
  }
  if (!finitePositive(thickness_m)) {
    return "TargetRenderOptions: thickness_m must be finite and > 0, got " +
           std::to_string(thickness_m);
  }
  if (multisamples < 0) {
    return "TargetRenderOptions: multisamples must be >= 0, got " + std::to_string(multisamples);
  }
  if (background_gray < 0 || background_gray > 255) {
    return "TargetRenderOptions: background_gray must be in [0, 255], got " +
           std::to_string(background_gray);
  }
  return {};
}

struct TargetRenderer::Impl {
  std::unique_ptr<World> world;
  std::unique_ptr<Renderer> renderer;
  std::string mjcf;
  std::string last_error;
  int background_gray = 0;  ///< Output pixels without a preimage.
  // Distortion map cache for the last camera.
  std::optional<models::PinholeCamera> map_camera;
  std::optional<models::PinholeCamera> ideal_camera;
  cv::Mat map_x, map_y;
  models::Image rgb;

  bool sameCamera(const models::PinholeCamera& c) const {
    return map_camera && map_camera->width() == c.width() && map_camera->height() == c.height() &&
           map_camera->intrinsics() == c.intrinsics();
  }
  // Builds map_x/map_y and ideal_camera for `camera` (with distortion). Returns "" or why not.
  std::string buildMap(const models::PinholeCamera& camera, int max_w, int max_h);
};

namespace {

std::string num(double v) {
  std::ostringstream s;
  s.precision(17);
  s << v;
  return s.str();
}

std::string uniqueTempDir() {
  static std::atomic<int> counter{0};
  return (fs::temp_directory_path() /
          ("linework_target_" + std::to_string(::getpid()) + "_" + std::to_string(counter++)))
      .string();
}

void toGray(const models::Image& rgb, models::Image& gray) {
  gray.width = rgb.width;
  gray.height = rgb.height;
  gray.channels = 1;
  gray.stamp_s = rgb.stamp_s;
  gray.data.resize(static_cast<size_t>(rgb.width) * rgb.height);
  if (rgb.channels == 1) {
    gray.data = rgb.data;
    return;
  }
  for (size_t i = 0; i < gray.data.size(); ++i) {
    int sum = 0;
    for (int c = 0; c < rgb.channels; ++c) sum += rgb.data[i * rgb.channels + c];
    gray.data[i] = static_cast<std::uint8_t>((sum + rgb.channels / 2) / rgb.channels);
  }
}

}  // namespace

std::string TargetRenderer::Impl::buildMap(const models::PinholeCamera& camera, int max_w,
                                           int max_h) {
  const int W = camera.width(), H = camera.height();
  cv::Mat ux(H, W, CV_64F), uy(H, W, CV_64F);
  cv::Mat valid(H, W, CV_8U, cv::Scalar(0));
  double u_min = 1e300, u_max = -1e300, v_min = 1e300, v_max = -1e300;
  for (int v = 0; v < H; ++v) {
    for (int u = 0; u < W; ++u) {
      const auto r = camera.undistort(Eigen::Vector2d(u, v));
      if (!r.summary.converged()) continue;
      const double iu = r.pixel.x();  // fx x + cx of the distortion-free camera
      const double iv = r.pixel.y();
      ux.at<double>(v, u) = iu;
      uy.at<double>(v, u) = iv;
      valid.at<std::uint8_t>(v, u) = 1;
      u_min = std::min(u_min, iu);
      u_max = std::max(u_max, iu);
      v_min = std::min(v_min, iv);
      v_max = std::max(v_max, iv);
    }
  }
  if (u_min > u_max) return "no pixel of the camera can be undistorted";
  // The ideal image covers every sample plus 2 px (the bilinear footprint and margin).
  const int ox = static_cast<int>(std::floor(u_min)) - 2;
  const int oy = static_cast<int>(std::floor(v_min)) - 2;
  const int w = static_cast<int>(std::ceil(u_max)) + 3 - ox;
  const int h = static_cast<int>(std::ceil(v_max)) + 3 - oy;
  if (w > max_w || h > max_h) {
    return "the ideal render for the distortion needs " + std::to_string(w) + " x " +
           std::to_string(h) + " px, more than the buffer's " + std::to_string(max_w) + " x " +
           std::to_string(max_h);
  }
  ideal_camera.emplace(w, h, camera.fx(), camera.fy(), camera.cx() - ox, camera.cy() - oy);
  map_x.create(H, W, CV_32F);
  map_y.create(H, W, CV_32F);
  for (int v = 0; v < H; ++v) {
    for (int u = 0; u < W; ++u) {
      const bool ok = valid.at<std::uint8_t>(v, u) != 0;
      map_x.at<float>(v, u) = ok ? static_cast<float>(ux.at<double>(v, u) - ox) : -100.0f;
      map_y.at<float>(v, u) = ok ? static_cast<float>(uy.at<double>(v, u) - oy) : -100.0f;
    }
  }
  map_camera = camera;
  return {};
}

TargetRenderer::TargetRenderer(const TargetTexture& texture, const TargetRenderOptions& options)
    : impl_(std::make_unique<Impl>()) {
  requireValid(options.validate());
  if (texture.image.empty() || texture.image.channels != 1 || !(texture.pixels_per_m > 0)) {
    throw std::invalid_argument("TargetRenderer: the texture must be a non-empty 1-channel image");
  }
  const std::string dir = uniqueTempDir();
  fs::create_directories(dir);
  const std::string png = (fs::path(dir) / "target.png").string();
  cv::Mat gray(texture.image.height, texture.image.width, CV_8UC1,
               const_cast<std::uint8_t*>(texture.image.data.data()));
  cv::Mat bgr;
  cv::cvtColor(gray, bgr, cv::COLOR_GRAY2BGR);
  if (!cv::imwrite(png, bgr)) {
    fs::remove_all(dir);
    throw std::runtime_error("TargetRenderer: cannot write the texture to '" + png + "'");
  }
  const TargetRect& a = texture.area;
  const double t = options.thickness_m;
  std::ostringstream x;
  const bool background = options.background_gray > 0;
  const std::string bg = num(options.background_gray / 255.0);
  x << "<mujoco model=\"linework_target\">\n"
    << "  <visual>\n"
    << (background ? "    <headlight active=\"0\" ambient=\"0 0 0\" diffuse=\"0 0 0\" specular=\"0 "
                     "0 0\"/>\n"
                   : "    <headlight ambient=\"0.4 0.4 0.4\" diffuse=\"0.6 0.6 0.6\" specular=\"0 "
                     "0 0\"/>\n")
    << "  </visual>\n"
    << "  <asset>\n"
    << "    <texture name=\"target\" type=\"2d\" file=\"" << png << "\"/>\n"
    << "    <material name=\"target\" texture=\"target\" texrepeat=\"1 1\" texuniform=\"false\"\n"
    << "              emission=\"1\" specular=\"0\" shininess=\"0\" reflectance=\"0\" "
       "rgba=\"1 1 1 1\"/>\n";
  if (background) {
    // emission 0.7: MuJoCo still adds 0.3 rgba with the headlight off (see the header).
    x << "    <material name=\"background\" emission=\"0.7\" specular=\"0\" shininess=\"0\" "
         "reflectance=\"0\" rgba=\""
      << bg << " " << bg << " " << bg << " 1\"/>\n";
  }
  x << "  </asset>\n"
    << "  <worldbody>\n"
    << "    <!-- Front face at z = 0 of the target frame (= the world frame). -->\n"
    << "    <geom name=\"target\" type=\"box\" material=\"target\" contype=\"0\" "
       "conaffinity=\"0\"\n"
    << "          pos=\"" << num(0.5 * (a.x_min_m + a.x_max_m)) << " "
    << num(0.5 * (a.y_min_m + a.y_max_m)) << " " << num(-0.5 * t) << "\"\n"
    << "          size=\"" << num(0.5 * a.width_m()) << " " << num(0.5 * a.height_m()) << " "
    << num(0.5 * t) << "\"/>\n";
  if (background) {
    x << "    <geom name=\"background\" type=\"box\" contype=\"0\" conaffinity=\"0\" "
         "pos=\"0 0 -5\" size=\"100 100 0.01\" material=\"background\"/>\n";
  }
  x << "  </worldbody>\n"
    << "</mujoco>\n";
  impl_->mjcf = x.str();
  impl_->background_gray = options.background_gray;
  try {
    impl_->world = std::make_unique<World>(World::fromMjcf(impl_->mjcf));
    RendererOptions ro;
    ro.max_width_px = options.max_width_px;
    ro.max_height_px = options.max_height_px;
    ro.multisamples = options.multisamples;
    ro.shadows = false;
    ro.znear_m = 0.01;
    ro.zfar_m = 100.0;
    impl_->renderer = std::make_unique<Renderer>(*impl_->world, ro);
  } catch (...) {
    fs::remove_all(dir);
    throw;
  }
  fs::remove_all(dir);  // MuJoCo holds the texture in the model now
}

TargetRenderer::~TargetRenderer() = default;

const std::string& TargetRenderer::mjcf() const { return impl_->mjcf; }
std::string TargetRenderer::lastError() const { return impl_->last_error; }

RenderStatus TargetRenderer::render(const models::PinholeCamera& camera,
                                    const Eigen::Isometry3d& T_cam_target, models::Image& gray) {
  Impl& m = *impl_;
  if (!T_cam_target.matrix().allFinite() || !models::isRotation(T_cam_target.linear(), 1e-6)) {
    m.last_error = "TargetRenderer: T_cam_target is not a finite rigid transform";
    return RenderStatus::kInvalidInput;
  }
  const Eigen::Isometry3d T_world_cam = models::inverse(T_cam_target);  // world = target
  if (camera.distortion().isZero()) {
    const RenderStatus s = m.renderer->renderPinhole(*m.world, camera, T_world_cam, m.rgb);
    if (s != RenderStatus::kOk) {
      m.last_error = m.renderer->lastError();
      return s;
    }
    toGray(m.rgb, gray);
    return RenderStatus::kOk;
  }
  if (!m.sameCamera(camera)) {
    m.map_camera.reset();
    const std::string why = m.buildMap(camera, m.renderer->maxWidth(), m.renderer->maxHeight());
    if (!why.empty()) {
      m.last_error = "TargetRenderer: " + why;
      return RenderStatus::kInvalidInput;
    }
  }
  const RenderStatus s = m.renderer->renderPinhole(*m.world, *m.ideal_camera, T_world_cam, m.rgb);
  if (s != RenderStatus::kOk) {
    m.last_error = m.renderer->lastError();
    return s;
  }
  models::Image ideal;
  toGray(m.rgb, ideal);
  cv::Mat src(ideal.height, ideal.width, CV_8UC1, ideal.data.data());
  cv::Mat dst;
  cv::remap(src, dst, m.map_x, m.map_y, cv::INTER_LINEAR, cv::BORDER_CONSTANT,
            cv::Scalar(m.background_gray));
  gray.width = camera.width();
  gray.height = camera.height();
  gray.channels = 1;
  gray.stamp_s = ideal.stamp_s;
  gray.data.assign(dst.data, dst.data + static_cast<size_t>(dst.total()));
  return RenderStatus::kOk;
}

}  // namespace linework::sim
