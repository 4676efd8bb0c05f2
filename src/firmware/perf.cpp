#include "firmware/perf.hpp"

namespace vgfc::firmware {

double LatencyHistogram::percentileUs(double p) const {
  if (count_ == 0) return 0.0;
  const double target = p * static_cast<double>(count_);
  std::uint64_t seen = 0;
  for (int i = 0; i < kBins; ++i) {
    seen += bins_[static_cast<std::size_t>(i)];
    if (static_cast<double>(seen) >= target) return static_cast<double>(i + 1);
  }
  return static_cast<double>(kBins);
}

}  // namespace vgfc::firmware
