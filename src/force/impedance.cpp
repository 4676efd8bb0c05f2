#include "force/impedance.hpp"

#include <algorithm>
#include <cmath>

namespace vgfc::force {

bool ImpedanceDesign::valid() const {
  return std::isfinite(mass_kg) && mass_kg > 0.0 && std::isfinite(damping_n_s_per_m) && damping_n_s_per_m >= 0.0 &&
         std::isfinite(stiffness_n_per_m) && stiffness_n_per_m >= 0.0;
}

ImpedanceDesign designImpedance(double contact_n_per_m, double natural_rad_s, double damping_ratio,
                                double stiffness_ratio) {
  // The contact k and the target K in series with the set-point: M z'' + D z' + (K + k) z = 0.
  ImpedanceDesign d;
  d.stiffness_n_per_m = stiffness_ratio * contact_n_per_m;
  const double total = d.stiffness_n_per_m + contact_n_per_m;
  d.mass_kg = total / (natural_rad_s * natural_rad_s);
  d.damping_n_s_per_m = 2.0 * damping_ratio * total / natural_rad_s;
  return d;
}

Mat3 matrixExponential3(const Mat3& m) {
  // Scale until the norm is at most 1/2, where 14 Taylor terms are exact to about 1e-20
  // relative, then square back.
  const double norm = m.cwiseAbs().rowwise().sum().maxCoeff();
  int squarings = 0;
  if (norm > 0.5) squarings = std::min(60, static_cast<int>(std::ceil(std::log2(norm / 0.5))));
  const Mat3 a = m / std::ldexp(1.0, squarings);
  Mat3 sum = Mat3::Identity(), term = Mat3::Identity();
  for (int k = 1; k <= 14; ++k) {
    term = term * a / static_cast<double>(k);
    sum += term;
  }
  for (int i = 0; i < squarings; ++i) sum = sum * sum;
  return sum;
}

void ImpedanceFilter::setDesign(const ImpedanceDesign& design, double period_s) {
  design_ = design;
  period_s_ = period_s;
  // x = (z, z'), x' = A x + B u with A = [0 1; -K/M -D/M], B = (0, 1/M); the augmented
  // exponential exp([[A, B], [0, 0]] h) = [[Phi, Gamma], [0, 1]] (zero-order hold).
  Mat3 aug = Mat3::Zero();
  aug(0, 1) = 1.0;
  aug(1, 0) = -design.stiffness_n_per_m / design.mass_kg;
  aug(1, 1) = -design.damping_n_s_per_m / design.mass_kg;
  aug(1, 2) = 1.0 / design.mass_kg;
  const Mat3 e = matrixExponential3(aug * period_s);
  phi_ = e.topLeftCorner<2, 2>();
  gamma_ = e.topRightCorner<2, 1>();
}

void ImpedanceFilter::reset(double z_m, double z_dot_m_s) {
  z_ = z_before_ = z_m;
  z_dot_ = z_dot_m_s;
}

void ImpedanceFilter::step(double force_error_n) {
  z_before_ = z_;
  const Vec2 x = phi_ * Vec2(z_, z_dot_) + gamma_ * force_error_n;
  z_ = x(0);
  z_dot_ = x(1);
}

void ImpedanceFilter::limitRate(double lo_m_s, double hi_m_s) {
  const double rate = (z_ - z_before_) / period_s_;
  if (rate < lo_m_s || rate > hi_m_s) z_ = z_before_ + period_s_ * std::clamp(rate, lo_m_s, hi_m_s);
  z_dot_ = std::clamp(z_dot_, lo_m_s, hi_m_s);
}

}  // namespace vgfc::force
