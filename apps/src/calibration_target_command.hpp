// `linework calibrate target SPEC --out target.png|target.pdf [--paper A4|A3] [--dpi 300]`:
// a printable calibration target at exact scale (calibration_target_command.cpp).
#pragma once

namespace CLI {
class App;
}

namespace linework::apps {

class CommandSet;

/// Adds `target` under `calibrate`.
void addCalibrationTargetCommand(CLI::App& calibrate, CommandSet& commands);

}  // namespace linework::apps
