// Access to a JR3 receiver channel, below the decoding: raw counts of a filter channel, the
// full scales, the zero-offset command. Implemented by the /dev/jr3 ioctl driver (jr3_pci.hpp)
// and by a fake that serves counts (fake_jr3.hpp).
#pragma once

#include <array>
#include <cstdint>

#include "hal/jr3/jr3_decode.hpp"

namespace vgfc::hal {

class Jr3Device {
 public:
  virtual ~Jr3Device() = default;
  // The six counts of filter channel 0..6 and, where the access provides it, the error word.
  virtual bool readFilter(int channel, Jr3Raw* raw) = 0;
  virtual bool readFullScales(std::array<std::int32_t, 6>* full_scale) = 0;
  // The DSP takes the present reading as the new zero.
  virtual bool zeroOffsets() = 0;
};

}  // namespace vgfc::hal
