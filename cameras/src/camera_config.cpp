#include <cstdio>
#include <string>
#include <vector>

#include <linework/cameras/camera_config.hpp>
#include <linework/cameras/pixel_format.hpp>
#include <linework/models/errors.hpp>

#include "yaml_io.hpp"

namespace linework::cameras {

namespace {

namespace yaml = models::yaml;

const std::string kWhat = "the camera config";

std::string shortText(double v) {
  char text[64];
  std::snprintf(text, sizeof text, "%.10g", v);
  return text;
}

/// The number at `key`, which must satisfy lo < v (or lo <= v when `closed_low`) and
/// v <= hi (or v < hi when `open_high`); the message names the interval.
double numberIn(const yaml::Document& doc, const YAML::Node& node, const std::string& key,
                double lo, bool closed_low, double hi, bool open_high) {
  const double v = yaml::asDouble(doc, node, key);
  const bool low_ok = closed_low ? v >= lo : v > lo;
  const bool high_ok = open_high ? v < hi : v <= hi;
  if (!low_ok || !high_ok) {
    yaml::fail(doc, node,
               key + " must be in " + (closed_low ? "[" : "(") + shortText(lo) + ", " +
                   shortText(hi) + (open_high ? ")" : "]") + ", got " + node.Scalar());
  }
  return v;
}

CameraConfig fromDocument(const yaml::Document& doc) {
  const YAML::Node& root = doc.root;
  yaml::rejectUnknownKeys(
      doc, root,
      {"driver", "left", "right", "exposure_us", "gain_db", "pixel_format", "frame_rate_hz",
       "trigger", "max_pair_skew_s", "right_stamp_offset_s", "calibration"},
      kWhat);
  const auto require = [&](const char* key) { return yaml::require(doc, root, key, kWhat); };
  CameraConfig c;
  c.file = doc.file;

  const YAML::Node driver = require("driver");
  const std::string driver_text = yaml::asString(doc, driver, "driver");
  if (driver_text == "aravis") {
    c.driver = CameraDriver::kAravis;
  } else if (driver_text == "v4l2") {
    c.driver = CameraDriver::kV4l2;
  } else {
    yaml::fail(doc, driver, "driver must be aravis or v4l2, got '" + driver_text + "'");
  }
  c.left_id = yaml::asString(doc, require("left"), "left");
  c.right_id = yaml::asString(doc, require("right"), "right");
  c.exposure_us = numberIn(doc, require("exposure_us"), "exposure_us", 0, false, 1e7, false);
  c.gain_db = numberIn(doc, require("gain_db"), "gain_db", 0, true, 48, false);
  const YAML::Node format = require("pixel_format");
  c.pixel_format = yaml::asString(doc, format, "pixel_format");
  if (!parsePixelFormat(c.pixel_format)) {
    yaml::fail(
        doc, format,
        "pixel_format must be one of " + pixelFormatNames() + ", got '" + c.pixel_format + "'");
  }
  c.frame_rate_hz = numberIn(doc, require("frame_rate_hz"), "frame_rate_hz", 0, false, 1000, false);

  const YAML::Node trigger = require("trigger");
  const std::string trigger_text = yaml::asString(doc, trigger, "trigger");
  if (trigger_text == "free") {
    c.trigger = TriggerMode::kFree;
  } else if (trigger_text == "software") {
    c.trigger = TriggerMode::kSoftware;
  } else if (trigger_text == "hardware") {
    c.trigger = TriggerMode::kHardware;
  } else {
    yaml::fail(doc, trigger,
               "trigger must be free, software or hardware, got '" + trigger_text + "'");
  }
  if (c.driver == CameraDriver::kV4l2 && c.trigger != TriggerMode::kFree) {
    yaml::fail(doc, trigger, "trigger: the v4l2 driver only runs free");
  }
  if (c.driver == CameraDriver::kV4l2 && c.pixel_format != "Mono8") {
    yaml::fail(doc, format,
               "pixel_format: the v4l2 driver delivers Mono8 (OpenCV converts the webcam's "
               "colour), got '" +
                   c.pixel_format + "'");
  }

  const YAML::Node skew = require("max_pair_skew_s");
  const double half_period_s = 0.5 / c.frame_rate_hz;
  c.max_pair_skew_s = yaml::asDouble(doc, skew, "max_pair_skew_s");
  if (!(c.max_pair_skew_s >= 0 && c.max_pair_skew_s < half_period_s)) {
    yaml::fail(doc, skew,
               "max_pair_skew_s must be in [0, " + shortText(half_period_s) +
                   ") (half the frame period at frame_rate_hz), got " + skew.Scalar());
  }
  if (const YAML::Node offset = root["right_stamp_offset_s"]) {
    c.right_stamp_offset_s = numberIn(doc, offset, "right_stamp_offset_s", -1, true, 1, false);
  }
  c.calibration_file =
      yaml::resolvePath(doc, yaml::asString(doc, require("calibration"), "calibration"));
  return c;
}

}  // namespace

CameraConfig readCameraConfig(const std::string& path) { return fromDocument(yaml::load(path)); }

CameraConfig parseCameraConfig(const std::string& text, const std::string& name) {
  return fromDocument(yaml::parse(text, name));
}

const char* toString(CameraDriver driver) {
  return driver == CameraDriver::kAravis ? "aravis" : "v4l2";
}

const char* toString(TriggerMode trigger) {
  switch (trigger) {
    case TriggerMode::kFree:
      return "free";
    case TriggerMode::kSoftware:
      return "software";
    case TriggerMode::kHardware:
      return "hardware";
  }
  return "unknown";
}

}  // namespace linework::cameras
