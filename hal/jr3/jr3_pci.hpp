// The JR3 PCI receiver through the jr3pci-linux character driver (/dev/jr3, major 39;
// docs/hardware.md 2.1). Chosen over comedi's jr3_pci because its ioctls hand over exactly the
// DSP's signed 16-bit filter words that decodeJr3 expects, with no library in between, and
// because it is what the Lund-era cells ran; the price is that it does not expose the error
// word (reported as 0: saturation is still seen at the count rail, and a stuck DSP as a failed
// read). Only one card channel is used; its ioctl numbers are the same in both known header
// versions (channel 0: reset 0, filters 1..7, zero offsets 8, full scales 9).
#pragma once

#include "hal/jr3/jr3_device.hpp"

namespace vgfc::hal {

class Jr3PciDevice : public Jr3Device {
 public:
  Jr3PciDevice() = default;
  ~Jr3PciDevice() override;
  Jr3PciDevice(const Jr3PciDevice&) = delete;
  Jr3PciDevice& operator=(const Jr3PciDevice&) = delete;

  // Init only: opens the device and reads the full scales once to prove the card answers.
  bool open(const char* path, char* error, int n);
  void close();

  bool readFilter(int channel, Jr3Raw* raw) override;
  bool readFullScales(std::array<std::int32_t, 6>* full_scale) override;
  bool zeroOffsets() override;

 private:
  int fd_ = -1;
};

}  // namespace vgfc::hal
