// Wireframe overlays (see overlay.hpp).
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <stdexcept>

#include <linework/models/pose.hpp>
#include <linework/vision/overlay.hpp>

namespace linework::vision {

namespace {

void checkImage(const models::Image& image, const char* what) {
  if ((image.channels != 1 && image.channels != 3) || image.width <= 0 || image.height <= 0 ||
      image.data.size() != static_cast<std::size_t>(image.width) * image.height * image.channels) {
    throw std::invalid_argument(std::string(what) + ": the image must be 8-bit gray or RGB with " +
                                "width * height * channels bytes (got " +
                                std::to_string(image.width) + " x " + std::to_string(image.height) +
                                " x " + std::to_string(image.channels) + ", " +
                                std::to_string(image.data.size()) + " bytes)");
  }
}

void checkPose(const Eigen::Isometry3d& T, const char* what) {
  if (!T.matrix().allFinite() || !models::isRotation(T.linear(), 1e-6)) {
    throw std::invalid_argument(std::string(what) + ": T_cam_obj is not a rigid transform");
  }
}

// Draws the 3D segment a-b (object frame) projected through the camera, cut into pieces.
class Painter {
 public:
  Painter(models::Image& rgb, const models::PinholeCamera& camera, const Eigen::Isometry3d& T,
          const OverlayOptions& options)
      : rgb_(rgb), camera_(camera), T_(T), options_(options) {}

  void segment(const Eigen::Vector3d& a_obj, const Eigen::Vector3d& b_obj) {
    const Eigen::Vector3d a = T_ * a_obj, b = T_ * b_obj;
    // Pieces: from the projected length of the ends (when both project), else a fixed 64.
    int pieces = 64;
    const auto pa = camera_.project(a), pb = camera_.project(b);
    if (pa && pb) {
      pieces = std::clamp(static_cast<int>(std::ceil((*pa - *pb).norm() / options_.max_segment_px)),
                          1, 2048);
    }
    std::optional<Eigen::Vector2d> previous;
    for (int k = 0; k <= pieces; ++k) {
      const Eigen::Vector3d p = a + (b - a) * (static_cast<double>(k) / pieces);
      std::optional<Eigen::Vector2d> px;
      if (p.z() > options_.near_m) px = camera_.project(p);
      if (px && previous) {
        drawSegment(rgb_, *previous, *px, options_.colour_rgb, options_.thickness_px);
        ++drawn_;
      }
      previous = px;
    }
  }

  void polyline(const std::vector<Eigen::Vector3d>& points, bool closed) {
    for (std::size_t i = 0; i + 1 < points.size(); ++i) segment(points[i], points[i + 1]);
    if (closed && points.size() > 2) segment(points.back(), points.front());
  }

  int drawn() const { return drawn_; }

 private:
  models::Image& rgb_;
  const models::PinholeCamera& camera_;
  Eigen::Isometry3d T_;
  const OverlayOptions& options_;
  int drawn_ = 0;
};

Eigen::Vector3d newellNormal(const std::vector<Eigen::Vector3d>& p) {
  Eigen::Vector3d n = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Eigen::Vector3d& a = p[i];
    const Eigen::Vector3d& b = p[(i + 1) % p.size()];
    n.x() += (a.y() - b.y()) * (a.z() + b.z());
    n.y() += (a.z() - b.z()) * (a.x() + b.x());
    n.z() += (a.x() - b.x()) * (a.y() + b.y());
  }
  return n;
}

std::vector<Eigen::Vector3d> circlePoints(const Eigen::Vector3d& c, const Eigen::Vector3d& normal,
                                          double radius, int segments) {
  Eigen::Vector3d n = normal.normalized();
  Eigen::Vector3d u = n.unitOrthogonal();
  Eigen::Vector3d v = n.cross(u);
  std::vector<Eigen::Vector3d> points;
  points.reserve(segments);
  for (int k = 0; k < segments; ++k) {
    const double a = 2.0 * M_PI * k / segments;
    points.push_back(c + radius * (std::cos(a) * u + std::sin(a) * v));
  }
  return points;
}

}  // namespace

