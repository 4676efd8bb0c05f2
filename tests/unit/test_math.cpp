// src/math: rotations (2.26-2.27, App. B), SO(3) projection (2.2), twist transform (2.17),
// thesis Euler angles (Tables 3.3-3.4), the pseudo-inverse rule.
#include <gtest/gtest.h>

#include <cmath>

#include "base/heap.hpp"
#include "base/units.hpp"
#include "math/pinv.hpp"
#include "math/pose.hpp"
#include "math/rotation.hpp"
#include "support/random.hpp"

namespace vgfc {
namespace {


TEST(Rotation, SkewIsCrossProduct) {
  test::Rng rng(1);
  for (int i = 0; i < 100; ++i) {
    const Vec3 a = rng.box(2.0), b = rng.box(2.0);
    EXPECT_LT((skew(a) * b - a.cross(b)).norm(), 1e-14);
    EXPECT_LT((vee(skew(a)) - a).norm(), 1e-15);
  }
}

TEST(Rotation, AngleAxisMatchesEigenAndRoundTrips) {
  test::Rng rng(2);
  for (int i = 0; i < 2000; ++i) {
    const Vec3 axis = rng.unitVector();
    const double th = rng.uniform(0.0, M_PI);
    const Mat3 r = rotationFromAngleAxis(th * axis);
    EXPECT_LT((r - Eigen::AngleAxisd(th, axis).toRotationMatrix()).norm(), 1e-13);
    const Vec3 k = angleAxisFromRotation(r);
    EXPECT_LT((rotationFromAngleAxis(k) - r).norm(), 1e-12);
    EXPECT_NEAR(k.norm(), th, 1e-9);
  }
}

TEST(Rotation, AngleAxisStableNearZeroAndPi) {
  test::Rng rng(3);
  for (double th : {0.0, 1e-300, 1e-12, 1e-8, 1e-5, 1e-3, M_PI - 1e-3, M_PI - 1e-6, M_PI - 1e-9, M_PI}) {
    for (int i = 0; i < 50; ++i) {
      const Vec3 axis = rng.unitVector();
      const Mat3 r = Eigen::AngleAxisd(th, axis).toRotationMatrix();
      const Vec3 k = angleAxisFromRotation(r);
      ASSERT_TRUE(k.allFinite());
      // Compare as rotations (at pi, k and -k are the same rotation).
      EXPECT_LT((rotationFromAngleAxis(k) - r).norm(), 1e-9) << "theta " << th;
      EXPECT_NEAR(k.norm(), th, 1e-7) << "theta " << th;
      if (th > 1e-12 && th < M_PI - 1e-3) {
        EXPECT_LT((k - th * axis).norm(), 1e-9 * std::max(1.0, th));
      }
    }
  }
}

TEST(Rotation, BetweenTwoDirectionsIsTheSmallestRotation) {
  test::Rng rng(21);
  for (int i = 0; i < 200; ++i) {
    Vec3 a = rng.unitVector() * (0.1 + rng.uniform(0, 3));
    Vec3 b = rng.unitVector();
    if (i % 4 == 1) b = -a * 2.0 + 1e-14 * rng.unitVector();  // opposite
    if (i % 4 == 2) b = a + 1e-13 * rng.unitVector();         // the same
    const Mat3 r = rotationBetween(a, b);
    EXPECT_LT((r * r.transpose() - Mat3::Identity()).norm(), 1e-14);
    EXPECT_NEAR(r.determinant(), 1.0, 1e-14);
    EXPECT_LT((r * a.normalized() - b.normalized()).norm(), 1e-12);
    // The smallest: its angle is the angle between a and b, its axis normal to both.
    const double angle = std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0));
    EXPECT_NEAR(rotationAngle(r), angle, 1e-7);
    if (angle < 1e-6) continue;  // the same direction: no axis to speak of
    const Vec3 axis = angleAxisFromRotation(r).normalized();
    EXPECT_LT(std::abs(axis.dot(a.normalized())), 1e-6);
    EXPECT_LT(std::abs(axis.dot(b.normalized())), 1e-6);
  }
}

TEST(Rotation, SmallAngleSeriesIsContinuous) {
  const Vec3 axis = Vec3(1, 2, -0.5).normalized();
  for (double th : {0.99e-4, 1.01e-4}) {
    EXPECT_LT((rotationFromAngleAxis(th * axis) - Eigen::AngleAxisd(th, axis).toRotationMatrix()).norm(), 1e-16);
  }
}

