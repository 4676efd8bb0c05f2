// Gain design for the force loop of Figure 2.4 (docs/force-control.md), at the sample level.
//
// The loop, per tick k of period h (F_r = 0, small signals, pen in contact):
//   plant (continuous, its set-point held over the tick): robot lag x' = (s - x) / T_rob (2.45),
//       spring F = k_z x (2.46), JR3 filter channel n = n cascaded first-order stages;
//       discretised exactly (matrix exponential of the augmented system);
//   sample y_k = F_jr3(kh) + w_k (sensor noise w, white);
//   our low-pass l_k = b l_{k-1} + (1 - b) y_k;
//   force law (2.47) u_k = -K_F l_k, integrated into the set-point s_k = s_{k-1} + h u_k,
//   which the robot receives `delay_ticks` later.
// The closed loop z_{k+1} = A(K_F) z_k + G w_k is stable iff the spectral radius of A is below
// one; maxStableGain() finds the limit by bisection, analyseForceLoop() also gives the
// stationary RMS of the true force error per unit of sensor noise (a discrete Lyapunov
// equation). Design-time code: it allocates (dynamic Eigen matrices); never call it per tick.
#pragma once

#include <Eigen/Core>

namespace vgfc::force {

struct ForceLoopModel {
  double period_s = 0.004;
  double robot_lag_s = 0.1;
  double stiffness_n_per_m = 400.0;
  int jr3_filter = 2;
  double jr3_rate_hz = 8000.0;
  double lowpass_hz = 8.0;
  int delay_ticks = 0;
};

struct LoopAnalysis {
  double spectral_radius = 0.0;
  bool stable = false;
  double force_noise_gain = 0.0;     // RMS of the true force error / sensor noise sigma
  double command_noise_gain = 0.0;   // RMS of the velocity command (m/s) / sensor noise sigma (N)
  double dominant_time_constant_s = 0.0;  // -h / ln(rho): the slowest mode's decay time
};

// The closed-loop matrix of the loop above (state: plant, filter, set-point history).
Eigen::MatrixXd closedLoopMatrix(const ForceLoopModel& m, double gain_m_per_n_s);
LoopAnalysis analyseForceLoop(const ForceLoopModel& m, double gain_m_per_n_s);
// The gain at which the spectral radius reaches one (the stable range is (0, that)).
double maxStableGain(const ForceLoopModel& m);
// The design rule of docs/force-control.md: K_F = 1 / (4 k_z T_rob) (the continuous loop
// K_F k_z / (s (s T_rob + 1)) critically damped), lowered if needed until the stationary RMS of
// the true force error from sensor noise of noise_n is at most budget_n.
double chooseGain(const ForceLoopModel& m, double noise_n, double budget_n);
// The exact zero-order-hold discretisation of x' = A x + B u over h: (Phi, Gamma).
void discretiseZoh(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, double h, Eigen::MatrixXd* phi,
                   Eigen::MatrixXd* gamma);
// Matrix exponential by scaling and squaring of a Taylor series (small, well-scaled matrices).
Eigen::MatrixXd matrixExponential(const Eigen::MatrixXd& m);

}  // namespace vgfc::force
