// src/force pieces in isolation: the force signal (tare, low-pass, noise estimate, checks), the
// contact detector, the laws (2.47)-(2.49), the plane estimate (2.50)-(2.51) against batch least
// squares, its gating, bounds, reset and uncertainty, the stiffness estimate, the settings check.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include <Eigen/Eigenvalues>

#include "base/heap.hpp"
#include "base/units.hpp"
#include "force/force_controller.hpp"
#include "force/force_law.hpp"
#include "force/force_signal.hpp"
#include "force/plane_estimator.hpp"
#include "force/stiffness_estimator.hpp"

namespace vgfc::force {
namespace {


struct Noise {
  explicit Noise(unsigned seed) : gen(seed) {}
  double operator()(double sigma) { return sigma * n(gen); }
  std::mt19937 gen;
  std::normal_distribution<double> n{0.0, 1.0};
};

ForceSignalSettings signalSettings() {
  ForceSignalSettings s;
  s.tare_s = 0.2;
  s.lowpass_hz = 8.0;
  return s;
}

TEST(ForceSignal, TareRemovesTheOffsetAndKeepTaringRefinesIt) {
  Noise noise(1);
  ForceSignal sig(signalSettings(), 0.004);
  const Vec3 bias(0.3, -0.1, -0.8);
  sig.startTare();
  ForceReading r;
  int n = 0;
  while (sig.taring()) {
    ASSERT_EQ(sig.update({bias + Vec3(noise(0.5), noise(0.5), noise(0.5)), false}, &r), SignalStatus::kOk);
    ++n;
  }
  EXPECT_EQ(n, 50);
  EXPECT_TRUE(sig.tared());
  EXPECT_LT((sig.offset() - bias).norm(), 4 * 0.5 / std::sqrt(50.0) * std::sqrt(3.0));
  // 2000 more free samples with the tare open: the offset error shrinks as 1 / sqrt(n).
  sig.keepTaring(true);
  for (int i = 0; i < 2000; ++i) sig.update({bias + Vec3(noise(0.5), noise(0.5), noise(0.5)), false}, &r);
  sig.keepTaring(false);
  EXPECT_LT((sig.offset() - bias).norm(), 4 * 0.5 / std::sqrt(2050.0) * std::sqrt(3.0));
  const Vec3 frozen = sig.offset();
  sig.update({bias + Vec3(0, 0, 2.0), false}, &r);
  EXPECT_EQ(sig.offset(), frozen);
  EXPECT_NEAR(r.contact_n, 2.0 + bias.z() - frozen.z(), 1e-12);
}

TEST(ForceSignal, NoiseEstimateAndLowPass) {
  Noise noise(2);
  ForceSignal sig(signalSettings(), 0.004);
  sig.startTare();
  ForceReading r;
  // A slowly varying force (0.5 Hz, 1 N) under 0.5 N noise: differences see the noise only.
  for (int i = 0; i < 5000; ++i) {
    const double f = 2.0 + std::sin(2 * M_PI * 0.5 * i * 0.004);
    sig.update({Vec3(0, 0, f + noise(0.5)), false}, &r);
  }
  EXPECT_NEAR(r.noise_sigma_n, 0.5, 0.05);
  // The low-pass is the exact lag at 8 Hz: a constant input converges, with the lag's pole.
  ForceSignal lp(signalSettings(), 0.004);
  lp.startTare();
  while (lp.taring()) lp.update({Vec3::Zero(), false}, &r);
  const double a = lagPole(lagTimeConstant(8.0), 0.004);
  lp.update({Vec3(0, 0, 1.0), false}, &r);
  EXPECT_NEAR(r.filtered_n, 1.0 - a, 1e-12);
  lp.update({Vec3(0, 0, 1.0), false}, &r);
  EXPECT_NEAR(r.filtered_n, 1.0 - a * a, 1e-12);
}

TEST(ForceSignal, BadSamplesAreFaultsThatChangeNothing) {
  ForceSignal sig(signalSettings(), 0.004);
  ForceReading r;
  sig.startTare();
  while (sig.taring()) sig.update({Vec3(0, 0, -0.8), false}, &r);
  sig.update({Vec3(0, 0, 1.2), false}, &r);
  const ForceReading before = sig.last();
  ForceReading out;
  out.contact_n = 123.0;
  const double nan = std::nan(""), inf = HUGE_VAL;
  EXPECT_EQ(sig.update({Vec3(0, nan, 0), false}, &out), SignalStatus::kNonFinite);
  EXPECT_EQ(sig.update({Vec3(inf, 0, 0), false}, &out), SignalStatus::kNonFinite);
  EXPECT_EQ(sig.update({Vec3(0, 0, 1.0), true}, &out), SignalStatus::kSaturated);
  EXPECT_EQ(sig.update({Vec3(0, 0, 20.0), false}, &out), SignalStatus::kOverLimit);
  EXPECT_EQ(sig.update({Vec3(12.0, 9.0, 0.0), false}, &out), SignalStatus::kOverLimit);  // |F| = 15.03
  EXPECT_EQ(out.contact_n, 123.0);
  EXPECT_EQ(sig.last().filtered_n, before.filtered_n);
  EXPECT_EQ(sig.last().contact_n, before.contact_n);
  EXPECT_STREQ(toString(SignalStatus::kSaturated), "force sensor saturated");
}

TEST(ContactDetector, NoFalseOnsetInNoiseAndFastOnAStep) {
  Noise noise(3);
  ContactDetector d{ContactDetectorSettings{}};
  int false_alarms = 0;
  for (int i = 0; i < 100000; ++i) {
    if (d.onset(noise(0.5), 0.5)) {
      ++false_alarms;
      d.reset();
    }
  }
  EXPECT_LE(false_alarms, 1);
  // A step to 1 N (2 sigma): detected within a dozen samples, every time.
  for (int trial = 0; trial < 200; ++trial) {
    d.reset();
    int k = 0;
    while (!d.onset(1.0 + noise(0.5), 0.5)) ++k;
    EXPECT_LE(k, 14);
  }
}

TEST(ContactDetector, LossOnlyWhenTheForceIsGone) {
  Noise noise(4);
  ContactDetector d{ContactDetectorSettings{}};
  for (int i = 0; i < 100000; ++i) ASSERT_FALSE(d.loss(2.0 + noise(0.5), 0.5, 2.0)) << i;
  // Also through a 1 N dip (stick-slip, a bump): no loss.
  d.reset();
  for (int i = 0; i < 50; ++i) EXPECT_FALSE(d.loss(1.0 + noise(0.5), 0.5, 2.0));
  for (int trial = 0; trial < 200; ++trial) {
    d.reset();
    int k = 0;
    while (!d.loss(noise(0.5), 0.5, 2.0)) ++k;
    EXPECT_LE(k, 12);
  }
}

TEST(ForceLaw, Equations247To249) {
  // (2.47) in base axes: v_z = -K_F (F_r - F), limited.
  EXPECT_DOUBLE_EQ(forceLawVelocity(2.0, 1.5, 0.01, 1.0, 1.0), -0.005);
  EXPECT_DOUBLE_EQ(forceLawVelocity(2.0, 2.5, 0.01, 1.0, 1.0), 0.005);
  EXPECT_DOUBLE_EQ(forceLawVelocity(2.0, 0.0, 0.01, 0.01, 0.02), -0.01);
  EXPECT_DOUBLE_EQ(forceLawVelocity(2.0, 10.0, 0.01, 0.01, 0.02), 0.02);
  // (2.48) and (2.49).
  const BoardPlane p{-0.0478, 0.0155, 1.237};
  const Vec2 xy(0.03, -0.01);
  EXPECT_DOUBLE_EQ(visionFeedForward(p, xy), -0.0478 * 0.03 + 0.0155 * -0.01);
  const Vec3 r = combinedLaw(-0.002, xy, p);
  EXPECT_DOUBLE_EQ(r.x(), 0.03);
  EXPECT_DOUBLE_EQ(r.y(), -0.01);
  EXPECT_DOUBLE_EQ(r.z(), -0.002 + p.p1 * 0.03 + p.p2 * -0.01);
  // With no force correction the motion stays on the plane (2.22): p . r' = 0.
  EXPECT_NEAR(p.upNormal().dot(combinedLaw(0.0, xy, p)), 0.0, 1e-17);
}

TEST(BoardPlane, GeometryHelpers) {
  const BoardPlane p{0.05, 0.0, 1.0};
  EXPECT_NEAR(p.tilt(), std::atan(0.05), 1e-15);
  EXPECT_NEAR(p.distanceAbove(Vec3(0.0, 0.0, 1.01)), 0.01 / std::hypot(1.0, 0.05), 1e-15);
  EXPECT_NEAR(slopeAngleBetween(p, BoardPlane{0.0, 0.0, 3.0}), std::atan(0.05), 1e-15);
}

TEST(PlanePrior, FromDotsIsTheLeastSquaresPlaneWithItsCovariance) {
  const BoardPlane truth{-0.0478, 0.0155, 1.237};
  const Vec2 xy[4] = {{0.8, -0.1}, {1.0, -0.1}, {1.0, 0.1}, {0.8, 0.12}};
  Vec3 exact[4];
  for (int i = 0; i < 4; ++i) exact[i] = Vec3(xy[i].x(), xy[i].y(), truth.height(xy[i].x(), xy[i].y()));
  PlanePrior prior;
  ASSERT_TRUE(planePriorFromPoints(exact, 4, 0.002, &prior));
  EXPECT_NEAR(prior.plane.p1, truth.p1, 1e-12);
  EXPECT_NEAR(prior.plane.p2, truth.p2, 1e-12);
  EXPECT_NEAR(prior.plane.p4, truth.p4, 1e-12);
  // Monte Carlo: the covariance of (p1, p2, height at the centroid) from 2 mm height noise.
  Noise noise(5);
  Mat3 cov = Mat3::Zero();
  const int runs = 20000;
  for (int k = 0; k < runs; ++k) {
    Vec3 pts[4];
    for (int i = 0; i < 4; ++i) pts[i] = exact[i] + Vec3(0, 0, noise(0.002));
    PlanePrior p;
    ASSERT_TRUE(planePriorFromPoints(pts, 4, 0.002, &p));
    const Vec3 e(p.plane.p1 - truth.p1, p.plane.p2 - truth.p2,
                 p.plane.height(prior.centre_xy.x(), prior.centre_xy.y()) -
                     truth.height(prior.centre_xy.x(), prior.centre_xy.y()));
    cov += e * e.transpose() / runs;
  }
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(cov(i, i), prior.covariance(i, i), 0.05 * prior.covariance(i, i));
  // Bad input.
  EXPECT_FALSE(planePriorFromPoints(exact, 2, 0.002, &prior));
  const Vec3 collinear[3] = {{0.8, 0, 1}, {0.9, 0, 1}, {1.0, 0, 1}};
  EXPECT_FALSE(planePriorFromPoints(collinear, 3, 0.002, &prior));
  Vec3 bad[3] = {exact[0], exact[1], Vec3(std::nan(""), 0, 0)};
  EXPECT_FALSE(planePriorFromPoints(bad, 3, 0.002, &prior));
}

PlaneEstimatorSettings plainSettings() {
  PlaneEstimatorSettings s;
  s.forgetting_time_s = 0.0;
  s.gate_sigma = 1e9;
  s.max_slope_sigma = 10.0;
  s.max_height_sigma_m = 10.0;
  s.min_slope_sigma = 1e-12;
  s.min_height_sigma_m = 1e-12;
  s.vision_correlation_s = 0.0;
  return s;
}

TEST(PlaneEstimator, EqualsBatchLeastSquaresOnBothRowTypes) {
  // RLS with no forgetting, gating or binding bounds is the batch weighted least squares with
  // the prior as a pseudo-observation: (P0^-1 + sum phi phi^T / s^2)^-1 (P0^-1 t0 + sum phi y / s^2).
  const PlaneEstimatorSettings s = plainSettings();
  PlaneEstimator est(s, 0.004);
  const Vec2 centre(0.9, 0.0);
  const PlanePrior prior = planePrior(BoardPlane{0.0, 0.0, 1.2}, centre, 0.05, 0.01);
  est.reset(prior);
  const BoardPlane truth{-0.0478, 0.0155, 1.237};
  Noise noise(6);
  Mat3 info = prior.covariance.inverse();
  Vec3 rhs = info * Vec3(0.0, 0.0, 1.2);
  const double k = 400.0, sf = 0.5;
  for (int i = 0; i < 300; ++i) {
    est.beginTick();
    const Vec3 tool(0.8 + 0.2 * i / 300.0, 0.05 * std::sin(i * 0.1), 0.0);
    const double depth = 0.005 + noise(0.0005);
    const Vec3 tool_b(tool.x(), tool.y(), truth.height(tool) - depth);
    const double f = k * depth + noise(sf);
    ASSERT_EQ(est.addContactRow(tool_b, f, k, sf), RowResult::kUsed);
    const Vec3 phi(tool_b.x() - centre.x(), tool_b.y() - centre.y(), 1.0);
    const double sigma2 = std::pow(sf / k, 2) + std::pow(s.contact_sigma_m, 2);
    info += phi * phi.transpose() / sigma2;
    rhs += phi * (tool_b.z() + f / k) / sigma2;
    // A vision screw along the board toward a dot, with noise.
    const Vec2 dir(std::cos(0.01 * i), std::sin(0.01 * i));
    Vec3 v(0.03 * dir.x(), 0.03 * dir.y(), 0.0);
    v.z() = truth.p1 * v.x() + truth.p2 * v.y() + noise(0.001);
    ASSERT_EQ(est.addVisionRow(v, 0.001), RowResult::kUsed);
    const Vec3 pv(v.x() / v.norm(), v.y() / v.norm(), 0.0);
    const double sv2 = std::pow(s.vision_sigma_rad, 2) + std::pow(0.001 / v.norm(), 2);
    info += pv * pv.transpose() / sv2;
    rhs += pv * (v.z() / v.norm()) / sv2;
  }
  const Vec3 batch = info.ldlt().solve(rhs);
  const BoardPlane e = est.plane();
  EXPECT_NEAR(e.p1, batch(0), 1e-9);
  EXPECT_NEAR(e.p2, batch(1), 1e-9);
  EXPECT_NEAR(e.height(centre.x(), centre.y()), batch(2), 1e-9);
  const Mat3 cov = info.inverse();
  EXPECT_LT((est.covariance() - cov).norm(), 1e-9 * cov.norm());
  // The thesis' parameters are the same plane: p4 = q - p1 cx - p2 cy.
  EXPECT_NEAR(e.p4, batch(2) - batch(0) * centre.x() - batch(1) * centre.y(), 1e-12);
  EXPECT_NEAR(std::sqrt(est.thesisCovariance()(2, 2)),
              std::sqrt((Vec3(-centre.x(), -centre.y(), 1.0).transpose() * cov * Vec3(-centre.x(), -centre.y(), 1.0))(0)),
              1e-12);
}

TEST(PlaneEstimator, AHeightShiftIsTheRowsRetakenWithANewStiffness) {
  // Rows at one force F taken with k1 on the first half of a line and k2 on the second carry
  // offsets F / k that differ between the halves: a tilt. Shifting the height by F (1/k2 - 1/k1)
  // when k changes gives the estimate of every row taken with k2 (the prior aside, which is
  // broad here), the controller's rule while k_z is still being learnt. Exact rows: the rows'
  // weights (their sigma F_sigma / k) then do not matter, the estimates must be the same plane.
  const PlaneEstimatorSettings s = plainSettings();
  const Vec2 centre(0.9, 0.0);
  const PlanePrior prior = planePrior(BoardPlane{0.0, 0.0, 1.2}, centre, 1.0, 1.0);
  PlaneEstimator shifted(s, 0.004), same(s, 0.004), mixed(s, 0.004);
  shifted.reset(prior);
  same.reset(prior);
  mixed.reset(prior);
  const BoardPlane truth{-0.14, 0.02, 1.34};
  const double f = 2.0, k1 = 420.0, k2 = 380.0;
  for (int i = 0; i < 600; ++i) {
    const Vec3 tool(0.8 + 0.2 * i / 600.0, 0.02 * std::sin(i * 0.05), 0.0);
    const Vec3 tool_b(tool.x(), tool.y(), truth.height(tool) - f / 390.0);
    const double k = i < 300 ? k1 : k2;
    if (i == 300) shifted.shiftHeight(f * (1.0 / k2 - 1.0 / k1));
    for (PlaneEstimator* e : {&shifted, &same, &mixed}) e->beginTick();
    shifted.addContactRow(tool_b, f, k, 0.5);
    mixed.addContactRow(tool_b, f, k, 0.5);
    same.addContactRow(tool_b, f, k2, 0.5);
  }
  EXPECT_NEAR(shifted.plane().p1, same.plane().p1, 1e-7);
  EXPECT_NEAR(shifted.plane().p2, same.plane().p2, 1e-7);
  EXPECT_NEAR(shifted.plane().height(centre.x(), centre.y()), same.plane().height(centre.x(), centre.y()), 1e-8);
  // Without the shift the step of F dk / k^2 = 0.5 mm between the halves tilts the plane.
  EXPECT_GT(std::abs(mixed.plane().p1 - same.plane().p1), 1e-3);
}

TEST(PlaneEstimator, ReportedUncertaintyMatchesTheSpreadOfTheEstimate) {
  // Monte Carlo over noise: the estimator's own sigma of the height and the slope along the
  // line is the standard deviation of its error (within sampling error).
  const BoardPlane truth{0.05, 0.0, 1.0};
  const int runs = 400;
  double sum_h = 0, sum_s = 0, pred_h = 0, pred_s = 0;
  for (int r = 0; r < runs; ++r) {
    Noise noise(100 + r);
    PlaneEstimator est(PlaneEstimatorSettings{}, 0.004);
    est.reset(planePrior(BoardPlane{0.0, 0.0, truth.p4 + truth.p1 * 0.9}, Vec2(0.9, 0.0), 0.05, 0.01));
    for (int i = 0; i < 1000; ++i) {
      est.beginTick();
      const double x = 0.8 + 0.2 * i / 1000.0;
      est.addContactRow(Vec3(x, 0.0, truth.height(x, 0.0) - 0.005), 2.0 + noise(0.5), 400.0, 0.5);
    }
    const BoardPlane e = est.plane();
    sum_h += std::pow(e.height(0.9, 0.0) - truth.height(0.9, 0.0), 2);
    sum_s += std::pow(e.p1 - truth.p1, 2);
    pred_h += est.heightSigma(0.9, 0.0) * est.heightSigma(0.9, 0.0);
    pred_s += est.covariance()(0, 0);
  }
  EXPECT_NEAR(std::sqrt(sum_h / pred_h), 1.0, 0.12);
  EXPECT_NEAR(std::sqrt(sum_s / pred_s), 1.0, 0.12);
}

TEST(PlaneEstimator, GatesOutliersAndResetsWhenTheBoardMoves) {
  const BoardPlane first{0.0, 0.0, 1.0}, second{0.03, 0.0, 1.004};
  PlaneEstimatorSettings s;
  PlaneEstimator est(s, 0.004);
  est.reset(planePrior(first, Vec2(0.9, 0.0), 0.01, 0.002));
  Noise noise(7);
  auto row = [&](const BoardPlane& b, double x, double f_noise) {
    return est.addContactRow(Vec3(x, 0.0, b.height(x, 0.0) - 0.005), 2.0 + f_noise, 400.0, 0.5);
  };
  for (int i = 0; i < 2000; ++i) {
    est.beginTick();
    row(first, 0.8 + 0.2 * (i % 500) / 500.0, noise(0.5));
  }
  // One wild sample (a 30 N spike reads as 7 cm of height) is rejected and changes nothing.
  const BoardPlane before = est.plane();
  est.beginTick();
  EXPECT_EQ(row(first, 0.9, 30.0), RowResult::kOutlier);
  EXPECT_EQ(est.plane().p4, before.p4);
  // No reset in a minute of noise on the same board.
  EXPECT_EQ(est.automaticResets(), 0);
  for (int j = 0; j < 15000; ++j) {
    est.beginTick();
    row(first, 0.8 + 0.2 * (j % 500) / 500.0, noise(0.5));
  }
  EXPECT_EQ(est.automaticResets(), 0);
  // A second board 4 mm higher (3 row sigmas: mostly inside the gate): the innovations' mean
  // drifts, the covariance resets within reset_after_s and the estimate follows.
  const long resets = est.automaticResets();
  int i = 0;
  for (; i < 5000 && est.automaticResets() == resets; ++i) {
    est.beginTick();
    row(second, 0.8 + 0.2 * (i % 500) / 500.0, noise(0.5));
  }
  EXPECT_EQ(est.automaticResets(), resets + 1);
  EXPECT_LE(i * 0.004, s.reset_after_s);
  for (int j = 0; j < 3000; ++j) {
    est.beginTick();
    row(second, 0.8 + 0.2 * (j % 500) / 500.0, noise(0.5));
  }
  const BoardPlane e = est.plane();
  EXPECT_LT(slopeAngleBetween(e, second), 0.1 * kRadPerDeg);
  EXPECT_LT(std::abs(e.height(0.9, 0.0) - second.height(0.9, 0.0)), 3e-4);
}

TEST(PlaneEstimator, AllOutliersForResetAfterAlsoReset) {
  // Without the drift test, a board 5 cm away (every row beyond the gate) resets after reset_after_s.
  PlaneEstimatorSettings s;
  s.drift_time_s = 0.0;
  PlaneEstimator est(s, 0.004);
  est.reset(planePrior(BoardPlane{0, 0, 1}, Vec2(0.9, 0.0), 0.001, 0.0005));
  int i = 0;
  for (; i < 1000 && est.automaticResets() == 0; ++i) {
    est.beginTick();
    est.addContactRow(Vec3(0.9, 0, 1.045), 2.0, 400.0, 0.5);
  }
  EXPECT_EQ(est.automaticResets(), 1);
  EXPECT_EQ(i, static_cast<int>(std::lround(s.reset_after_s / 0.004)));
  EXPECT_NEAR(est.plane().p4, 1.05, 0.002);  // the row that triggered it was taken
}

TEST(PlaneEstimator, CovarianceStaysWithinItsBounds) {
  // Forgetting with rows along x only: the y slope is never excited, and its variance must stop
  // at the bound instead of growing as lambda^-n.
  PlaneEstimatorSettings s;
  s.forgetting_time_s = 2.0;
  PlaneEstimator est(s, 0.004);
  est.reset(planePrior(BoardPlane{0, 0, 1}, Vec2(0.9, 0.0), 0.01, 0.002));
  for (int i = 0; i < 20000; ++i) {
    est.beginTick();
    est.addContactRow(Vec3(0.8 + 0.2 * (i % 500) / 500.0, 0.0, 0.995), 2.0, 400.0, 0.5);
    ASSERT_LE(est.covariance()(1, 1), s.max_slope_sigma * s.max_slope_sigma * (1 + 1e-12));
    ASSERT_GE(est.covariance()(0, 0), s.min_slope_sigma * s.min_slope_sigma * (1 - 1e-12));
  }
  EXPECT_NEAR(est.covariance()(1, 1), s.max_slope_sigma * s.max_slope_sigma, 1e-12);
  const Eigen::SelfAdjointEigenSolver<Mat3> es(est.covariance());
  EXPECT_GT(es.eigenvalues().minCoeff(), 0.0);
  EXPECT_NEAR(est.slopeSigma(), s.max_slope_sigma, 1e-6);
}

TEST(PlaneEstimator, HeldRowsEnterAsTheRowsTakenOneByOne) {
  // Rows at one tool point (X, Y) with different depths and forces: their mean as one row is
  // the same estimate and covariance as the rows one by one (the same regressor, n times; the
  // k_z known only at the end is the one both use), and an empty sum is no row.
  const BoardPlane board{-0.05, 0.03, 1.05};
  const PlanePrior prior = planePrior(BoardPlane{0.0, 0.0, 1.0}, Vec2(0.9, 0.0), 0.05, 0.01);
  PlaneEstimator one_by_one(PlaneEstimatorSettings{}, 0.004), held(PlaneEstimatorSettings{}, 0.004);
  one_by_one.reset(prior);
  held.reset(prior);
  std::mt19937 gen(3);
  std::uniform_real_distribution<double> noise(-1.0, 1.0);  // within the gate
  HeldContactRows rows;
  EXPECT_EQ(held.addHeldContactRows(rows, 400.0), RowResult::kSkipped);
  const double k = 430.0;
  for (int i = 0; i < 500; ++i) {
    const double f = 2.0 + (i % 100 < 50 ? -1.0 : 1.0);  // the probe's square wave
    const double x = 0.85, y = 0.02;
    const Vec3 tool(x, y, board.height(x, y) - f / k + 0.0005 * noise(gen));
    const double measured = f + 0.5 * noise(gen);
    ASSERT_EQ(one_by_one.addContactRow(tool, measured, k, 0.5), RowResult::kUsed);
    rows.add(tool, measured, 0.5);
  }
  EXPECT_EQ(held.addHeldContactRows(rows, k), RowResult::kUsed);
  const BoardPlane a = one_by_one.plane(), b = held.plane();
  EXPECT_NEAR(a.height(0.85, 0.02), b.height(0.85, 0.02), 1e-9);
  EXPECT_NEAR(a.height(0.85, 0.02), board.height(0.85, 0.02), 4.0 * held.heightSigma(0.85, 0.02));
  EXPECT_NEAR(a.p1, b.p1, 1e-9);
  EXPECT_NEAR(a.p2, b.p2, 1e-9);
  EXPECT_LT((one_by_one.covariance() - held.covariance()).norm(), 1e-9 * one_by_one.covariance().norm());
}

TEST(PlaneEstimator, VisionRowsNeedSpeedAndFiniteInput) {
  PlaneEstimator est(PlaneEstimatorSettings{}, 0.004);
  EXPECT_EQ(est.addVisionRow(Vec3(0.001, 0.001, 0.0)), RowResult::kSkipped);
  EXPECT_EQ(est.addVisionRow(Vec3(0.0, 0.0, 0.05)), RowResult::kSkipped);  // straight down: no direction in the board
  EXPECT_EQ(est.addVisionRow(Vec3(std::nan(""), 0.03, 0.0)), RowResult::kSkipped);
  EXPECT_EQ(est.addVisionRow(Vec3(0.03, 0.0, 0.0)), RowResult::kUsed);
  EXPECT_EQ(est.addContactRow(Vec3(0.9, 0, 1), 2.0, 0.0, 0.5), RowResult::kSkipped);
}

// The pen on a tilted board (slope -0.05, 0.03) as the controller drives it: a touch-down into
// the low half of the probe (F_r - 50 % for 1 s), its high half (F_r + 50 %, 1 s), 1 s settling
// at F_r on the dot, then a line of 20 cm at F_r; F = k (h(X, Y) - Z), 0.5 N noise, 250 Hz.
struct SpringRow {
  Vec3 tool;
  double force;
};
std::vector<SpringRow> springRows(double k_true, unsigned seed) {
  Noise noise(seed);
  const BoardPlane board{-0.05, 0.03, 1.05};
  std::vector<SpringRow> rows;
  for (int i = 0; i < 1750; ++i) {
    const double x = 0.9 + (i < 750 ? 0.0 : 0.2 * (i - 750) / 1000.0), y = -0.1 + 0.5 * (x - 0.9);
    double f = 2.0;
    if (i < 250) f = 1.0 * std::min(1.0, i / 25.0);  // the touch-down into the low half
    else if (i < 500) f = 3.0;                        // the high half
    const Vec3 tool(x, y, board.height(x, y) - f / k_true);
    rows.push_back({tool, f + noise(0.5)});
  }
  return rows;
}

TEST(StiffnessEstimator, UnbiasedOnATiltedBoardOverTheWholeRange) {
  // The same rows by batch least squares (no prior) in the thesis' form F = k (p1 X + p2 Y +
  // p4 - Z), linear in (k, k p1, k p2, k p4): the recursive estimate with its wide prior meets
  // it. The rows' own information gives k's sigma, sigma_F sqrt((A^T A)^-1)_kk: the probe is
  // what makes it small enough to use (below use_below_relative_sigma, with room for the
  // estimate's own noise in the relative sigma's denominator), and the estimate says so. What
  // the estimator claims is then tested against 100 noise draws per stiffness: each draw within
  // 4.5 of its reported sigmas (7e-6 per draw), their mean the truth within 4 sigmas of a mean,
  // the mean square of the normalised errors 1 within 3.5 of its sigmas (sqrt(2 / 100)).
  const StiffnessSettings settings;
  for (double k_true : {100.0, 400.0, 3000.0}) {
    double sum = 0.0, sum_z2 = 0.0, worst_batch = 0.0, design_sigma = 0.0;
    const int runs = 100;
    for (int r = 0; r < runs; ++r) {
      StiffnessEstimator est{settings};
      est.reset(400.0);
      const std::vector<SpringRow> rows = springRows(k_true, 300 + r);
      est.touchDown(rows.front().tool);
      Eigen::Matrix4d ata = Eigen::Matrix4d::Zero();
      Eigen::Vector4d atb = Eigen::Vector4d::Zero();
      for (const SpringRow& row : rows) {
        est.addRow(row.tool, row.force, 0.5);
        const Vec3 p = row.tool - rows.front().tool;  // centred: the columns are far from collinear
        const Eigen::Vector4d a(-p.z(), p.x(), p.y(), 1.0);
        ata += a * a.transpose();
        atb += a * row.force;
      }
      const double k_batch = ata.ldlt().solve(atb)(0);
      // The line's Y follows its X, so b2 is b1's column again: k's information is that of
      // (k, b1, c) alone (the same every draw).
      const int kept[3] = {0, 1, 3};
      Eigen::Matrix3d info;
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) info(i, j) = ata(kept[i], kept[j]);
      design_sigma = 0.5 * std::sqrt(info.inverse()(0, 0)) / k_true;
      ASSERT_LT(design_sigma * (1.0 + 5.0 * design_sigma), 0.75 * settings.use_below_relative_sigma) << k_true;
      worst_batch = std::max(worst_batch, std::abs(est.estimate() - k_batch) / k_true);
      const double sigma = est.relativeSigma() * est.estimate();
      EXPECT_NEAR(sigma, design_sigma * k_true, 0.02 * design_sigma * k_true) << k_true;  // the prior adds little
      EXPECT_TRUE(est.usable()) << k_true;
      EXPECT_LT(std::abs(est.stiffness() - k_true), 4.5 * sigma) << k_true << " draw " << r;
      sum += est.estimate();
      sum_z2 += (est.estimate() - k_true) * (est.estimate() - k_true) / (sigma * sigma);
    }
    std::printf("[force] k_z %.0f N/m: the probe's rows give a relative sigma of %.2f %% (usable below %.0f %%); over "
                "%d draws the mean %.1f N/m, the normalised errors' mean square %.2f\n",
                k_true, 100.0 * design_sigma, 100.0 * settings.use_below_relative_sigma, runs, sum / runs, sum_z2 / runs);
    EXPECT_LT(worst_batch, 0.01) << k_true;  // the prior is worth less than 1 %
    EXPECT_NEAR(sum / runs, k_true, 4.0 * design_sigma * k_true / std::sqrt(runs));
    EXPECT_NEAR(sum_z2 / runs, 1.0, 3.5 * std::sqrt(2.0 / runs)) << k_true;
  }
  StiffnessEstimator fresh{StiffnessSettings{}};
  fresh.reset(350.0);
  EXPECT_FALSE(fresh.usable());
  EXPECT_EQ(fresh.stiffness(), 350.0);  // nothing learnt: the nominal
}

TEST(StiffnessEstimator, ClampedToItsRangeAndANewBoardKeepsTheSpring) {
  StiffnessEstimator est{StiffnessSettings{}};
  est.reset(400.0);
  for (const SpringRow& row : springRows(5000.0, 9)) est.addRow(row.tool, row.force, 0.5);
  EXPECT_GT(est.estimate(), 4500.0);
  EXPECT_EQ(est.stiffness(), 3000.0);
  // Another board 1 cm lower: b and c are new, k_z is kept and goes on from there.
  est.reset(400.0);
  for (const SpringRow& row : springRows(800.0, 10)) est.addRow(row.tool, row.force, 0.5);
  const double before = est.estimate();
  est.forgetBoard();
  EXPECT_EQ(est.estimate(), before);
  EXPECT_TRUE(est.usable());
  for (const SpringRow& row : springRows(800.0, 11)) est.addRow(row.tool - Vec3(0, 0, 0.01), row.force, 0.5);
  EXPECT_NEAR(est.estimate(), 800.0, 40.0);
}

TEST(ForceSettings, DefaultsPassAndABadValueIsNamed) {
  const char* key = nullptr;
  EXPECT_TRUE(checkForceSettings(ForceSettings{}, &key));
  ForceSettings s;
  s.approach_speed_m_s = 0.001;  // slower than the contact speed
  EXPECT_FALSE(checkForceSettings(s, &key));
  EXPECT_STREQ(key, "approach_speed_m_s >= contact_speed_m_s");
  s = ForceSettings{};
  s.signal.jr3_filter = 7;
  EXPECT_FALSE(checkForceSettings(s, &key));
  EXPECT_STREQ(key, "signal.jr3_filter 0..6");
  s = ForceSettings{};
  s.gain_m_per_n_s = std::nan("");
  EXPECT_FALSE(checkForceSettings(s, &key));
  EXPECT_STREQ(key, "gain_m_per_n_s > 0");
}

TEST(ForceAllocation, SignalAndEstimatorStepsAllocateNothing) {
  ForceSignal sig(signalSettings(), 0.004);
  PlaneEstimator est(PlaneEstimatorSettings{}, 0.004);
  StiffnessEstimator k{StiffnessSettings{}};
  k.reset(400.0);
  k.touchDown(Vec3(0.9, 0, 1));
  sig.startTare();
  ForceReading r;
  heap::Probe probe;
  for (int i = 0; i < 1000; ++i) {
    sig.update({Vec3(0, 0, 0.01 * i), false}, &r);
    est.beginTick();
    est.addContactRow(Vec3(0.9 + 1e-4 * i, 0, 0.995), r.contact_n, k.stiffness(), 0.5);
    est.addVisionRow(Vec3(0.03, 0.001, 0.0), 0.001);
    k.addRow(Vec3(0.9, 0, 0.995), r.contact_n, 0.5);
  }
  EXPECT_EQ(probe.count(), 0u);
}

}  // namespace
}  // namespace vgfc::force
