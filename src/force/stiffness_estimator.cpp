#include "force/stiffness_estimator.hpp"

#include <algorithm>
#include <cmath>

namespace vgfc::force {

void StiffnessEstimator::reset(double nominal_n_per_m) {
  nominal_ = nominal_n_per_m;
  theta_ = Vec4(nominal_n_per_m, 0.0, 0.0, 0.0);
  p_.setZero();
  p_(0, 0) = s_.prior_sigma_n_per_m * s_.prior_sigma_n_per_m;
  rows_ = 0;
  boardPrior();
}

void StiffnessEstimator::boardPrior() {
  referenced_ = false;
  // b = k_z times the slope: its prior spans the stiffest contact on a steep board.
  const double sb = s_.slope_prior * s_.max_n_per_m;
  // k_z's marginal is kept; the new board's b and c are independent of it.
  const double pkk = p_(0, 0);
  theta_.tail<3>().setZero();
  p_.setZero();
  p_(0, 0) = pkk;
  p_(1, 1) = s_.intercept_prior_n * s_.intercept_prior_n;
  p_(2, 2) = p_(3, 3) = sb * sb;
}

void StiffnessEstimator::forgetBoard() { boardPrior(); }

void StiffnessEstimator::touchDown(const Vec3& tool_b) {
  if (referenced_ || !tool_b.allFinite()) return;
  reference_ = tool_b;
  referenced_ = true;
}

void StiffnessEstimator::addRow(const Vec3& tool_b, double force_n, double force_sigma_n) {
  if (!tool_b.allFinite() || !std::isfinite(force_n)) return;
  if (!referenced_) touchDown(tool_b);
  // (2.46) about the reference: F = k_z (Z_r - Z) + c + b . (XY - XY_r).
  const Vec4 phi(reference_.z() - tool_b.z(), 1.0, tool_b.x() - reference_.x(), tool_b.y() - reference_.y());
  const double sigma = std::max(force_sigma_n, 0.01);
  const Vec4 pphi = p_ * phi;
  const double s = phi.dot(pphi) + sigma * sigma;
  const Vec4 k = pphi / s;
  theta_ += k * (force_n - phi.dot(theta_));
  p_ -= k * pphi.transpose();
  p_ = 0.5 * (p_ + p_.transpose());
  ++rows_;
}

double StiffnessEstimator::relativeSigma() const {
  return theta_(0) > 0.0 ? std::sqrt(std::max(0.0, p_(0, 0))) / theta_(0) : HUGE_VAL;
}

double StiffnessEstimator::upperBound(double n_sigma) const {
  const double k = theta_(0) + n_sigma * std::sqrt(std::max(0.0, p_(0, 0)));
  return std::isfinite(k) ? std::clamp(k, s_.min_n_per_m, s_.max_n_per_m) : s_.max_n_per_m;
}

double StiffnessEstimator::nearestAdmitted(double k_n_per_m, double n_sigma) const {
  const double spread = n_sigma * std::sqrt(std::max(0.0, p_(0, 0)));
  const double k = std::clamp(k_n_per_m, theta_(0) - spread, theta_(0) + spread);
  return std::isfinite(k) ? std::clamp(k, s_.min_n_per_m, s_.max_n_per_m) : k_n_per_m;
}

double StiffnessEstimator::stiffness() const {
  if (!usable()) return nominal_;
  return std::clamp(theta_(0), s_.min_n_per_m, s_.max_n_per_m);
}

}  // namespace vgfc::force
