#include "hal/sim/force_sensor_model.hpp"

#include <algorithm>
#include <cmath>

namespace vgfc::sim {

ForceSensorModel::ForceSensorModel(const ForceSensorConfig& config)
    : config_(config), dsp_period_s_(1.0 / config.dsp_rate_hz), rng_(config.seed) {
  config_.filter_channel = std::clamp(config_.filter_channel, 0, force::kJr3MaxFilter);
  stages_[0] = FirstOrderLag<Vec3>(0.0, dsp_period_s_);
  for (int k = 1; k <= force::kJr3MaxFilter; ++k) {
    stages_[k] = FirstOrderLag<Vec3>::fromCutoff(force::jr3StageCutoffHz(k, config.dsp_rate_hz), dsp_period_s_);
  }
}

void ForceSensorModel::advance(const Vec3& force_b, double dt) {
  // The DSP samples the input every dsp period; the carry keeps its phase across calls.
  input_ = force_b;
  carry_s_ += dt;
  while (carry_s_ >= dsp_period_s_ * (1.0 - 1e-9)) {
    carry_s_ -= dsp_period_s_;
    stages_[0].reset(input_);
    for (int k = 1; k <= config_.filter_channel; ++k) stages_[k].step(stages_[k - 1].value());
  }
}

force::WrenchSample ForceSensorModel::read() {
  force::WrenchSample s;
  for (int i = 0; i < 3; ++i) {
    const double v = filtered()(i) + config_.bias_n(i) + config_.noise_n * normal_(rng_);
    if (std::abs(v) >= config_.full_scale_n) s.saturated = true;
    s.force_b(i) = std::clamp(v, -config_.full_scale_n, config_.full_scale_n);
  }
  return s;
}

}  // namespace vgfc::sim
