#include "visp_output.hpp"

#include <iostream>
#include <mutex>
#include <sstream>
#include <string>

#include <linework/models/log.hpp>

namespace linework::vision {

namespace {

std::mutex& streamsMutex() {
  static std::mutex m;
  return m;
}

/// Redirects std::cout and std::cerr into one buffer while it lives; on destruction
/// restores them and logs each captured non-empty line at debug.
class CapturedStreams {
 public:
  CapturedStreams()
      : cout_(std::cout.rdbuf(captured_.rdbuf())), cerr_(std::cerr.rdbuf(captured_.rdbuf())) {}
  ~CapturedStreams() {
    std::cout.rdbuf(cout_);
    std::cerr.rdbuf(cerr_);
    std::istringstream lines(captured_.str());
    for (std::string line; std::getline(lines, line);) {
      if (!line.empty()) log::debug("visp", line);
    }
  }
  CapturedStreams(const CapturedStreams&) = delete;
  CapturedStreams& operator=(const CapturedStreams&) = delete;

 private:
  std::ostringstream captured_;
  std::streambuf* cout_;
  std::streambuf* cerr_;
};

}  // namespace

void withVispOutputLogged(const std::function<void()>& call) {
  const std::lock_guard<std::mutex> lock(streamsMutex());
  const CapturedStreams captured;
  call();
}

}  // namespace linework::vision
