// src/robot: IRB 2000 forward kinematics (against a product of exponentials built from the
// zero pose), the closed-form inverse with every configuration (FK -> IK round trips), the
// errors for unreachable and invalid targets, the Jacobian against finite differences of the
// screw motion model of math/pose.hpp, the singularity measure, the drive convention, the
// work area with the tool pointing down, and no allocation.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "base/heap.hpp"
#include "base/units.hpp"
#include "hal/common/drive_convention.hpp"
#include "math/pose.hpp"
#include "math/rotation.hpp"
#include "robot/irb2000.hpp"
#include "support/random.hpp"

namespace vgfc {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The test's own statement of the body keep-out of Irb2000Geometry.
bool inBody(const Irb2000Geometry& g, const Vec3& p) {
  return p.z() < 0.0 || (p.z() < g.d1_m && std::hypot(p.x(), p.y()) < g.column_radius_m);
}

Joints randomJoints(test::Rng& rng, const JointLimits& l) {
  Joints q;
  for (int i = 0; i < 6; ++i) q(i) = rng.uniform(l.min_rad(i) + 1e-6, l.max_rad(i) - 1e-6);
  return q;
}

// Random joints within the limits whose tool centre point and wrist centre are outside the body.
Joints randomReachableJoints(test::Rng& rng, const Irb2000& robot) {
  for (;;) {
    const Joints q = randomJoints(rng, robot.limits());
    if (!inBody(robot.geometry(), robot.forward(q).translation()) &&
        !inBody(robot.geometry(), robot.wristCentre(q))) {
      return q;
    }
  }
}

double wrappedDifference(double a, double b) { return std::remainder(a - b, 2.0 * M_PI); }

double rotationError(const Pose& a, const Pose& b) { return rotationAngle(a.linear().transpose() * b.linear()); }

// A pose as the product of exponentials of the joint screws at q = 0 (axes and points read off
// the documented zero pose), an FK independent of Irb2000::forward.
Pose productOfExponentials(const Irb2000Geometry& g, const Joints& q) {
  const Vec3 w0(g.a1_m + g.d4_m, 0.0, g.d1_m + g.a2_m + g.a3_m);  // wrist centre at q = 0
  const Vec3 axis[6] = {Vec3::UnitZ(), Vec3::UnitY(), Vec3::UnitY(), Vec3::UnitX(), Vec3::UnitY(), Vec3::UnitX()};
  const Vec3 point[6] = {Vec3::Zero(), Vec3(g.a1_m, 0, g.d1_m), Vec3(g.a1_m, 0, g.d1_m + g.a2_m), w0, w0, w0};
  Pose t = Pose::Identity();
  for (int i = 0; i < 6; ++i) {
    const Mat3 r = rotationFromAngleAxis(q(i) * axis[i]);
    t = t * makePose(r, point[i] - r * point[i]);
  }
  // At q = 0 the flange's z (the tool axis) is base x, its y base y.
  Mat3 r_flange0;
  r_flange0 << 0, 0, 1, 0, 1, 0, -1, 0, 0;
  return t * makePose(r_flange0, w0 + Vec3(g.d6_m, 0, 0)) * g.T_flange_g;
}

// The gripper pointing straight down (z_g = -z_b), turned by yaw about the vertical.
Mat3 toolDown(double yaw) { return rotationFromAngleAxis(Vec3(0, 0, yaw)) * rotationFromAngleAxis(Vec3(M_PI, 0, 0)); }

TEST(Irb2000, LimitsAreTheDataSheet) {
  const JointLimits l = irb2000Limits();
  const double max_deg[6] = {180, 100, 60, 200, 120, 200};
  const double speed_deg[6] = {150, 150, 150, 360, 360, 450};
  for (int i = 0; i < 6; ++i) {
    EXPECT_NEAR(l.max_rad(i) / kRadPerDeg, max_deg[i], 1e-12);
    EXPECT_NEAR(l.min_rad(i) / kRadPerDeg, -max_deg[i], 1e-12);
    EXPECT_NEAR(l.max_speed_rad_s(i) / kRadPerDeg, speed_deg[i], 1e-12);
  }
}

TEST(Irb2000, ZeroPoseAndSignsAreTheDocumentedOnes) {
  const Irb2000 robot;
  const Irb2000Geometry& g = robot.geometry();
  Joints q = Joints::Zero();
  // q = 0: upper arm up, forearm and tool along base x.
  Pose t = robot.forward(q);
  EXPECT_LT((robot.wristCentre(q) - Vec3(0.85, 0, 1.615)).norm(), 1e-15);
  EXPECT_LT((t.translation() - Vec3(0.85 + 0.15 + kDefaultToolLength_m, 0, 1.615)).norm(), 1e-15);
  EXPECT_LT((t.linear().col(2) - Vec3::UnitX()).norm(), 1e-15);
  EXPECT_LT((t.linear().col(1) - Vec3::UnitY()).norm(), 1e-15);
  // q1 = +90 deg turns the arm to base +y.
  q << 90 * kRadPerDeg, 0, 0, 0, 0, 0;
  EXPECT_LT((robot.wristCentre(q) - Vec3(0, 0.85, 1.615)).norm(), 1e-15);
  // q2 = +90 deg lays the upper arm forward; the forearm then points down.
  q << 0, 90 * kRadPerDeg, 0, 0, 0, 0;
  EXPECT_LT((robot.wristCentre(q) - Vec3(g.a2_m + g.a3_m, 0, g.d1_m - g.d4_m)).norm(), 1e-15);
  // q3 = +90 deg points the forearm down.
  q << 0, 0, 90 * kRadPerDeg, 0, 0, 0;
  EXPECT_LT((robot.wristCentre(q) - Vec3(g.a3_m, 0, g.d1_m + g.a2_m - g.d4_m)).norm(), 1e-15);
  // q5 = +90 deg points the tool straight down; q4 = +90 then q5 = +90 points it to base +y.
  q << 0, 0, 0, 0, 90 * kRadPerDeg, 0;
  EXPECT_LT((robot.forward(q).linear().col(2) + Vec3::UnitZ()).norm(), 1e-15);
  q << 0, 0, 0, 90 * kRadPerDeg, 90 * kRadPerDeg, 0;
  EXPECT_LT((robot.forward(q).linear().col(2) - Vec3::UnitY()).norm(), 1e-15);
  // q6 turns the gripper about its own z, which stays put.
  q << 0, 0, 0, 0, 0, 90 * kRadPerDeg;
  EXPECT_LT((robot.forward(q).linear().col(1) - Vec3::UnitZ()).norm(), 1e-15);
}

TEST(Irb2000, ForwardMatchesProductOfExponentials) {
  test::Rng rng(201);
  Irb2000Geometry g;
  g.a1_m = 0.1;  // also exercise the shoulder offset
  g.T_flange_g = makePose(rng.rotation(), Vec3(0.01, -0.02, 0.2));
  for (const Irb2000Geometry& geometry : {Irb2000Geometry{}, g}) {
    const Irb2000 robot(geometry);
    for (int i = 0; i < 500; ++i) {
      const Joints q = randomJoints(rng, robot.limits());
      const Pose a = robot.forward(q), b = productOfExponentials(geometry, q);
      EXPECT_LT((a.translation() - b.translation()).norm(), 1e-14);
      EXPECT_LT(rotationError(a, b), 1e-14);
      // The wrist centre is d6 behind the flange along the tool axis.
      const Pose flange = a * geometry.T_flange_g.inverse();
      EXPECT_LT((robot.wristCentre(q) - (flange.translation() - geometry.d6_m * flange.linear().col(2))).norm(), 1e-14);
    }
  }
}

void roundTrip(const Irb2000& robot, int n, unsigned seed) {
  test::Rng rng(seed);
  const JointLimits& l = robot.limits();
  int solutions = 0, outside = 0;
  double max_pos = 0.0, max_rot = 0.0;
  for (int i = 0; i < n; ++i) {
    const Joints q = randomReachableJoints(rng, robot);
    const Pose t = robot.forward(q);
    IkSolutions sols;
    ASSERT_EQ(robot.inverseAll(t, &sols), IkStatus::kOk) << q.transpose();
    ASSERT_GE(sols.size(), 1);
    ASSERT_LE(sols.size(), 8);
    solutions += sols.size();
    int same_config = -1;
    int config_seen = 0;
    for (int k = 0; k < sols.size(); ++k) {
      const Pose tk = robot.forward(sols[k].q);
      max_pos = std::max(max_pos, (tk.translation() - t.translation()).norm());
      max_rot = std::max(max_rot, rotationError(tk, t));
      EXPECT_LT((tk.translation() - t.translation()).norm(), 1e-9) << sols[k].q.transpose();
      EXPECT_LT(rotationError(tk, t), 1e-9) << sols[k].q.transpose();
      bool really_within = sols[k].q.allFinite();
      for (int j = 0; j < 6; ++j) really_within = really_within && sols[k].q(j) >= l.min_rad(j) && sols[k].q(j) <= l.max_rad(j);
      EXPECT_EQ(sols[k].within_limits, really_within);
      if (!sols[k].within_limits) ++outside;
      // Every configuration appears once, and the joints are in the configuration they claim.
      const int bit = 1 << sols[k].config.index();
      EXPECT_EQ(config_seen & bit, 0);
      config_seen |= bit;
      EXPECT_EQ(robot.configuration(sols[k].q), sols[k].config) << sols[k].q.transpose();
      if (sols[k].config == robot.configuration(q)) same_config = k;
    }
    ASSERT_GE(same_config, 0);
    ASSERT_TRUE(sols[same_config].within_limits);
    for (int j = 0; j < 6; ++j) EXPECT_NEAR(wrappedDifference(sols[same_config].q(j), q(j)), 0.0, 1e-7);
    // Started near the generating joints, inverse() returns them.
    Joints q_near = q;
    for (int j = 0; j < 6; ++j) q_near(j) += rng.uniform(-0.02, 0.02);
    Joints q_out;
    ASSERT_EQ(robot.inverse(t, q_near, &q_out), IkStatus::kOk);
    EXPECT_LT((q_out - q).cwiseAbs().maxCoeff(), 1e-7) << q.transpose() << "\n" << q_out.transpose();
  }
  std::printf("%d poses: %d solutions (%d outside the limits); max error %.2e m, %.2e rad\n", n, solutions,
              outside, max_pos, max_rot);
  // The arm has 8 solutions for most poses, some outside the limits.
  EXPECT_GT(solutions, 7 * n);
  EXPECT_GT(outside, n);
}

TEST(Irb2000, ForwardInverseRoundTrip10000) { roundTrip(Irb2000(), 10000, 202); }

// inverse() abandons a branch once its first joints are already farther from q_near than the
// nearest solution so far; it must still return exactly the brute-force nearest of inverseAll()
// within the limits, and the same status: for q_near near the generating joints (the servo's
// case), anywhere in the joint space, and near the wrist, elbow and shoulder singularities.
TEST(Irb2000, InverseIsTheNearestOfAllSolutions) {
  const Irb2000 robot;
  test::Rng rng(303);
  int compared = 0;
  for (int i = 0; i < 20000; ++i) {
    Joints q = randomReachableJoints(rng, robot);
    if (i % 8 == 1) q(4) = rng.uniform(-1e-3, 1e-3);                    // the wrist singularity
    if (i % 8 == 2) q(2) = std::atan2(robot.geometry().a3_m, robot.geometry().d4_m) + rng.uniform(-1e-3, 1e-3);  // elbow
    const Pose t = robot.forward(q);
    Joints q_near = q;
    const double spread = i % 3 == 0 ? 0.01 : i % 3 == 1 ? 0.5 : 3.0;
    for (int j = 0; j < 6; ++j) q_near(j) += rng.uniform(-spread, spread);
    if (i % 4 == 3) q_near = randomJoints(rng, robot.limits());
    IkSolutions sols;
    const IkStatus all = robot.inverseAll(t, &sols, q_near);
    Joints q_out = Joints::Constant(7.0);
    const IkStatus one = robot.inverse(t, q_near, &q_out);
    ASSERT_EQ(one, all) << q.transpose();
    if (all != IkStatus::kOk) continue;
    double best = HUGE_VAL;
    Joints q_best;
    for (int k = 0; k < sols.size(); ++k) {
      if (!sols[k].within_limits) continue;
      const double d = robot.jointDistance(sols[k].q, q_near);
      if (d < best) {
        best = d;
        q_best = sols[k].q;
      }
    }
    EXPECT_NEAR(robot.jointDistance(q_out, q_near), best, 1e-12) << q.transpose();
    EXPECT_LT((q_out - q_best).cwiseAbs().maxCoeff(), 1e-12) << q.transpose() << "\n" << q_out.transpose();
    ++compared;
  }
  EXPECT_GT(compared, 19000);
}

TEST(Irb2000, ForwardInverseRoundTripWithShoulderOffsetAndTool) {
  test::Rng rng(203);
  Irb2000Geometry g;
  g.a1_m = 0.15;
  g.T_flange_g = makePose(rotationFromAngleAxis(Vec3(0.2, -0.1, 0.4)), Vec3(0.02, 0.01, 0.18));
  roundTrip(Irb2000(g), 2000, 204);
}

TEST(Irb2000, UnreachableAndInvalidTargetsReturnErrors) {
  const Irb2000 robot;
  const Irb2000Geometry& g = robot.geometry();
  test::Rng rng(205);
  const Joints q_near = Joints::Constant(0.1);
  const Joints untouched = Joints::Constant(42.0);
  const double reach = g.a2_m + std::hypot(g.a3_m, g.d4_m);
  int n = 0;
  const auto expect_error = [&](const Pose& t, IkStatus expected) {
    IkSolutions sols;
    EXPECT_EQ(robot.inverseAll(t, &sols, q_near), expected);
    EXPECT_EQ(sols.size(), 0);
    Joints q_out = untouched;
    EXPECT_EQ(robot.inverse(t, q_near, &q_out), expected);
    EXPECT_EQ(q_out, untouched);  // nothing half-written
    ++n;
  };
  // Beyond reach: the wrist centre farther from the shoulder than the stretched arm.
  for (int i = 0; i < 400; ++i) {
    Vec3 dir = rng.unitVector();
    dir.z() = std::abs(dir.z());
    const Vec3 w = Vec3(0, 0, g.d1_m) + rng.uniform(reach + 1e-6, 3.0) * dir;
    const Mat3 r_b_f = rng.rotation();
    expect_error(makePose(r_b_f, w + g.d6_m * r_b_f.col(2)) * g.T_flange_g, IkStatus::kUnreachable);
  }
  // Inside the base column, or below the mounting plane.
  for (int i = 0; i < 300; ++i) {
    const double r = rng.uniform(0.0, g.column_radius_m - 1e-6), a = rng.uniform(-M_PI, M_PI);
    const double z = i % 3 == 0 ? rng.uniform(-1.0, -1e-6) : rng.uniform(0.0, g.d1_m - 1e-6);
    expect_error(makePose(rng.rotation(), Vec3(r * std::cos(a), r * std::sin(a), z)), IkStatus::kUnreachable);
  }
  // Non-finite or non-rigid.
  for (int i = 0; i < 300; ++i) {
    Pose t = robot.forward(randomReachableJoints(rng, robot));
    switch (i % 6) {
      case 0: t.matrix()(rng.integer(0, 2), rng.integer(0, 3)) = kNaN; break;
      case 1: t.matrix()(rng.integer(0, 2), rng.integer(0, 3)) = (i % 12 ? 1 : -1) * HUGE_VAL; break;
      case 2: t.linear() *= rng.uniform(1.001, 2.0); break;                           // scaled
      case 3: t.linear().col(0) *= -1.0; break;                                        // mirrored
      case 4: t.linear()(rng.integer(0, 2), rng.integer(0, 2)) += 1e-6; break;         // sheared
      case 5: t.matrix()(3, rng.integer(0, 3)) += 0.5; break;                          // projective row
    }
    expect_error(t, IkStatus::kInvalidInput);
  }
  EXPECT_EQ(n, 1000);
  // A non-finite q_near is invalid too.
  Joints bad_near = q_near;
  bad_near(3) = kNaN;
  Joints q_out = untouched;
  EXPECT_EQ(robot.inverse(robot.forward(Joints::Zero()), bad_near, &q_out), IkStatus::kInvalidInput);
  EXPECT_EQ(q_out, untouched);
}

TEST(Irb2000, PoseWhoseSolutionsAreAllOutsideTheLimits) {
  const Irb2000 robot;
  Joints q;
  q << 0.3, 0.0, -75 * kRadPerDeg, 0.2, 30 * kRadPerDeg, 0.1;  // forearm raised beyond J3's -60 deg
  const Pose t = robot.forward(q);
  IkSolutions sols;
  ASSERT_EQ(robot.inverseAll(t, &sols), IkStatus::kOutsideLimits);
  EXPECT_EQ(sols.size(), 8);
  for (int k = 0; k < sols.size(); ++k) {
    EXPECT_FALSE(sols[k].within_limits);
    EXPECT_LT((robot.forward(sols[k].q).translation() - t.translation()).norm(), 1e-9);
  }
  Joints q_out = Joints::Zero();
  EXPECT_EQ(robot.inverse(t, q, &q_out), IkStatus::kOutsideLimits);
  EXPECT_EQ(q_out, Joints::Zero());
}

TEST(Irb2000, InverseWrapsJoints4And6NearTheCurrentJoints) {
  const Irb2000 robot;
  Joints q;
  q << 0.2, 0.3, 0.1, 190 * kRadPerDeg, 50 * kRadPerDeg, -195 * kRadPerDeg;  // beyond +-180: both wrapped forms fit
  const Pose t = robot.forward(q);
  Joints q_out;
  ASSERT_EQ(robot.inverse(t, q, &q_out), IkStatus::kOk);
  EXPECT_LT((q_out - q).cwiseAbs().maxCoeff(), 1e-9);
  Joints q_wrapped = q;
  q_wrapped(3) -= 2 * M_PI;
  q_wrapped(5) += 2 * M_PI;
  ASSERT_EQ(robot.inverse(t, q_wrapped, &q_out), IkStatus::kOk);
  EXPECT_LT((q_out - q_wrapped).cwiseAbs().maxCoeff(), 1e-9);
  // A q_near far outside the limits still gets the representative within them.
  Joints q_far = q;
  q_far(3) += 6 * M_PI;
  ASSERT_EQ(robot.inverse(t, q_far, &q_out), IkStatus::kOk);
  EXPECT_TRUE(robot.withinLimits(q_out));
  EXPECT_LT(rotationError(robot.forward(q_out), t), 1e-9);
}

TEST(Irb2000, WristSingularityKeepsQ4AndPutsTheRestIntoQ6) {
  const Irb2000 robot;
  Joints q;
  q << 0.1, 0.4, 0.2, 0.5, 0.0, -0.3;
  const Pose t = robot.forward(q);
  for (double q4_near : {-1.0, 0.0, 0.7}) {
    Joints q_near = q;
    q_near(3) = q4_near;
    Joints q_out;
    ASSERT_EQ(robot.inverse(t, q_near, &q_out), IkStatus::kOk);
    EXPECT_NEAR(q_out(3), q4_near, 1e-12);
    EXPECT_NEAR(q_out(4), 0.0, 1e-12);
    EXPECT_NEAR(q_out(3) + q_out(5), q(3) + q(5), 1e-9);
    EXPECT_LT((robot.forward(q_out).translation() - t.translation()).norm(), 1e-12);
    EXPECT_LT(rotationError(robot.forward(q_out), t), 1e-12);
  }
}

// The joints 2 and 3 that put the wrist centre on the joint 1 axis (a1 = 0), from the arm-plane
// geometry: rho_w = (a2 - dd sin g) sin q2 + dd cos g cos q2 = 0, g = q3 - atan2(a3, d4).
Joints shoulderSingular(const Irb2000Geometry& geo, double q3) {
  const double dd = std::hypot(geo.a3_m, geo.d4_m), gm = q3 - std::atan2(geo.a3_m, geo.d4_m);
  Joints q;
  q << 0.4, std::atan2(-dd * std::cos(gm), geo.a2_m - dd * std::sin(gm)), q3, 0.3, 0.8, -0.2;
  return q;
}

TEST(Irb2000, ShoulderSingularityKeepsQ1) {
  const Irb2000 robot;
  const Joints q = shoulderSingular(robot.geometry(), 30 * kRadPerDeg);
  ASSERT_LT(robot.wristCentre(q).head<2>().norm(), 1e-12);
  ASSERT_TRUE(robot.withinLimits(q));
  const Pose t = robot.forward(q);
  for (double q1_near : {-0.5, 0.4, 1.0}) {
    Joints q_near = q;
    q_near(0) = q1_near;
    Joints q_out;
    ASSERT_EQ(robot.inverse(t, q_near, &q_out), IkStatus::kOk);
    EXPECT_NEAR(q_out(0), q1_near, 1e-12);
    EXPECT_LT((robot.forward(q_out).translation() - t.translation()).norm(), 1e-9);
    EXPECT_LT(rotationError(robot.forward(q_out), t), 1e-9);
  }
}

TEST(Irb2000, JacobianMatchesFiniteDifferencesOfTheScrewMotion) {
  test::Rng rng(206);
  Irb2000Geometry g;
  g.a1_m = 0.1;
  g.T_flange_g = makePose(rotationFromAngleAxis(Vec3(0.1, 0.3, -0.2)), Vec3(0.03, -0.01, 0.2));
  for (const Irb2000Geometry& geometry : {Irb2000Geometry{}, g}) {
    const Irb2000 robot(geometry);
    for (int i = 0; i < 300; ++i) {
      const Joints q = randomJoints(rng, robot.limits());
      const Mat6 j = robot.jacobian(q);
      const double h = 1e-5;
      for (int k = 0; k < 6; ++k) {
        Joints dq = Joints::Zero();
        dq(k) = h;
        // Central difference of the screw that applyScrew() integrates (math/pose.hpp).
        const Vec6 fd = screwBetween(robot.forward(q - dq), robot.forward(q + dq), 2 * h);
        EXPECT_LT((j.col(k) - fd).norm() / j.col(k).norm(), 1e-6) << "joint " << k + 1;
      }
      // One sample of the screw J q_dot lands where the joints move to (to first order).
      const Joints q_dot = Joints::Random();
      const double dt = 1e-6;
      const Pose a = applyScrew(robot.forward(q), j * q_dot, dt), b = robot.forward(q + dt * q_dot);
      EXPECT_LT((a.translation() - b.translation()).norm(), 1e-10);
      EXPECT_LT(rotationError(a, b), 1e-10);
    }
  }
}

double scaledSigmaMinByEigenvalues(const Mat6& j) {
  Mat6 js = j;
  js.bottomRows<3>() *= kSingularityLength_m;
  const Eigen::SelfAdjointEigenSolver<Mat6> eig(js.transpose() * js, Eigen::EigenvaluesOnly);
  return std::sqrt(std::max(0.0, eig.eigenvalues()(0)));
}

TEST(Irb2000, SingularityMeasureIsTheSmallestScaledSingularValue) {
  const Irb2000 robot;
  test::Rng rng(207);
  for (int i = 0; i < 200; ++i) {
    const Joints q = randomJoints(rng, robot.limits());
    const double m = robot.singularityMeasure(q);
    const double oracle = scaledSigmaMinByEigenvalues(robot.jacobian(q));
    EXPECT_NEAR(m, oracle, 1e-6 * std::max(1.0, oracle));
    // Turning the whole arm about joint 1 changes nothing.
    Joints q_turned = q;
    q_turned(0) = rng.uniform(-M_PI, M_PI);
    EXPECT_NEAR(robot.singularityMeasure(q_turned), m, 1e-9);
  }
}

// At a singularity the measure is zero, it grows linearly away from it, and det J changes sign
// across it (the determinant by LU, independent of the SVD). `joint` moves off the singularity.
// Returns false (and checks nothing) where q is also near another singularity.
bool expectSingularAt(const Irb2000& robot, const Joints& q, int joint, const char* what) {
  Joints q_off = q;
  q_off(joint) += 0.3;
  if (robot.singularityMeasure(q_off) < 0.03) return false;
  EXPECT_LT(robot.singularityMeasure(q), 1e-10) << what;
  EXPECT_LT(std::abs(robot.jacobian(q).determinant()), 1e-12) << what;
  const double d = 1e-4;
  Joints qa = q, qb = q, qc = q;
  qa(joint) += d;
  qb(joint) += 2 * d;
  qc(joint) -= d;
  const double ma = robot.singularityMeasure(qa), mb = robot.singularityMeasure(qb);
  EXPECT_GT(ma, 1e-7) << what;
  EXPECT_NEAR(mb / ma, 2.0, 0.02) << what;
  EXPECT_LT(robot.jacobian(qa).determinant() * robot.jacobian(qc).determinant(), 0.0) << what;
  return true;
}

TEST(Irb2000, SingularityMeasureVanishesAtTheWristElbowAndShoulderSingularities) {
  const Irb2000 robot;
  const Irb2000Geometry& g = robot.geometry();
  test::Rng rng(208);
  int tested[3] = {0, 0, 0};
  for (int i = 0; i < 20; ++i) {
    Joints q = randomReachableJoints(rng, robot);
    q(4) = 0.0;  // wrist: joints 4 and 6 aligned
    tested[0] += expectSingularAt(robot, q, 4, "wrist");
    q = randomReachableJoints(rng, robot);
    q(2) = std::atan2(g.a3_m, g.d4_m) - M_PI / 2;  // elbow: the arm stretched (beyond J3's limit)
    EXPECT_NEAR((robot.wristCentre(q) - Vec3(0, 0, g.d1_m)).norm(), g.a2_m + std::hypot(g.a3_m, g.d4_m), 1e-12);
    tested[1] += expectSingularAt(robot, q, 2, "elbow");
    q = shoulderSingular(g, rng.uniform(-50 * kRadPerDeg, 50 * kRadPerDeg));
    q(0) = rng.uniform(-3.0, 3.0);
    q(4) = rng.uniform(0.3, 1.5);
    ASSERT_LT(robot.wristCentre(q).head<2>().norm(), 1e-12);
    tested[2] += expectSingularAt(robot, q, 1, "shoulder");
  }
  for (int n : tested) EXPECT_GE(n, 15);
}

TEST(Irb2000, WorkAreaWithTheToolDownIsComfortable) {
  // The drawing and grasping area: tool centre point 0.8-1.3 m in front, 0.9-1.3 m high,
  // +-0.3 m to the side, tool straight down at any yaw, in the working configuration (front,
  // elbow up, wrist not flipped). Printed per (X, Z) over Y and yaw: the smallest singularity
  // measure, the smallest distance of joints 1, 2, 3, 5 to a limit and which joint that is
  // (joints 4 and 6 wrap and stay at least 20 deg inside their +-200 deg).
  const Irb2000 robot;
  const JointLimits& l = robot.limits();
  std::printf("tool down, working configuration: min singularity measure (m) / min joint margin (deg) joint\n");
  std::printf("  Z \\ X");
  for (int ix = 0; ix <= 5; ++ix) std::printf("        %.1f       ", 0.8 + 0.1 * ix);
  std::printf("\n");
  double area_measure = HUGE_VAL, area_margin = HUGE_VAL;
  for (int iz = 0; iz <= 4; ++iz) {
    const double z = 0.9 + 0.1 * iz;
    std::printf("  %.1f  ", z);
    for (int ix = 0; ix <= 5; ++ix) {
      const double x = 0.8 + 0.1 * ix;
      double measure = HUGE_VAL, margin = HUGE_VAL;
      int limiting = 0;
      bool reachable = true;
      for (int iy = -2; iy <= 2; ++iy) {
        for (int iyaw = -6; iyaw < 6; ++iyaw) {
          const Pose t = makePose(toolDown(iyaw * 30 * kRadPerDeg), Vec3(x, 0.15 * iy, z));
          IkSolutions sols;
          robot.inverseAll(t, &sols);
          int k = 0;
          while (k < sols.size() && sols[k].config.index() != 0) ++k;
          if (k == sols.size() || !sols[k].within_limits) {
            reachable = false;
            continue;
          }
          const Joints& q = sols[k].q;
          measure = std::min(measure, robot.singularityMeasure(q));
          for (int j : {0, 1, 2, 4}) {
            const double mj = std::min(q(j) - l.min_rad(j), l.max_rad(j) - q(j));
            if (mj < margin) {
              margin = mj;
              limiting = j + 1;
            }
          }
          EXPECT_GE(std::min(q(3) - l.min_rad(3), l.max_rad(3) - q(3)), 20 * kRadPerDeg - 1e-9);
          EXPECT_GE(std::min(q(5) - l.min_rad(5), l.max_rad(5) - q(5)), 20 * kRadPerDeg - 1e-9);
        }
      }
      if (reachable) {
        std::printf("  %.3f / %4.1f J%d ", measure, margin / kRadPerDeg, limiting);
      } else {
        std::printf("    unreachable    ");
      }
      // The comfortable part: X 0.8-1.2 m, Z 0.9-1.2 m.
      if (x <= 1.2 + 1e-9 && z <= 1.2 + 1e-9) {
        EXPECT_TRUE(reachable) << x << " " << z;
        area_measure = std::min(area_measure, measure);
        area_margin = std::min(area_margin, margin);
      }
    }
    std::printf("\n");
  }
  std::printf("X 0.8-1.2 m, Z 0.9-1.2 m: min measure %.3f m, min joint margin %.1f deg\n", area_measure,
              area_margin / kRadPerDeg);
  EXPECT_GT(area_measure, 0.2);
  EXPECT_GT(area_margin, 20 * kRadPerDeg);
  Joints q_stretched = Joints::Zero();
  q_stretched(2) = l.min_rad(2);
  std::printf("wrist centre reach from the shoulder at J3's limit: %.3f m; wrist centre to tool centre point %.3f m\n",
              (robot.wristCentre(q_stretched) - Vec3(0, 0, robot.geometry().d1_m)).norm(),
              (robot.forward(q_stretched).translation() - robot.wristCentre(q_stretched)).norm());
}

TEST(Irb2000, ThesisWhiteboardIsReachableWithTheToolDown) {
  // The board Z = -0.0478 X + 0.0155 Y + 1.237 (section 3.4), X 0.8-1.3 m, Y +-0.3 m.
  const Irb2000 robot;
  double measure = HUGE_VAL, margin = HUGE_VAL;
  int limiting = 0;
  for (int ix = 0; ix <= 10; ++ix) {
    for (int iy = -6; iy <= 6; ++iy) {
      const double x = 0.8 + 0.05 * ix, y = 0.05 * iy;
      const Pose t = makePose(toolDown(0.0), Vec3(x, y, -0.0478 * x + 0.0155 * y + 1.237));
      Joints q;
      Joints q_near;
      q_near << 0, 30 * kRadPerDeg, 0, 0, 60 * kRadPerDeg, 0;
      ASSERT_EQ(robot.inverse(t, q_near, &q), IkStatus::kOk) << x << " " << y;
      EXPECT_EQ(robot.configuration(q).index(), 0);
      measure = std::min(measure, robot.singularityMeasure(q));
      for (int j : {0, 1, 2, 4}) {
        const double mj = std::min(q(j) - robot.limits().min_rad(j), robot.limits().max_rad(j) - q(j));
        if (mj < margin) {
          margin = mj;
          limiting = j + 1;
        }
      }
    }
  }
  std::printf("thesis board, X 0.8-1.3 m, Y +-0.3 m: min measure %.3f m, min joint margin %.1f deg (J%d)\n",
              measure, margin / kRadPerDeg, limiting);
  EXPECT_GT(measure, 0.05);
  EXPECT_GT(margin, 1 * kRadPerDeg);
}

TEST(DriveConvention, RoundTripsAndCouplingOneIsTheForearmAngle) {
  test::Rng rng(209);
  const Irb2000 robot;
  for (double coupling : {0.0, 1.0, -1.0, 0.5}) {
    const hal::DriveConvention dc{coupling};
    for (int i = 0; i < 1000; ++i) {
      const Joints q = randomJoints(rng, robot.limits());
      const Joints d = dc.toDrive(q);
      for (int j : {0, 1, 3, 4, 5}) EXPECT_EQ(d(j), q(j));
      EXPECT_EQ(d(2), q(2) + coupling * q(1));
      // Exact up to the rounding of the sum (half an ulp of |q3| + |coupling q2|).
      const double ulp = std::numeric_limits<double>::epsilon() * (std::abs(q(2)) + std::abs(coupling * q(1)));
      EXPECT_LE((dc.fromDrive(d) - q).cwiseAbs().maxCoeff(), ulp);
      EXPECT_LE((dc.toDrive(dc.fromDrive(d)) - d).cwiseAbs().maxCoeff(), 2 * ulp);
    }
  }
  // With coupling 1 the drive's q3 is the forearm's inclination below the horizontal, which
  // with the wrist at zero is the tool axis's (read off forward()).
  const hal::DriveConvention parallel{1.0};
  for (int i = 0; i < 200; ++i) {
    Joints q = randomJoints(rng, robot.limits());
    q.tail<3>().setZero();
    const Vec3 tool = robot.forward(q).linear().col(2);
    const double forward = tool.x() * std::cos(q(0)) + tool.y() * std::sin(q(0));  // in the arm's plane
    EXPECT_NEAR(std::remainder(parallel.toDrive(q)(2) - std::atan2(-tool.z(), forward), 2 * M_PI), 0.0, 1e-12);
  }
}

TEST(Irb2000, WithinLimitsAndSpeedRatio) {
  const Irb2000 robot;
  const JointLimits& l = robot.limits();
  EXPECT_TRUE(robot.withinLimits(l.max_rad));
  EXPECT_TRUE(robot.withinLimits(l.min_rad));
  EXPECT_FALSE(robot.withinLimits(l.max_rad, 1e-3));
  for (int j = 0; j < 6; ++j) {
    Joints q = Joints::Zero();
    q(j) = l.max_rad(j) + 1e-9;
    EXPECT_FALSE(robot.withinLimits(q));
    q(j) = l.min_rad(j) - 1e-9;
    EXPECT_FALSE(robot.withinLimits(q));
    q(j) = kNaN;
    EXPECT_FALSE(robot.withinLimits(q));
  }
  Joints qd = 0.5 * l.max_speed_rad_s;
  qd(4) = -1.5 * l.max_speed_rad_s(4);
  EXPECT_DOUBLE_EQ(robot.speedRatio(qd), 1.5);
  EXPECT_DOUBLE_EQ(robot.speedRatio(Joints::Zero()), 0.0);
  qd(2) = kNaN;
  EXPECT_EQ(robot.speedRatio(qd), HUGE_VAL);
}

TEST(Irb2000, NoAllocationInAnyCall) {
  ASSERT_TRUE(heap::counting());
  const Irb2000 robot;
  Joints q;
  q << 0.1, 0.4, 0.2, 0.5, 0.7, -0.3;
  const hal::DriveConvention dc{1.0};
  heap::Probe probe;
  const Pose t = robot.forward(q);
  const Vec3 w = robot.wristCentre(q);
  const ArmConfiguration c = robot.configuration(q);
  IkSolutions sols;
  const IkStatus s1 = robot.inverseAll(t, &sols, q);
  Joints q_out;
  const IkStatus s2 = robot.inverse(t, q, &q_out);
  Pose bad = t;
  bad.matrix()(0, 0) = kNaN;
  const IkStatus s3 = robot.inverse(bad, q, &q_out);
  const Mat6 j = robot.jacobian(q);
  const double m = robot.singularityMeasure(q);
  const bool within = robot.withinLimits(q);
  const double ratio = robot.speedRatio(q);
  const Joints d = dc.fromDrive(dc.toDrive(q));
  const double dist = robot.jointDistance(q, q_out);
  EXPECT_EQ(probe.count(), 0u);
  EXPECT_EQ(s1, IkStatus::kOk);
  EXPECT_EQ(s2, IkStatus::kOk);
  EXPECT_EQ(s3, IkStatus::kInvalidInput);
  EXPECT_TRUE(w.allFinite() && j.allFinite() && d.allFinite() && within && c.index() == 0);
  EXPECT_GT(m, 0.0);
  EXPECT_GT(ratio, 0.0);
  EXPECT_LT(dist, 1e-9);
}

TEST(IkStatus, Names) {
  EXPECT_STREQ(toString(IkStatus::kOk), "ok");
  EXPECT_STREQ(toString(IkStatus::kUnreachable), "unreachable");
  EXPECT_STREQ(toString(IkStatus::kOutsideLimits), "outside the joint limits");
  EXPECT_STREQ(toString(IkStatus::kInvalidInput), "invalid input");
}

}  // namespace
}  // namespace vgfc
