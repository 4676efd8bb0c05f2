// On-line estimate of the contact stiffness k_z of (2.46), which the plane's contact rows (2.50)
// and the force law's gain need (section 2.4: it "could also be estimated on line").
//
// The spring on a plane board, F = k_z (p1 X + p2 Y + p4 - Z), is linear in (k_z, k_z p1,
// k_z p2, k_z p4). About a reference tool point r (the first touch-down):
//     F = k_z (Z_r - Z) + b1 (X - X_r) + b2 (Y - Y_r) + c,    b = k_z (p1, p2), c = F at r,
// with the measured force as the regressand (its noise causes no bias; the tool point from the
// kinematics is exact by comparison). b is a free parameter, not the plane estimate's slope
// times k_z: a slope error would enter the depth while the force control holds F constant and
// pull k_z low, so the estimator learns the slope it needs itself. k_z is what explains force
// changes that the position along the board does not: the touch-down transient and the
// controller's probe (a brief step in F_r). The prior on k_z is wide (the bounds' span), so a
// contact far from the nominal is learnt as fast as the nominal; the estimate is reported once
// its relative sigma is below use_below_relative_sigma, clamped to [min, max]; upperBound() is
// the stiffest contact it admits, which falls continuously from max as the data come in, and
// nearestAdmitted() the value nearest the nominal that it admits, which the gain uses: it moves
// away from the nominal only as far as the data demand, without a jump. No forgetting
// (a pen's stiffness does not drift); a new board (the plane's reset) forgets b and c only.
// Fixed-size, no allocation, bounded work per row.
#pragma once

#include "math/types.hpp"

namespace vgfc::force {

struct StiffnessSettings {
  double min_n_per_m = 100.0;              // the range the estimate is clamped to, and the
  double max_n_per_m = 3000.0;             //   stiffnesses the gain design must be safe for
  double prior_sigma_n_per_m = 3000.0;     // of the nominal: wide, the data decide
  double slope_prior = 0.25;               // b's prior sigma, k_z times this (a 14 deg board)
  double intercept_prior_n = 5.0;          // c's prior sigma: the force at the reference
  double use_below_relative_sigma = 0.04;  // report the estimate once it is this good
};

class StiffnessEstimator {
 public:
  explicit StiffnessEstimator(const StiffnessSettings& settings) : s_(settings) {}
  // A fresh pen and board: the nominal k_z as the prior mean.
  void reset(double nominal_n_per_m);
  // The same pen on another board (or the board moved): b and c are forgotten, k_z is kept.
  void forgetBoard();
  // A touch-down at the tool point tool_b: the reference, unless the board already has one.
  void touchDown(const Vec3& tool_b);
  // A row: the tool point (undeformed pen tip, kinematics), the contact force F, its noise.
  void addRow(const Vec3& tool_b, double force_n, double force_sigma_n);
  // The estimate once it is usable, clamped to the range, else the nominal value.
  double stiffness() const;
  bool usable() const { return relativeSigma() < s_.use_below_relative_sigma; }
  // The stiffest contact the estimate admits, k_z + n sigma within the range (the range's top
  // before any data): what the gain and the contact speed must be safe for.
  double upperBound(double n_sigma = 2.0) const;
  // The value nearest k_n_per_m that the estimate admits (within n sigma, and the range): the
  // nominal while the data allow it, then continuously the estimate as its sigma shrinks.
  double nearestAdmitted(double k_n_per_m, double n_sigma = 2.0) const;
  double estimate() const { return theta_(0); }
  double relativeSigma() const;
  long rows() const { return rows_; }
  const StiffnessSettings& settings() const { return s_; }

 private:
  void boardPrior();

  StiffnessSettings s_;
  double nominal_ = 400.0;
  bool referenced_ = false;
  Vec3 reference_ = Vec3::Zero();
  Vec4 theta_ = Vec4::Zero();   // k_z, c, b1, b2
  Mat4 p_ = Mat4::Identity();
  long rows_ = 0;
};

}  // namespace vgfc::force
