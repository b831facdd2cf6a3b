// `linework triangulate --calib stereo.yaml --pixels pairs.csv --out points.csv`:
// triangulates raw (distorted) pixel pairs with vision::triangulateBatch.
//
// Input: one pair a line, `u_left,v_left,u_right,v_right` in raw pixels; a first line
// that is not four numbers is taken as a header; blank lines and lines starting with
// '#' are skipped. Output: a header and one line per input pair, in the same order:
//   x_m,y_m,z_m,cov_xx,cov_xy,cov_xz,cov_yy,cov_yz,cov_zz,reprojection_px,status
// with the point in the left camera frame (m), its first-order covariance (m^2, from
// --sigma px of pixel noise), the RMS reprojection error (px) and the status ("ok",
// "parallel rays", ...; the numbers are "nan" unless ok).
#include <charconv>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>

#include <linework/calibration/calibration_file.hpp>
#include <linework/models/errors.hpp>
#include <linework/vision/triangulation.hpp>

#include "commands.hpp"

namespace linework::apps {

namespace {

bool parseFour(const std::string& line, Eigen::Vector4d& out) {
  std::size_t start = 0;
  for (int k = 0; k < 4; ++k) {
    const std::size_t end = k < 3 ? line.find(',', start) : line.size();
    if (end == std::string::npos) return false;
    std::string field = line.substr(start, end - start);
    while (!field.empty() && (field.front() == ' ' || field.front() == '\t')) field.erase(0, 1);
    while (!field.empty() && (field.back() == ' ' || field.back() == '\t' || field.back() == '\r'))
      field.pop_back();
    const auto [ptr, ec] = std::from_chars(field.data(), field.data() + field.size(), out[k]);
    if (field.empty() || ec != std::errc() || ptr != field.data() + field.size()) return false;
    start = end + 1;
  }
  return true;
}

}  // namespace

int triangulate(const TriangulateArgs& args) {
  static const std::map<std::string, vision::TriangulationMethod> kMethods = {
      {"optimal", vision::TriangulationMethod::kOptimal},
      {"dlt", vision::TriangulationMethod::kDlt},
      {"midpoint", vision::TriangulationMethod::kMidpoint}};
  const auto method = kMethods.find(args.method);
  if (method == kMethods.end()) {
    throw std::invalid_argument("--method must be optimal, dlt or midpoint, got '" + args.method +
                                "'");
  }
  const calibration::StereoCalibration calib = calibration::readStereoCalibration(args.calib_file);

  std::ifstream in(args.pixels_file);
  if (!in) throw models::ParseError({args.pixels_file, 0, 0}, "cannot open file");
  std::vector<Eigen::Vector4d> pairs;
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (line.empty() || line == "\r" || line[0] == '#') continue;
    Eigen::Vector4d pair;
    if (!parseFour(line, pair)) {
      if (pairs.empty() && n == 1) continue;  // a header line
      throw models::ParseError(
          {args.pixels_file, n, 0},
          "expected u_left,v_left,u_right,v_right (four numbers), got '" + line + "'");
    }
    pairs.push_back(pair);
  }

  vision::TriangulationOptions options;
  options.method = method->second;
  options.pixel_sigma_px = args.sigma_px;
  std::string why;
  if (!options.isValid(&why)) throw std::invalid_argument(why);
  std::vector<vision::TriangulatedPoint> points;
  vision::triangulateBatch(calib.rig, pairs, options, points);

  std::ostringstream out;
  out << "x_m,y_m,z_m,cov_xx,cov_xy,cov_xz,cov_yy,cov_yz,cov_zz,reprojection_px,status\n";
  out.precision(17);
  int ok = 0;
  for (const auto& p : points) {
    const Eigen::Matrix3d& C = p.covariance_m2;
    for (double v : {p.p_left_m.x(), p.p_left_m.y(), p.p_left_m.z(), C(0, 0), C(0, 1), C(0, 2),
                     C(1, 1), C(1, 2), C(2, 2), p.reprojection_error_px}) {
      out << v << ',';
    }
    out << vision::toString(p.status) << '\n';
    ok += p.ok() ? 1 : 0;
  }
  std::ofstream file(args.out_file);
  file << out.str();
  if (!file) throw std::runtime_error(args.out_file + ": cannot write");
  std::cout << "triangulated " << ok << " of " << points.size() << " pairs ("
            << vision::toString(options.method) << ") -> " << args.out_file << "\n";
  return ok == static_cast<int>(points.size()) ? 0 : 1;
}

}  // namespace linework::apps