TEST(Rotation, ProjectionToSO3IsNearestRotation) {
  test::Rng rng(4);
  for (int i = 0; i < 200; ++i) {
    const Mat3 r = rng.rotation();
    Mat3 noisy = r;
    for (int k = 0; k < 9; ++k) noisy(k / 3, k % 3) += rng.normal(0.01);
    const Mat3 p = projectToRotation(noisy);
    EXPECT_LT((p.transpose() * p - Mat3::Identity()).norm(), 1e-13);
    EXPECT_NEAR(p.determinant(), 1.0, 1e-13);
    // Brute force: no rotation near p is closer to the noisy matrix.
    const double d0 = (noisy - p).norm();
    for (int k = 0; k < 30; ++k) {
      const Mat3 q = rotationFromAngleAxis(rng.unitVector() * rng.uniform(1e-4, 1e-2)) * p;
      EXPECT_GE((noisy - q).norm(), d0 - 1e-12);
    }
  }
  // A reflection is turned into the nearest proper rotation.
  const Mat3 reflect = Eigen::Vector3d(1, 1, -1).asDiagonal();
  EXPECT_NEAR(projectToRotation(reflect).determinant(), 1.0, 1e-12);
}

TEST(Rotation, EulerRoundTripAndGimbalLock) {
  test::Rng rng(5);
  for (int i = 0; i < 1000; ++i) {
    const Vec3 a(rng.uniform(-M_PI, M_PI), rng.uniform(-M_PI / 2 + 1e-3, M_PI / 2 - 1e-3), rng.uniform(-M_PI, M_PI));
    EXPECT_LT((eulerXYZFromRotation(rotationFromEulerXYZ(a)) - a).norm(), 1e-9);
  }
  const Mat3 lock = rotationFromEulerXYZ(Vec3(0.3, M_PI / 2, -0.2));
  EXPECT_LT((rotationFromEulerXYZ(eulerXYZFromRotation(lock)) - lock).norm(), 1e-9);
}

// The thesis prints T_b^{c1} and T_{c2}^{c1} (section 3.1) and their Euler angles (Tables 3.3,
// 3.4, rows "Images 1-8"): R = Rz Ry Rx reproduces them from the printed 4-decimal matrices.
TEST(Rotation, ThesisTablesEulerConvention) {
  Mat3 r_c1_b, r_c1_c2;
  r_c1_b << -0.9996, 0.0089, 0.0286, -0.0275, 0.1107, -0.9935, -0.0120, -0.9938, -0.1104;
  r_c1_c2 << 0.9156, 0.0240, -0.4013, 0.0056, 0.9974, 0.0725, 0.4020, -0.0686, 0.9131;
  const Vec3 e1 = eulerXYZFromRotation(projectToRotation(r_c1_b)) / kRadPerDeg;
  const Vec3 e2 = eulerXYZFromRotation(projectToRotation(r_c1_c2)) / kRadPerDeg;
  EXPECT_NEAR(e1.x(), -96.3400, 0.01);
  EXPECT_NEAR(e1.y(), 0.6883, 0.01);
  EXPECT_NEAR(e1.z(), -178.4269, 0.01);
  EXPECT_NEAR(e2.x(), -4.2973, 0.01);
  EXPECT_NEAR(e2.y(), -23.7007, 0.01);
  EXPECT_NEAR(e2.z(), 0.3522, 0.01);
}

TEST(Pose, InverseAndComposeFollowAppendixB) {
  test::Rng rng(6);
  for (int i = 0; i < 200; ++i) {
    const Pose a = rng.pose(2.0), b = rng.pose(2.0);
    const Vec3 x = rng.box(1.0);
    const Pose ai = a.inverse();
    EXPECT_LT((ai.linear() - a.linear().transpose()).norm(), 1e-15);
    EXPECT_LT((ai.translation() + a.linear().transpose() * a.translation()).norm(), 1e-14);
    EXPECT_LT(((a * b) * x - a * (b * x)).norm(), 1e-13);
    EXPECT_LT(((a * b).matrix() - a.matrix() * b.matrix()).norm(), 1e-13);
  }
}

TEST(Pose, FromMatrixRejectsNonRigid) {
  Pose p;
  Mat4 m = Mat4::Identity();
  EXPECT_TRUE(poseFromMatrix(m, &p));
  m(0, 1) = 0.1;
  EXPECT_FALSE(poseFromMatrix(m, &p));
  m = Mat4::Identity();
  m(3, 0) = 1.0;
  EXPECT_FALSE(poseFromMatrix(m, &p));
  m = Mat4::Identity();
  m(0, 0) = -1.0;  // a reflection
  EXPECT_FALSE(poseFromMatrix(m, &p));
  m = Mat4::Identity();
  m(1, 3) = NAN;
  EXPECT_FALSE(poseFromMatrix(m, &p));
}

