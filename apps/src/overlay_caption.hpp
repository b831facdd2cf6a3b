// The caption of an overlay picture (`linework replay --overlay`): what the picture shows
// written on it, so that a reader of one PNG needs nothing else. Top-left, on a dark band:
// the frame number and the status of each estimate drawn ("frame 13  CrossArm: lost
// Hole_RoadSide_CrossArm: not_found"), a status that is not ok in red. Bottom-left: the
// legend of the colours the replay draws with.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <linework/models/hardware/stereo_camera.hpp>

namespace linework::apps {

struct OverlayStatus {
  std::string what;  ///< "CrossArm", "Hole_RoadSide_CrossArm".
  std::string status;
  bool ok = false;
};

/// The legend under the picture (colours as replay_command.cpp draws them).
inline constexpr const char* kOverlayLegend =
    "model: green tracked, red not ok   hole: magenta + found, red x not found (predicted)";

/// Writes the caption and the legend on `rgb` (3 channels; nothing for another image).
/// Never throws.
void drawOverlayCaption(models::Image& rgb, std::int64_t frame,
                        const std::vector<OverlayStatus>& statuses);

}  // namespace linework::apps
