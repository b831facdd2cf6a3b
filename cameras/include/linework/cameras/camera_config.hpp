// Camera config files: which two cameras make the stereo pair, how they are set up, and
// the stereo calibration that describes them. YAML, read strictly. Example shipped:
// cameras/config/fake_stereo.yaml (Aravis's in-process simulated cameras).
//
//   driver: aravis              # aravis (GenICam: GigE Vision, USB3 Vision) | v4l2 (UVC webcams
//                               # through OpenCV's VideoCapture)
//   left: Fake_1                # aravis: device id, serial number or IP address as Aravis lists
//   right: Fake_1               #   them; v4l2: a device path (/dev/video0) or an index (0)
//   exposure_us: 10000          # (0, 10000000]
//   gain_db: 0                  # [0, 48]
//   pixel_format: Mono8         # what the cameras send (pixel_format.hpp): Mono8, Mono10,
//                               # Mono12, Mono16, BayerRG8, BayerGR8, BayerGB8, BayerBG8,
//                               # RGB8, BGR8; frames are converted to Mono8 (v4l2: Mono8)
//   frame_rate_hz: 30           # (0, 1000]; trigger software: grab() triggers at most this
//   trigger: free               # free (free running at frame_rate_hz) | software (grab()
//                               # triggers both cameras) | hardware (TriggerSource Line1)
//   max_pair_skew_s: 0.005      # left/right stamps further apart are not a pair;
//                               # [0, half the frame period)
//   right_stamp_offset_s: 0     # optional (default 0): added to the right camera's stamps before
//                               # pairing, for two clocks with a known constant offset; [-1, 1]
//   calibration: fake_stereo_calibration.yaml   # stereo calibration file (calibration_file.hpp),
//                               # relative to this file; its image size sets the cameras' region
//
// Every key above except right_stamp_offset_s is required. Errors are models::ParseError at
// the file and line of the offending node:
//   - "unknown key 'K' in the camera config (expected one of: ...)";
//   - "missing key 'K' in the camera config";
//   - "driver must be aravis or v4l2, got 'X'", "trigger must be free, software or hardware,
//     got 'X'", "pixel_format must be one of Mono8, Mono10, ..., BGR8, got 'X'";
//   - a number out of range: "exposure_us must be in (0, 10000000], got V" (and likewise with
//     the range above; max_pair_skew_s: "max_pair_skew_s must be in [0, P) (half the frame
//     period at frame_rate_hz), got V", P in seconds, numbers as %.10g);
//   - "trigger: the v4l2 driver only runs free" for a v4l2 config with another trigger;
//   - "pixel_format: the v4l2 driver delivers Mono8 (OpenCV converts the webcam's colour),
//     got 'X'";
//   - the YAML helpers' own errors (not a number, YAML syntax, cannot open file).
// The calibration file is only named here, not read (the cameras read it when they open).
#pragma once

#include <string>

namespace linework::cameras {

enum class CameraDriver { kAravis, kV4l2 };
enum class TriggerMode { kFree, kSoftware, kHardware };

struct CameraConfig {
  std::string file;  ///< The config file as given (for messages); "" when parsed from text.
  CameraDriver driver = CameraDriver::kAravis;
  std::string left_id;
  std::string right_id;
  double exposure_us = 10000.0;
  double gain_db = 0.0;
  std::string pixel_format = "Mono8";
  double frame_rate_hz = 30.0;
  TriggerMode trigger = TriggerMode::kFree;
  double max_pair_skew_s = 0.005;
  double right_stamp_offset_s = 0.0;
  std::string calibration_file;  ///< Resolved against the config file's folder.
};

/// Reads and validates a camera config file (see the file comment for the errors).
CameraConfig readCameraConfig(const std::string& path);
/// The same from text; `name` stands for the file in messages and relative paths.
CameraConfig parseCameraConfig(const std::string& text, const std::string& name);

const char* toString(CameraDriver driver);
const char* toString(TriggerMode trigger);

}  // namespace linework::cameras
