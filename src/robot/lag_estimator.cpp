#include "robot/lag_estimator.hpp"

#include <algorithm>
#include <cmath>

namespace vgfc {

LagEstimator::LagEstimator(const LagEstimatorSettings& settings, double period_s) : s_(settings), period_s_(period_s) {
  const double ratio = std::log(s_.max_lag_s / s_.min_lag_s) / (kLagCandidates - 1);
  for (int i = 0; i < kLagCandidates; ++i) {
    const auto c = static_cast<std::size_t>(i);
    lag_s_[c] = s_.min_lag_s * std::exp(ratio * i);
    pole_[c] = std::exp(-period_s_ / lag_s_[c]);  // the exact discretisation of (2.45), held input
  }
  reset(Joints::Zero());
}

void LagEstimator::reset(const Joints& q_rad) {
  for (auto& row : model_) row.fill(q_rad);
  for (auto& row : cost_) row.fill(0.0);
  history_.fill(q_rad);
  last_cmd_ = q_rad;
  started_ = false;
  moving_ticks_ = 0;
}

void LagEstimator::step(const Joints& q_cmd_rad, const Joints& q_meas_rad) {
  if (!q_cmd_rad.allFinite() || !q_meas_rad.allFinite()) return;
  const bool moving = (q_cmd_rad - last_cmd_).cwiseAbs().maxCoeff() > s_.min_speed_rad_s * period_s_;
  last_cmd_ = q_cmd_rad;
  if (moving) {
    started_ = true;
    ++moving_ticks_;
  }
  for (int d = kLagDelays - 1; d > 0; --d) history_[static_cast<std::size_t>(d)] = history_[static_cast<std::size_t>(d - 1)];
  history_[0] = q_cmd_rad;
  for (int d = 0; d < kLagDelays; ++d) {
    const auto dd = static_cast<std::size_t>(d);
    for (int i = 0; i < kLagCandidates; ++i) {
      const auto c = static_cast<std::size_t>(i);
      Joints& y = model_[dd][c];
      // The model's joints now (from the set-points of earlier ticks) against the measured.
      if (started_) cost_[dd][c] += (q_meas_rad - y).squaredNorm();
      y = pole_[c] * y + (1.0 - pole_[c]) * history_[dd];
    }
  }
}

void LagEstimator::best(int* lag_index, int* delay) const {
  double lowest = HUGE_VAL;
  *lag_index = 0;
  *delay = 0;
  for (int d = 0; d < kLagDelays; ++d)
    for (int i = 0; i < kLagCandidates; ++i) {
      const double c = cost_[static_cast<std::size_t>(d)][static_cast<std::size_t>(i)];
      if (c < lowest) {
        lowest = c;
        *lag_index = i;
        *delay = d;
      }
    }
}

double LagEstimator::lag() const {
  int i = 0, d = 0;
  best(&i, &d);
  if (i == 0 || i == kLagCandidates - 1) return lag_s_[static_cast<std::size_t>(i)];
  // A parabola through the best candidate and its neighbours, in log T (the grid's spacing).
  const auto& c = cost_[static_cast<std::size_t>(d)];
  const double a = c[static_cast<std::size_t>(i - 1)], b = c[static_cast<std::size_t>(i)], e = c[static_cast<std::size_t>(i + 1)];
  const double curvature = a - 2.0 * b + e;
  const double offset = curvature > 0.0 ? std::clamp(0.5 * (a - e) / curvature, -0.5, 0.5) : 0.0;
  const double ratio = std::log(s_.max_lag_s / s_.min_lag_s) / (kLagCandidates - 1);
  return lag_s_[static_cast<std::size_t>(i)] * std::exp(offset * ratio);
}

int LagEstimator::delayTicks() const {
  int i = 0, d = 0;
  best(&i, &d);
  return d;
}

}  // namespace vgfc
