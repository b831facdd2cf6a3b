#include "import_util.hpp"

#include <unistd.h>

#include <cstdint>
#include <opencv2/core.hpp>
#include <system_error>

#include <linework/models/errors.hpp>

namespace linework::datasets::import_util {

namespace fs = std::filesystem;

std::string folderName(const std::string& dir) {
  fs::path p = fs::path(dir).lexically_normal();
  if (p.filename().empty()) p = p.parent_path();
  const std::string n = p.filename().string();
  return n.empty() ? "imported" : n;
}

TempFile::TempFile(const std::string& stem)
    : path(fs::temp_directory_path() /
           (stem + "_" + std::to_string(::getpid()) + "_" +
            std::to_string(reinterpret_cast<std::uintptr_t>(this)) + ".yaml")) {}

TempFile::~TempFile() {
  std::error_code ec;
  fs::remove(path, ec);
}

models::Image toImage(const cv::Mat& m) {
  const cv::Mat c = m.isContinuous() ? m : m.clone();
  models::Image im;
  im.width = c.cols;
  im.height = c.rows;
  im.channels = c.channels();
  im.data.assign(c.data, c.data + c.total() * c.elemSize());
  return im;
}

void checkSameSize(const models::Image& image, const models::Image& first, const std::string& path,
                   const std::string& at, const std::string& first_name) {
  auto size = [](const models::Image& im) {
    return std::to_string(im.width) + "x" + std::to_string(im.height) + "x" +
           std::to_string(im.channels);
  };
  if (size(image) != size(first)) {
    throw models::ParseError(
        {path, 0, 0}, at + "image is " + size(image) + ", " + first_name + " is " + size(first));
  }
}

}  // namespace linework::datasets::import_util
