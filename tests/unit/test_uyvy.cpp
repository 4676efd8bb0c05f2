// UYVY 4:2:2 to Y8: the luma bytes, exactly, with row strides.
#include <gtest/gtest.h>

#include <vector>

#include "vision/uyvy.hpp"

namespace vgfc {
namespace {

TEST(Uyvy, TakesTheLumaBytesExactly) {
  constexpr int w = 320, h = 240, stride = 2 * w + 16;  // padded rows
  std::vector<std::uint8_t> uyvy(static_cast<std::size_t>(stride) * h, 0xEE);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      std::uint8_t* p = &uyvy[static_cast<std::size_t>(y) * stride + 2 * x];
      p[0] = static_cast<std::uint8_t>(x & 1 ? 200 + (y % 50) : 10);  // V or U
      p[1] = static_cast<std::uint8_t>((x * 7 + y * 13) & 0xFF);      // Y
    }
  GrayImage img(w, h);
  ASSERT_TRUE(uyvyToY8(uyvy.data(), w, h, stride, img.mutableView()));
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) ASSERT_EQ(img.at(x, y), (x * 7 + y * 13) & 0xFF) << x << "," << y;
}

TEST(Uyvy, RefusesBadSizes) {
  std::vector<std::uint8_t> buf(640 * 480 * 2);
  GrayImage img(320, 240);
  EXPECT_FALSE(uyvyToY8(buf.data(), 321, 240, 642, img.mutableView()));  // odd width
  EXPECT_FALSE(uyvyToY8(buf.data(), 320, 240, 600, img.mutableView()));  // stride < 2 w
  EXPECT_FALSE(uyvyToY8(buf.data(), 640, 480, 1280, img.mutableView())); // larger than out
  EXPECT_FALSE(uyvyToY8(nullptr, 320, 240, 640, img.mutableView()));
  EXPECT_TRUE(uyvyToY8(buf.data(), 320, 240, 640, img.mutableView()));
}

}  // namespace
}  // namespace vgfc
