// Wireframe overlays: a tracker model (ViSP .cao, models::CaoModel) or a triangle mesh
// drawn at a pose over a camera image, as in the paper's Fig. 4 (the 3D frame model
// superimposed on the photograph), and the image file I/O the overlays and the track
// command need.
//
// Projection: every model edge is cut into pieces of at most `max_segment_px` pixels
// (measured after projecting its end points) and each piece end is projected with the
// full camera model (PinholeCamera::project, distortion included), so straight 3D edges
// bend with the lens exactly as the image does. Pieces with an end behind the camera
// (z <= near_m) are dropped, so an edge crossing the image plane is drawn only in front.
//
// Visibility: back-face culling only (no z-buffer). A face is front-facing when its
// outward normal n (the Newell normal of its points, counter-clockwise seen from
// outside, the .cao convention of models/mesh.hpp) satisfies n . (c - p) > 0, with c the
// camera centre and p a point of the face, in the object frame. An edge shared by faces
// is drawn when at least one of them is front-facing; an edge of no face (a .cao 3D line)
// is always drawn. A circle is drawn when its plane faces the camera (or always, with
// cull_back_faces false); a cylinder is drawn as its two end circles and the two limb
// lines (generators tangent to the viewing rays). For convex objects (boxes, cylinders,
// the crossarm) back-face culling is exact; concave or overlapping objects can show
// edges that are hidden.
//
// Mesh overlays draw the feature edges of the mesh: edges whose two triangles differ in
// normal by more than `crease_angle_deg` and boundary edges (a flat face split into
// triangles does not show its diagonals).
//
// Lines are drawn anti-aliasing-free with a square brush of `thickness_px`, clipped to
// the image; a gray image is promoted to RGB first.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <string>

#include <linework/models/camera.hpp>
#include <linework/models/hardware.hpp>
#include <linework/models/mesh.hpp>

namespace linework::vision {

struct OverlayOptions {
  std::array<std::uint8_t, 3> colour_rgb{0, 255, 0};
  int thickness_px = 1;           ///< Square brush edge, >= 1.
  double max_segment_px = 8.0;    ///< Longest straight piece of a projected edge, > 0.
  int circle_segments = 48;       ///< Polygon used for circles, >= 8.
  bool cull_back_faces = true;    ///< See the file comment.
  double crease_angle_deg = 1.0;  ///< Mesh overlays: feature edge threshold.
  double near_m = 1e-3;           ///< Points closer than this (z) are not drawn.
  /// True when usable; `why` says which field is wrong.
  bool isValid(std::string* why = nullptr) const;
};

/// A 3-channel copy of `image` (gray replicated; RGB copied). Throws
/// std::invalid_argument for an image that is not 1- or 3-channel with consistent size.
models::Image toRgb(const models::Image& image);

/// Draws the segment a-b (pixels, Linework convention) on an RGB image, clipped to it.
void drawSegment(models::Image& rgb, const Eigen::Vector2d& a_px, const Eigen::Vector2d& b_px,
                 const std::array<std::uint8_t, 3>& colour_rgb, int thickness_px = 1);

/// Draws `model` at T_cam_obj (object points to camera) over `image` (promoted to RGB)
/// and returns the number of line pieces drawn. Throws std::invalid_argument for bad
/// options, an image of another size than the camera's, or a non-rigid T_cam_obj.
int drawWireframe(models::Image& image, const models::PinholeCamera& camera,
                  const models::CaoModel& model, const Eigen::Isometry3d& T_cam_obj,
                  const OverlayOptions& options = {});
/// The same for the feature edges of a triangle mesh.
int drawWireframe(models::Image& image, const models::PinholeCamera& camera,
                  const models::Mesh& mesh, const Eigen::Isometry3d& T_cam_obj,
                  const OverlayOptions& options = {});

/// Reads an image file (PNG, PGM, JPEG, ... through OpenCV) as 8-bit gray (channels
/// 1) or RGB (channels 3) as stored. Throws std::invalid_argument "cannot read image
/// 'PATH'" when it is missing or not decodable.
models::Image readImageFile(const std::string& path);
/// Writes an 8-bit gray or RGB image as PNG, through a temporary file renamed into
/// place (never a half file). Throws std::invalid_argument for a bad image,
/// std::runtime_error when the file cannot be written.
void writePng(const std::string& path, const models::Image& image);

}  // namespace linework::vision
