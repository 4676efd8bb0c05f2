// The last N records before a fault (as libfranka keeps its last states): the loop pushes
// every tick's record; freeze() copies the ring, oldest first, into a report the service thread
// writes out while the loop goes on. Fixed size, no allocation.
#pragma once

#include <array>
#include <cstddef>

namespace vgfc::safety {

template <typename Record, std::size_t N>
class LastRecords {
 public:
  static constexpr std::size_t kCapacity = N;

  void push(const Record& r) {
    ring_[next_] = r;
    next_ = (next_ + 1) % N;
    if (count_ < N) ++count_;
  }
  std::size_t size() const { return count_; }
  // Records oldest first into out; returns how many.
  std::size_t copyOldestFirst(std::array<Record, N>* out) const {
    const std::size_t start = (next_ + N - count_) % N;
    for (std::size_t i = 0; i < count_; ++i) (*out)[i] = ring_[(start + i) % N];
    return count_;
  }
  void clear() {
    count_ = 0;
    next_ = 0;
  }

 private:
  std::array<Record, N> ring_{};
  std::size_t next_ = 0;
  std::size_t count_ = 0;
};

}  // namespace vgfc::safety
