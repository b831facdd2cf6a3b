#include <arpa/inet.h>
#include <arv.h>
#include <ifaddrs.h>
#include <netinet/in.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include <linework/calibration/calibration_file.hpp>
#include <linework/cameras/aravis_stereo_camera.hpp>
#include <linework/cameras/pixel_format.hpp>
#include <linework/cameras/stamp_pairer.hpp>
#include <linework/models/number_text.hpp>

namespace linework::cameras {

namespace {

using Clock = std::chrono::steady_clock;
constexpr int kBuffersPerStream = 16;

std::string text(const char* s) { return s ? std::string(s) : std::string(); }

/// The message of `error` (and frees it); "" when there was no error.
std::string takeError(GError*& error) {
  if (!error) return {};
  std::string message = error->message ? error->message : "unknown error";
  g_clear_error(&error);
  return message;
}

/// IPv4 addresses of this host's interfaces.
std::set<std::string> localAddresses() {
  std::set<std::string> out;
  ifaddrs* list = nullptr;
  if (getifaddrs(&list) != 0) return out;
  for (ifaddrs* a = list; a; a = a->ifa_next) {
    if (!a->ifa_addr || a->ifa_addr->sa_family != AF_INET) continue;
    char buffer[INET_ADDRSTRLEN] = {};
    const auto* in = reinterpret_cast<const sockaddr_in*>(a->ifa_addr);
    if (inet_ntop(AF_INET, &in->sin_addr, buffer, sizeof buffer)) out.insert(buffer);
  }
  freeifaddrs(list);
  return out;
}

void onControlLost(ArvDevice*, gpointer flag) {
  static_cast<std::atomic<bool>*>(flag)->store(true);
}

struct Stream {
  const char* name = "left";
  std::string id;         ///< As the config gives it.
  std::string device_id;  ///< Aravis's id of the device opened.
  ArvCamera* camera = nullptr;
  ArvStream* stream = nullptr;
  std::atomic<bool> control_lost{false};
  Clock::time_point last_frame;
  std::int64_t bad_buffers = 0;
  bool gone = false;  ///< Lost or stalled: not told to stop (it would not answer).

  std::string who() const { return std::string(name) + " camera '" + id + "'"; }
};

/// Throws std::invalid_argument "<who>: cannot set FEATURE to VALUE: <message>" when the
/// call left an error.
void check(const Stream& side, GError*& error, const std::string& feature,
           const std::string& value) {
  if (error) {
    throw std::invalid_argument(side.who() + ": cannot set " + feature + " to " + value + ": " +
                                takeError(error));
  }
}

}  // namespace

std::vector<AravisDeviceInfo> listAravisDevices(bool with_fake) {
  if (with_fake) arv_enable_interface("Fake");
  arv_update_device_list();
  std::vector<AravisDeviceInfo> out;
  const unsigned n = arv_get_n_devices();
  for (unsigned i = 0; i < n; ++i) {
    out.push_back({text(arv_get_device_id(i)), text(arv_get_device_serial_nbr(i)),
                   text(arv_get_device_address(i)), text(arv_get_device_protocol(i))});
  }
  return out;
}

std::string describeAravisDevices(const std::vector<AravisDeviceInfo>& devices) {
  if (devices.empty()) return "none";
  std::string out;
  for (const AravisDeviceInfo& d : devices) {
    if (!out.empty()) out += ", ";
    out += d.id + " (serial " + d.serial;
    if (!d.address.empty() && d.address != "0.0.0.0") out += ", address " + d.address;
    out += ")";
  }
  return out;
}

/// Aravis's code of a PFNC pixel format.
ArvPixelFormat aravisFormat(PixelFormat format) {
  switch (format) {
    case PixelFormat::kMono8:
      return ARV_PIXEL_FORMAT_MONO_8;
    case PixelFormat::kMono10:
      return ARV_PIXEL_FORMAT_MONO_10;
    case PixelFormat::kMono12:
      return ARV_PIXEL_FORMAT_MONO_12;
    case PixelFormat::kMono16:
      return ARV_PIXEL_FORMAT_MONO_16;
    case PixelFormat::kBayerRG8:
      return ARV_PIXEL_FORMAT_BAYER_RG_8;
    case PixelFormat::kBayerGR8:
      return ARV_PIXEL_FORMAT_BAYER_GR_8;
    case PixelFormat::kBayerGB8:
      return ARV_PIXEL_FORMAT_BAYER_GB_8;
    case PixelFormat::kBayerBG8:
      return ARV_PIXEL_FORMAT_BAYER_BG_8;
    case PixelFormat::kRGB8:
      return ARV_PIXEL_FORMAT_RGB_8_PACKED;
    case PixelFormat::kBGR8:
      return ARV_PIXEL_FORMAT_BGR_8_PACKED;
  }
  return ARV_PIXEL_FORMAT_MONO_8;
}

/// The PFNC name of an Aravis pixel format code, or its hexadecimal code when unknown here.
std::string aravisFormatName(ArvPixelFormat code) {
  for (const PixelFormat f :
       {PixelFormat::kMono8, PixelFormat::kMono10, PixelFormat::kMono12, PixelFormat::kMono16,
        PixelFormat::kBayerRG8, PixelFormat::kBayerGR8, PixelFormat::kBayerGB8,
        PixelFormat::kBayerBG8, PixelFormat::kRGB8, PixelFormat::kBGR8}) {
    if (aravisFormat(f) == code) return std::string(pixelFormatName(f));
  }
  char hex[32];
  std::snprintf(hex, sizeof hex, "pixel format 0x%08x", static_cast<unsigned>(code));
  return hex;
}

struct AravisStereoCamera::Impl {
  CameraConfig config;
  PixelFormat format = PixelFormat::kMono8;  ///< config.pixel_format.
  ArvPixelFormat arv_format = ARV_PIXEL_FORMAT_MONO_8;
  std::optional<models::StereoRig> rig;
  Stream side[2];
  std::optional<StampPairer> pairer;
  std::int64_t pairs_returned = 0;
  std::string error;
  bool faulted = false;
  Clock::time_point last_trigger;
  bool triggered_once = false;

