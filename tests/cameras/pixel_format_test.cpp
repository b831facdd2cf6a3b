// Pixel formats and their conversion to Mono8 (cameras/pixel_format.hpp), on frames built
// here with known values.
//
// Tolerances: mono formats are exact (a shift). Colour to gray is OpenCV's fixed-point
// BT.601 luma (weights in 1/16384 units, rounded), so a gray level within 1 of
// 0.299 R + 0.587 G + 0.114 B. Bilinear demosaicing of a mosaic of one uniform colour
// reconstructs that colour exactly away from the border (every neighbour average is an
// average of equal values), so Bayer is checked on the interior to the same 1 level; the
// colour (200, 100, 20) makes a layout read with red and blue swapped land at 87.5
// instead of 120.8, far outside it.
#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <vector>

#include <linework/cameras/pixel_format.hpp>

namespace lc = linework::cameras;

namespace {

constexpr int kW = 8, kH = 6;

double luma(double r, double g, double b) { return 0.299 * r + 0.587 * g + 0.114 * b; }

/// A kW x kH mosaic of the uniform colour (r, g, b) whose first row starts with `first`
/// and `second` ('R', 'G' or 'B'); PFNC names the layout by those two.
std::vector<std::uint8_t> mosaic(char first, char second, int r, int g, int b) {
  const auto value = [&](char c) { return c == 'R' ? r : c == 'G' ? g : b; };
  // The second row swaps the roles: R G / G B, G R / B G, G B / R G, B G / G R.
  const char third = first == 'G' ? (second == 'R' ? 'B' : 'R') : 'G';
  const char fourth = first == 'G' ? 'G' : (first == 'R' ? 'B' : 'R');
  std::vector<std::uint8_t> out(kW * kH);
  for (int y = 0; y < kH; ++y) {
    for (int x = 0; x < kW; ++x) {
      const char c = y % 2 == 0 ? (x % 2 == 0 ? first : second) : (x % 2 == 0 ? third : fourth);
      out[y * kW + x] = static_cast<std::uint8_t>(value(c));
    }
  }
  return out;
}

}  // namespace

TEST(PixelFormat, NamesRoundTrip) {
  for (const std::string name : {"Mono8", "Mono10", "Mono12", "Mono16", "BayerRG8", "BayerGR8",
                                 "BayerGB8", "BayerBG8", "RGB8", "BGR8"}) {
    const auto format = lc::parsePixelFormat(name);
    ASSERT_TRUE(format) << name;
    EXPECT_EQ(lc::pixelFormatName(*format), name);
  }
  EXPECT_FALSE(lc::parsePixelFormat("mono8"));
  EXPECT_FALSE(lc::parsePixelFormat("Mono12Packed"));
  EXPECT_EQ(lc::pixelFormatNames(),
            "Mono8, Mono10, Mono12, Mono16, BayerRG8, BayerGR8, BayerGB8, BayerBG8, RGB8, BGR8");
  EXPECT_EQ(lc::frameBytes(lc::PixelFormat::kMono8, 4, 3), 12u);
  EXPECT_EQ(lc::frameBytes(lc::PixelFormat::kMono12, 4, 3), 24u);
  EXPECT_EQ(lc::frameBytes(lc::PixelFormat::kRGB8, 4, 3), 36u);
}

