#include "hal/sim/uyvy.hpp"

namespace vgfc::sim {

bool y8ToUyvy(GrayView src, std::uint8_t* dst, std::size_t dst_stride, std::size_t dst_bytes) {
  if (src.empty() || dst == nullptr || src.width % 2 != 0) return false;
  const std::size_t row_bytes = uyvyRowBytes(src.width);
  if (dst_stride < row_bytes || dst_bytes < dst_stride * (src.height - 1) + row_bytes) return false;
  for (int y = 0; y < src.height; ++y) {
    const std::uint8_t* s = src.row(y);
    std::uint8_t* d = dst + dst_stride * y;
    for (int x = 0; x < src.width; x += 2, d += 4) {
      d[0] = 128;  // U of the pair
      d[1] = s[x];
      d[2] = 128;  // V of the pair
      d[3] = s[x + 1];
    }
  }
  return true;
}

}  // namespace vgfc::sim
