// Helpers shared by the importers (import.cpp: image sequences, EuRoC, convert;
// rosbag_import.cpp: ROS 1 bags). Private to the datasets module.
#pragma once

#include <filesystem>
#include <string>

#include <linework/models/hardware/stereo_camera.hpp>

namespace cv {
class Mat;
}

namespace linework::datasets::import_util {

/// The last component of `dir` (a trailing '/' ignored), the default dataset name;
/// "imported" when there is none (e.g. "/").
std::string folderName(const std::string& dir);

/// A file name in the system's temporary folder, unique to this process and object
/// (`stem`_PID_ADDRESS.yaml), removed (if it exists) when the object goes. Used for the
/// calibration an importer writes before the DatasetWriter copies it into the dataset.
struct TempFile {
  explicit TempFile(const std::string& stem);
  ~TempFile();
  TempFile(const TempFile&) = delete;
  TempFile& operator=(const TempFile&) = delete;
  std::filesystem::path path;
};

/// A copy of `m`, an 8-bit image of 1 (gray) or 3 (RGB, in that order) channels, as a
/// models::Image (stamp 0). The caller checks depth and channels; `m` need not be
/// continuous.
models::Image toImage(const cv::Mat& m);

/// Throws models::ParseError at `path`, "<at>image is 32x24x1, <first_name> is 32x24x3",
/// unless `image` has the size and channels of `first`. `at` names the place and ends
/// in ": " (e.g. "frame 3: ").
void checkSameSize(const models::Image& image, const models::Image& first, const std::string& path,
                   const std::string& at, const std::string& first_name = "the first image");

}  // namespace linework::datasets::import_util