// (2.17) against a finite difference of a moving rigid body: a point fixed on the body moves,
// in frame a, with the velocity that the transformed screw gives it at a's origin.
TEST(Pose, TwistTransformMatchesMovingRigidBody) {
  test::Rng rng(7);
  for (int i = 0; i < 200; ++i) {
    const Pose t_a_b = rng.pose(2.0);
    Vec6 screw_b;  // (v, w) of the body, referred to b's origin, in b's axes
    screw_b << rng.box(0.5), rng.box(0.8);
    const Vec3 x_b = rng.box(1.0);  // a body point, in b coordinates at t = 0
    const double h = 1e-6;
    // The motion in b: x(t) = R(t w) x + t v  (a rigid motion with screw (v, w) about b's origin).
    auto position_a = [&](double t) {
      const Vec3 xb = rotationFromAngleAxis(t * screw_b.tail<3>()) * x_b + t * screw_b.head<3>();
      return Vec3(t_a_b * xb);
    };
    const Vec3 v_fd = (position_a(h) - position_a(-h)) / (2 * h);
    const Vec6 screw_a = twistTransform(t_a_b.linear(), t_a_b.translation()) * screw_b;
    const Vec3 x_a = t_a_b * x_b;
    const Vec3 v_screw = screw_a.head<3>() + screw_a.tail<3>().cross(x_a);
    EXPECT_LT((v_fd - v_screw).norm(), 1e-7);
  }
}

TEST(Pose, ScrewStepRoundTrip) {
  test::Rng rng(8);
  for (int i = 0; i < 200; ++i) {
    const Pose p = rng.pose(1.0);
    Vec6 s;
    s << rng.box(0.3), rng.box(1.0);
    const double h = 0.004;
    const Pose q = applyScrew(p, s, h);
    EXPECT_LT((screwBetween(p, q, h) - s).norm(), 1e-9);
    // The tool point moves by h v; the orientation by R_Omega(h w).
    EXPECT_LT((q.translation() - p.translation() - h * s.head<3>()).norm(), 1e-15);
  }
}

TEST(Pinv, MatchesCompleteOrthogonalDecompositionWhenWellConditioned) {
  test::Rng rng(9);
  for (int i = 0; i < 100; ++i) {
    Eigen::Matrix<double, 12, 6> a;
    for (int k = 0; k < a.size(); ++k) a.data()[k] = rng.normal();
    const Eigen::Matrix<double, 6, 12> p = pseudoInverse(a);
    const Eigen::MatrixXd ref = Eigen::MatrixXd(a).completeOrthogonalDecomposition().pseudoInverse();
    EXPECT_LT((p - ref).norm(), 1e-10);
    // Penrose conditions.
    EXPECT_LT((a * p * a - a).norm(), 1e-10);
    EXPECT_LT((p * a * p - p).norm(), 1e-10);
  }
}

// Fewer rows than columns (one point in two cameras against six degrees of freedom), in the
// bounded-dynamic type the servo uses: the A A^T path.
TEST(Pinv, WideBoundedMatchesCompleteOrthogonalDecomposition) {
  test::Rng rng(10);
  using Wide = Eigen::Matrix<double, Eigen::Dynamic, 6, Eigen::ColMajor, 32, 6>;
  for (int rows = 1; rows <= 5; ++rows) {
    for (int i = 0; i < 20; ++i) {
      Wide a(rows, 6);
      for (int k = 0; k < a.size(); ++k) a.data()[k] = rng.normal();
      PinvReport rep;
      const PinvOf<Wide> p = pseudoInverse(a, PinvPolicy{}, &rep);
      const Eigen::MatrixXd ref = Eigen::MatrixXd(a).completeOrthogonalDecomposition().pseudoInverse();
      EXPECT_LT((Eigen::MatrixXd(p) - ref).norm(), 1e-9);
      EXPECT_LT((a * p * a - a).norm(), 1e-10);
      EXPECT_EQ(rep.rank, rows);
    }
  }
}

