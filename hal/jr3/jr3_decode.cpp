#include "hal/jr3/jr3_decode.hpp"

#include <cmath>
#include <limits>

namespace vgfc::hal {

bool Jr3Calibration::valid() const {
  for (const std::int32_t fs : full_scale)
    if (fs <= 0) return false;
  return force_unit_n > 0.0 && moment_unit_nm > 0.0 && std::isfinite(force_unit_n) && std::isfinite(moment_unit_nm);
}

Jr3Wrench decodeJr3(const Jr3Raw& raw, const Jr3Calibration& cal) {
  Jr3Wrench w;
  double v[6];
  for (int i = 0; i < 6; ++i) {
    const std::int16_t c = raw.counts[static_cast<std::size_t>(i)];
    v[i] = static_cast<double>(c) * cal.fullScale(i) / kJr3FullScaleCounts;
    const bool rail = c == std::numeric_limits<std::int16_t>::max() || c == std::numeric_limits<std::int16_t>::min();
    if (rail || (raw.error_word & (1u << i))) w.saturated_mask = static_cast<std::uint8_t>(w.saturated_mask | (1u << i));
    if (c > kJr3FullScaleCounts || c < -kJr3FullScaleCounts)
      w.over_range_mask = static_cast<std::uint8_t>(w.over_range_mask | (1u << i));
  }
  w.force_n = Vec3(v[0], v[1], v[2]);
  w.torque_nm = Vec3(v[3], v[4], v[5]);
  w.sensor_error = (raw.error_word & kJr3ErrorMask) != 0;
  return w;
}

std::int16_t jr3Counts(double value, double full_scale, bool* clipped) {
  *clipped = false;
  if (!std::isfinite(value) || !(full_scale > 0.0)) {
    *clipped = true;
    return 0;
  }
  const double c = std::round(value * kJr3FullScaleCounts / full_scale);
  constexpr double kMax = std::numeric_limits<std::int16_t>::max();
  constexpr double kMin = std::numeric_limits<std::int16_t>::min();
  if (c >= kMax) {
    *clipped = c > kMax;
    return std::numeric_limits<std::int16_t>::max();
  }
  if (c <= kMin) {
    *clipped = c < kMin;
    return std::numeric_limits<std::int16_t>::min();
  }
  return static_cast<std::int16_t>(c);
}

double jr3FilterCutoffHz(int channel, double sample_rate_hz) {
  if (channel <= 0) return sample_rate_hz;
  return sample_rate_hz / 16.0 / std::pow(4.0, channel - 1);
}

}  // namespace vgfc::hal
