// YUV 4:2:2 (UYVY byte order, as every IIDC camera sends it) to Y8: the luma of pixel x is
// byte 2x + 1 of its row. The same function runs on the real cameras (hal/dc1394) and on the
// simulated ones, so both boards see identical grey images. No allocation.
#pragma once

#include <cstdint>

#include "vision/image.hpp"

namespace vgfc {

// Converts a width x height UYVY image with the given row stride (bytes, >= 2 width) into out,
// which must be at least that size. Returns false (and writes nothing) on bad sizes.
bool uyvyToY8(const std::uint8_t* uyvy, int width, int height, int stride_bytes, const MutableGrayView& out);

}  // namespace vgfc
