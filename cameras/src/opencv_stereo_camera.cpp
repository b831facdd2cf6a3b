#include <chrono>
#include <cstdlib>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <optional>
#include <stdexcept>
#include <string>

#include <linework/calibration/calibration_file.hpp>
#include <linework/cameras/opencv_stereo_camera.hpp>
#include <linework/cameras/stamp_pairer.hpp>
#include <linework/models/number_text.hpp>

namespace linework::cameras {

namespace {

struct Device {
  const char* name = "left";
  std::string id;
  cv::VideoCapture capture;
  std::int64_t failed_grabs = 0;

  std::string who() const { return std::string(name) + " camera '" + id + "'"; }
};

/// The id as a /dev/videoN index, or nullopt for a path.
std::optional<int> deviceIndex(const std::string& id) {
  if (id.empty() || id.find_first_not_of("0123456789") != std::string::npos) return std::nullopt;
  return std::atoi(id.c_str());
}

double hostNowS() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

}  // namespace

struct OpenCvStereoCamera::Impl {
  CameraConfig config;
  std::optional<models::StereoRig> rig;
  Device device[2];
  std::optional<StampPairer> pairer;
  std::int64_t pairs_returned = 0;
  std::string error;
  bool faulted = false;
  cv::Mat raw, gray;

  void open(Device& d) {
    const std::optional<int> index = deviceIndex(d.id);
    const bool opened =
        index ? d.capture.open(*index, cv::CAP_V4L2) : d.capture.open(d.id, cv::CAP_V4L2);
    if (!opened || !d.capture.isOpened()) {
      throw std::invalid_argument(d.who() + ": cannot open the V4L2 device");
    }
    const int width = rig->left.width(), height = rig->left.height();
    d.capture.set(cv::CAP_PROP_FRAME_WIDTH, width);
    d.capture.set(cv::CAP_PROP_FRAME_HEIGHT, height);
    d.capture.set(cv::CAP_PROP_FPS, config.frame_rate_hz);
    d.capture.set(cv::CAP_PROP_AUTO_EXPOSURE, 1);
    d.capture.set(cv::CAP_PROP_EXPOSURE, config.exposure_us / 100.0);
    d.capture.set(cv::CAP_PROP_GAIN, config.gain_db);
    const int w = static_cast<int>(d.capture.get(cv::CAP_PROP_FRAME_WIDTH));
    const int h = static_cast<int>(d.capture.get(cv::CAP_PROP_FRAME_HEIGHT));
    if (w != width || h != height) {
      throw std::invalid_argument(d.who() + ": delivers " + std::to_string(w) + "x" +
                                  std::to_string(h) + " images; the calibration " +
                                  config.calibration_file + " is for " + std::to_string(width) +
                                  "x" + std::to_string(height));
    }
  }

  models::DeviceStatus fault(const std::string& message) {
    faulted = true;
    error = message;
    return models::DeviceStatus::kFault;
  }

  /// Grabs one image of device k into the pairer; false (fault set) on failure.
  bool grabOne(int k) {
    Device& d = device[k];
    if (!d.capture.grab()) {
      ++d.failed_grabs;
      fault(d.who() + ": no frame (the device stopped delivering)");
      return false;
    }
    const double stamp_s = hostNowS();
    if (!d.capture.retrieve(raw) || raw.empty()) {
      ++d.failed_grabs;
      fault(d.who() + ": no frame (the device stopped delivering)");
      return false;
    }
    if (raw.channels() == 3) {
      cv::cvtColor(raw, gray, cv::COLOR_BGR2GRAY);
    } else if (raw.channels() == 4) {
      cv::cvtColor(raw, gray, cv::COLOR_BGRA2GRAY);
    } else {
      gray = raw;
    }
    const int width = rig->left.width(), height = rig->left.height();
    if (gray.cols != width || gray.rows != height || gray.depth() != CV_8U) {
      fault(d.who() + ": frame of " + std::to_string(gray.cols) + "x" + std::to_string(gray.rows) +
            ", expected " + std::to_string(width) + "x" + std::to_string(height));
      return false;
    }
    models::Image image;
    image.width = width;
    image.height = height;
    image.channels = 1;
    image.data.resize(static_cast<size_t>(width) * height);
    for (int v = 0; v < height; ++v) {
      const std::uint8_t* row = gray.ptr<std::uint8_t>(v);
      std::copy(row, row + width, image.data.begin() + static_cast<std::ptrdiff_t>(v) * width);
    }
    image.stamp_s = stamp_s;
    pairer->push(k == 0 ? Side::kLeft : Side::kRight, std::move(image));
    return true;
  }

  models::DeviceStatus grab(models::StereoFrame& frame) {
    if (faulted) return models::DeviceStatus::kFault;
    models::StereoFrame pair;
    for (int attempt = 0; attempt < 3 && !pairer->pop(pair); ++attempt) {
      if (!grabOne(0) || !grabOne(1)) return models::DeviceStatus::kFault;
      if (pairer->pop(pair)) break;
      if (attempt == 2) return models::DeviceStatus::kNoData;
    }
    frame.index = pairs_returned++;
    std::swap(frame.left, pair.left);
    std::swap(frame.right, pair.right);
    frame.stamp_s = pair.stamp_s;
    frame.depth_left = {};
    frame.frame_id = "stereo_left";
    frame.region[0] = models::PixelRegion::whole(frame.left.width, frame.left.height);
    frame.region[1] = models::PixelRegion::whole(frame.right.width, frame.right.height);
    return models::DeviceStatus::kOk;
  }
};

OpenCvStereoCamera::OpenCvStereoCamera(const CameraConfig& config)
    : impl_(std::make_unique<Impl>()) {
  Impl& c = *impl_;
  c.config = config;
  c.rig = calibration::readStereoCalibration(config.calibration_file).rig;
  c.pairer.emplace(config.max_pair_skew_s, config.right_stamp_offset_s, 8);
  c.device[0].name = "left";
  c.device[0].id = config.left_id;
  c.device[1].name = "right";
  c.device[1].id = config.right_id;
  c.open(c.device[0]);
  c.open(c.device[1]);
}

OpenCvStereoCamera::~OpenCvStereoCamera() = default;

const models::StereoRig& OpenCvStereoCamera::rig() const { return *impl_->rig; }

models::DeviceStatus OpenCvStereoCamera::grab(models::StereoFrame& frame) {
  try {
    return impl_->grab(frame);
  } catch (const std::exception& e) {
    return impl_->fault(std::string("grab: ") + e.what());
  }
}

std::string OpenCvStereoCamera::lastError() const { return impl_->error; }

CaptureCounts OpenCvStereoCamera::counts() const {
  const PairingCounts& p = impl_->pairer->counts();
  CaptureCounts out;
  out.paired = p.paired;
  for (int k = 0; k < 2; ++k) {
    out.dropped[k] = impl_->device[k].failed_grabs;
    out.unpaired[k] = p.unpaired[k] + p.rejected[k];
  }
  return out;
}

std::string OpenCvStereoCamera::description() const {
  const Impl& c = *impl_;
  return std::string("v4l2: left '") + c.device[0].id + "', right '" + c.device[1].id + "', " +
         std::to_string(c.rig->left.width()) + "x" + std::to_string(c.rig->left.height()) +
         " Mono8, " + models::fixedText(c.config.frame_rate_hz, 1) + " Hz free";
}

}  // namespace linework::cameras
