// src/calib/online_calibration: the resection's Jacobian against finite differences, the
// sliding-window estimator against a brute-force batch solution of the same cost, its error
// against its own covariance across seeds, and the change test's false alarms and detection.
#include <gtest/gtest.h>

#include <cmath>

#include "base/units.hpp"
#include "calib/online_calibration.hpp"
#include "cell/thesis_cell.hpp"
#include "math/pose.hpp"
#include "math/rotation.hpp"
#include "support/random.hpp"

namespace vgfc::calib {
namespace {

std::array<Vec3, kOnlineMaxPoints> dots() {
  std::array<Vec3, kOnlineMaxPoints> p{};
  const auto d = cell::gripperDots();
  for (int i = 0; i < kOnlineMaxPoints; ++i) p[static_cast<std::size_t>(i)] = d[static_cast<std::size_t>(i)];
  return p;
}

// A gripper pose in the work volume the cameras see (cell/thesis_cell).
Pose workPose(test::Rng& rng) {
  const Vec3 p(rng.uniform(cell::kWorkXMin + 0.02, cell::kWorkXMax - 0.02), rng.uniform(-0.1, 0.1),
               rng.uniform(cell::kWorkZMin + 0.02, cell::kWorkZMax - 0.02));
  return cell::pointingDown(p, rng.uniform(-0.4, 0.4));
}

OnlineObservation observe(const Camera& cam, const Pose& t_c_b, const Pose& t_b_g, double sigma_px, test::Rng& rng,
                          double t_s = 0.0) {
  OnlineObservation o;
  o.t_b_g = t_b_g;
  o.t_s = t_s;
  const auto p = dots();
  for (int i = 0; i < kOnlineMaxPoints; ++i) {
    const auto s = static_cast<std::size_t>(i);
    o.uv[s] = project(cam, t_c_b * (t_b_g * p[s])) + Vec2(rng.normal(sigma_px), rng.normal(sigma_px));
    o.valid[s] = true;
  }
  return o;
}

Pose offPose(const Pose& t, double m, double rad, test::Rng& rng) {
  Vec6 d;
  d.head<3>() = rng.unitVector() * m;
  d.tail<3>() = rng.unitVector() * rad;
  return perturbLeft(t, d);
}

// The cost the estimator minimises, written out: the prior's quadratic form in
// differenceLeft(T, mean) plus the weighted squared pixel residuals.
double cost(const Camera& cam, const Pose& t, const Pose& prior_mean, const Mat6& prior_info,
            const std::vector<OnlineObservation>& obs, double w) {
  const Vec6 e = differenceLeft(t, prior_mean);
  double c = e.dot(prior_info * e);
  const auto p = dots();
  for (const auto& o : obs)
    for (int i = 0; i < kOnlineMaxPoints; ++i) {
      Vec2 r;
      resectionResidual(cam, t, o.t_b_g, p[static_cast<std::size_t>(i)], o.uv[static_cast<std::size_t>(i)], &r,
                        nullptr);
      c += w * r.squaredNorm();
    }
  return c;
}

// Brute force: Newton's method on the cost with a numerical gradient and Hessian over an
// absolute parameterisation (angle-axis of R, t), from the start, to convergence.
Pose batchSolve(const Camera& cam, const Pose& start, const Pose& prior_mean, const Mat6& prior_info,
                const std::vector<OnlineObservation>& obs, double w) {
  Vec6 x;
  x.head<3>() = angleAxisFromRotation(start.rotation());
  x.tail<3>() = start.translation();
  auto pose = [](const Vec6& v) { return makePose(rotationFromAngleAxis(v.head<3>()), v.tail<3>()); };
  auto f = [&](const Vec6& v) { return cost(cam, pose(v), prior_mean, prior_info, obs, w); };
  for (int it = 0; it < 30; ++it) {
    const double h = 1e-5;
    Vec6 g;
    Mat6 hess;
    for (int a = 0; a < 6; ++a) {
      Vec6 da = Vec6::Zero();
      da(a) = h;
      g(a) = (f(x + da) - f(x - da)) / (2 * h);
      for (int b = 0; b < 6; ++b) {
        Vec6 db = Vec6::Zero();
        db(b) = h;
        hess(a, b) = (f(x + da + db) - f(x + da - db) - f(x - da + db) + f(x - da - db)) / (4 * h * h);
      }
    }
    const Vec6 step = hess.ldlt().solve(-g);
    x += step;
    if (step.norm() < 1e-12) break;
  }
  return pose(x);
}

Mat6 priorInfo(const OnlineSettings& s) {
  Mat6 l = Mat6::Zero();
  const double im = 1.0 / (s.prior_sigma_m * s.prior_sigma_m), ir = 1.0 / (s.prior_sigma_rad * s.prior_sigma_rad);
  l.diagonal() << im, im, im, ir, ir, ir;
  return l;
}

TEST(OnlineCalibration, JacobianMatchesFiniteDifferences) {
  test::Rng rng(3);
  const StereoRig rig = cell::defaultRig();
  const auto p = dots();
  for (int trial = 0; trial < 40; ++trial) {
    const int k = trial % 2;
    const Pose t_c_b = offPose(rig.T_c_b(k), 0.02, 0.03, rng);
    const Pose t_b_g = workPose(rng);
    const Vec3& p_g = p[static_cast<std::size_t>(trial % 4)];
    const Vec2 uv(rng.uniform(0, 320), rng.uniform(0, 240));
    Vec2 r;
    Mat26 j;
    ASSERT_TRUE(resectionResidual(rig.cam[k], t_c_b, t_b_g, p_g, uv, &r, &j));
    const double h = 1e-7;
    for (int c = 0; c < 6; ++c) {
      Vec6 d = Vec6::Zero();
      d(c) = h;
      Vec2 rp, rm;
      resectionResidual(rig.cam[k], perturbLeft(t_c_b, d), t_b_g, p_g, uv, &rp, nullptr);
      resectionResidual(rig.cam[k], perturbLeft(t_c_b, -d), t_b_g, p_g, uv, &rm, nullptr);
      const Vec2 fd = (rp - rm) / (2 * h);
      EXPECT_LT((fd - j.col(c)).norm(), 1e-5 * (1.0 + fd.norm())) << "column " << c << " trial " << trial;
    }
  }
}

TEST(OnlineCalibration, PerturbationRoundTrips) {
  test::Rng rng(4);
  for (int trial = 0; trial < 50; ++trial) {
    const Pose a = rng.pose(1.0);
    Vec6 d;
    d.head<3>() = rng.box(0.1);
    d.tail<3>() = rng.unitVector() * rng.uniform(0.0, 1.0);
    const Vec6 back = differenceLeft(perturbLeft(a, d), a);
    EXPECT_LT((back - d).norm(), 1e-12);
  }
}

// While the window still holds every observation, the estimate iterated to convergence is the
// minimum of prior + observations, found apart by brute force.
TEST(OnlineCalibration, WindowMatchesBruteForceBatch) {
  const StereoRig rig = cell::defaultRig();
  for (unsigned seed = 1; seed <= 4; ++seed) {
    test::Rng rng(seed);
    const int k = static_cast<int>(seed % 2);
    const Pose truth = rig.T_c_b(k);
    OnlineSettings s;
    const Pose start = offPose(truth, 0.01, 0.01, rng);
    OnlineCameraPose est;
    est.configure(rig.cam[k], dots(), kOnlineMaxPoints, start, s);
    std::vector<OnlineObservation> obs;
    for (int n = 0; n < kOnlineWindow; ++n) {
      obs.push_back(observe(rig.cam[k], truth, workPose(rng), 0.2, rng, 0.1 * n));
      est.add(obs.back());
    }
    est.iterate(20);
    const double w = 1.0 / (s.pixel_sigma_px * s.pixel_sigma_px);
    const Pose batch = batchSolve(rig.cam[k], start, start, priorInfo(s), obs, w);
    const PoseDistance d = poseDistance(est.pose(), batch);
    EXPECT_LT(d.translation_m, 2e-5) << "seed " << seed;
    EXPECT_LT(d.rotation_rad, 2e-6) << "seed " << seed;
    // And the batch is near the truth (the data are informative).
    EXPECT_LT(poseDistance(batch, truth).translation_m, 0.005) << "seed " << seed;
  }
}

// Beyond the window the old observations live in the prior, folded at the estimate of their
// time: the estimate stays within a quarter of its own sigma of the batch over them all.
TEST(OnlineCalibration, FoldedWindowStaysNearTheBatch) {
  const StereoRig rig = cell::defaultRig();
  for (unsigned seed = 11; seed <= 13; ++seed) {
    test::Rng rng(seed);
    const Pose truth = rig.T_c1_b;
    OnlineSettings s;
    const Pose start = offPose(truth, 0.02, 0.035, rng);
    OnlineCameraPose est;
    est.configure(rig.cam[0], dots(), kOnlineMaxPoints, start, s);
    std::vector<OnlineObservation> obs;
    for (int n = 0; n < 4 * kOnlineWindow; ++n) {
      obs.push_back(observe(rig.cam[0], truth, workPose(rng), 0.2, rng, 0.1 * n));
      est.add(obs.back());
    }
    est.iterate(5);
    const double w = 1.0 / (s.pixel_sigma_px * s.pixel_sigma_px);
    const Pose batch = batchSolve(rig.cam[0], truth, start, priorInfo(s), obs, w);  // from elsewhere
    const Vec6 d = differenceLeft(est.pose(), batch);
    const Mat6 c = est.covariance();
    for (int a = 0; a < 6; ++a) EXPECT_LT(std::abs(d(a)), 0.25 * std::sqrt(c(a, a))) << "axis " << a << " seed " << seed;
  }
}

// The error against the truth is what the estimator's covariance says (normalised squared
// error over seeds near its 6 degrees of freedom), from the rough start of --calib-rough.
TEST(OnlineCalibration, ErrorMatchesCovarianceAcrossSeeds) {
  const StereoRig rig = cell::defaultRig();
  double nees = 0.0;
  const int runs = 40;
  for (int seed = 0; seed < runs; ++seed) {
    test::Rng rng(100 + static_cast<unsigned>(seed));
    const int k = seed % 2;
    const Pose truth = rig.T_c_b(k);
    OnlineSettings s;
    OnlineCameraPose est;
    est.configure(rig.cam[k], dots(), kOnlineMaxPoints, offPose(truth, 0.02, 0.035, rng), s);
    for (int n = 0; n < 3 * kOnlineWindow; ++n) est.add(observe(rig.cam[k], truth, workPose(rng), 0.3, rng, 0.1 * n));
    est.iterate(3);
    const Vec6 e = differenceLeft(est.pose(), truth);
    nees += e.dot(est.covariance().inverse() * e);
    EXPECT_EQ(est.alarms(), 0) << "seed " << seed;
  }
  nees /= runs;
  EXPECT_GT(nees, 6.0 * 0.6);
  EXPECT_LT(nees, 6.0 * 1.6);
}

// False alarms: with the rate set to 1e-2 per observation, Lorden's bound promises at least 100
// observations between alarms on average; count them over many unchanged observations.
TEST(OnlineCalibration, FalseAlarmsWithinTheStatedRate) {
  const StereoRig rig = cell::defaultRig();
  int alarms = 0, tested = 0;
  for (unsigned seed = 0; seed < 10; ++seed) {
    test::Rng rng(200 + seed);
    OnlineSettings s;
    s.false_alarm_rate = 1e-2;
    s.prior_sigma_m = 0.002;
    s.prior_sigma_rad = 0.001;
    OnlineCameraPose est;
    est.configure(rig.cam[0], dots(), kOnlineMaxPoints, rig.T_c1_b, s);
    const double sigma = 0.1 + 0.05 * seed;  // the test learns each scene's own noise
    for (int n = 0; n < 1000; ++n) est.add(observe(rig.cam[0], rig.T_c1_b, workPose(rng), sigma, rng, 0.03 * n));
    alarms += est.alarms();
    tested += 1000 - s.warmup;
    EXPECT_NEAR(std::sqrt(est.test().sigma2), sigma, 0.25 * sigma) << "seed " << seed;
  }
  EXPECT_LE(alarms, tested / 100);
}

// A camera moved by 0.5 deg and 5 mm: detected within a few observations, whatever the noise,
// and the estimate re-converges to the new pose.
TEST(OnlineCalibration, DetectsAMovedCameraAndReconverges) {
  const StereoRig rig = cell::defaultRig();
  for (unsigned seed = 0; seed < 6; ++seed) {
    test::Rng rng(300 + seed);
    OnlineSettings s;
    OnlineCameraPose est;
    est.configure(rig.cam[0], dots(), kOnlineMaxPoints, rig.T_c1_b, s);
    const double sigma = 0.1 + 0.1 * seed;
    int n = 0;
    for (; n < 200; ++n) est.add(observe(rig.cam[0], rig.T_c1_b, workPose(rng), sigma, rng, 0.03 * n));
    ASSERT_EQ(est.alarms(), 0) << "seed " << seed;
    Vec6 bump;
    bump.head<3>() = rng.unitVector() * 0.005;
    bump.tail<3>() = rng.unitVector() * 0.5 * kRadPerDeg;
    const Pose moved = perturbLeft(rig.T_c1_b, bump);
    const double t_bump = 0.03 * n;
    for (int m = 0; m < 300; ++m, ++n) est.add(observe(rig.cam[0], moved, workPose(rng), sigma, rng, 0.03 * n));
    ASSERT_GE(est.alarms(), 1) << "seed " << seed;
    EXPECT_LT(est.alarmAt() - t_bump, 0.03 * 5) << "seed " << seed;
    EXPECT_EQ(est.alarms(), 1) << "seed " << seed;
    // Within what its covariance allows (chi^2 with 6 degrees of freedom, 99.9 %).
    const Vec6 e = differenceLeft(est.pose(), moved);
    EXPECT_LT(e.dot(est.covariance().inverse() * e), 22.5) << "seed " << seed;
  }
}

}  // namespace
}  // namespace vgfc::calib
