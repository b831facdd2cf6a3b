#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

#include <linework/cameras/stamp_pairer.hpp>
#include <linework/models/number_text.hpp>

namespace linework::cameras {

StampPairer::StampPairer(double max_skew_s, double right_offset_s, int max_queued)
    : max_skew_s_(max_skew_s), right_offset_s_(right_offset_s), max_queued_(max_queued) {
  if (!(std::isfinite(max_skew_s) && max_skew_s >= 0)) {
    throw std::invalid_argument("StampPairer: max_skew_s must be finite and >= 0, got " +
                                models::exactText(max_skew_s));
  }
  if (!std::isfinite(right_offset_s)) {
    throw std::invalid_argument("StampPairer: right_offset_s must be finite, got " +
                                models::exactText(right_offset_s));
  }
  if (max_queued < 1) {
    throw std::invalid_argument("StampPairer: max_queued must be >= 1, got " +
                                std::to_string(max_queued));
  }
}

bool StampPairer::push(Side side, models::Image&& image) {
  const int s = static_cast<int>(side);
  ++counts_.pushed[s];
  if (!std::isfinite(image.stamp_s) || (has_last_[s] && !(image.stamp_s > last_stamp_s_[s]))) {
    ++counts_.rejected[s];
    return false;
  }
  if (!has_last_[s]) first_stamp_s_[s] = image.stamp_s + (s == 1 ? right_offset_s_ : 0.0);
  has_last_[s] = true;
  last_stamp_s_[s] = image.stamp_s;
  queue_[s].push_back(std::move(image));
  match();
  while (static_cast<int>(queue_[s].size()) > max_queued_) {
    queue_[s].pop_front();
    ++counts_.unpaired[s];
  }
  return true;
}

void StampPairer::match() {
  std::deque<models::Image>& left = queue_[0];
  std::deque<models::Image>& right = queue_[1];
  while (!left.empty() && !right.empty()) {
    const double t_left = left.front().stamp_s;
    const double t_right = right.front().stamp_s + right_offset_s_;
    if (std::abs(t_left - t_right) <= max_skew_s_) {
      models::StereoFrame& pair = ready_.emplace_back();
      pair.left = std::move(left.front());
      pair.right = std::move(right.front());
      pair.stamp_s = t_left;
      left.pop_front();
      right.pop_front();
      ++counts_.paired;
    } else if (t_left < t_right) {
      left.pop_front();
      ++(t_left < first_stamp_s_[1] - max_skew_s_ ? counts_.before_start[0] : counts_.unpaired[0]);
    } else {
      right.pop_front();
      ++(t_right < first_stamp_s_[0] - max_skew_s_ ? counts_.before_start[1] : counts_.unpaired[1]);
    }
  }
}

bool StampPairer::pop(models::StereoFrame& frame) {
  if (ready_.empty()) return false;
  models::StereoFrame& pair = ready_.front();
  std::swap(frame.left, pair.left);
  std::swap(frame.right, pair.right);
  frame.stamp_s = pair.stamp_s;
  ready_.pop_front();
  return true;
}

int StampPairer::queued(Side side) const {
  return static_cast<int>(queue_[static_cast<int>(side)].size());
}

void StampPairer::clear() {
  for (int s = 0; s < 2; ++s) {
    counts_.unpaired[s] += static_cast<std::int64_t>(queue_[s].size());
    queue_[s].clear();
  }
}

}  // namespace linework::cameras
