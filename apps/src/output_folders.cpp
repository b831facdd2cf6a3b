#include "output_folders.hpp"

#include <unistd.h>

#include <filesystem>
#include <stdexcept>
#include <system_error>

namespace linework::apps {

namespace fs = std::filesystem;

void checkCreatableOutputPath(const std::string& path, const std::string& option) {
  if (path.empty()) return;
  fs::path ancestor = fs::absolute(path).parent_path();
  std::error_code ec;
  while (!fs::exists(ancestor, ec) && ancestor.has_parent_path() &&
         ancestor.parent_path() != ancestor) {
    ancestor = ancestor.parent_path();
  }
  if (!fs::is_directory(ancestor, ec))
    throw std::invalid_argument(option + " '" + path + "': '" + ancestor.string() +
                                "' is not a folder");
  if (::access(ancestor.c_str(), W_OK) != 0)
    throw std::invalid_argument(option + " '" + path + "': folder '" + ancestor.string() +
                                "' is not writable");
}

void createOutputFolders(const std::string& path) {
  if (path.empty()) return;
  const fs::path folder = fs::absolute(path).parent_path();
  std::error_code ec;
  fs::create_directories(folder, ec);
  if (ec)
    throw std::runtime_error("cannot create folder '" + folder.string() + "': " + ec.message());
}

void refuseToOverwrite(const std::string& dir, const std::vector<std::string>& files,
                       const std::string& what, bool overwrite) {
  if (overwrite) return;
  for (const std::string& file : files) {
    std::error_code ec;
    if (fs::exists(fs::path(dir) / file, ec)) {
      throw std::invalid_argument(dir + ": already holds " + what + " (give --overwrite)");
    }
  }
}

}  // namespace linework::apps