  ~Impl() {
    for (Stream& s : side) {
      if (s.camera && !s.gone) arv_camera_stop_acquisition(s.camera, nullptr);
      if (s.stream) g_object_unref(s.stream);
      if (s.camera) g_object_unref(s.camera);
    }
  }

  void open(Stream& s, const std::vector<AravisDeviceInfo>& devices) {
    const AravisDeviceInfo* found = nullptr;
    for (const auto& field :
         {&AravisDeviceInfo::id, &AravisDeviceInfo::serial, &AravisDeviceInfo::address}) {
      for (const AravisDeviceInfo& d : devices) {
        if (!found && d.*field == s.id) found = &d;
      }
    }
    if (!found) {
      throw std::invalid_argument(
          s.who() + ": no such camera (Aravis sees: " + describeAravisDevices(devices) + ")");
    }
    s.device_id = found->id;
    GError* error = nullptr;
    s.camera = arv_camera_new(found->id.c_str(), &error);
    if (!s.camera) throw std::invalid_argument(s.who() + ": cannot open: " + takeError(error));
    g_signal_connect(arv_camera_get_device(s.camera), "control-lost", G_CALLBACK(onControlLost),
                     &s.control_lost);

    const int width = rig->left.width(), height = rig->left.height();
    arv_camera_set_region(s.camera, 0, 0, width, height, &error);
    check(s, error, "the region", std::to_string(width) + "x" + std::to_string(height));
    arv_camera_set_pixel_format_from_string(s.camera, config.pixel_format.c_str(), &error);
    check(s, error, "PixelFormat", config.pixel_format);
    if (arv_camera_is_exposure_auto_available(s.camera, nullptr)) {
      arv_camera_set_exposure_time_auto(s.camera, ARV_AUTO_OFF, &error);
      check(s, error, "ExposureAuto", "Off");
    }
    arv_camera_set_exposure_time(s.camera, config.exposure_us, &error);
    check(s, error, "ExposureTime", models::fixedText(config.exposure_us, 1) + " us");
    if (arv_camera_is_gain_auto_available(s.camera, nullptr)) {
      arv_camera_set_gain_auto(s.camera, ARV_AUTO_OFF, &error);
      check(s, error, "GainAuto", "Off");
    }
    arv_camera_set_gain(s.camera, config.gain_db, &error);
    check(s, error, "Gain", models::fixedText(config.gain_db, 2) + " dB");
    arv_camera_set_acquisition_mode(s.camera, ARV_ACQUISITION_MODE_CONTINUOUS, &error);
    check(s, error, "AcquisitionMode", "Continuous");
    switch (config.trigger) {
      case TriggerMode::kFree:
        arv_camera_clear_triggers(s.camera, &error);
        check(s, error, "TriggerMode", "Off");
        arv_camera_set_frame_rate(s.camera, config.frame_rate_hz, &error);
        check(s, error, "AcquisitionFrameRate", models::fixedText(config.frame_rate_hz, 3));
        break;
      case TriggerMode::kSoftware:
        arv_camera_set_trigger(s.camera, "Software", &error);
        check(s, error, "TriggerSource", "Software");
        break;
      case TriggerMode::kHardware:
        arv_camera_set_trigger(s.camera, "Line1", &error);
        check(s, error, "TriggerSource", "Line1");
        break;
    }
    int x = 0, y = 0, w = 0, h = 0;
    arv_camera_get_region(s.camera, &x, &y, &w, &h, &error);
    check(s, error, "the region", std::to_string(width) + "x" + std::to_string(height));
    if (w != width || h != height) {
      throw std::invalid_argument(s.who() + ": delivers " + std::to_string(w) + "x" +
                                  std::to_string(h) + " images; the calibration " +
                                  config.calibration_file + " is for " + std::to_string(width) +
                                  "x" + std::to_string(height));
    }

    if (arv_camera_is_gv_device(s.camera) && localAddresses().count(found->address)) {
      arv_camera_gv_set_stream_options(s.camera, ARV_GV_STREAM_OPTION_PACKET_SOCKET_DISABLED);
    }
    s.stream = arv_camera_create_stream(s.camera, nullptr, nullptr, &error);
    if (!s.stream) {
      throw std::invalid_argument(s.who() + ": cannot start streaming: " + takeError(error));
    }
    if (ARV_IS_GV_STREAM(s.stream)) {
      g_object_set(s.stream, "socket-buffer", ARV_GV_STREAM_SOCKET_BUFFER_AUTO, nullptr);
    }
    const guint payload = arv_camera_get_payload(s.camera, &error);
    check(s, error, "the payload", "a buffer size");
    for (int i = 0; i < kBuffersPerStream; ++i) {
      arv_stream_push_buffer(s.stream, arv_buffer_new(payload, nullptr));
    }
  }

