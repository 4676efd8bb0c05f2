// The force sensor for the force tests and the simulated cell, in newtons (the cell's JR3 fake
// turns it into counts): the JR3 filter channel as its cascade of first-order low-pass stages
// (force/force_signal.hpp: jr3StageCutoffHz), run at the DSP rate, a constant bias (the pen's
// weight, drift: what a tare removes), white Gaussian noise of a given standard deviation per
// axis on every sample read, and saturation at the full scale (clipped and flagged).
#pragma once

#include <array>
#include <random>

#include "force/force_signal.hpp"
#include "math/filters.hpp"
#include "math/types.hpp"

namespace vgfc::sim {

struct ForceSensorConfig {
  int filter_channel = 2;          // 0 = unfiltered .. 6
  double dsp_rate_hz = 8000.0;
  double noise_n = 0.5;            // std per axis per sample read
  Vec3 bias_n = Vec3(0.0, 0.0, -0.8);
  double full_scale_n = 100.0;
  unsigned seed = 1;
};

class ForceSensorModel {
 public:
  explicit ForceSensorModel(const ForceSensorConfig& config);

  // Feeds the true force on the tool (base axes) held for dt; the DSP filters run at their rate.
  void advance(const Vec3& force_b, double dt);
  // One sample as the driver would deliver it: filtered force + bias + noise, clipped.
  force::WrenchSample read();
  // The filtered force without bias or noise.
  const Vec3& filtered() const { return stages_[config_.filter_channel].value(); }
  // Filter channel k (0: the unfiltered input) without bias or noise; the cascade runs up to
  // config().filter_channel, so the simulated JR3 sets it to 6 to serve every channel.
  const Vec3& stage(int k) const { return stages_[static_cast<std::size_t>(k)].value(); }
  const ForceSensorConfig& config() const { return config_; }

 private:
  ForceSensorConfig config_;
  double dsp_period_s_;
  double carry_s_ = 0.0;
  Vec3 input_ = Vec3::Zero();
  // stages_[0] holds the unfiltered input; stages_[k] is stage k of the cascade.
  std::array<FirstOrderLag<Vec3>, force::kJr3MaxFilter + 1> stages_;
  std::mt19937 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
};

}  // namespace vgfc::sim
