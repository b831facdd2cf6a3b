#include "pictures.hpp"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <linework/vision/overlay.hpp>

#include "util.hpp"

namespace linework::system {

namespace {

std::vector<Eigen::Vector2d> rim(const models::PinholeCamera& camera,
                                 const Eigen::Isometry3d& T_left_hole, double radius) {
  std::vector<Eigen::Vector2d> pts;
  for (int k = 0; k <= 64; ++k) {
    const double a = 2 * std::numbers::pi * k / 64;
    const auto p = camera.project(T_left_hole *
                                  Eigen::Vector3d(radius * std::cos(a), radius * std::sin(a), 0));
    if (p) pts.push_back(*p);
  }
  return pts;
}

void drawPolyline(models::Image& img, const std::vector<Eigen::Vector2d>& pts,
                  const std::array<std::uint8_t, 3>& colour, int thickness) {
  for (std::size_t i = 1; i < pts.size(); ++i)
    vision::drawSegment(img, pts[i - 1], pts[i], colour, thickness);
}

void drawCross(models::Image& img, const Eigen::Vector2d& c, double half,
               const std::array<std::uint8_t, 3>& colour, int thickness) {
  vision::drawSegment(img, c - Eigen::Vector2d(half, 0), c + Eigen::Vector2d(half, 0), colour,
                      thickness);
  vision::drawSegment(img, c - Eigen::Vector2d(0, half), c + Eigen::Vector2d(0, half), colour,
                      thickness);
}

}  // namespace

void writeFindPictures(const std::string& dir, const models::Image& left_in,
                       const models::PinholeCamera& camera, const vision::FindResult& result,
                       double diameter_m) {
  const models::Image left = vision::toRgb(left_in);
  const auto ring = rim(camera, result.hole_left.T_frame_obj, 0.5 * diameter_m);
  const Eigen::Vector2d c = result.summary.left.measured_px;
  const std::array<std::uint8_t, 3> green{0, 255, 0}, red{255, 40, 40};
  {
    models::Image full = left;
    drawPolyline(full, ring, green, 1);
    drawCross(full, c, 12, red, 1);
    vision::writePng(dir + "/find_left.png", full);
  }
  // 6x zoom of a 106 x 80 window around the hole, the overlay drawn at the zoomed scale.
  const int zoom = 6, w = 106, h = 80;
  const int u0 = std::clamp(int(std::lround(c.x())) - w / 2, 0, std::max(0, left.width - w));
  const int v0 = std::clamp(int(std::lround(c.y())) - h / 2, 0, std::max(0, left.height - h));
  models::Image z;
  z.width = w * zoom;
  z.height = h * zoom;
  z.channels = 3;
  z.data.resize(std::size_t(z.width) * z.height * 3);
  for (int v = 0; v < z.height; ++v)
    for (int u = 0; u < z.width; ++u) {
      const int su = std::min(left.width - 1, u0 + u / zoom);
      const int sv = std::min(left.height - 1, v0 + v / zoom);
      for (int k = 0; k < 3; ++k)
        z.data[(std::size_t(v) * z.width + u) * 3 + k] =
            left.data[(std::size_t(sv) * left.width + su) * 3 + k];
    }
  // Pixel (u, v) of the source covers zoomed pixels zoom*(u-u0) .. +zoom-1: its centre is at
  // zoom*(u - u0) + (zoom - 1) / 2.
  const auto toZoom = [&](const Eigen::Vector2d& p) {
    return Eigen::Vector2d(zoom * (p.x() - u0) + 0.5 * (zoom - 1),
                           zoom * (p.y() - v0) + 0.5 * (zoom - 1));
  };
  std::vector<Eigen::Vector2d> zring;
  for (const auto& p : ring) zring.push_back(toZoom(p));
  drawPolyline(z, zring, green, 2);
  drawCross(z, toZoom(c), 24, red, 2);
  vision::writePng(dir + "/fig9a_find.png", z);
}

bool writeStrip(const std::string& path, const std::vector<std::string>& panels,
                const std::vector<std::string>& captions, int panel_height_px) {
  std::vector<cv::Mat> scaled;
  bool any = false;
  const int pw = panel_height_px * 4 / 3;
  for (std::size_t i = 0; i < panels.size(); ++i) {
    cv::Mat m =
        std::filesystem::exists(panels[i]) ? cv::imread(panels[i], cv::IMREAD_COLOR) : cv::Mat();
    cv::Mat panel(panel_height_px, pw, CV_8UC3, cv::Scalar(90, 90, 90));
    if (!m.empty()) {
      any = true;
      cv::resize(m, panel, cv::Size(pw, panel_height_px), 0, 0, cv::INTER_AREA);
    }
    const std::string text = i < captions.size() ? captions[i] : "";
    cv::rectangle(panel, cv::Point(0, 0), cv::Point(pw, 30), cv::Scalar(0, 0, 0), cv::FILLED);
    cv::putText(panel, text, cv::Point(8, 21), cv::FONT_HERSHEY_SIMPLEX, 0.6,
                cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
    if (i + 1 < panels.size())
      cv::line(panel, cv::Point(pw - 1, 0), cv::Point(pw - 1, panel_height_px - 1),
               cv::Scalar(255, 255, 255), 2);
    scaled.push_back(panel);
  }
  if (!any) return false;
  cv::Mat strip;
  cv::hconcat(scaled, strip);
  return cv::imwrite(path, strip);
}

std::vector<std::string> writeServoPlots(const std::string& dir) {
  std::vector<std::string> written;
  namespace fs = std::filesystem;
  const auto plot = [&](const std::string& data, const std::string& png, const std::string& body) {
    if (!fs::exists(dir + "/" + data) || fs::file_size(dir + "/" + data) < 40) return;
    const std::string script = dir + "/" + png + ".gp";
    {
      std::ofstream gp(script);
      gp << "set terminal pngcairo size 800,480 font ',10'\n"
         << "set output '" << dir << "/" << png << "'\n"
         << "set grid\nset key top right\n"
         << body;
    }
    std::string cmd = "gnuplot '" + script + "' > /dev/null 2>&1";
    if (std::system(cmd.c_str()) != 0) {
      // Older gnuplot without cairo.
      std::ifstream in(script);
      std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
      text.replace(text.find("pngcairo"), 8, "png");
      std::ofstream(script) << text;
      if (std::system(cmd.c_str()) != 0) return;
    }
    fs::remove(script);
    written.push_back(dir + "/" + png);
  };
  plot("movevf.dat", "plot_movevf.png",
       "set title 'MoveVF: image error (RMS of the 8 coordinates)'\n"
       "set xlabel 'time (s)'\nset ylabel 'error (px)'\nset logscale y\n"
       "plot '" +
           dir + "/movevf.dat' using 1:2 with lines lw 2 title 'image error'\n");
  plot("movefc.dat", "plot_movefc.png",
       "set title 'MoveFC: force and depth'\nset xlabel 'time (s)'\n"
       "set ylabel 'force (N)'\nset y2label 'depth (mm)'\nset y2tics\nset ytics nomirror\n"
       "plot '" +
           dir +
           "/movefc.dat' using 1:3 with lines lw 2 title 'axial force', '' using "
           "1:4 with lines lw 1 title 'lateral force', '' using 1:2 axes x1y2 with lines lw 2 "
           "title 'depth'\n");
  return written;
}

void writeServoData(const std::string& path, const std::string& header,
                    const std::vector<std::vector<double>>& rows) {
  std::ofstream out(path);
  out << "# " << header << "\n";
  for (const auto& r : rows) {
    for (std::size_t i = 0; i < r.size(); ++i) out << (i ? " " : "") << detail::exact(r[i]);
    out << "\n";
  }
}

}  // namespace linework::system
