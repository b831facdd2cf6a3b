// The CG display's pictures (Fig. 9-like) and the servo plots of a run.
#pragma once

#include <string>
#include <vector>

#include <linework/models/camera.hpp>
#include <linework/models/hardware.hpp>
#include <linework/vision/find.hpp>

namespace linework::system {

/// DIR/find_left.png (the left image with the found hole's rim and centre drawn) and
/// DIR/fig9a_find.png (a 6x zoom around the hole, the rim drawn over it).
void writeFindPictures(const std::string& dir, const models::Image& left,
                       const models::PinholeCamera& camera, const vision::FindResult& result,
                       double diameter_m);

/// One image of the panels side by side, each scaled to panel_height_px and captioned.
/// Missing panels are grey with their caption. Returns false when no panel exists.
bool writeStrip(const std::string& path, const std::vector<std::string>& panels,
                const std::vector<std::string>& captions, int panel_height_px = 360);

/// A servo history for the plots: "# header", then one row of numbers per line
/// (17 significant digits, space separated).
void writeServoData(const std::string& path, const std::string& header,
                    const std::vector<std::vector<double>>& rows);

/// gnuplot (pngcairo or png) of DIR/movevf.dat and DIR/movefc.dat into
/// DIR/plot_movevf.png and DIR/plot_movefc.png, when the data exist. Returns the files
/// written.
std::vector<std::string> writeServoPlots(const std::string& dir);

}  // namespace linework::system
