#include "firmware/frame_recorder.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <thread>

#include "io/frame_sequence.hpp"

namespace vgfc::firmware {

namespace {

// All of n bytes to fd; false on an error.
bool writeAll(int fd, const void* data, std::size_t n) {
  const char* p = static_cast<const char*>(data);
  while (n > 0) {
    const ssize_t w = ::write(fd, p, n);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) return false;
    p += w, n -= static_cast<std::size_t>(w);
  }
  return true;
}

}  // namespace

FrameRecorder::~FrameRecorder() {
  if (csv_fd_ >= 0) ::close(csv_fd_);
}

bool FrameRecorder::open(const std::string& dir, int cameras, int max_pixels, bool wait_for_slot, std::string* error) {
  if (dir.size() + 40 > sizeof dir_) {
    *error = "--record: " + dir + ": the path is too long";
    return false;
  }
  std::error_code ec;
  for (int k = 1; k <= cameras; ++k) {
    std::filesystem::create_directories(dir + "/cam" + std::to_string(k), ec);
    if (ec) {
      *error = "--record: " + dir + ": cannot create the directory (" + ec.message() + ")";
      return false;
    }
  }
  const std::string csv = dir + "/frames.csv";
  csv_fd_ = ::open(csv.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  const std::string header = std::string(io::kFramesHeader) + "\n";
  if (csv_fd_ < 0 || !writeAll(csv_fd_, header.data(), header.size())) {
    *error = "--record: " + csv + ": cannot create the file (" + std::strerror(errno) + ")";
    return false;
  }
  std::snprintf(dir_, sizeof dir_, "%s", dir.c_str());
  slots_.resize(kSlots);
  for (int i = 0; i < kSlots; ++i) {
    slots_[static_cast<std::size_t>(i)].pixels.resize(static_cast<std::size_t>(std::max(max_pixels, 1)));
    free_.push(static_cast<std::uint16_t>(i));
  }
  wait_for_slot_ = wait_for_slot;
  open_ = true;
  return true;
}

bool FrameRecorder::offer(int camera, const hal::Frame& frame, double t_s) {
  if (!open_) return false;
  const GrayView& v = frame.image;
  std::uint16_t i = 0;
  while (!free_.pop(&i)) {
    if (!wait_for_slot_) {
      dropped_.fetch_add(1, std::memory_order_relaxed);
      return false;
    }
    std::this_thread::sleep_for(std::chrono::microseconds(50));
  }
  Slot& s = slots_[i];
  const std::size_t bytes = static_cast<std::size_t>(v.width) * static_cast<std::size_t>(v.height);
  if (v.empty() || bytes > s.pixels.size()) {  // not a frame of the size the camera announced
    free_.push(i);
    dropped_.fetch_add(1, std::memory_order_relaxed);
    return false;
  }
  s.camera = camera, s.width = v.width, s.height = v.height;
  s.sequence = frame.sequence, s.stamp_ns = frame.stamp_ns, s.t_s = t_s;
  for (int y = 0; y < v.height; ++y)
    std::memcpy(s.pixels.data() + static_cast<std::size_t>(y) * static_cast<std::size_t>(v.width), v.row(y),
                static_cast<std::size_t>(v.width));
  full_.push(i);  // never refused: there are as many entries as slots
  return true;
}

bool FrameRecorder::writeSlot(const Slot& s) {
  char name[32], path[sizeof dir_ + 40], tmp[sizeof dir_ + 48], header[40], line[160];
  io::formatFrameFile(name, sizeof name, s.camera + 1, s.sequence);
  std::snprintf(path, sizeof path, "%s/%s", dir_, name);
  std::snprintf(tmp, sizeof tmp, "%s.tmp", path);
  const int h = std::snprintf(header, sizeof header, "P5\n%d %d\n255\n", s.width, s.height);
  const int fd = ::open(tmp, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return false;
  const bool ok = writeAll(fd, header, static_cast<std::size_t>(h)) &&
                  writeAll(fd, s.pixels.data(), static_cast<std::size_t>(s.width) * static_cast<std::size_t>(s.height));
  if (::close(fd) != 0 || !ok || std::rename(tmp, path) != 0) {
    ::unlink(tmp);
    return false;
  }
  const int n = io::formatFrameLine(line, sizeof line, s.camera + 1, s.sequence, s.stamp_ns, s.t_s);
  return writeAll(csv_fd_, line, static_cast<std::size_t>(n));
}

int FrameRecorder::drain() {
  int n = 0;
  std::uint16_t i = 0;
  while (full_.pop(&i)) {
    if (writeSlot(slots_[i])) {
      recorded_.fetch_add(1, std::memory_order_relaxed);
      ++n;
    } else {
      failed_.fetch_add(1, std::memory_order_relaxed);
    }
    free_.push(i);
  }
  return n;
}

bool FrameRecorder::close() {
  if (!open_) return true;
  drain();
  open_ = false;
  const bool ok = ::close(csv_fd_) == 0;
  csv_fd_ = -1;
  return ok && failed() == 0;
}

}  // namespace vgfc::firmware
