// The pixel formats a live camera may deliver (GenICam PFNC names, as cameras report and
// take them), and their conversion to the 8-bit gray images the vision system works on.
//
//   Mono8                        copied
//   Mono10, Mono12, Mono16       unpacked: one little-endian 16-bit word per pixel holding
//                                10, 12 or 16 significant bits; gray = word >> (bits - 8),
//                                the top 8 bits (a word above the format's range saturates
//                                at 255)
//   BayerRG8, BayerGR8,          a colour filter mosaic named by its first row's first two
//   BayerGB8, BayerBG8           pixels (PFNC: BayerRG8 is R G / G B); demosaiced by OpenCV's
//                                bilinear Bayer to gray (cv::cvtColor; OpenCV names the same
//                                mosaic by its second row, so PFNC RG is OpenCV's BG)
//   RGB8, BGR8                   packed colour, 3 bytes per pixel, to gray by cv::cvtColor
//
// Colour to gray is ITU-R BT.601's luma, 0.299 R + 0.587 G + 0.114 B (OpenCV's weights).
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace linework::cameras {

enum class PixelFormat {
  kMono8,
  kMono10,
  kMono12,
  kMono16,
  kBayerRG8,
  kBayerGR8,
  kBayerGB8,
  kBayerBG8,
  kRGB8,
  kBGR8,
};

/// The format of a PFNC name ("Mono8", "BayerRG8", ...); nullopt for any other text.
std::optional<PixelFormat> parsePixelFormat(std::string_view name);
/// The PFNC name of `format`.
std::string_view pixelFormatName(PixelFormat format);
/// "Mono8, Mono10, Mono12, Mono16, BayerRG8, BayerGR8, BayerGB8, BayerBG8, RGB8, BGR8".
std::string pixelFormatNames();
/// Bytes of one width x height frame in `format` (no padding between rows).
std::size_t frameBytes(PixelFormat format, int width_px, int height_px);

/// Converts one frame to 8-bit gray, width x height bytes row-major into `gray`. False
/// (gray untouched) when `size` is below frameBytes() or the size is not positive; never
/// throws.
bool toMono8(PixelFormat format, const std::uint8_t* data, std::size_t size, int width_px,
             int height_px, std::vector<std::uint8_t>& gray);

}  // namespace linework::cameras