TEST(PixelFormat, MonoKeepsTheTopEightBits) {
  // Little-endian words: 0x03FF (Mono10 white), 0x0200, 0x0FFF, 0xFFFF (out of a Mono10's
  // range: saturates), 0x1234.
  const std::vector<std::uint16_t> words = {0x03FF, 0x0200, 0x0FFF, 0xFFFF, 0x1234, 0x0001};
  std::vector<std::uint8_t> bytes;
  for (const std::uint16_t w : words) {
    bytes.push_back(static_cast<std::uint8_t>(w & 0xFF));
    bytes.push_back(static_cast<std::uint8_t>(w >> 8));
  }
  std::vector<std::uint8_t> gray;
  ASSERT_TRUE(lc::toMono8(lc::PixelFormat::kMono10, bytes.data(), bytes.size(), 3, 2, gray));
  EXPECT_EQ(gray, (std::vector<std::uint8_t>{255, 128, 255, 255, 255, 0}));
  ASSERT_TRUE(lc::toMono8(lc::PixelFormat::kMono12, bytes.data(), bytes.size(), 3, 2, gray));
  EXPECT_EQ(gray, (std::vector<std::uint8_t>{63, 32, 255, 255, 255, 0}));
  ASSERT_TRUE(lc::toMono8(lc::PixelFormat::kMono16, bytes.data(), bytes.size(), 3, 2, gray));
  EXPECT_EQ(gray, (std::vector<std::uint8_t>{3, 2, 15, 255, 18, 0}));
  const std::vector<std::uint8_t> mono8 = {1, 2, 3, 4, 5, 6};
  ASSERT_TRUE(lc::toMono8(lc::PixelFormat::kMono8, mono8.data(), mono8.size(), 3, 2, gray));
  EXPECT_EQ(gray, mono8);
}

TEST(PixelFormat, PackedColourIsLuma) {
  const std::vector<std::uint8_t> rgb = {200, 100, 20, 0, 0, 255};
  std::vector<std::uint8_t> gray;
  ASSERT_TRUE(lc::toMono8(lc::PixelFormat::kRGB8, rgb.data(), rgb.size(), 2, 1, gray));
  EXPECT_NEAR(gray[0], luma(200, 100, 20), 1.0);
  EXPECT_NEAR(gray[1], luma(0, 0, 255), 1.0);
  // The same bytes read as BGR: blue 200, red 20.
  ASSERT_TRUE(lc::toMono8(lc::PixelFormat::kBGR8, rgb.data(), rgb.size(), 2, 1, gray));
  EXPECT_NEAR(gray[0], luma(20, 100, 200), 1.0);
  EXPECT_NEAR(gray[1], luma(255, 0, 0), 1.0);
}

TEST(PixelFormat, BayerLayoutsDemosaicToTheirColoursLuma) {
  const struct {
    lc::PixelFormat format;
    char first, second;
  } layouts[] = {{lc::PixelFormat::kBayerRG8, 'R', 'G'},
                 {lc::PixelFormat::kBayerGR8, 'G', 'R'},
                 {lc::PixelFormat::kBayerGB8, 'G', 'B'},
                 {lc::PixelFormat::kBayerBG8, 'B', 'G'}};
  for (const auto& l : layouts) {
    const std::vector<std::uint8_t> raw = mosaic(l.first, l.second, 200, 100, 20);
    std::vector<std::uint8_t> gray;
    ASSERT_TRUE(lc::toMono8(l.format, raw.data(), raw.size(), kW, kH, gray));
    ASSERT_EQ(gray.size(), static_cast<size_t>(kW * kH));
    for (int y = 1; y < kH - 1; ++y) {
      for (int x = 1; x < kW - 1; ++x) {
        EXPECT_NEAR(gray[y * kW + x], luma(200, 100, 20), 1.0)
            << lc::pixelFormatName(l.format) << " at (" << x << ", " << y << ")";
      }
    }
  }
}

TEST(PixelFormat, ShortOrEmptyFramesAreRefused) {
  std::vector<std::uint8_t> gray = {42};
  const std::vector<std::uint8_t> bytes(11, 0);
  EXPECT_FALSE(lc::toMono8(lc::PixelFormat::kMono8, bytes.data(), bytes.size(), 4, 3, gray));
  EXPECT_FALSE(lc::toMono8(lc::PixelFormat::kMono16, bytes.data(), bytes.size(), 3, 2, gray));
  EXPECT_FALSE(lc::toMono8(lc::PixelFormat::kMono8, bytes.data(), bytes.size(), 0, 3, gray));
  EXPECT_FALSE(lc::toMono8(lc::PixelFormat::kMono8, nullptr, 12, 4, 3, gray));
  EXPECT_EQ(gray, std::vector<std::uint8_t>{42});  // untouched
}
