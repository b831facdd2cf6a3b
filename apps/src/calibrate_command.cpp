// Placeholder: being written.
#include "command_set.hpp"

namespace linework::apps {
void addCalibrateCommands(CLI::App& /*calibrate*/, CommandSet& /*commands*/) {}
}  // namespace linework::apps