// The tall path's fixed-size Gram solver against the bounded-dynamic one it replaced, on the
// servo's shapes (16 x C, C = 2, 3, 4, 6), well and badly conditioned, with the damping rule on:
// the same pseudo-inverse and the same report.
template <int C>
void expectFixedGramMatchesDynamic(test::Rng* rng) {
  PinvPolicy pol;
  pol.truncation = 1e-4;
  pol.damping_start = 0.05;
  pol.max_damping = 0.02;
  for (int i = 0; i < 200; ++i) {
    Eigen::Matrix<double, 16, C> a;
    for (int k = 0; k < a.size(); ++k) a.data()[k] = rng->normal();
    if (i % 2 == 1) a.col(C - 1) = a.col(0) * (1.0 + 1e-3 * rng->normal()) + 1e-3 * a.col(C - 1);  // near-singular
    PinvReport fixed_rep, dyn_rep;
    const Eigen::Matrix<double, C, C> g = a.transpose() * a;
    const Eigen::Matrix<double, C, C> fixed = detail::gramCoreFixed<C>(g, pol, &fixed_rep);
    const detail::Gram dyn = detail::gramCore(detail::Gram(g), pol, &dyn_rep);
    EXPECT_LT((Eigen::MatrixXd(fixed) - Eigen::MatrixXd(dyn)).norm(), 1e-9 * (1.0 + Eigen::MatrixXd(dyn).norm()));
    EXPECT_EQ(fixed_rep.rank, dyn_rep.rank);
    EXPECT_EQ(fixed_rep.damped, dyn_rep.damped);
    EXPECT_NEAR(fixed_rep.sigma_max, dyn_rep.sigma_max, 1e-12 * dyn_rep.sigma_max);
    EXPECT_NEAR(fixed_rep.sigma_min, dyn_rep.sigma_min, 1e-7 * dyn_rep.sigma_max);
  }
}

TEST(Pinv, FixedGramSolverMatchesTheBoundedDynamicOne) {
  test::Rng rng(11);
  expectFixedGramMatchesDynamic<2>(&rng);
  expectFixedGramMatchesDynamic<3>(&rng);
  expectFixedGramMatchesDynamic<4>(&rng);
  expectFixedGramMatchesDynamic<6>(&rng);
}

TEST(Pinv, TruncatesAndDampsByTheStatedRule) {
  // A diagonal matrix makes the rule visible singular value by singular value.
  Eigen::Matrix<double, 3, 3> a = Eigen::Vector3d(2.0, 0.05, 1e-9).asDiagonal();
  PinvReport rep;
  PinvPolicy pol;
  pol.damping_start = 0.1;
  pol.max_damping = 0.2;
  const Mat3 p = pseudoInverse(a, pol, &rep);
  EXPECT_EQ(rep.rank, 2);
  EXPECT_TRUE(rep.damped);
  EXPECT_NEAR(p(0, 0), 0.5, 1e-15);
  const double l2 = 0.04 * (1.0 - 0.25);
  EXPECT_NEAR(p(1, 1), 0.05 / (0.0025 + l2), 1e-12);
  EXPECT_EQ(p(2, 2), 0.0);
  EXPECT_GT(rep.condition, 1e8);
  // Continuity at damping_start.
  for (double s : {0.1 - 1e-9, 0.1 + 1e-9}) {
    Mat3 b = Eigen::Vector3d(2.0, s, 1.0).asDiagonal();
    EXPECT_NEAR(pseudoInverse(b, pol)(1, 1), 10.0, 1e-6);
  }
  // A zero matrix gives a zero inverse, not NaN.
  const Mat3 z = pseudoInverse(Mat3::Zero().eval(), pol, &rep);
  EXPECT_TRUE(z.allFinite());
  EXPECT_EQ(z.norm(), 0.0);
  EXPECT_EQ(rep.rank, 0);
}

TEST(Math, NoAllocation) {
  ASSERT_TRUE(heap::counting());
  test::Rng rng(10);
  const Pose a = rng.pose(1.0), b = rng.pose(1.0);
  Eigen::Matrix<double, Eigen::Dynamic, 6, 0, 16, 6> j(12, 6);
  for (int k = 0; k < j.size(); ++k) j.data()[k] = rng.normal();
  Eigen::Matrix<double, 12, 6> jf = j;
  Vec6 s;
  s << 0.1, 0.2, 0.3, 0.4, 0.5, 0.6;
  double sink = 0.0;
  Eigen::internal::set_is_malloc_allowed(false);
  heap::Probe probe;
  for (int i = 0; i < 10; ++i) {
    const Mat3 r = rotationFromAngleAxis(Vec3(0.1 * i, 0.2, 0.3));
    sink += angleAxisFromRotation(r).norm() + projectToRotation(r).trace();
    sink += eulerXYZFromRotation(r).sum() + skew(Vec3(1, 2, 3)).sum();
    sink += (a * b.inverse()).translation().sum();
    sink += twistTransform(a.linear(), a.translation()).sum();
    sink += applyScrew(a, s, 0.004).translation().sum() + screwBetween(a, b, 0.004).sum();
    PinvReport rep;
    sink += pseudoInverse(j, PinvPolicy{}, &rep).sum() + pseudoInverse(jf).sum();
  }
  EXPECT_EQ(probe.count(), 0u);
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_TRUE(std::isfinite(sink));
}

}  // namespace
}  // namespace vgfc