bool OverlayOptions::isValid(std::string* why) const {
  const auto fail = [&](const std::string& text) {
    if (why) *why = "OverlayOptions: " + text;
    return false;
  };
  if (thickness_px < 1 || thickness_px > 64) return fail("thickness_px must be in [1, 64]");
  if (!(max_segment_px > 0) || !std::isfinite(max_segment_px))
    return fail("max_segment_px must be finite and > 0");
  if (circle_segments < 8 || circle_segments > 4096)
    return fail("circle_segments must be in [8, 4096]");
  if (!(crease_angle_deg >= 0) || !(crease_angle_deg < 180))
    return fail("crease_angle_deg must be in [0, 180)");
  if (!(near_m > 0) || !std::isfinite(near_m)) return fail("near_m must be finite and > 0");
  return true;
}

models::Image toRgb(const models::Image& image) {
  checkImage(image, "toRgb");
  if (image.channels == 3) return image;
  models::Image rgb;
  rgb.width = image.width;
  rgb.height = image.height;
  rgb.channels = 3;
  rgb.stamp_s = image.stamp_s;
  rgb.data.resize(image.data.size() * 3);
  for (std::size_t i = 0; i < image.data.size(); ++i) {
    rgb.data[3 * i] = rgb.data[3 * i + 1] = rgb.data[3 * i + 2] = image.data[i];
  }
  return rgb;
}

void drawSegment(models::Image& rgb, const Eigen::Vector2d& a_px, const Eigen::Vector2d& b_px,
                 const std::array<std::uint8_t, 3>& colour_rgb, int thickness_px) {
  if (rgb.channels != 3 || !a_px.allFinite() || !b_px.allFinite()) return;
  const double length = (b_px - a_px).norm();
  // Far outside the image: nothing to draw (and avoid huge loops).
  const double big = 4.0 * (rgb.width + rgb.height);
  if (a_px.cwiseAbs().maxCoeff() > big && b_px.cwiseAbs().maxCoeff() > big) return;
  const int steps = std::clamp(static_cast<int>(std::ceil(length * 2.0)), 1, 100000);
  const int r0 = (thickness_px - 1) / 2, r1 = thickness_px / 2;
  for (int k = 0; k <= steps; ++k) {
    const Eigen::Vector2d p = a_px + (b_px - a_px) * (static_cast<double>(k) / steps);
    const int u = static_cast<int>(std::lround(p.x())), v = static_cast<int>(std::lround(p.y()));
    for (int dv = -r0; dv <= r1; ++dv) {
      for (int du = -r0; du <= r1; ++du) {
        const int x = u + du, y = v + dv;
        if (x < 0 || y < 0 || x >= rgb.width || y >= rgb.height) continue;
        std::uint8_t* px = &rgb.data[(static_cast<std::size_t>(y) * rgb.width + x) * 3];
        px[0] = colour_rgb[0];
        px[1] = colour_rgb[1];
        px[2] = colour_rgb[2];
      }
    }
  }
}

