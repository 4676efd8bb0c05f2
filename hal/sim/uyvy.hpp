// Y8 -> UYVY 4:2:2 for the simulated IIDC cameras (DESIGN 5): the byte order the Sony DFW-V300
// sends in its 320x240 YUV 4:2:2 mode (DC1394_BYTE_ORDER_UYVY), U0 Y0 V0 Y1 U2 Y2 V2 Y3 ...,
// two bytes a pixel. A grey image has no chroma: U = V = 128. The controller converts back with
// its own UYVY -> Y8, on both boards.
#pragma once

#include <cstddef>
#include <cstdint>

#include "vision/image.hpp"

namespace vgfc::sim {

// Bytes of one UYVY row of `width` pixels.
constexpr std::size_t uyvyRowBytes(int width) { return static_cast<std::size_t>(width) * 2; }

// Writes src as UYVY into dst (rows of dst_stride >= 2 * width bytes, height rows). False, and
// nothing written, when the width is odd or not positive, or the buffer is too small.
bool y8ToUyvy(GrayView src, std::uint8_t* dst, std::size_t dst_stride, std::size_t dst_bytes);

}  // namespace vgfc::sim