  void start(Stream& s) {
    GError* error = nullptr;
    arv_camera_start_acquisition(s.camera, &error);
    if (error) {
      throw std::invalid_argument(s.who() + ": cannot start streaming: " + takeError(error));
    }
    s.last_frame = Clock::now();
  }

  double periodS() const { return 1.0 / config.frame_rate_hz; }

  models::DeviceStatus fault(const std::string& message) {
    faulted = true;
    error = message;
    return models::DeviceStatus::kFault;
  }

  /// Moves every buffer that has arrived on side `k` into the pairer. False (and the
  /// fault set) when a frame has the wrong size or format.
  bool drain(int k, std::int64_t wait_us) {
    Stream& s = side[k];
    ArvBuffer* buffer = wait_us > 0 ? arv_stream_timeout_pop_buffer(s.stream, wait_us)
                                    : arv_stream_try_pop_buffer(s.stream);
    while (buffer) {
      bool ok = true;
      if (arv_buffer_get_status(buffer) != ARV_BUFFER_STATUS_SUCCESS) {
        ++s.bad_buffers;
      } else {
        s.last_frame = Clock::now();
        const int w = arv_buffer_get_image_width(buffer), h = arv_buffer_get_image_height(buffer);
        size_t size = 0;
        const auto* data = static_cast<const std::uint8_t*>(arv_buffer_get_data(buffer, &size));
        const int width = rig->left.width(), height = rig->left.height();
        const ArvPixelFormat arrived = arv_buffer_get_image_pixel_format(buffer);
        models::Image image;
        if (w != width || h != height || arrived != arv_format) {
          fault(s.who() + ": frame of " + std::to_string(w) + "x" + std::to_string(h) + " " +
                aravisFormatName(arrived) + ", expected " + std::to_string(width) + "x" +
                std::to_string(height) + " " + config.pixel_format);
          ok = false;
        } else if (!toMono8(format, data, size, w, h, image.data)) {
          fault(s.who() + ": a " + config.pixel_format + " frame of " + std::to_string(size) +
                " bytes, expected " + std::to_string(frameBytes(format, w, h)));
          ok = false;
        } else {
          image.width = w;
          image.height = h;
          image.channels = 1;
          image.stamp_s = 1e-9 * static_cast<double>(arv_buffer_get_timestamp(buffer));
          pairer->push(k == 0 ? cameras::Side::kLeft : cameras::Side::kRight, std::move(image));
        }
      }
      arv_stream_push_buffer(s.stream, buffer);
      if (!ok) return false;
      buffer = arv_stream_try_pop_buffer(s.stream);
    }
    return true;
  }

  /// A fault text when a camera is lost or stalled (marked gone); "" when both are fine.
  std::string health() {
    for (Stream& s : side) {
      if (s.control_lost.load()) {
        s.gone = true;
        return s.who() + ": lost (the device stopped answering)";
      }
    }
    if (config.trigger == TriggerMode::kHardware) return {};
    const double stall_s = std::max(2.0, 20 * periodS());
    const Clock::time_point now = Clock::now();
    for (Stream& s : side) {
      const double silent_s = std::chrono::duration<double>(now - s.last_frame).count();
      if (silent_s > stall_s) {
        s.gone = true;
        return s.who() + ": no frame for " + models::fixedText(stall_s, 1) + " s";
      }
    }
    return {};
  }

