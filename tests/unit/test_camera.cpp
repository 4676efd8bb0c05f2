// src/camera: the pinhole model (App. A), its derivative, the stereo rig and the stereo error
// analysis of 2.40-2.44 (checked against section 3.3's worst case and a Monte Carlo).
#include <gtest/gtest.h>

#include <Eigen/SVD>
#include <cmath>

#include "base/heap.hpp"
#include "camera/pinhole.hpp"
#include "camera/stereo.hpp"
#include "support/random.hpp"

namespace vgfc {
namespace {

Camera thesisCamera1() {
  Camera c;
  c.K = intrinsicMatrix(816.5573, 854.2631, -1.2822, 78.2626, 96.6541);
  return c;
}

TEST(Pinhole, ProjectsThroughKWithSkew) {
  const Camera c = thesisCamera1();
  const Vec3 x(0.1, -0.2, 2.0);
  const Vec2 uv = project(c, x);
  const Vec3 h = c.K * x;
  EXPECT_NEAR(uv.x(), h.x() / h.z(), 1e-12);
  EXPECT_NEAR(uv.y(), h.y() / h.z(), 1e-12);
}

TEST(Pinhole, JacobianMatchesFiniteDifferences) {
  test::Rng rng(11);
  for (int i = 0; i < 200; ++i) {
    Camera c = thesisCamera1();
    if (i % 2) {
      c.k1 = rng.uniform(-0.3, 0.3);
      c.k2 = rng.uniform(-0.1, 0.1);
    }
    if (i % 4 == 3) {  // the full plumb_bob model
      c.p1 = rng.uniform(-0.01, 0.01);
      c.p2 = rng.uniform(-0.01, 0.01);
      c.k3 = rng.uniform(-0.05, 0.05);
    }
    const Vec3 x(rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), rng.uniform(1.0, 3.0));
    const Mat23 j = projectionJacobian(c, x);
    Mat23 fd;
    const double h = 1e-6;
    for (int k = 0; k < 3; ++k) {
      Vec3 dx = Vec3::Zero();
      dx(k) = h;
      fd.col(k) = (project(c, x + dx) - project(c, x - dx)) / (2 * h);
    }
    EXPECT_LT((j - fd).norm() / j.norm(), 1e-7);
  }
}

TEST(Pinhole, NormaliseInvertsProjection) {
  test::Rng rng(12);
  for (int i = 0; i < 200; ++i) {
    Camera c = thesisCamera1();
    c.k1 = rng.uniform(-0.2, 0.2);
    c.k2 = rng.uniform(-0.05, 0.05);
    if (i % 2) {
      c.p1 = rng.uniform(-0.005, 0.005);
      c.p2 = rng.uniform(-0.005, 0.005);
      c.k3 = rng.uniform(-0.02, 0.02);
    }
    const Vec3 x(rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3), rng.uniform(1.0, 3.0));
    const Vec2 xn = normalise(c, project(c, x));
    EXPECT_LT((xn - Vec2(x.x() / x.z(), x.y() / x.z())).norm(), 1e-10);
    EXPECT_LT((pixelRay(c, project(c, x)) - x.normalized()).norm(), 1e-10);
  }
}

// The strong barrel distortion of OpenCV's stereo samples (k1 -0.29, k2 0.11, r up to 0.7 in
// the image corners) is inverted to 1e-10 too.
TEST(Pinhole, NormaliseInvertsStrongBarrelDistortion) {
  Camera c;
  c.K = intrinsicMatrix(533.1, 533.5, 0.0, 342.4, 233.2);
  c.k1 = -0.2914, c.k2 = 0.1085, c.p1 = 0.0012, c.p2 = -0.0001;
  for (double u = 0; u <= 640; u += 40)
    for (double v = 0; v <= 480; v += 40) {
      const Vec2 xn = normalise(c, Vec2(u, v));
      EXPECT_LT((project(c, Vec3(xn.x(), xn.y(), 1.0)) - Vec2(u, v)).norm(), 1e-8) << u << " " << v;
    }
}

TEST(Stereo, CameraTwoPoseFollowsEquation28) {
  test::Rng rng(13);
  StereoRig rig;
  rig.T_c1_b = rng.pose(2.0);
  rig.T_c1_c2 = rng.pose(1.0);
  const Vec3 xb = rng.box(1.0);
  // (2.8): camera 2 sees (T_c2^c1)^{-1} T_b^c1 X.
  EXPECT_LT((rig.T_c_b(1) * xb - rig.T_c1_c2.inverse() * (rig.T_c1_b * xb)).norm(), 1e-13);
  EXPECT_LT((rig.T_c_b(0) * xb - rig.T_c1_b * xb).norm(), 1e-15);
}