int drawWireframe(models::Image& image, const models::PinholeCamera& camera,
                  const models::CaoModel& model, const Eigen::Isometry3d& T_cam_obj,
                  const OverlayOptions& options) {
  std::string why;
  if (!options.isValid(&why)) throw std::invalid_argument(why);
  checkImage(image, "drawWireframe");
  checkPose(T_cam_obj, "drawWireframe");
  if (image.width != camera.width() || image.height != camera.height()) {
    throw std::invalid_argument("drawWireframe: image is " + std::to_string(image.width) + " x " +
                                std::to_string(image.height) + " px, the camera " +
                                std::to_string(camera.width()) + " x " +
                                std::to_string(camera.height()));
  }
  if (image.channels == 1) image = toRgb(image);
  Painter painter(image, camera, T_cam_obj, options);
  const Eigen::Vector3d centre_obj = T_cam_obj.inverse().translation();
  const auto& P = model.points_m;
  const int np = static_cast<int>(P.size());
  const auto point = [&](int i) -> const Eigen::Vector3d* {
    return i >= 0 && i < np ? &P[i] : nullptr;
  };
  const auto facing = [&](const std::vector<Eigen::Vector3d>& poly) {
    if (!options.cull_back_faces || poly.size() < 3) return true;
    return newellNormal(poly).dot(centre_obj - poly.front()) > 0;
  };

  // Edges: key (min, max) point index -> front-facing among its faces.
  std::map<std::pair<int, int>, bool> edges;
  const auto addEdge = [&](int a, int b, bool front) {
    if (!point(a) || !point(b) || a == b) return;
    auto& visible = edges[{std::min(a, b), std::max(a, b)}];
    visible = visible || front;
  };
  for (const auto& face : model.faces_from_points) {
    std::vector<Eigen::Vector3d> poly;
    for (int i : face.indices)
      if (point(i)) poly.push_back(P[i]);
    const bool front = facing(poly);
    for (std::size_t k = 0; k < face.indices.size(); ++k) {
      addEdge(face.indices[k], face.indices[(k + 1) % face.indices.size()], front);
    }
  }
  std::vector<bool> line_in_face(model.lines.size(), false);
  for (const auto& face : model.faces_from_lines) {
    // Ordered points of the face's lines, for its normal.
    std::vector<Eigen::Vector3d> poly;
    for (int l : face.indices) {
      if (l < 0 || l >= static_cast<int>(model.lines.size())) continue;
      if (const auto* p = point(model.lines[l].a)) poly.push_back(*p);
    }
    const bool front = facing(poly);
    for (int l : face.indices) {
      if (l < 0 || l >= static_cast<int>(model.lines.size())) continue;
      line_in_face[l] = true;
      addEdge(model.lines[l].a, model.lines[l].b, front);
    }
  }
  for (std::size_t l = 0; l < model.lines.size(); ++l) {
    if (!line_in_face[l]) addEdge(model.lines[l].a, model.lines[l].b, true);
  }
  for (const auto& [key, visible] : edges) {
    if (visible) painter.segment(P[key.first], P[key.second]);
  }

  for (const auto& circle : model.circles) {
    const auto *c = point(circle.centre), *a = point(circle.plane_a), *b = point(circle.plane_b);
    if (!c || !a || !b) continue;
    const Eigen::Vector3d n = (*a - *c).cross(*b - *c);
    if (n.norm() == 0) continue;
    if (options.cull_back_faces && n.dot(centre_obj - *c) <= 0) continue;
    painter.polyline(circlePoints(*c, n, circle.radius_m, options.circle_segments), true);
  }
  for (const auto& cylinder : model.cylinders) {
    const auto *a = point(cylinder.axis_a), *b = point(cylinder.axis_b);
    if (!a || !b || (*b - *a).norm() == 0) continue;
    const Eigen::Vector3d axis = (*b - *a).normalized();
    painter.polyline(circlePoints(*a, axis, cylinder.radius_m, options.circle_segments), true);
    painter.polyline(circlePoints(*b, axis, cylinder.radius_m, options.circle_segments), true);
    // Limbs: the generators where the surface normal is perpendicular to the view ray,
    // i.e. along +-(axis x (c - a)) normalised.
    Eigen::Vector3d side = axis.cross(centre_obj - *a);
    if (side.norm() > 1e-12) {
      side = side.normalized() * cylinder.radius_m;
      painter.segment(*a + side, *b + side);
      painter.segment(*a - side, *b - side);
    }
  }
  return painter.drawn();
}

