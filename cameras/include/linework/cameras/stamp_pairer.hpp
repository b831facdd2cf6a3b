// Pairs the frames of two free-running or triggered cameras by their stamps.
//
// Each side's frames come in stamp order (a camera's clock does not go back). A left and
// a right frame are a pair when |stamp_left - (stamp_right + right_offset_s)| <=
// max_skew_s. The pairer keeps the frames of each side not yet paired in a queue and
// compares the two oldest: within the skew they leave as a pair; otherwise the older one
// can have no partner any more (every later frame of the other side is later still) and is
// dropped as unpaired. This is exact when max_skew_s is less than half the frame period
// (so at most one frame of the other side is within the skew), which the camera config
// enforces. A queue longer than `max_queued` (the other side is silent) drops its oldest
// frame as unpaired. A frame dropped because it is older than the other side's first
// frame (less the skew) is not unpaired but `before_start`: the other camera was not
// streaming yet (two cameras never start on the same exposure).
//
// Pure and single-threaded; no clock, no I/O. Images are moved in and out, never copied.
#pragma once

#include <cstdint>
#include <deque>

#include <linework/models/hardware/stereo_camera.hpp>

namespace linework::cameras {

enum class Side { kLeft = 0, kRight = 1 };

/// How many frames went where since the pairer was made.
struct PairingCounts {
  std::int64_t pushed[2] = {0, 0};        ///< Frames pushed, left and right.
  std::int64_t paired = 0;                ///< Pairs emitted (each holds one frame of each side).
  std::int64_t unpaired[2] = {0, 0};      ///< Frames dropped without a partner, left and right.
  std::int64_t rejected[2] = {0, 0};      ///< Frames refused by push() (stamp not increasing).
  std::int64_t before_start[2] = {0, 0};  ///< Dropped: before the other side's first frame.
};

class StampPairer {
 public:
  /// max_skew_s >= 0 and finite, |right_offset_s| finite, max_queued >= 1; otherwise
  /// std::invalid_argument ("StampPairer: max_skew_s must be finite and >= 0, got V", ...).
  explicit StampPairer(double max_skew_s, double right_offset_s = 0.0, int max_queued = 8);

  /// Adds one frame of `side`; image.stamp_s is its stamp (the right side's without the
  /// offset). Returns false, and counts it as rejected, when the stamp is not finite or not
  /// after that side's previous stamp; the frame is then ignored.
  bool push(Side side, models::Image&& image);

  /// The oldest complete pair, if any: fills frame.left, frame.right (moved out), and
  /// frame.stamp_s = the left stamp; other fields unchanged. False when there is none yet.
  bool pop(models::StereoFrame& frame);

  /// Frames of `side` waiting for a partner.
  int queued(Side side) const;
  const PairingCounts& counts() const { return counts_; }
  /// Drops every queued frame (counted as unpaired), e.g. when a stream restarts.
  void clear();

 private:
  void match();

  double max_skew_s_;
  double right_offset_s_;
  int max_queued_;
  std::deque<models::Image> queue_[2];
  std::deque<models::StereoFrame> ready_;
  bool has_last_[2] = {false, false};
  double last_stamp_s_[2] = {0, 0};
  double first_stamp_s_[2] = {0, 0};  ///< Right: with the offset.
  PairingCounts counts_;
};

}  // namespace linework::cameras
