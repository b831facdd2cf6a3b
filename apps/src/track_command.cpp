// Placeholder: being written.
#include "command_set.hpp"

namespace linework::apps {
void addTrackCommand(CLI::App& /*app*/, CommandSet& /*commands*/) {}
}  // namespace linework::apps
