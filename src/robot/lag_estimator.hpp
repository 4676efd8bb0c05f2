// Identification of the robot's lag T_rob of (2.45) from the commanded and the measured joint
// trajectories: each joint follows its set-point through 1 / (s T_rob + 1), the set-point held
// over the tick, possibly a few ticks late (the bus).
//
// Output error, not equation error: a bank of candidate lags (log-spaced over [min, max]) and
// delays, each candidate's model driven by the commanded joints, and the squared difference of
// its output from the measured joints summed over the ticks and the joints. Measurement noise
// (the encoders) then adds the same to every candidate and biases none, where a regression of
// q_{k+1} - q_k on q_cmd - q_k would be biased by the noise in its regressor. The identified
// lag is the best candidate refined by a parabola through its neighbours in log T; the sums
// count only while the commanded joints move (the excitation), and the estimate is reported
// once the motion was long enough. Fixed-size, no allocation, bounded work per tick
// (kLagCandidates x kLagDelays x 6 first-order updates).
#pragma once

#include <array>

#include "math/types.hpp"

namespace vgfc {

constexpr int kLagCandidates = 25;
constexpr int kLagDelays = 3;  // 0, 1, 2 ticks

struct LagEstimatorSettings {
  double min_lag_s = 0.02;
  double max_lag_s = 0.5;
  double min_speed_rad_s = 0.02;  // a tick counts while some commanded joint moves this fast
  double min_moving_s = 0.4;      // the estimate is reported after this much motion
};

class LagEstimator {
 public:
  LagEstimator(const LagEstimatorSettings& settings, double period_s);
  // Restart from the joints q (the robot at rest there).
  void reset(const Joints& q_rad);
  // One tick: the set-point sent now and the joints measured now (the result of the earlier
  // set-points).
  void step(const Joints& q_cmd_rad, const Joints& q_meas_rad);
  bool identified() const { return moving_ticks_ * period_s_ >= s_.min_moving_s; }
  // The identified lag (s) and delay (ticks); meaningful once identified().
  double lag() const;
  int delayTicks() const;
  double movingTime() const { return moving_ticks_ * period_s_; }
  const LagEstimatorSettings& settings() const { return s_; }

 private:
  void best(int* lag_index, int* delay) const;

  LagEstimatorSettings s_;
  double period_s_;
  std::array<double, kLagCandidates> lag_s_{};
  std::array<double, kLagCandidates> pole_{};
  std::array<std::array<Joints, kLagCandidates>, kLagDelays> model_{};
  std::array<std::array<double, kLagCandidates>, kLagDelays> cost_{};
  std::array<Joints, kLagDelays> history_{};  // the set-points of the last ticks, newest first
  Joints last_cmd_ = Joints::Zero();
  bool started_ = false;
  long moving_ticks_ = 0;
};

}  // namespace vgfc
