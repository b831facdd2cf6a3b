#include "cli_inputs.hpp"

#include <glob.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include <linework/models/atomic_file.hpp>

namespace linework::apps {

namespace fs = std::filesystem;

std::vector<std::string> expandGlob(const std::string& pattern, const std::string& option) {
  if (pattern.empty()) throw std::invalid_argument(option + ": empty pattern");
  glob_t g{};
  const int rc = ::glob(pattern.c_str(), 0, nullptr, &g);
  std::vector<std::string> files;
  if (rc == 0) {
    for (size_t i = 0; i < g.gl_pathc; ++i) files.emplace_back(g.gl_pathv[i]);
  }
  globfree(&g);
  files.erase(std::remove_if(files.begin(), files.end(),
                             [](const std::string& f) {
                               std::error_code ec;
                               return fs::is_directory(f, ec);
                             }),
              files.end());
  if (files.empty())
    throw std::invalid_argument(option + " '" + pattern +
                                "' matches no file (quote the pattern so that the shell does "
                                "not expand it)");
  std::sort(files.begin(), files.end());
  return files;
}

void writeFileAtomically(const std::string& path, const std::string& text) {
  models::writeFileAtomically(path, text);
}

std::array<double, 4> parseIntrinsics(const std::string& text, const std::string& option) {
  std::array<double, 4> k{};
  char extra = 0;
  if (std::sscanf(text.c_str(), "%lf,%lf,%lf,%lf%c", &k[0], &k[1], &k[2], &k[3], &extra) != 4 ||
      !std::all_of(k.begin(), k.end(), [](double v) { return std::isfinite(v); }) ||
      !(k[0] > 0 && k[1] > 0)) {
    throw std::invalid_argument(option + " must be fx,fy,cx,cy (pixels, fx and fy > 0), got '" +
                                text + "'");
  }
  return k;
}

}  // namespace linework::apps
