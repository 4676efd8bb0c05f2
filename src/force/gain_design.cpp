#include "force/gain_design.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "force/force_signal.hpp"
#include "math/filters.hpp"

namespace vgfc::force {

using Eigen::MatrixXd;

MatrixXd matrixExponential(const MatrixXd& m) {
  // Scale so that |M / 2^s| <= 1/2, sum 20 Taylor terms (error below 1e-20 relative), square s times.
  const double norm = m.cwiseAbs().rowwise().sum().maxCoeff();
  int squarings = 0;
  if (norm > 0.5) squarings = static_cast<int>(std::ceil(std::log2(norm / 0.5)));
  const MatrixXd a = m / std::ldexp(1.0, squarings);
  MatrixXd term = MatrixXd::Identity(m.rows(), m.cols());
  MatrixXd sum = term;
  for (int k = 1; k <= 20; ++k) {
    term = term * a / k;
    sum += term;
  }
  for (int i = 0; i < squarings; ++i) sum = sum * sum;
  return sum;
}

void discretiseZoh(const MatrixXd& a, const MatrixXd& b, double h, MatrixXd* phi, MatrixXd* gamma) {
  const int n = static_cast<int>(a.rows()), m = static_cast<int>(b.cols());
  MatrixXd aug = MatrixXd::Zero(n + m, n + m);
  aug.topLeftCorner(n, n) = a * h;
  aug.topRightCorner(n, m) = b * h;
  const MatrixXd e = matrixExponential(aug);
  *phi = e.topLeftCorner(n, n);
  *gamma = e.topRightCorner(n, m);
}

namespace {

struct Plant {
  MatrixXd phi, gamma;  // np x np, np x 1
  Eigen::RowVectorXd c; // measured force
  int np = 0;
};

Plant plant(const ForceLoopModel& m) {
  const int stages = std::clamp(m.jr3_filter, 0, kJr3MaxFilter);
  const int np = 1 + stages;
  MatrixXd a = MatrixXd::Zero(np, np), b = MatrixXd::Zero(np, 1);
  a(0, 0) = -1.0 / m.robot_lag_s;
  b(0, 0) = 1.0 / m.robot_lag_s;
  for (int k = 1; k <= stages; ++k) {
    const double tau = lagTimeConstant(jr3StageCutoffHz(k, m.jr3_rate_hz));
    a(k, k) = -1.0 / tau;
    a(k, k - 1) = (k == 1 ? m.stiffness_n_per_m : 1.0) / tau;
  }
  Plant p;
  p.np = np;
  discretiseZoh(a, b, m.period_s, &p.phi, &p.gamma);
  p.c = Eigen::RowVectorXd::Zero(np);
  if (stages == 0) {
    p.c(0) = m.stiffness_n_per_m;
  } else {
    p.c(stages) = 1.0;
  }
  return p;
}

// State z_k = [p_k (np), l_{k-1}, s_{k-1}, ..., s_{k-nb}], nb = max(delay, 1). Fills A and the
// noise input G of z_{k+1} = A z_k + G w_k.
void closedLoop(const ForceLoopModel& m, double gain, MatrixXd* a_out, MatrixXd* g_out, int* np_out) {
  const Plant p = plant(m);
  const int np = p.np;
  const int d = std::max(m.delay_ticks, 0);
  const int nb = std::max(d, 1);
  const int n = np + 1 + nb;
  const int il = np, is = np + 1;  // index of l_{k-1} and s_{k-1}
  const double b = lagPole(lagTimeConstant(m.lowpass_hz), m.period_s);
  const double h = m.period_s;

  // l_k = b l_{k-1} + (1 - b) (C p_k + w_k), as a row over z_k and a noise coefficient.
  Eigen::RowVectorXd l_row = Eigen::RowVectorXd::Zero(n);
  l_row.head(np) = (1.0 - b) * p.c;
  l_row(il) = b;
  const double l_w = 1.0 - b;
  // s_k = s_{k-1} - h K l_k.
  Eigen::RowVectorXd s_row = -h * gain * l_row;
  s_row(is) += 1.0;
  const double s_w = -h * gain * l_w;
  // The set-point applied over the tick: a_k = s_{k-d}.
  Eigen::RowVectorXd a_row = Eigen::RowVectorXd::Zero(n);
  double a_w = 0.0;
  if (d == 0) {
    a_row = s_row;
    a_w = s_w;
  } else {
    a_row(is + d - 1) = 1.0;
  }

  MatrixXd a = MatrixXd::Zero(n, n);
  MatrixXd g = MatrixXd::Zero(n, 1);
  a.topLeftCorner(np, np) = p.phi;
  a.topRows(np) += p.gamma * a_row;
  g.topRows(np) = p.gamma * a_w;
  a.row(il) = l_row;
  g(il, 0) = l_w;
  a.row(is) = s_row;
  g(is, 0) = s_w;
  for (int j = 1; j < nb; ++j) a(is + j, is + j - 1) = 1.0;  // shift the set-point history
  *a_out = a;
  *g_out = g;
  *np_out = np;
}

double spectralRadius(const MatrixXd& a) {
  const Eigen::EigenSolver<MatrixXd> es(a, false);
  return es.eigenvalues().cwiseAbs().maxCoeff();
}

}  // namespace

MatrixXd closedLoopMatrix(const ForceLoopModel& m, double gain_m_per_n_s) {
  MatrixXd a, g;
  int np = 0;
  closedLoop(m, gain_m_per_n_s, &a, &g, &np);
  return a;
}

LoopAnalysis analyseForceLoop(const ForceLoopModel& m, double gain_m_per_n_s) {
  MatrixXd a, g;
  int np = 0;
  closedLoop(m, gain_m_per_n_s, &a, &g, &np);
  LoopAnalysis r;
  r.spectral_radius = spectralRadius(a);
  r.stable = r.spectral_radius < 1.0;
  if (!r.stable) return r;
  r.dominant_time_constant_s = r.spectral_radius > 0.0 ? -m.period_s / std::log(r.spectral_radius) : 0.0;
  // Stationary covariance X = A X A^T + G G^T by doubling (Smith): X = sum_j A^j G G^T A^jT.
  MatrixXd x = g * g.transpose();
  MatrixXd ak = a;
  for (int i = 0; i < 64; ++i) {
    const MatrixXd next = x + ak * x * ak.transpose();
    ak = ak * ak;
    const bool done = (next - x).norm() <= 1e-15 * next.norm();
    x = next;
    if (done) break;
  }
  r.force_noise_gain = m.stiffness_n_per_m * std::sqrt(std::max(0.0, x(0, 0)));
  // The command u_k = -K l_k, l_k = (row np of A) z_k + (1 - b) w_k with w_k independent of z_k.
  const double b = lagPole(lagTimeConstant(m.lowpass_hz), m.period_s);
  const Eigen::RowVectorXd l_row = a.row(np);
  const double var_l = (l_row * x * l_row.transpose())(0, 0) + (1.0 - b) * (1.0 - b);
  r.command_noise_gain = gain_m_per_n_s * std::sqrt(std::max(0.0, var_l));
  return r;
}

double maxStableGain(const ForceLoopModel& m) {
  // Bracket from a gain that is surely stable (closed-loop bandwidth 1e-3 / h) upward.
  double lo = 1e-3 / (m.stiffness_n_per_m * m.period_s);
  if (!analyseForceLoop(m, lo).stable) return 0.0;
  double hi = lo;
  for (int i = 0; i < 80 && analyseForceLoop(m, hi).stable; ++i) hi *= 2.0;
  for (int i = 0; i < 60; ++i) {
    const double mid = 0.5 * (lo + hi);
    (analyseForceLoop(m, mid).stable ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

double chooseGain(const ForceLoopModel& m, double noise_n, double budget_n) {
  const double critical = 1.0 / (4.0 * m.stiffness_n_per_m * m.robot_lag_s);
  auto noise = [&](double k) {
    const LoopAnalysis a = analyseForceLoop(m, k);
    return a.stable ? noise_n * a.force_noise_gain : HUGE_VAL;
  };
  if (noise(critical) <= budget_n) return critical;
  // The noise grows with the gain: bisect on it below the critical gain.
  double lo = 0.0, hi = critical;
  for (int i = 0; i < 60; ++i) {
    const double mid = 0.5 * (lo + hi);
    (noise(mid) <= budget_n ? lo : hi) = mid;
  }
  return lo;
}

}  // namespace vgfc::force
