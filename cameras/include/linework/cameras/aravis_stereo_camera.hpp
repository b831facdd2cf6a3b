// Two GenICam cameras (GigE Vision, USB3 Vision, or Aravis's simulated "Fake" camera)
// through Aravis, paired by their device timestamps (StampPairer).
//
// Device timestamps are compared as they are: the two cameras' clocks must agree (PTP /
// IEEE 1588 on GigE Vision cameras, cameras sharing a clock, or Aravis's simulated cameras,
// whose clocks are the host's real-time clock), or differ by a known constant given as
// right_stamp_offset_s.
//
// Ids: each of the config's `left` and `right` is looked up in Aravis's device list by
// device id, then serial number, then address; an id starting with "Fake_" enables Aravis's
// in-process Fake interface first. A GigE Vision camera at an address of this host (a
// simulated camera, arv-fake-gv-camera-0.8) streams through an ordinary UDP socket,
// because traffic to oneself never reaches a packet socket bound to the network card.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <linework/cameras/live_stereo_camera.hpp>

namespace linework::cameras {

/// One camera Aravis can open.
struct AravisDeviceInfo {
  std::string id;
  std::string serial;
  std::string address;   ///< IP address (GigE Vision), "" or "0.0.0.0" otherwise.
  std::string protocol;  ///< "GigEVision", "USB3Vision", "Fake".
};

/// Scans the interfaces (the Fake interface included when `with_fake`) and returns every
/// camera found, in Aravis's order.
std::vector<AravisDeviceInfo> listAravisDevices(bool with_fake);

/// "ID (serial S, address A), ..." of `devices` (address left out when empty or
/// 0.0.0.0); "none" for an empty list. Used in the unknown-camera error.
std::string describeAravisDevices(const std::vector<AravisDeviceInfo>& devices);

class AravisStereoCamera : public LiveStereoCamera {
 public:
  /// Opens both cameras, sets region (0, 0, calibration width x height), the config's pixel
  /// format (frames are converted to Mono8 as pixel_format.hpp says), exposure, gain (auto
  /// exposure and auto gain off), trigger and frame rate, and starts streaming.
  /// Throws std::invalid_argument:
  ///   - "pixel_format must be one of <pixelFormatNames>, got 'X'" (a config not read by
  ///     readCameraConfig);
  ///   - "left camera 'ID': no such camera (Aravis sees: <describeAravisDevices>)";
  ///   - "left camera 'ID' and right camera 'ID2' are the same device" (one device cannot
  ///     be both; Fake_1 excepted: every open of it is a new simulated camera);
  ///   - "left camera 'ID': cannot open: <Aravis's message>";
  ///   - "left camera 'ID': cannot set <Feature> to <value>: <Aravis's message>";
  ///   - "left camera 'ID': cannot start streaming: <Aravis's message>".
  /// models::ParseError from readStereoCalibration for the calibration file.
  explicit AravisStereoCamera(const CameraConfig& config);
  ~AravisStereoCamera() override;  ///< Stops acquisition and releases the cameras.
  AravisStereoCamera(const AravisStereoCamera&) = delete;
  AravisStereoCamera& operator=(const AravisStereoCamera&) = delete;

  const models::StereoRig& rig() const override;
  /// See live_stereo_camera.hpp. Fault texts: "left camera 'ID': lost (the device stopped
  /// answering)" when Aravis reports the control connection lost; "left camera 'ID': no
  /// frame for S s" when one camera sends nothing for max(2 s, 20 frame periods) while
  /// streaming free or software-triggered; "left camera 'ID': frame of WxH FORMAT, expected
  /// WxH FORMAT" (another size or pixel format arrived); "left camera 'ID': a FORMAT frame of
  /// N bytes, expected M" (a short buffer).
  models::DeviceStatus grab(models::StereoFrame& frame) override;
  std::string lastError() const override;
  CaptureCounts counts() const override;
  std::string description() const override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace linework::cameras
