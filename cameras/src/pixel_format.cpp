#include <algorithm>
#include <array>
#include <cstring>
#include <opencv2/imgproc.hpp>

#include <linework/cameras/pixel_format.hpp>

namespace linework::cameras {

namespace {

struct FormatInfo {
  PixelFormat format;
  std::string_view name;
  int bytes_per_pixel;
};

constexpr std::array<FormatInfo, 10> kFormats{{
    {PixelFormat::kMono8, "Mono8", 1},
    {PixelFormat::kMono10, "Mono10", 2},
    {PixelFormat::kMono12, "Mono12", 2},
    {PixelFormat::kMono16, "Mono16", 2},
    {PixelFormat::kBayerRG8, "BayerRG8", 1},
    {PixelFormat::kBayerGR8, "BayerGR8", 1},
    {PixelFormat::kBayerGB8, "BayerGB8", 1},
    {PixelFormat::kBayerBG8, "BayerBG8", 1},
    {PixelFormat::kRGB8, "RGB8", 3},
    {PixelFormat::kBGR8, "BGR8", 3},
}};

const FormatInfo& info(PixelFormat format) {
  return *std::find_if(kFormats.begin(), kFormats.end(),
                       [format](const FormatInfo& f) { return f.format == format; });
}

/// Significant bits of an unpacked mono format.
int monoBits(PixelFormat format) {
  switch (format) {
    case PixelFormat::kMono10:
      return 10;
    case PixelFormat::kMono12:
      return 12;
    default:
      return 16;
  }
}

/// OpenCV's conversion code of a colour format (OpenCV names a mosaic by its second row's
/// second and third pixels: PFNC RG8 = R G / G B is OpenCV's BG).
int openCvCode(PixelFormat format) {
  switch (format) {
    case PixelFormat::kBayerRG8:
      return cv::COLOR_BayerBG2GRAY;
    case PixelFormat::kBayerGR8:
      return cv::COLOR_BayerGB2GRAY;
    case PixelFormat::kBayerGB8:
      return cv::COLOR_BayerGR2GRAY;
    case PixelFormat::kBayerBG8:
      return cv::COLOR_BayerRG2GRAY;
    case PixelFormat::kRGB8:
      return cv::COLOR_RGB2GRAY;
    default:
      return cv::COLOR_BGR2GRAY;
  }
}

}  // namespace

std::optional<PixelFormat> parsePixelFormat(std::string_view name) {
  for (const FormatInfo& f : kFormats) {
    if (f.name == name) return f.format;
  }
  return std::nullopt;
}

std::string_view pixelFormatName(PixelFormat format) { return info(format).name; }

std::string pixelFormatNames() {
  std::string out;
  for (const FormatInfo& f : kFormats) {
    if (!out.empty()) out += ", ";
    out += f.name;
  }
  return out;
}

std::size_t frameBytes(PixelFormat format, int width_px, int height_px) {
  return static_cast<std::size_t>(info(format).bytes_per_pixel) *
         static_cast<std::size_t>(std::max(width_px, 0)) *
         static_cast<std::size_t>(std::max(height_px, 0));
}

bool toMono8(PixelFormat format, const std::uint8_t* data, std::size_t size, int width_px,
             int height_px, std::vector<std::uint8_t>& gray) {
  if (width_px <= 0 || height_px <= 0 || !data || size < frameBytes(format, width_px, height_px)) {
    return false;
  }
  const std::size_t pixels = static_cast<std::size_t>(width_px) * height_px;
  std::vector<std::uint8_t> out(pixels);
  switch (format) {
    case PixelFormat::kMono8:
      std::memcpy(out.data(), data, pixels);
      break;
    case PixelFormat::kMono10:
    case PixelFormat::kMono12:
    case PixelFormat::kMono16: {
      const int shift = monoBits(format) - 8;
      for (std::size_t i = 0; i < pixels; ++i) {
        const unsigned word = data[2 * i] | (static_cast<unsigned>(data[2 * i + 1]) << 8);
        out[i] = static_cast<std::uint8_t>(std::min(word >> shift, 255u));
      }
      break;
    }
    default: {
      const int type = info(format).bytes_per_pixel == 3 ? CV_8UC3 : CV_8UC1;
      const cv::Mat in(height_px, width_px, type, const_cast<std::uint8_t*>(data));
      cv::Mat result(height_px, width_px, CV_8UC1, out.data());
      try {
        cv::cvtColor(in, result, openCvCode(format));
      } catch (const cv::Exception&) {
        return false;  // e.g. a mosaic too small to demosaic
      }
      break;
    }
  }
  gray = std::move(out);
  return true;
}

}  // namespace linework::cameras
