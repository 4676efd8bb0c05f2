// A discrete first-order low-pass / lag, y' = (u - y) / T, discretised exactly for an input
// held over each step (zero-order hold): y(t + h) = a y(t) + (1 - a) u, a = exp(-h / T).
// Used for the robot drives of (2.45), the JR3 filter stages and the controller's own force
// low-pass. T <= 0 makes it a pass-through. Value type: double or any fixed-size Eigen vector.
#pragma once

#include <cmath>
#include <numbers>
#include <type_traits>

namespace vgfc {

// The pole a = exp(-h / T) of the exact discretisation; 0 (pass-through) for T <= 0.
inline double lagPole(double time_constant_s, double period_s) {
  return time_constant_s > 0.0 ? std::exp(-period_s / time_constant_s) : 0.0;
}

// The time constant of a first-order low-pass with the given -3 dB cutoff: T = 1 / (2 pi f_c).
inline double lagTimeConstant(double cutoff_hz) {
  return cutoff_hz > 0.0 ? 1.0 / (2.0 * std::numbers::pi * cutoff_hz) : 0.0;
}

template <typename T = double>
class FirstOrderLag {
 public:
  FirstOrderLag() : y_(zero()) {}
  FirstOrderLag(double time_constant_s, double period_s, const T& initial = zero())
      : a_(lagPole(time_constant_s, period_s)), time_constant_s_(time_constant_s), y_(initial) {}
  static FirstOrderLag fromCutoff(double cutoff_hz, double period_s, const T& initial = zero()) {
    return FirstOrderLag(lagTimeConstant(cutoff_hz), period_s, initial);
  }

  // One period with u held: returns the output at its end.
  const T& step(const T& u) {
    y_ = a_ * y_ + (1.0 - a_) * u;
    return y_;
  }
  // A step of another length dt (one exp per call).
  const T& step(const T& u, double dt) {
    const double a = lagPole(time_constant_s_, dt);
    y_ = a * y_ + (1.0 - a) * u;
    return y_;
  }
  void reset(const T& y) { y_ = y; }
  const T& value() const { return y_; }
  double pole() const { return a_; }
  double timeConstant() const { return time_constant_s_; }

  static T zero() {
    if constexpr (std::is_arithmetic_v<T>) {
      return T(0);
    } else {
      return T::Zero();
    }
  }

 private:
  double a_ = 0.0;
  double time_constant_s_ = 0.0;
  T y_;
};

}  // namespace vgfc
