// `linework apriltag`: the pose of every tag36h11 tag in a set of images, with its
// covariance (vision/apriltag.hpp: libapriltag corners, IPPE + Levenberg-Marquardt).
//
//   linework apriltag --images 'GLOB' (--intrinsics fx,fy,cx,cy | --calib stereo.yaml
//                     [--camera left|right]) --tag-size M [--family tag36h11]
//                     [--border-bits 1] [--sigma 0.3] --out poses.csv
//
// poses.csv, one line per tag seen per image (images in sorted order):
//   image,id,status,tx,ty,tz,qx,qy,qz,qw,residual_px,ambiguity,c00,c01,...,c55
// T_cam_tag in metres and a unit quaternion (the tag frame of apriltag.hpp), status ok or
// degenerate (the two IPPE poses reproject alike: the pose's tilt may be the other one),
// the RMS reprojection error, the candidate ratio, and the upper triangle (row by row,
// 21 values) of the 6x6 covariance of [dt (m); dr (rad)] (tracked.hpp's convention).
// Written atomically (writeFileAtomically). Exit 0 when at least one tag was
// found, 1 when none was, 2 for bad input.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include <linework/calibration/calibration_file.hpp>
#include <linework/models/camera.hpp>
#include <linework/vision/apriltag.hpp>
#include <linework/vision/overlay.hpp>

#include "cli_inputs.hpp"
#include "command_set.hpp"
#include "output_folders.hpp"

namespace linework::apps {

namespace {

struct AprilTagArgs {
  std::string images;
  std::string intrinsics;
  std::string calib;
  std::string camera = "left";
  std::string family = "tag36h11";
  double tag_size_m = 0;
  int border_bits = 1;
  double sigma_px = 0.3;
  std::string out;
};

models::PinholeCamera cameraOf(const AprilTagArgs& a, const models::Image& first) {
  if (a.intrinsics.empty() == a.calib.empty())
    throw std::invalid_argument("give the camera: exactly one of --intrinsics and --calib");
  if (!a.intrinsics.empty()) {
    const auto k = parseIntrinsics(a.intrinsics, "--intrinsics");
    return models::PinholeCamera(first.width, first.height, k[0], k[1], k[2], k[3]);
  }
  if (a.camera != "left" && a.camera != "right")
    throw std::invalid_argument("--camera must be left or right, got '" + a.camera + "'");
  const auto rig = calibration::readStereoCalibration(a.calib).rig;
  return a.camera == "left" ? rig.left : rig.right;
}

int runAprilTag(const AprilTagArgs& a) {
  if (a.family != "tag36h11")
    throw std::invalid_argument("--family '" + a.family +
                                "' is not supported: Linework detects tag36h11 only");
  checkCreatableOutputPath(a.out, "--out");
  const std::vector<std::string> files = expandGlob(a.images, "--images");
  const models::Image first = vision::readImageFile(files.front());
  const models::PinholeCamera camera = cameraOf(a, first);
  vision::AprilTagPoseOptions options;
  options.tag_size_m = a.tag_size_m;
  options.corner_sigma_px = a.sigma_px;
  options.detect.border_bits = a.border_bits;
  std::string why;
  if (!options.isValid(&why)) throw std::invalid_argument(why);

  std::ostringstream csv;
  csv << "image,id,status,tx,ty,tz,qx,qy,qz,qw,residual_px,ambiguity";
  for (int i = 0; i < 6; ++i)
    for (int j = i; j < 6; ++j) csv << ",c" << i << j;
  csv << "\n";
  csv.precision(12);
  int tags = 0, images_with_tags = 0;
  for (const std::string& file : files) {
    const models::Image image = file == files.front() ? first : vision::readImageFile(file);
    if (image.width != camera.width() || image.height != camera.height()) {
      throw std::invalid_argument(file + ": the image is " + std::to_string(image.width) + "x" +
                                  std::to_string(image.height) + " px but the camera is " +
                                  std::to_string(camera.width()) + "x" +
                                  std::to_string(camera.height()) + " px");
    }
    const auto poses = vision::detectAprilTagPoses(image, camera, options);
    images_with_tags += poses.empty() ? 0 : 1;
    for (const vision::AprilTagPose& p : poses) {
      ++tags;
      const Eigen::Vector3d t = p.pose.T_frame_obj.translation();
      const Eigen::Quaterniond q(p.pose.T_frame_obj.linear());
      csv << file << ',' << p.id << ',' << vision::toString(p.pose.status) << ',' << t.x() << ','
          << t.y() << ',' << t.z() << ',' << q.x() << ',' << q.y() << ',' << q.z() << ',' << q.w()
          << ',' << p.pose.residual_px << ',' << p.ambiguity;
      for (int i = 0; i < 6; ++i)
        for (int j = i; j < 6; ++j) csv << ',' << p.pose.covariance(i, j);
      csv << "\n";
    }
  }
  createOutputFolders(a.out);
  writeFileAtomically(a.out, csv.str());
  std::cout << tags << " tag pose(s) in " << images_with_tags << " of " << files.size()
            << " image(s) -> " << a.out << "\n";
  return tags > 0 ? 0 : 1;
}

}  // namespace

void addAprilTagCommand(CLI::App& app, CommandSet& commands) {
  auto args = std::make_shared<AprilTagArgs>();
  CLI::App* cmd = app.add_subcommand(
      "apriltag", "Pose and covariance of every tag36h11 AprilTag in a set of images");
  cmd->add_option("--images", args->images, "Images (a quoted glob, e.g. 'cam/*.png')")->required();
  cmd->add_option("--intrinsics", args->intrinsics, "Pinhole fx,fy,cx,cy (px; no distortion)");
  cmd->add_option("--calib", args->calib, "Stereo calibration (OpenCV FileStorage)");
  cmd->add_option("--camera", args->camera, "With --calib: left or right")->capture_default_str();
  cmd->add_option("--family", args->family, "Tag family (tag36h11)")->capture_default_str();
  cmd->add_option("--tag-size", args->tag_size_m, "Black square edge to edge, metres")
      ->required()
      ->check(CLI::Range(1e-4, 10.0));
  cmd->add_option("--border-bits", args->border_bits,
                  "Black border in bits: 1 for libapriltag's prints, 2 for Kalibr's grids")
      ->capture_default_str()
      ->check(CLI::Range(1, 2));
  cmd->add_option("--sigma", args->sigma_px, "Corner noise for the covariance, px")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--out", args->out, "poses.csv to write")->required();
  commands.add(cmd, [args] { return runAprilTag(*args); });
}

}  // namespace linework::apps