int drawWireframe(models::Image& image, const models::PinholeCamera& camera,
                  const models::Mesh& mesh, const Eigen::Isometry3d& T_cam_obj,
                  const OverlayOptions& options) {
  std::string why;
  if (!options.isValid(&why)) throw std::invalid_argument(why);
  checkImage(image, "drawWireframe");
  checkPose(T_cam_obj, "drawWireframe");
  if (image.width != camera.width() || image.height != camera.height()) {
    throw std::invalid_argument("drawWireframe: the image and the camera differ in size");
  }
  if (image.channels == 1) image = toRgb(image);
  Painter painter(image, camera, T_cam_obj, options);
  const Eigen::Vector3d centre_obj = T_cam_obj.inverse().translation();
  const double cos_crease = std::cos(options.crease_angle_deg * M_PI / 180.0);
  const auto& V = mesh.vertices_m;
  const int nv = static_cast<int>(V.size());
  struct EdgeFaces {
    std::vector<Eigen::Vector3d> normals;
    bool front = false;
  };
  std::map<std::pair<int, int>, EdgeFaces> edges;
  for (const auto& t : mesh.triangles) {
    if (t[0] < 0 || t[1] < 0 || t[2] < 0 || t[0] >= nv || t[1] >= nv || t[2] >= nv) continue;
    const Eigen::Vector3d n = (V[t[1]] - V[t[0]]).cross(V[t[2]] - V[t[0]]);
    if (n.norm() == 0) continue;
    const bool front = !options.cull_back_faces || n.dot(centre_obj - V[t[0]]) > 0;
    for (int k = 0; k < 3; ++k) {
      const int a = t[k], b = t[(k + 1) % 3];
      auto& e = edges[{std::min(a, b), std::max(a, b)}];
      e.normals.push_back(n.normalized());
      e.front = e.front || front;
    }
  }
  for (const auto& [key, e] : edges) {
    if (!e.front) continue;
    const bool feature = e.normals.size() != 2 || e.normals[0].dot(e.normals[1]) < cos_crease;
    if (feature) painter.segment(V[key.first], V[key.second]);
  }
  return painter.drawn();
}

models::Image readImageFile(const std::string& path) {
  cv::Mat mat;
  if (std::filesystem::is_regular_file(path)) mat = cv::imread(path, cv::IMREAD_UNCHANGED);
  if (mat.empty()) {
    throw std::invalid_argument("cannot read image '" + path +
                                "': the file is missing or not a decodable image");
  }
  if (mat.depth() != CV_8U) {
    throw std::invalid_argument("image '" + path + "' is not 8-bit");
  }
  models::Image image;
  image.width = mat.cols;
  image.height = mat.rows;
  if (mat.channels() == 1) {
    image.channels = 1;
    image.data.assign(mat.datastart, mat.datastart + mat.total());
    if (!mat.isContinuous()) {
      image.data.resize(mat.total());
      for (int r = 0; r < mat.rows; ++r) {
        std::copy(mat.ptr<std::uint8_t>(r), mat.ptr<std::uint8_t>(r) + mat.cols,
                  image.data.begin() + static_cast<std::ptrdiff_t>(r) * mat.cols);
      }
    }
    return image;
  }
  image.channels = 3;
  image.data.resize(mat.total() * 3);
  const int step = mat.channels();
  for (int r = 0; r < mat.rows; ++r) {
    const std::uint8_t* row = mat.ptr<std::uint8_t>(r);
    for (int c = 0; c < mat.cols; ++c) {
      std::uint8_t* out = &image.data[(static_cast<std::size_t>(r) * mat.cols + c) * 3];
      out[0] = row[c * step + 2];  // BGR(A) -> RGB
      out[1] = row[c * step + 1];
      out[2] = row[c * step + 0];
    }
  }
  return image;
}

void writePng(const std::string& path, const models::Image& image) {
  checkImage(image, "writePng");
  cv::Mat mat(image.height, image.width, image.channels == 1 ? CV_8UC1 : CV_8UC3);
  if (image.channels == 1) {
    std::copy(image.data.begin(), image.data.end(), mat.data);
  } else {
    for (std::size_t i = 0; i < mat.total(); ++i) {
      mat.data[3 * i] = image.data[3 * i + 2];
      mat.data[3 * i + 1] = image.data[3 * i + 1];
      mat.data[3 * i + 2] = image.data[3 * i];
    }
  }
  std::vector<std::uint8_t> bytes;
  if (!cv::imencode(".png", mat, bytes)) throw std::runtime_error(path + ": cannot encode PNG");
  const std::string temp = path + ".tmp" + std::to_string(::getpid());
  {
    FILE* f = std::fopen(temp.c_str(), "wb");
    if (!f) throw std::runtime_error(path + ": cannot write (cannot open '" + temp + "')");
    const bool ok = std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size();
    if (std::fclose(f) != 0 || !ok) {
      std::remove(temp.c_str());
      throw std::runtime_error(path + ": cannot write");
    }
  }
  std::error_code ec;
  std::filesystem::rename(temp, path, ec);
  if (ec) {
    std::remove(temp.c_str());
    throw std::runtime_error(path + ": cannot write (" + ec.message() + ")");
  }
}

}  // namespace linework::vision
