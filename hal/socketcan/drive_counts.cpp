#include "hal/socketcan/drive_counts.hpp"

#include <cmath>
#include <limits>
#include <numbers>

namespace vgfc::hal {
namespace {
constexpr double kMin = static_cast<double>(std::numeric_limits<std::int32_t>::min());
constexpr double kMax = static_cast<double>(std::numeric_limits<std::int32_t>::max());

// Rounds to the nearest count (halves away from zero) and saturates to int32.
CountStatus saturate(double counts, std::int32_t* out) {
  if (!std::isfinite(counts)) return CountStatus::kNotFinite;
  const double r = std::round(counts);
  if (r < kMin) {
    *out = std::numeric_limits<std::int32_t>::min();
    return CountStatus::kSaturated;
  }
  if (r > kMax) {
    *out = std::numeric_limits<std::int32_t>::max();
    return CountStatus::kSaturated;
  }
  *out = static_cast<std::int32_t>(r);
  return CountStatus::kOk;
}
}  // namespace

bool validScale(const CountScale& scale) {
  return std::isfinite(scale.counts_per_rad) && scale.counts_per_rad > 0.0 &&
         scale.counts_per_rad * 2.0 * std::numbers::pi < kMax;
}

CountStatus radToCounts(double rad, const CountScale& scale, std::int32_t* counts) {
  if (!std::isfinite(rad)) return CountStatus::kNotFinite;
  // zero_counts is added in double: exact, since |counts| stays far below 2^53 before saturation.
  return saturate(static_cast<double>(scale.zero_counts) + rad * scale.counts_per_rad, counts);
}

double countsToRad(std::int32_t counts, const CountScale& scale) {
  // The difference is formed in int64 so it cannot overflow; it is exact in double.
  const std::int64_t rel = static_cast<std::int64_t>(counts) - scale.zero_counts;
  return static_cast<double>(rel) / scale.counts_per_rad;
}

CountStatus radPerSToCounts(double rad_per_s, const CountScale& scale, std::int32_t* counts_per_s) {
  if (!std::isfinite(rad_per_s)) return CountStatus::kNotFinite;
  return saturate(rad_per_s * scale.counts_per_rad, counts_per_s);
}

double countsToRadPerS(std::int32_t counts_per_s, const CountScale& scale) {
  return static_cast<double>(counts_per_s) / scale.counts_per_rad;
}

}  // namespace vgfc::hal
