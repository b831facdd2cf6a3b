// Clicked initialisation: .init points and the pose from picked pixels (clicked_pose.hpp).
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <opencv2/calib3d.hpp>
#include <sstream>

#include <linework/models/errors.hpp>
#include <linework/vision/clicked_pose.hpp>

#include "cv_pose.hpp"

namespace linework::vision {

namespace {

// The non-comment lines of a file with their numbers.
std::vector<std::pair<int, std::string>> contentLines(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw models::ParseError({path, 0, 0}, "cannot open the .init file");
  std::vector<std::pair<int, std::string>> lines;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    lines.emplace_back(number, line);
  }
  return lines;
}

double numberAt(std::istringstream& in, const std::string& path, int line, const char* what) {
  std::string token;
  if (!(in >> token)) throw models::ParseError({path, line, 0}, std::string("missing ") + what);
  double v = 0;
  const auto r = std::from_chars(token.data(), token.data() + token.size(), v);
  if (r.ec != std::errc() || r.ptr != token.data() + token.size() || !std::isfinite(v)) {
    throw models::ParseError({path, line, 0},
                             std::string(what) + " must be a number, got '" + token + "'");
  }
  return v;
}

}  // namespace

std::vector<Eigen::Vector3d> readInitPoints(const std::string& path) {
  const auto lines = contentLines(path);
  if (lines.empty())
    throw models::ParseError({path, 0, 0}, "empty .init file, expected the point count");
  std::istringstream head(lines[0].second);
  const double count = numberAt(head, path, lines[0].first, "point count");
  if (count != std::floor(count) || count < 4 || count > 100000) {
    throw models::ParseError(
        {path, lines[0].first, 0},
        "point count must be an integer in [4, 100000], got " + lines[0].second.substr(0, 40));
  }
  const size_t n = static_cast<size_t>(count);
  if (lines.size() - 1 < n) {
    throw models::ParseError(
        {path, lines.back().first, 0},
        "expected " + std::to_string(n) + " points, found " + std::to_string(lines.size() - 1));
  }
  std::vector<Eigen::Vector3d> points;
  for (size_t i = 1; i <= n; ++i) {
    std::istringstream in(lines[i].second);
    Eigen::Vector3d p;
    for (int k = 0; k < 3; ++k) p[k] = numberAt(in, path, lines[i].first, "point coordinate");
    points.push_back(p);
  }
  return points;
}

ClickedPose poseFromClickedPoints(const models::PinholeCamera& camera,
                                  const std::vector<Eigen::Vector3d>& points_obj_m,
                                  const std::vector<Eigen::Vector2d>& pixels,
                                  const ClickedPoseOptions& options) {
  ClickedPose out;
  out.pose.frame = "camera";
  auto fail = [&](TrackStatus status, const std::string& why) {
    out.pose.status = status;
    out.message = why;
    return out;
  };
  if (points_obj_m.size() < 4)
    return fail(TrackStatus::kInvalidInput,
                "at least 4 points are needed, got " + std::to_string(points_obj_m.size()));
  if (pixels.size() != points_obj_m.size()) {
    return fail(TrackStatus::kInvalidInput, std::to_string(points_obj_m.size()) + " points but " +
                                                std::to_string(pixels.size()) +
                                                " pixels: give one pixel per point, in order");
  }
  std::vector<cv::Point3d> object;
  std::vector<cv::Point2d> image;
  for (size_t i = 0; i < pixels.size(); ++i) {
    if (!points_obj_m[i].allFinite() || !pixels[i].allFinite())
      return fail(TrackStatus::kInvalidInput, "point " + std::to_string(i + 1) + " is not finite");
    object.emplace_back(points_obj_m[i].x(), points_obj_m[i].y(), points_obj_m[i].z());
    image.emplace_back(pixels[i].x(), pixels[i].y());
  }
  const cv::Mat K = detail::cvCameraMatrix(camera), D = detail::cvDistortion(camera);
  cv::Mat rvec, tvec;
  try {
    if (!cv::solvePnP(object, image, K, D, rvec, tvec, false, cv::SOLVEPNP_SQPNP))
      return fail(TrackStatus::kNotFound,
                  "OpenCV's SQPnP found no pose (are the points collinear?)");
    cv::solvePnPRefineLM(object, image, K, D, rvec, tvec);
  } catch (const cv::Exception& e) {
    return fail(TrackStatus::kNotFound, std::string("OpenCV's PnP failed: ") + e.what());
  }
  out.pose.T_frame_obj = detail::isometryFromCv(rvec, tvec);
  double sse = 0;
  for (size_t i = 0; i < pixels.size(); ++i) {
    const auto p = camera.project(out.pose.T_frame_obj * points_obj_m[i]);
    if (!p)
      return fail(TrackStatus::kDegenerate,
                  "the clicks do not fit the points: point " + std::to_string(i + 1) +
                      " is behind the camera in the fitted pose (wrong order?)");
    sse += (*p - pixels[i]).squaredNorm();
  }
  out.pose.residual_px = std::sqrt(sse / static_cast<double>(pixels.size()));
  if (!(out.pose.residual_px <= options.max_rms_px)) {
    char text[160];
    std::snprintf(text, sizeof text,
                  "the clicks do not fit the points: RMS %.2f px above %.2f px (wrong order?)",
                  out.pose.residual_px, options.max_rms_px);
    return fail(TrackStatus::kDegenerate, text);
  }
  out.pose.status = TrackStatus::kOk;
  return out;
}

}  // namespace linework::vision
