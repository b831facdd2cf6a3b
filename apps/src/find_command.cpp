// Placeholder: being written.
#include "command_set.hpp"

namespace linework::apps {
void addFindCommand(CLI::App& /*app*/, CommandSet& /*commands*/) {}
}  // namespace linework::apps
