// Compiled as C++17; see visp_bridge.hpp.
#include "visp_bridge.hpp"

#include <fcntl.h>
#include <unistd.h>
#include <visp3/core/vpCameraParameters.h>
#include <visp3/core/vpException.h>
#include <visp3/core/vpHomogeneousMatrix.h>
#include <visp3/core/vpXmlParserCamera.h>
#include <visp3/vision/vpHandEyeCalibration.h>

#include <cstdio>

namespace linework::calibration::visp_bridge {

namespace {

vpHomogeneousMatrix toVisp(const Eigen::Matrix4d& T) {
  vpHomogeneousMatrix M;
  for (unsigned r = 0; r < 4; ++r) {
    for (unsigned c = 0; c < 4; ++c) M[r][c] = T(r, c);
  }
  return M;
}

/// Sends stdout to /dev/null while alive: vpXmlParserCamera::parse prints
/// "Found camera with name ..." on stdout, which would mix with the CLI's output.
class QuietStdout {
 public:
  QuietStdout() {
    std::fflush(stdout);
    saved_ = ::dup(1);
    const int null = ::open("/dev/null", O_WRONLY);
    if (saved_ >= 0 && null >= 0) ::dup2(null, 1);
    if (null >= 0) ::close(null);
  }
  ~QuietStdout() {
    std::fflush(stdout);
    if (saved_ >= 0) {
      ::dup2(saved_, 1);
      ::close(saved_);
    }
  }
  QuietStdout(const QuietStdout&) = delete;
  QuietStdout& operator=(const QuietStdout&) = delete;

 private:
  int saved_ = -1;
};

}  // namespace

bool parseCamera(const std::string& path, const std::string& name, bool with_distortion,
                 VispCamera& out, std::string& why) {
  vpCameraParameters cam;
  vpXmlParserCamera parser;
  try {
    const QuietStdout quiet;
    const int status =
        parser.parse(cam, path, name,
                     with_distortion ? vpCameraParameters::perspectiveProjWithDistortion
                                     : vpCameraParameters::perspectiveProjWithoutDistortion);
    if (status != vpXmlParserCamera::SEQUENCE_OK) {
      why = "vpXmlParserCamera::parse failed";
      return false;
    }
  } catch (const vpException& e) {
    why = e.getMessage();
    return false;
  }
  out.width = int(parser.getWidth());
  out.height = int(parser.getHeight());
  out.px = cam.get_px();
  out.py = cam.get_py();
  out.u0 = cam.get_u0();
  out.v0 = cam.get_v0();
  out.kud = with_distortion ? cam.get_kud() : 0.0;
  out.kdu = with_distortion ? cam.get_kdu() : 0.0;
  return true;
}

bool handEye(const std::vector<Eigen::Matrix4d>& T_cam_target,
             const std::vector<Eigen::Matrix4d>& T_base_flange, Eigen::Matrix4d& T_flange_cam,
             std::string& why) {
  std::vector<vpHomogeneousMatrix> cMo, rMe;
  for (const auto& T : T_cam_target) cMo.push_back(toVisp(T));
  for (const auto& T : T_base_flange) rMe.push_back(toVisp(T));
  vpHomogeneousMatrix eMc;
  try {
    if (vpHandEyeCalibration::calibrate(cMo, rMe, eMc) != 0) {
      why = "vpHandEyeCalibration::calibrate failed";
      return false;
    }
  } catch (const vpException& e) {
    why = e.getMessage();
    return false;
  }
  for (unsigned r = 0; r < 4; ++r) {
    for (unsigned c = 0; c < 4; ++c) T_flange_cam(r, c) = eMc[r][c];
  }
  return true;
}

}  // namespace linework::calibration::visp_bridge