// Section 3.3: b = 0.7 m, (X, Y, Z) = (0, 0, 2.0) m, f = 850, du = 1.0 px. The thesis quotes
// the worst case as "Delta X = 3 mm and Delta Z = 14 mm"; (2.44) gives 2.35 mm and 13.4 mm, which
// it rounds up.
TEST(StereoError, ReproducesSection33WorstCase) {
  const StereoWorstCase w = stereoWorstCase(850.0, 0.7, Vec3(0, 0, 2.0), 1.0);
  EXPECT_NEAR(w.dx_m, 2.4e-3, 0.1e-3);
  EXPECT_NEAR(w.dz_m, 13.5e-3, 0.2e-3);
  EXPECT_LE(w.dx_m, 3e-3);
  EXPECT_LE(w.dz_m, 14e-3);
  // The approximations of (2.44) at that corner.
  const StereoError e = stereoError({850.0, 0.7, Vec3(0, 0, 2.0), -1.0, 1.0, 0.0});
  EXPECT_NEAR(e.dz_approx_m, 2.0 / (850.0 * 0.7) * 4.0, 1e-15);
  EXPECT_NEAR(e.exact_m.z(), e.dz_approx_m, 0.02 * e.dz_approx_m);
  const StereoError s = stereoError({850.0, 0.7, Vec3(0, 0, 2.0), 1.0, 1.0, 0.0});
  EXPECT_NEAR(s.exact_m.x(), s.dx_approx_m, 1e-9);
}

TEST(StereoError, ExactSolutionReprojectsToTheErroneousImages) {
  test::Rng rng(14);
  for (int i = 0; i < 100; ++i) {
    const StereoErrorCase c{rng.uniform(500, 1000), rng.uniform(0.3, 1.0),
                            Vec3(rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3), rng.uniform(1, 3)),
                            rng.normal(), rng.normal(), rng.normal()};
    const Vec3 p = c.point_m + stereoError(c).exact_m;
    const double b = c.baseline_m, f = c.f_px;
    EXPECT_NEAR(f * (p.x() + b / 2) / p.z(), f * (c.point_m.x() + b / 2) / c.point_m.z() + c.du1_px, 1e-9);
    EXPECT_NEAR(f * (p.x() - b / 2) / p.z(), f * (c.point_m.x() - b / 2) / c.point_m.z() + c.du2_px, 1e-9);
    EXPECT_NEAR(f * p.y() / p.z(), f * c.point_m.y() / c.point_m.z() + c.dv_px, 1e-9);
  }
}

// Linear (DLT) triangulation from two 3x4 projection matrices: an independent computation.
Vec3 triangulateDlt(const Eigen::Matrix<double, 3, 4>& p1, const Eigen::Matrix<double, 3, 4>& p2,
                    const Vec2& x1, const Vec2& x2) {
  Eigen::Matrix4d a;
  a.row(0) = x1.x() * p1.row(2) - p1.row(0);
  a.row(1) = x1.y() * p1.row(2) - p1.row(1);
  a.row(2) = x2.x() * p2.row(2) - p2.row(0);
  a.row(3) = x2.y() * p2.row(2) - p2.row(1);
  Eigen::JacobiSVD<Eigen::Matrix4d> svd(a, Eigen::ComputeFullV);
  const Vec4 h = svd.matrixV().col(3);
  return h.head<3>() / h(3);
}

TEST(StereoError, AgreesWithMonteCarloTriangulation) {
  const double f = 850.0, b = 0.7, z = 2.0, sigma = 0.5;
  Eigen::Matrix<double, 3, 4> p1, p2;
  p1 << f, 0, 0, f * b / 2, 0, f, 0, 0, 0, 0, 1, 0;
  p2 << f, 0, 0, -f * b / 2, 0, f, 0, 0, 0, 0, 1, 0;
  const Vec3 x(0.05, -0.03, z);
  auto proj = [&](const Eigen::Matrix<double, 3, 4>& p) {
    const Vec3 h = p * x.homogeneous();
    return Vec2(h.x() / h.z(), h.y() / h.z());
  };
  test::Rng rng(15);
  const int n = 20000;
  Vec3 sum = Vec3::Zero(), sum2 = Vec3::Zero();
  for (int i = 0; i < n; ++i) {
    // The analysis' assumption: a common v error (epipolar), independent u errors.
    const double dv = rng.normal(sigma);
    const Vec2 x1 = proj(p1) + Vec2(rng.normal(sigma), dv);
    const Vec2 x2 = proj(p2) + Vec2(rng.normal(sigma), dv);
    const Vec3 d = triangulateDlt(p1, p2, x1, x2) - x;
    sum += d;
    sum2 += d.cwiseProduct(d);
  }
  const Vec3 sd = (sum2 / n - (sum / n).cwiseProduct(sum / n)).cwiseSqrt();
  const Vec3 analytic = stereoErrorStd(f, b, z, sigma);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(sd(k), analytic(k), 0.05 * analytic(k)) << "axis " << k;
}

TEST(Camera, NoAllocation) {
  Camera c = thesisCamera1();
  c.k1 = 0.1;
  StereoRig rig;
  double sink = 0;
  heap::Probe probe;
  for (int i = 0; i < 10; ++i) {
    const Vec3 x(0.1 * i, 0.2, 2.0);
    sink += project(c, x).sum() + projectionJacobian(c, x).sum() + normalise(c, Vec2(100, 50)).sum();
    sink += rig.projectBase(1, x).sum();
    sink += stereoError({850, 0.7, x, 1, -1, 0.5}).exact_m.sum();
  }
  EXPECT_EQ(probe.count(), 0u);
  EXPECT_TRUE(std::isfinite(sink));
}

}  // namespace
}  // namespace vgfc
