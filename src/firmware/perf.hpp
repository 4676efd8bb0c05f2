// Perf counters of the loop (PX4's perf_counter in fixed form): per task the number of runs,
// total, maximum and overruns of its time budget; for the whole tick a histogram (1 us bins)
// for the 99th percentile, and for wake-ups the jitter against the deadline. Times come from
// std::chrono::steady_clock (wall time, preemption included, also on a simulated board); the
// loop's own budget check on a simulated board reads the thread's CPU time instead
// (perfThreadCpuNs), which a shared machine's other processes do not inflate. No allocation.
#pragma once

#include <array>
#include <chrono>
#include <cstdint>
#include <ctime>

namespace vgfc::firmware {

inline std::int64_t perfNowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

// CPU time consumed by the calling thread (CLOCK_THREAD_CPUTIME_ID): a system call, about
// 0.3 us, so read once or twice per tick, not per task.
inline std::int64_t perfThreadCpuNs() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000LL + ts.tv_nsec;
}

class PerfCounter {
 public:
  void add(std::int64_t ns, std::int64_t budget_ns) {
    ++runs_;
    total_ns_ += ns;
    if (ns > max_ns_) max_ns_ = ns;
    if (budget_ns > 0 && ns > budget_ns) ++overruns_;
  }
  void reset() { *this = PerfCounter{}; }
  std::uint64_t runs() const { return runs_; }
  std::uint64_t overruns() const { return overruns_; }
  double meanUs() const { return runs_ ? static_cast<double>(total_ns_) / static_cast<double>(runs_) * 1e-3 : 0.0; }
  double maxUs() const { return static_cast<double>(max_ns_) * 1e-3; }

 private:
  std::uint64_t runs_ = 0;
  std::int64_t total_ns_ = 0;
  std::int64_t max_ns_ = 0;
  std::uint64_t overruns_ = 0;
};

class LatencyHistogram {
 public:
  static constexpr int kBins = 8192;  // 1 us each; the last bin takes everything longer
  void add(std::int64_t ns) {
    std::int64_t us = ns / 1000;
    if (us < 0) us = 0;
    if (us >= kBins) us = kBins - 1;
    ++bins_[static_cast<std::size_t>(us)];
    ++count_;
  }
  // The smallest t (us, bin upper edge) with at least fraction p of the samples <= t.
  double percentileUs(double p) const;
  std::uint64_t count() const { return count_; }
  void reset() {
    bins_.fill(0);
    count_ = 0;
  }

 private:
  std::array<std::uint32_t, kBins> bins_{};
  std::uint64_t count_ = 0;
};

}  // namespace vgfc::firmware
