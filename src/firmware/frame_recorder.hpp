// Recording the frames the cameras deliver (vgfc --record DIR, docs/firmware.md) without
// disturbing the loop. At init the recorder creates DIR/cam1, DIR/cam2 and DIR/frames.csv and
// allocates a ring of frame slots of the cameras' size. In the loop, offer() copies a new frame
// into a free slot and hands it over; with no slot free the frame is dropped from the record
// (never from the loop) and counted. The service thread's drain() writes each slot as
// DIR/cam<k>/<sequence>.pgm (written as .tmp, then renamed) with its line of frames.csv
// (`camera,sequence,stamp_ns,t_s,file`: the one recording layout, io/frame_sequence, which
// vgfc-camera writes too) and frees it. A simulated board's loop waits for a
// slot instead (its time is simulated; nothing is dropped, as for telemetry). Nothing
// allocates after open(): fixed buffers and write(2).
#pragma once

#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include "hal/camera.hpp"
#include "telemetry/ring.hpp"

namespace vgfc::firmware {

class FrameRecorder {
 public:
  static constexpr int kSlots = 64;  // 2 s of two cameras at 15 Hz, 1 s at 30 Hz

  FrameRecorder() = default;
  ~FrameRecorder();
  FrameRecorder(const FrameRecorder&) = delete;
  FrameRecorder& operator=(const FrameRecorder&) = delete;

  // Init only: the directories, frames.csv and the slots for frames of up to max_pixels.
  // False with the reason in *error.
  bool open(const std::string& dir, int cameras, int max_pixels, bool wait_for_slot, std::string* error);
  bool isOpen() const { return open_; }

  // The loop: a new frame of camera k (0-based), captured at t_s on the run's clock. No
  // allocation; no waiting unless the board is simulated. False if it was dropped.
  bool offer(int camera, const hal::Frame& frame, double t_s);

  // The service thread: writes what the loop handed over; the number of frames written.
  int drain();
  // After the loop and the service thread: drains and closes frames.csv. False if a file
  // could not be written (counted in failed()).
  bool close();

  std::uint64_t recorded() const { return recorded_.load(std::memory_order_relaxed); }
  std::uint64_t dropped() const { return dropped_.load(std::memory_order_relaxed); }
  std::uint64_t failed() const { return failed_.load(std::memory_order_relaxed); }

 private:
  struct Slot {
    int camera = 0, width = 0, height = 0;
    std::uint32_t sequence = 0;
    hal::TimeNs stamp_ns = 0;
    double t_s = 0.0;
    std::vector<std::uint8_t> pixels;  // sized at open()
  };
  bool writeSlot(const Slot& s);

  bool open_ = false;
  bool wait_for_slot_ = false;
  char dir_[400] = {};
  int csv_fd_ = -1;
  std::vector<Slot> slots_;
  telemetry::SpscRing<std::uint16_t, kSlots> free_;  // service thread -> loop
  telemetry::SpscRing<std::uint16_t, kSlots> full_;  // loop -> service thread
  std::atomic<std::uint64_t> recorded_{0}, dropped_{0}, failed_{0};
};

}  // namespace vgfc::firmware
