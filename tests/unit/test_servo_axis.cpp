// 6-DOF drawing (servo/law.hpp, docs/servo.md "6-DOF drawing"): the pen's axis task and the
// image task with a prescribed turn, against finite differences of THE SCREW's motion
// (applyScrew, 2.26-2.30), an analytic case, and the stacked least-squares solution of both
// tasks' interactions.
#include <gtest/gtest.h>

#include <Eigen/SVD>
#include <cmath>

#include "base/heap.hpp"
#include "cell/thesis_cell.hpp"
#include "math/pose.hpp"
#include "math/rotation.hpp"
#include "servo/law.hpp"
#include "support/random.hpp"
#include "support/servo_cell.hpp"

namespace vgfc {
namespace {

// A gripper pointing down somewhere in the work volume, tilted up to tilt_rad, and one point
// (the pen's tip mark) on it.
Pose randomPose(test::Rng& rng, double tilt_rad) {
  Pose t = test::pointingDown(Vec3(rng.uniform(test::kWorkXMin, test::kWorkXMax), rng.uniform(-test::kWorkYHalf, test::kWorkYHalf),
                                   rng.uniform(test::kWorkZMin, test::kWorkZMax)),
                              rng.uniform(-0.4, 0.4));
  const double a = rng.uniform(-M_PI, M_PI);
  t.linear() = rotationFromAngleAxis(rng.uniform(0.0, tilt_rad) * Vec3(std::cos(a), std::sin(a), 0.0)) * t.linear();
  return t;
}

GripperPoints tipMark() {
  GripperPoints g;
  g.count = 1;
  g.p_g[0] = cell::tipMarkInGripper();
  return g;
}

// The pen's axis (tip to cap) of the gripper at t.
Vec3 penAxis(const Pose& t) { return t.linear() * cell::penInGripper().linear().col(2); }

TEST(ServoAxis, AnalyticCaseTurnsAlongTheGreatCircle) {
  // The axis straight up, the reference 30 deg towards +y: w about -x, |w| = K_a theta below the
  // rate limit; with the limit, |w| = w_max; theta then falls as exp(-K_a t) or linearly.
  AxisLaw law{2.0, 10.0};
  const Vec3 a(0, 0, 1), r(0, std::sin(0.5236), std::cos(0.5236));
  double theta = 0.0;
  const Vec3 w = axisRate(a, r, law, &theta);
  EXPECT_NEAR(theta, 0.5236, 1e-12);
  EXPECT_LT((w - Vec3(-2.0 * 0.5236, 0, 0)).norm(), 1e-12);
  law.max_rate_rad_s = 0.25;
  EXPECT_LT((axisRate(a, r, law) - Vec3(-0.25, 0, 0)).norm(), 1e-12);
  // Closed loop through applyScrew at 250 Hz: the angle follows the analytic solution.
  for (double max_rate : {10.0, 0.25}) {
    law.max_rate_rad_s = max_rate;
    Pose t = Pose::Identity();
    const double h = 0.004;
    for (int k = 1; k <= 250; ++k) {
      Vec6 screw;
      screw << Vec3::Zero(), axisRate(t.linear().col(2), r, law);
      t = applyScrew(t, screw, h);
      const double angle = axisAngle(t.linear().col(2), r);
      // Exact discretisation: each step turns by h |w| along the fixed great circle.
      const double expected = max_rate > 1.0 ? 0.5236 * std::pow(1.0 - 2.0 * h, k) : std::max(0.0, 0.5236 - 0.25 * h * k);
      ASSERT_NEAR(angle, expected, 1e-9) << "step " << k << " max rate " << max_rate;
    }
  }
}

TEST(ServoAxis, AxisInteractionAndAngleRateMatchFiniteDifferences) {
  test::Rng rng(1801);
  const AxisLaw law{2.0, 0.25};
  for (int trial = 0; trial < 200; ++trial) {
    const Pose t = randomPose(rng, 0.6);
    const Vec3 a = penAxis(t);
    const Vec3 r = rotationFromAngleAxis(rng.uniform(0.01, 0.6) * rng.unitVector()) * a;
    const Vec3 w = axisRate(a, r, law);
    EXPECT_LE(w.norm(), law.max_rate_rad_s + 1e-12);
    EXPECT_NEAR(w.dot(a), 0.0, 1e-12);  // no turn about the axis itself
    Vec6 screw;
    screw << rng.box(0.05), w;
    const double h = 1e-6;
    // a_dot = w x a = -S(a) w (the axis task's interaction).
    const Vec3 a_dot = (penAxis(applyScrew(t, screw, h)) - penAxis(applyScrew(t, screw, -h))) / (2 * h);
    EXPECT_LT((a_dot + skew(a) * w).norm(), 1e-7);
    // theta_dot = -|w|: the great circle.
    const double theta_dot = (axisAngle(penAxis(applyScrew(t, screw, h)), r) - axisAngle(penAxis(applyScrew(t, screw, -h)), r)) / (2 * h);
    EXPECT_NEAR(theta_dot, -w.norm(), 1e-6);
  }
  // Degenerate inputs give no turn.
  EXPECT_EQ(axisRate(Vec3::Zero(), Vec3(0, 0, 1), law), Vec3::Zero());
  EXPECT_EQ(axisRate(Vec3(0, 0, 1), Vec3(0, 0, NAN), law), Vec3::Zero());
  EXPECT_EQ(axisRate(Vec3(0, 0, 1), Vec3(0, 0, -1), law), Vec3::Zero());
}

TEST(ServoAxis, TurnAboutAPointMatchesFiniteDifferences) {
  test::Rng rng(1802);
  const StereoRig rig = test::thesisLikeRig();
  const GripperPoints mark = tipMark();
  const Vec3 tip_g = cell::penInGripper().translation();
  for (int trial = 0; trial < 200; ++trial) {
    const Pose t = randomPose(rng, 0.6);
    const Vec3 c = t.linear() * tip_g;  // the tip from the TCP, base axes
    const Vec3 v = rng.box(0.05), w = rng.box(0.3);
    const Vec6 screw = screwAboutPoint(v, w, c);
    const double h = 1e-6;
    // The centre moves at v_P.
    const Vec3 p_dot = (applyScrew(t, screw, h) * tip_g - applyScrew(t, screw, -h) * tip_g) / (2 * h);
    EXPECT_LT((p_dot - v).norm(), 1e-8);
    // The features move as J_v v_P + J_w,P w (kNone: all four rows, raw pixels).
    StereoJacobian jac;
    ASSERT_EQ(stereoJacobian(rig, t, mark, Redundancy::kNone, &jac), JacobianStatus::kOk);
    Vec4 fd;
    for (int k = 0; k < 2; ++k)
      fd.segment<2>(2 * k) = (rig.projectBase(k, applyScrew(t, screw, h) * mark.p_g[0]) -
                              rig.projectBase(k, applyScrew(t, screw, -h) * mark.p_g[0])) / (2 * h);
    const ImageVector model = jacobian3Dof(jac.J) * v + turnImageJacobian(jac, c) * w;
    EXPECT_LT((model - ImageVector(fd)).norm(), 1e-5 * (1.0 + fd.norm())) << trial;
  }
}

// Both tasks at once: the law's screw is the exact solution of the stacked interactions
// [J_v J_w; 0 -S(a); 0 a^T] (v, w) = (K_v e, -S(a) w_a, 0), solved here by an SVD of the 7x6
// stack (image rows of one point in both cameras, epipolar redundancy removed).
TEST(ServoAxis, ScrewSolvesBothTasksStacked) {
  test::Rng rng(1803);
  const StereoRig rig = test::thesisLikeRig();
  const GripperPoints mark = tipMark();
  const AxisLaw law{2.0, 0.25};
  for (int trial = 0; trial < 200; ++trial) {
    const Pose t = randomPose(rng, 0.5);
    const Vec3 a = penAxis(t);
    const Vec3 normal = rotationFromAngleAxis(rng.uniform(0.0, 0.5) * rng.unitVector()) * a;
    StereoJacobian jac;
    ASSERT_EQ(stereoJacobian(rig, t, mark, Redundancy::kEpipolar, &jac), JacobianStatus::kOk);
    ASSERT_EQ(jac.rows(), 3);
    ImageVector e(3);
    for (int i = 0; i < 3; ++i) e(i) = rng.uniform(-5.0, 5.0);
    ServoLawConfig cfg;
    cfg.dof = ServoDof::k3;
    cfg.gain_per_s = 3.0;
    cfg.max_speed_m_s = cfg.max_rate_rad_s = 1e9;
    cfg.turn.w_b = axisRate(a, normal, law);
    cfg.turn.centre_from_tcp_b = t.linear() * cell::penInGripper().translation();
    ServoOutput out;
    ASSERT_TRUE(moves(servoScrew(jac, e, cfg, &out)));
    Eigen::Matrix<double, 7, 6> stack = Eigen::Matrix<double, 7, 6>::Zero();
    Eigen::Matrix<double, 7, 1> rhs;
    stack.topRows<3>() = jac.J;
    stack.block<3, 3>(3, 3) = -skew(a);
    stack.block<1, 3>(6, 3) = a.transpose();
    rhs << cfg.gain_per_s * Eigen::Vector3d(e), -skew(a) * cfg.turn.w_b, 0.0;
    const Eigen::Matrix<double, 6, 1> ref = stack.jacobiSvd(Eigen::ComputeFullU | Eigen::ComputeFullV).solve(rhs);
    EXPECT_LT((out.screw - ref).norm(), 1e-9 * (1.0 + ref.norm())) << trial;
    // And the image task is met exactly: J r_dot = K_v e.
    EXPECT_LT((jac.J * out.screw - cfg.gain_per_s * e).norm(), 1e-9 * (1.0 + e.norm()));
  }
}

// The constrained law of (2.49) with the turn: for an error that a motion in the plane and the
// turn produce exactly, (X_dot, Y_dot) is K_v times that motion, the turn's part taken out.
TEST(ServoAxis, ConstrainedLawTakesTheTurnOut) {
  test::Rng rng(1804);
  const StereoRig rig = test::thesisLikeRig();
  const GripperPoints mark = tipMark();
  for (int trial = 0; trial < 200; ++trial) {
    const Pose t = randomPose(rng, 0.5);
    StereoJacobian jac;
    ASSERT_EQ(stereoJacobian(rig, t, mark, Redundancy::kEpipolar, &jac), JacobianStatus::kOk);
    const double p1 = rng.uniform(-0.6, 0.6), p2 = rng.uniform(-0.6, 0.6), gain = 1.5;
    PrescribedTurn turn{rng.box(0.2), t.linear() * cell::penInGripper().translation()};
    const Vec2 xy(rng.uniform(-0.02, 0.02), rng.uniform(-0.02, 0.02));
    const ImageVector e = constrainedJacobian(jac.J, p1, p2) * xy + turnImageJacobian(jac, turn.centre_from_tcp_b) * turn.w_b / gain;
    ConstrainedLaw cl;
    ASSERT_TRUE(moves(constrainedLaw(jac, e, p1, p2, gain, kServoPinvPolicy, &cl, turn)));
    EXPECT_LT((cl.xy_dot_m_s - gain * xy).norm(), 1e-9);
    // Without the turn the law would take the turn's image motion for a motion in the plane.
    ConstrainedLaw held;
    ASSERT_TRUE(moves(constrainedLaw(jac, e, p1, p2, gain, kServoPinvPolicy, &held)));
    if (turn.w_b.norm() > 0.05) {
      EXPECT_GT((held.xy_dot_m_s - gain * xy).norm(), 1e-4);
    }
    // k3Plane in servoScrew: the same motion, as the TCP's screw.
    ServoLawConfig cfg;
    cfg.dof = ServoDof::k3Plane;
    cfg.gain_per_s = gain;
    cfg.max_speed_m_s = cfg.max_rate_rad_s = 1e9;
    cfg.plane_p1 = p1;
    cfg.plane_p2 = p2;
    cfg.turn = turn;
    ServoOutput out;
    ASSERT_TRUE(moves(servoScrew(jac, e, cfg, &out)));
    const Vec3 v_tip(gain * xy.x(), gain * xy.y(), gain * (p1 * xy.x() + p2 * xy.y()));
    EXPECT_LT((out.screw - screwAboutPoint(v_tip, turn.w_b, turn.centre_from_tcp_b)).norm(), 1e-9);
  }
}

// The kinematic loop: the tip mark servoed to a fixed reference while the axis turns onto a
// tilted normal, both converge (true rig = model): the image error falls as (1 - K_v h)^k.
TEST(ServoAxis, BothTasksConvergeInTheLoop) {
  test::Rng rng(1805);
  const StereoRig rig = test::thesisLikeRig();
  const GripperPoints mark = tipMark();
  const AxisLaw law{2.0, 0.25};
  for (int trial = 0; trial < 20; ++trial) {
    Pose t = randomPose(rng, 0.05);
    const Vec3 normal = rotationFromAngleAxis(rng.uniform(0.2, 0.55) * Vec3(1, 0, 0)) * Vec3(0, 0, 1);
    const StereoFeatures y_r = test::projectPoints(rig, applyScrew(t, (Vec6() << rng.box(0.2), Vec3::Zero()).finished(), 0.1), mark);
    ServoLawConfig cfg;
    cfg.dof = ServoDof::k3;
    cfg.gain_per_s = 2.0;
    cfg.max_speed_m_s = cfg.max_rate_rad_s = 1e9;
    const double h = 0.004;
    double e0 = 0.0;
    for (int k = 0; k < 1500; ++k) {
      cfg.turn.w_b = axisRate(penAxis(t), normal, law);
      cfg.turn.centre_from_tcp_b = t.linear() * cell::penInGripper().translation();
      ServoOutput out;
      ASSERT_TRUE(moves(servoStep(rig, t, mark, y_r, test::projectPoints(rig, t, mark), cfg, &out)));
      if (k == 0) e0 = out.error_inf_px;
      t = applyScrew(t, out.screw, h);
    }
    ServoOutput out;
    servoStep(rig, t, mark, y_r, test::projectPoints(rig, t, mark), cfg, &out);
    EXPECT_LT(out.error_inf_px, 1e-3 * e0 + 1e-6) << trial;
    EXPECT_LT(axisAngle(penAxis(t), normal), 1e-4) << trial;
  }
}

TEST(ServoAxis, AllocatesNothing) {
  test::Rng rng(1806);
  const StereoRig rig = test::thesisLikeRig();
  const Pose t = randomPose(rng, 0.3);
  StereoJacobian jac;
  stereoJacobian(rig, t, tipMark(), Redundancy::kEpipolar, &jac);
  ImageVector e(3);
  e << 1.0, -2.0, 0.5;
  heap::Probe probe;
  const PrescribedTurn turn{axisRate(penAxis(t), Vec3(0.3, 0.1, 1.0), AxisLaw{}), Vec3(0, 0, -0.1)};
  ServoLawConfig cfg;
  cfg.dof = ServoDof::k3;
  cfg.turn = turn;
  ServoOutput out;
  servoScrew(jac, e, cfg, &out);
  ConstrainedLaw cl;
  constrainedLaw(jac, e, 0.3, 0.1, 1.5, kServoPinvPolicy, &cl, turn);
  EXPECT_EQ(probe.count(), 0u);
}

}  // namespace
}  // namespace vgfc
