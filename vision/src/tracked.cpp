#include <linework/vision/tracked.hpp>

namespace linework::vision {

std::string_view toString(TrackStatus status) {
  switch (status) {
    case TrackStatus::kOk:
      return "ok";
    case TrackStatus::kNotInitialised:
      return "not_initialised";
    case TrackStatus::kLost:
      return "lost";
    case TrackStatus::kNotFound:
      return "not_found";
    case TrackStatus::kDegenerate:
      return "degenerate";
    case TrackStatus::kInvalidInput:
      return "invalid_input";
  }
  return "unknown";
}

}  // namespace linework::vision
