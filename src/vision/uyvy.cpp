#include "vision/uyvy.hpp"

namespace vgfc {

bool uyvyToY8(const std::uint8_t* uyvy, int width, int height, int stride_bytes, const MutableGrayView& out) {
  if (uyvy == nullptr || out.data == nullptr || width <= 0 || height <= 0 || (width % 2) != 0 ||
      stride_bytes < 2 * width || out.width < width || out.height < height)
    return false;
  for (int y = 0; y < height; ++y) {
    const std::uint8_t* src = uyvy + static_cast<std::ptrdiff_t>(y) * stride_bytes + 1;
    std::uint8_t* dst = out.row(y);
    for (int x = 0; x < width; ++x) dst[x] = src[2 * x];
  }
  return true;
}

}  // namespace vgfc
