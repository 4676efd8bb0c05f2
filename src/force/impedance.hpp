// Impedance control in admittance form for the position-controlled arm (the thesis' section 5.2,
// "use impedance control in combination with visual servoing"; docs/force-control.md).
//
// Along the board's normal the pen's set-point leaves the reference path (the vision's
// trajectory on the estimated board, F_r / k_z below its surface, carried by the feed-forward
// (2.48)) by z, the deviation that a target impedance gives the force error:
//     M z'' + D z' + K z = F - F_r.
// The arm is position-controlled (2.45), so the admittance runs in the controller and its z is
// what the set-point follows; on a spring contact k (2.46) with the reference at the depth of
// F_r the deviation and the force error meet at z = 0, F = F_r.
//
// Design (designImpedance): the contact in series with the target closes the loop
// M z'' + D z' + (K + k) z = 0 (the arm's lag aside), so for a natural frequency w_n and a
// damping ratio zeta: K = ratio k, M = (K + k) / w_n^2, D = 2 zeta (K + k) / w_n.
//
// Discretisation: zero-order hold, exact. The force sample is held over the tick (as the gain
// design's plant and the arm's set-point are), so x_{k+1} = Phi x_k + Gamma u_k with
// (Phi, Gamma) from the matrix exponential of the augmented system [[A, B], [0, 0]] h reproduces
// the continuous response to a held input at every sample, whatever w_n h is: the damping the
// design states holds at 15 Hz as at 250 Hz, where Tustin's map would warp the frequency by
// tan(w h / 2) / (w h / 2) and not be exact for a held input. Fixed-size, no allocation:
// setDesign may run in the loop (a 3 x 3 exponential, bounded work).
#pragma once

#include "math/types.hpp"

namespace vgfc::force {

struct ImpedanceDesign {
  double mass_kg = 0.0;          // M
  double damping_n_s_per_m = 0.0;  // D
  double stiffness_n_per_m = 0.0;  // K (0: a mass and a damper, integral force control)
  bool valid() const;
};

struct ImpedanceSettings {
  double damping_ratio = 1.0;          // zeta of M s^2 + D s + (K + k)
  double bandwidth_lag_fraction = 0.4; // w_n = this / T_rob: 4 rad/s (0.64 Hz) at T_rob = 0.1 s,
                                       //   slow enough for the arm's lag (docs/force-control.md)
  double stiffness_ratio = 1.0;        // K = this times the contact's k_z
};

// M, D, K for contact stiffness k (N/m), natural frequency w_n (rad/s) and damping ratio zeta.
ImpedanceDesign designImpedance(double contact_n_per_m, double natural_rad_s, double damping_ratio,
                                double stiffness_ratio);

// exp(m) for a 3 x 3 matrix: scaling and squaring of a Taylor series (bounded work, no heap).
Mat3 matrixExponential3(const Mat3& m);

// The target impedance's state (z, z') driven by u = F - F_r, held over each period.
class ImpedanceFilter {
 public:
  ImpedanceFilter() = default;
  // A new design at the period h: the state is kept (a change of k_z moves the poles, not z).
  void setDesign(const ImpedanceDesign& design, double period_s);
  void reset(double z_m, double z_dot_m_s);
  // One period with u held: the state at its end.
  void step(double force_error_n);
  // The deviation z moved by dz (the reference moved by -dz), its rate kept.
  void shift(double dz_m) { z_ += dz_m; }
  // Limits z' (and what the last step added to z) to [lo, hi]: the arm's speed limits.
  void limitRate(double lo_m_s, double hi_m_s);
  double z() const { return z_; }
  double zDot() const { return z_dot_; }
  // The mean rate of z over the last step: the set-point's velocity along the normal.
  double rate() const { return period_s_ > 0.0 ? (z_ - z_before_) / period_s_ : 0.0; }
  const ImpedanceDesign& design() const { return design_; }
  const Mat2& phi() const { return phi_; }
  const Vec2& gamma() const { return gamma_; }

 private:
  ImpedanceDesign design_;
  double period_s_ = 0.0;
  Mat2 phi_ = Mat2::Identity();
  Vec2 gamma_ = Vec2::Zero();
  double z_ = 0.0, z_dot_ = 0.0;
  double z_before_ = 0.0;  // z at the start of the last step
};

}  // namespace vgfc::force
