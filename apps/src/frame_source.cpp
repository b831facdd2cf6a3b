#include "frame_source.hpp"

#include <memory>

#include <linework/cameras/live_stereo_camera.hpp>

#include "stop_signal.hpp"

namespace linework::apps {

FrameSource liveFrameSource(cameras::LiveStereoCamera& camera, const StopOnSignal& stop,
                            std::int64_t max_frames, const std::string& config_path) {
  auto count = std::make_shared<std::int64_t>(0);
  FrameSource source;
  source.name = " from cameras " + config_path;
  source.next = [&camera, &stop, max_frames, count](models::StereoFrame& frame) {
    while (!stop.requested() && (max_frames == 0 || *count < max_frames)) {
      const models::DeviceStatus status = camera.grab(frame);
      if (status == models::DeviceStatus::kNoData) continue;
      if (status == models::DeviceStatus::kOk) ++*count;
      return status;
    }
    return models::DeviceStatus::kNoData;
  };
  return source;
}

}  // namespace linework::apps
