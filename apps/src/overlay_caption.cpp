#include "overlay_caption.hpp"

#include <opencv2/imgproc.hpp>

namespace linework::apps {

namespace {

constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
constexpr double kScale = 0.42;
constexpr int kThickness = 1;

/// Text at (x, baseline y) on a filled dark box; returns the x after it.
int putLabel(cv::Mat& image, const std::string& text, int x, int y, const cv::Scalar& colour) {
  int baseline = 0;
  const cv::Size size = cv::getTextSize(text, kFont, kScale, kThickness, &baseline);
  cv::rectangle(image, cv::Point(x - 2, y - size.height - 3),
                cv::Point(x + size.width + 2, y + baseline + 1), cv::Scalar(20, 20, 20),
                cv::FILLED);
  cv::putText(image, text, cv::Point(x, y), kFont, kScale, colour, kThickness, cv::LINE_AA);
  return x + size.width + 10;
}

}  // namespace

void drawOverlayCaption(models::Image& rgb, std::int64_t frame,
                        const std::vector<OverlayStatus>& statuses) {
  if (rgb.channels != 3 || rgb.width <= 0 || rgb.height <= 0 ||
      rgb.data.size() != static_cast<size_t>(rgb.width) * rgb.height * 3) {
    return;
  }
  try {
    cv::Mat image(rgb.height, rgb.width, CV_8UC3, rgb.data.data());  // RGB order
    const cv::Scalar white(255, 255, 255), red(255, 80, 80), green(120, 255, 120);
    int x = putLabel(image, "frame " + std::to_string(frame), 6, 16, white);
    for (const OverlayStatus& s : statuses) {
      x = putLabel(image, s.what + ": " + s.status, x, 16, s.ok ? green : red);
    }
    putLabel(image, kOverlayLegend, 6, rgb.height - 6, white);
  } catch (const cv::Exception&) {
    // A caption is not worth failing a replay for: the picture stays without it.
  }
}

}  // namespace linework::apps
