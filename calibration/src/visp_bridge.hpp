// The ViSP calls of camera_export.cpp and hand_eye.cpp, behind an Eigen-only interface.
// visp_bridge.cpp is compiled as C++17 (calibration/CMakeLists.txt): ViSP 3.5's headers
// declare constructors as `vpArray2D<Type>()`, which C++20 (GCC >= 11) rejects. So
// nothing here may need C++20, and no ViSP header may be included from a C++20 file.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace linework::calibration::visp_bridge {

/// Parameters of one camera model as vpXmlParserCamera::parse gives them.
struct VispCamera {
  int width = 0;
  int height = 0;
  double px = 0, py = 0, u0 = 0, v0 = 0, kud = 0, kdu = 0;
};

/// vpXmlParserCamera::parse of camera `name` with the perspective model with (or
/// without) distortion. False, with the reason in `why`, when ViSP cannot find it.
/// ViSP's "Found camera with name" message on stdout is suppressed (fd 1 is redirected to
/// /dev/null during the call, so do not call this while another thread writes stdout).
bool parseCamera(const std::string& path, const std::string& name, bool with_distortion,
                 VispCamera& out, std::string& why);

/// vpHandEyeCalibration::calibrate(cMo, rMe, eMc): ViSP's hand-eye solver (Tsai's
/// rotation, then least-squares translation, then ViSP's virtual-visual-servoing
/// refinement). Inputs are 4x4 homogeneous matrices T_cam_target (cMo) and
/// T_base_flange (rMe); the result is T_flange_cam (eMc). False (with `why`) when
/// ViSP reports failure.
bool handEye(const std::vector<Eigen::Matrix4d>& T_cam_target,
             const std::vector<Eigen::Matrix4d>& T_base_flange, Eigen::Matrix4d& T_flange_cam,
             std::string& why);

}  // namespace linework::calibration::visp_bridge
