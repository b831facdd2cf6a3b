// Where a command's frames come from, one frame at a time: an image sequence, a dataset
// or a live camera pair (`linework track`, `linework replay`).
//
// next(frame) fills the frame and returns
//   kOk      a frame (frame.index: the sequence's or dataset's frame number, or the live
//            pair's index counted from 0),
//   kNoData  the end: the last frame was returned, --frames were taken, or a stop
//            signal came,
//   kFault   a camera failed; the source's camera names it (LiveStereoCamera::lastError).
#pragma once

#include <cstdint>
#include <functional>
#include <string>

#include <linework/models/hardware/stereo_camera.hpp>

namespace linework::cameras {
class LiveStereoCamera;
}

namespace linework::apps {

class StopOnSignal;

struct FrameSource {
  std::function<models::DeviceStatus(models::StereoFrame&)> next;
  std::string name;  ///< For a command's last line, e.g. " from cameras cams.yaml".
};

/// The live pair's frames until `max_frames` were returned (0: no limit) or `stop` is
/// requested. A grab that times out (kNoData) is retried: a camera that stays silent
/// becomes the pair's fault (see live_stereo_camera.hpp). `camera` and `stop` must
/// outlive the source.
FrameSource liveFrameSource(cameras::LiveStereoCamera& camera, const StopOnSignal& stop,
                            std::int64_t max_frames, const std::string& config_path);

}  // namespace linework::apps
