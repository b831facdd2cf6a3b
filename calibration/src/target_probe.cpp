#include <algorithm>
#include <future>
#include <opencv2/calib3d.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <linework/calibration/target_probe.hpp>

namespace linework::calibration {

namespace {

// A gray cv::Mat of the image (1 channel: a header over its bytes; 3: their mean, as
// detectTarget does).
cv::Mat grayView(const models::Image& image) {
  if (image.width <= 0 || image.height <= 0 || (image.channels != 1 && image.channels != 3) ||
      image.data.size() != static_cast<size_t>(image.width) * image.height * image.channels) {
    throw std::invalid_argument(
        "describeBoardLikePattern: the image must be a 1- or 3-channel 8-bit image with "
        "width * height * channels bytes");
  }
  cv::Mat m(image.height, image.width, image.channels == 1 ? CV_8UC1 : CV_8UC3,
            const_cast<std::uint8_t*>(image.data.data()));
  if (image.channels == 1) return m;
  cv::Mat channels[3], gray;
  cv::split(m, channels);
  cv::addWeighted(channels[0], 1.0 / 3, channels[1], 1.0 / 3, 0, gray);
  cv::addWeighted(gray, 1.0, channels[2], 1.0 / 3, 0, gray);
  return gray;
}

// The inner corners of a chessboard of any size in the image, larger count first: the
// sector-based detector grows the board from a 3 x 3 seed with CALIB_CB_LARGER and gives
// its size as `meta`'s. Without CALIB_CB_NORMALIZE_IMAGE: with it, measured on rendered
// 9x6 boards, the board came out as 8x6 or 3x4 (about 0.1 s per 640 x 480 image).
std::optional<cv::Size> chessboardSize(const cv::Mat& gray) {
  std::vector<cv::Point2f> corners;
  cv::Mat meta;
  if (!cv::findChessboardCornersSB(gray, cv::Size(3, 3), corners, cv::CALIB_CB_LARGER, meta) ||
      meta.empty())
    return std::nullopt;
  return cv::Size(std::max(meta.cols, meta.rows), std::min(meta.cols, meta.rows));
}

std::string chessboardPhrase(const cv::Size& size) {
  return "a chessboard of " + std::to_string(size.width) + "x" + std::to_string(size.height) +
         " inner corners";
}

std::string viewList(const std::vector<std::string>& files, size_t n) {
  if (n == 1) return files[0];
  return files[0] + " … " + files[n - 1];
}

}  // namespace

std::string describeBoardLikePattern(const models::Image& image) {
  const cv::Mat gray = grayView(image);
  // 1. A chessboard of any size (see chessboardSize).
  if (const auto size = chessboardSize(gray)) return chessboardPhrase(*size);
  // 2. tag36h11 tags, Kalibr's 2-bit border first.
  for (const int border : {2, 1}) {
    AprilTagDetectOptions o;
    o.border_bits = border;
    const std::vector<AprilTagDetection> tags = detectAprilTags(image, o);
    if (!tags.empty()) {
      return std::to_string(tags.size()) + " tag36h11 tags (ids " +
             std::to_string(tags.front().id) + ".." + std::to_string(tags.back().id) + ", " +
             std::to_string(border) + "-bit border)";
    }
  }
  // 3. Dark blobs, as cv::findCirclesGrid's default blob detector sees them.
  std::vector<cv::KeyPoint> blobs;
  cv::SimpleBlobDetector::create()->detect(gray, blobs);
  if (blobs.size() >= 6) return std::to_string(blobs.size()) + " circle-like blobs";
  return "nothing board-like";
}

void requireTargetInFirstViews(const std::vector<std::string>& images, const TargetSpec& target,
                               DetectionCache& cache, const DetectOptions& options, int views) {
  if (views < 1) {
    throw std::invalid_argument("requireTargetInFirstViews: views must be >= 1, got " +
                                std::to_string(views));
  }
  const size_t n = std::min(images.size(), static_cast<size_t>(views));
  if (n == 0) return;
  // In batches of one image per hardware thread, stopping after the first batch that
  // shows the target (every detection is cached for the full pass).
  const size_t batch = std::max(1u, std::thread::hardware_concurrency());
  for (size_t first = 0; first < n; first += batch) {
    std::vector<std::future<TargetDetection>> jobs;
    for (size_t i = first; i < std::min(n, first + batch); ++i)
      jobs.push_back(std::async(std::launch::async,
                                [&, i] { return cache.detect(images[i], target, options); }));
    bool found = false;
    for (auto& job : jobs) found = job.get().found || found;  // get() rethrows
    if (found) return;
  }
  // The largest chessboard of the probed images (the detector may grow a board short of
  // its edge in one view), else what the first view shows.
  std::optional<cv::Size> best;
  for (size_t i = 0; i < n; ++i) {
    const auto size = chessboardSize(grayView(readGrayImage(images[i])));
    if (size && (!best || size->area() > best->area())) best = size;
  }
  const std::string seen =
      best ? chessboardPhrase(*best) : describeBoardLikePattern(readGrayImage(images[0]));
  throw std::invalid_argument(
      "no " + target.describe() + " (--board " + target.toString() + ") in the first " +
      (n == 1 ? std::string("view") : std::to_string(n) + " views") + " (" + viewList(images, n) +
      "); the views show " + seen +
      ": check --board (COLSxROWS counts inner corners for a chessboard, tags for an AprilGrid, "
      "circles for a circle grid)");
}

}  // namespace linework::calibration
