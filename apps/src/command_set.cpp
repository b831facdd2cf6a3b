#include "command_set.hpp"

#include <CLI/CLI.hpp>

namespace linework::apps {

void CommandSet::add(CLI::App* command, std::function<int()> action) {
  actions_.emplace_back(command, std::move(action));
}

std::optional<int> CommandSet::runParsed() const {
  for (const auto& [command, action] : actions_) {
    if (command->parsed()) return action();
  }
  return std::nullopt;
}

}  // namespace linework::apps