  void softwareTrigger() {
    const Clock::time_point now = Clock::now();
    if (triggered_once && std::chrono::duration<double>(now - last_trigger).count() < periodS())
      return;
    for (Stream& s : side) {
      GError* error = nullptr;
      arv_camera_software_trigger(s.camera, &error);
      g_clear_error(&error);  // a lost camera is reported by health()
    }
    last_trigger = now;
    triggered_once = true;
  }

  models::DeviceStatus grab(models::StereoFrame& frame) {
    if (faulted) return models::DeviceStatus::kFault;
    const double timeout_s = std::max(0.2, 3 * periodS());
    const Clock::time_point deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                                          std::chrono::duration<double>(timeout_s));
    models::StereoFrame pair;
    while (true) {
      if (config.trigger == TriggerMode::kSoftware) softwareTrigger();
      if (!drain(0, 0) || !drain(1, 0)) return models::DeviceStatus::kFault;
      if (pairer->pop(pair)) break;
      if (const std::string problem = health(); !problem.empty()) return fault(problem);
      if (Clock::now() >= deadline) return models::DeviceStatus::kNoData;
      // Wait on the side that is behind (the other has frames queued).
      const int behind = pairer->queued(cameras::Side::kLeft) > 0 ? 1 : 0;
      if (!drain(behind, 5000)) return models::DeviceStatus::kFault;
      if (pairer->pop(pair)) break;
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

AravisStereoCamera::AravisStereoCamera(const CameraConfig& config)
    : impl_(std::make_unique<Impl>()) {
  Impl& c = *impl_;
  c.config = config;
  const std::optional<PixelFormat> format = parsePixelFormat(config.pixel_format);
  if (!format) {
    throw std::invalid_argument("pixel_format must be one of " + pixelFormatNames() + ", got '" +
                                config.pixel_format + "'");
  }
  c.format = *format;
  c.arv_format = aravisFormat(*format);
  c.rig = calibration::readStereoCalibration(config.calibration_file).rig;
  c.pairer.emplace(config.max_pair_skew_s, config.right_stamp_offset_s, kBuffersPerStream);
  c.side[0].name = "left";
  c.side[0].id = config.left_id;
  c.side[1].name = "right";
  c.side[1].id = config.right_id;
  const bool with_fake =
      config.left_id.rfind("Fake_", 0) == 0 || config.right_id.rfind("Fake_", 0) == 0;
  const std::vector<AravisDeviceInfo> devices = listAravisDevices(with_fake);
  c.open(c.side[0], devices);
  c.open(c.side[1], devices);
  if (c.side[0].device_id == c.side[1].device_id && c.side[0].device_id.rfind("Fake_", 0) != 0) {
    throw std::invalid_argument(c.side[0].who() + " and right camera '" + c.side[1].id +
                                "' are the same device");
  }
  c.start(c.side[0]);
  c.start(c.side[1]);
}

AravisStereoCamera::~AravisStereoCamera() = default;

const models::StereoRig& AravisStereoCamera::rig() const { return *impl_->rig; }

models::DeviceStatus AravisStereoCamera::grab(models::StereoFrame& frame) {
  try {
    return impl_->grab(frame);
  } catch (const std::exception& e) {
    return impl_->fault(std::string("grab: ") + e.what());
  }
}

std::string AravisStereoCamera::lastError() const { return impl_->error; }

CaptureCounts AravisStereoCamera::counts() const {
  const Impl& c = *impl_;
  CaptureCounts out;
  const PairingCounts& p = c.pairer->counts();
  out.paired = p.paired;
  for (int k = 0; k < 2; ++k) {
    guint64 completed = 0, failures = 0, underruns = 0;
    arv_stream_get_statistics(c.side[k].stream, &completed, &failures, &underruns);
    out.dropped[k] = static_cast<std::int64_t>(failures + underruns);
    out.unpaired[k] = p.unpaired[k] + p.rejected[k];
  }
  return out;
}

std::string AravisStereoCamera::description() const {
  const Impl& c = *impl_;
  return std::string("aravis: left '") + c.side[0].id + "', right '" + c.side[1].id + "', " +
         std::to_string(c.rig->left.width()) + "x" + std::to_string(c.rig->left.height()) + " " +
         c.config.pixel_format + ", " + models::fixedText(c.config.frame_rate_hz, 1) + " Hz " +
         toString(c.config.trigger);
}

}  // namespace linework::cameras
