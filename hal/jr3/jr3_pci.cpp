#include "hal/jr3/jr3_pci.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fcntl.h>
#include <sys/ioctl.h>
#include <unistd.h>

namespace vgfc::hal {
namespace {
// The driver's structures (jr3pci-ioctl.h): ints, one per axis.
struct SixAxisArray {
  int f[3];
  int m[3];
};
struct ForceArray {
  int f[3];
  int m[3];
  int v[2];
};
constexpr char kMagic = 'k';
// Channel 0 of the card.
unsigned long filterRequest(int k) {
  return _IOR(kMagic, 1 + k, SixAxisArray);  // NOLINT: the kernel's macro
}
constexpr unsigned long kZeroOffsets = _IO(kMagic, 8);
constexpr unsigned long kGetFullScales = _IOR(kMagic, 9, ForceArray);
}  // namespace

Jr3PciDevice::~Jr3PciDevice() { close(); }

void Jr3PciDevice::close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

bool Jr3PciDevice::open(const char* path, char* error, int n) {
  close();
  const int fd = ::open(path, O_RDWR | O_CLOEXEC);
  if (fd < 0) {
    std::snprintf(error, static_cast<std::size_t>(n), "JR3 force sensor %s: %s%s", path, std::strerror(errno),
                  errno == ENOENT ? " (is the jr3pci driver loaded and the node made?)" : "");
    return false;
  }
  fd_ = fd;
  std::array<std::int32_t, 6> fs{};
  if (!readFullScales(&fs)) {
    std::snprintf(error, static_cast<std::size_t>(n), "JR3 force sensor %s: the card does not answer (%s)", path,
                  std::strerror(errno));
    close();
    return false;
  }
  return true;
}

bool Jr3PciDevice::readFilter(int channel, Jr3Raw* raw) {
  if (fd_ < 0 || channel < 0 || channel >= kJr3FilterCount) return false;
  SixAxisArray a{};
  if (::ioctl(fd_, filterRequest(channel), &a) < 0) return false;
  // The driver casts each DSP word to short before widening: the values fit int16.
  for (int i = 0; i < 3; ++i) {
    raw->counts[static_cast<std::size_t>(i)] = static_cast<std::int16_t>(a.f[i]);
    raw->counts[static_cast<std::size_t>(i + 3)] = static_cast<std::int16_t>(a.m[i]);
  }
  raw->error_word = 0;  // not exposed by this driver
  return true;
}

bool Jr3PciDevice::readFullScales(std::array<std::int32_t, 6>* fs) {
  if (fd_ < 0) return false;
  ForceArray a{};
  if (::ioctl(fd_, kGetFullScales, &a) < 0) return false;
  for (int i = 0; i < 3; ++i) {
    (*fs)[static_cast<std::size_t>(i)] = a.f[i];
    (*fs)[static_cast<std::size_t>(i + 3)] = a.m[i];
  }
  return true;
}

bool Jr3PciDevice::zeroOffsets() { return fd_ >= 0 && ::ioctl(fd_, kZeroOffsets) == 0; }

}  // namespace vgfc::hal
