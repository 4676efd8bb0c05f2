// The simulated cell through the devices the controller drives (the sim board's assembly): the
// arm behind the CANopen master follows its set-points through the lag of (2.45) (against the
// closed form), at most at the joint's top speed, quantised to encoder counts, and holds when
// not enabled; T_b_g is the kinematics of src/robot; the gripper catches the pen with the actual
// relative pose and lets it go into its holder or onto the table; the pen pressed onto the board
// reads k_z times the depth (2.46) through the JR3 counts and the real decoder, lays ink and
// serves every JR3 filter channel; a whole run allocates nothing.
#include <gtest/gtest.h>

#include <cfenv>
#include <cmath>

#include "base/heap.hpp"
#include "base/units.hpp"
#include "cell/thesis_cell.hpp"
#include "math/pose.hpp"
#include "math/rotation.hpp"
#include "hal/sim/pen_model.hpp"
#include "support/sim_harness.hpp"

namespace vgfc {
namespace {

using test::SimHarness;

constexpr double kCountsPerRad = 16777216.0 / (2.0 * M_PI);  // board/sim/board.json

// Cyclic synchronous position: a set-point commanded in one tick is taken by the drive at that
// tick's SYNC (t_start), and the position a tick reads is the one the drive sampled at the
// previous SYNC, one period earlier.
TEST(SimArm, FollowsAStepThroughTheLagOf245) {
  SimHarness h;
  ASSERT_TRUE(h.init(test::quietScene()));
  ASSERT_TRUE(h.enable());
  h.run(0.2);
  const Joints q0 = h.joints.q_rad;
  const double step = 0.02;  // rad: far below the speed limit (e / T_rob = 0.2 rad/s)
  const double dt = h.period_ns * 1e-9;
  h.q_cmd = q0;
  h.q_cmd[0] += step;
  h.tick();
  const double t_start = h.t();
  double worst = 0.0;
  for (int k = 0; k < 200; ++k) {
    h.tick();
    const double expected = q0[0] + step * (1.0 - std::exp(-(h.t() - dt - t_start) / 0.1));
    worst = std::max(worst, std::abs(h.joints.q_rad[0] - expected));
    for (int j = 1; j < 6; ++j) EXPECT_NEAR(h.joints.q_rad[j], q0[j], 1e-6) << "joint " << j + 1 << " moved";
  }
  EXPECT_LT(worst, 1.0 / kCountsPerRad);  // within one encoder count of the closed form
}

TEST(SimArm, StepResponseTimeConstantIsTheScenes) {
  sim::CellScene s = test::quietScene();
  s.robot_lag_s = 0.25;
  SimHarness h;
  ASSERT_TRUE(h.init(s));
  ASSERT_TRUE(h.enable());
  const Joints q0 = h.world().arm().driveAngles();
  h.q_cmd[5] += 0.05;
  h.tick();
  const double t_start = h.t();
  while (h.t() < t_start + 0.25 - 1e-9) h.tick();  // 0.252 s: whole ticks
  const double tau = (h.t() - t_start) / 0.25;
  EXPECT_NEAR((h.world().arm().driveAngles()[5] - q0[5]) / 0.05, 1.0 - std::exp(-tau), 1e-6);
}

TEST(SimArm, LargeStepsRunAtTheJointsTopSpeed) {
  SimHarness h;
  ASSERT_TRUE(h.init(test::quietScene()));
  ASSERT_TRUE(h.enable());
  const double vmax = h.board.limits.max_speed_rad_s[0];
  const double dt = h.period_ns * 1e-9;
  const Joints q0 = h.world().arm().driveAngles();
  h.q_cmd[0] += 1.0;  // e / T = 10 rad/s > vmax: saturated until e = vmax T
  h.tick();
  const double t_start = h.t();
  double fastest = 0.0, prev = h.joints.q_rad[0];
  for (int k = 0; k < 100; ++k) {
    h.tick();
    fastest = std::max(fastest, (h.joints.q_rad[0] - prev) / dt);
    prev = h.joints.q_rad[0];
  }
  EXPECT_NEAR(fastest, vmax, 2.0 / kCountsPerRad / dt);  // two counts per tick
  // Full speed until the error is vmax T, then the lag.
  const double t = h.t() - t_start, t_sat = (1.0 - vmax * 0.1) / vmax;
  const double e = vmax * 0.1 * std::exp(-(t - t_sat) / 0.1);
  EXPECT_NEAR(h.world().arm().driveAngles()[0] - q0[0], 1.0 - e, 1.0 / kCountsPerRad);  // set-points in counts
  // The reported speed (TPDO2) is the motor's at the previous SYNC: e / T there.
  EXPECT_NEAR(h.joints.qd_rad_s[0], vmax * 0.1 * std::exp(-(t - dt - t_sat) / 0.1) / 0.1, 0.01);
}

TEST(SimArm, ReportsWholeEncoderCountsAndTheKinematicsPose) {
  SimHarness h;
  ASSERT_TRUE(h.init(test::quietScene()));
  ASSERT_TRUE(h.enable());
  h.q_cmd += Joints::Constant(0.0123456);
  h.run(1.5);  // settled to far below a count
  const Joints drive = hal::DriveConvention{h.board.joints.j23_coupling}.toDrive(h.joints.q_rad);
  for (int j = 0; j < 6; ++j) {
    const double counts = drive[j] * kCountsPerRad;
    EXPECT_NEAR(counts, std::round(counts), 1e-5) << "joint " << j + 1;
    // The true angle differs from the reported one by less than a count.
    EXPECT_LT(std::abs(h.world().arm().driveAngles()[j] - drive[j]), 1.0 / kCountsPerRad);
  }
  const Pose truth = h.world().toolPose();
  EXPECT_LT((truth.matrix() - h.robot.forward(h.world().arm().joints()).matrix()).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((truth.translation() - h.robot.forward(h.joints.q_rad).translation()).norm(), 1e-5);
}

// The true arm is not the model: its joint zeros (the encoders read q_true - offset) and its
// link lengths and tool point differ, and its encoders are noisy. The reported angles still
// settle on the set-points; the tool is where the true geometry puts the true angles, which
// is not where the model puts the reported ones.
TEST(SimArm, TrueJointZerosLinksAndNoisyEncoders) {
  sim::CellScene s = test::quietScene();
  s.joint_offset_rad << 0.05, -0.08, 0.03, 0.1, -0.06, 0.09;
  s.joint_offset_rad *= kRadPerDeg;
  s.link_error.a2_m = 0.0015;
  s.link_error.d4_m = -0.002;
  s.link_error.tool_m = Vec3(0.0005, -0.001, 0.0008);
  s.encoder_noise_counts = 40.0;
  SimHarness h;
  ASSERT_TRUE(h.init(s));
  ASSERT_TRUE(h.enable());
  h.q_cmd += Joints::Constant(0.0123456);
  const Joints cmd = h.q_cmd;
  h.run(1.5);
  // The reported angles: the set-points plus the encoders' noise (40 counts is 1.5e-5 rad).
  double sum2 = 0.0;
  int n = 0;
  for (int k = 0; k < 200; ++k) {
    h.tick();
    const Joints drive = hal::DriveConvention{h.board.joints.j23_coupling}.toDrive(h.joints.q_rad);
    const Joints want = hal::DriveConvention{h.board.joints.j23_coupling}.toDrive(cmd);
    for (int j = 0; j < 6; ++j, ++n) sum2 += std::pow((drive[j] - want[j]) * kCountsPerRad, 2);
  }
  EXPECT_NEAR(std::sqrt(sum2 / n), 40.0, 4.0);
  // The true tool pose: the true geometry of the true angles.
  const Joints q_true = h.world().arm().joints();
  const Joints q_enc = hal::DriveConvention{h.board.joints.j23_coupling}.fromDrive(h.world().arm().driveAngles());
  EXPECT_LT((q_true - q_enc - s.joint_offset_rad).cwiseAbs().maxCoeff(), 1e-12);
  const Irb2000 true_arm(sim::trueGeometry(s.link_error), h.board.limits);
  EXPECT_LT((h.world().toolPose().matrix() - true_arm.forward(q_true).matrix()).cwiseAbs().maxCoeff(), 1e-12);
  // ... which the model of the reported angles misses by millimetres.
  const double model_err = (h.world().toolPose().translation() - h.robot.forward(h.joints.q_rad).translation()).norm();
  EXPECT_GT(model_err, 0.002);
  EXPECT_LT(model_err, 0.01);
}

TEST(SimArm, HoldsWhileNotEnabledAndAfterDisable) {
  SimHarness h;
  ASSERT_TRUE(h.init(test::quietScene()));
  const Joints q0 = h.world().arm().driveAngles();
  h.q_cmd[0] += 0.3;
  h.run(0.3);  // not enabled: the set-point is not followed
  EXPECT_LT((h.world().arm().driveAngles() - q0).cwiseAbs().maxCoeff(), 1e-12);
  h.q_cmd = h.joints.q_rad;
  ASSERT_TRUE(h.enable());
  h.q_cmd[0] += 0.1;
  h.run(0.05);
  h.hal.joints->disable();
  h.run(0.1);
  const Joints held = h.world().arm().driveAngles();
  h.run(0.5);
  EXPECT_LT((h.world().arm().driveAngles() - held).cwiseAbs().maxCoeff(), 1e-12);
}

// The gripper at the grasp of the default scene's pen, offset by d (base axes).
Pose graspPose(const sim::CellScene& s, const Vec3& d = Vec3::Zero()) {
  Pose p = cell::holderOnTable(s.pen_xy_m, s.pen_yaw_rad) * cell::graspInHolder();
  p.translation() += d;
  return p;
}

Pose above(const Pose& p, double dz) {
  Pose q = p;
  q.translation().z() += dz;
  return q;
}

TEST(SimCellGripper, CatchesThePenWithTheActualRelativePose) {
  const sim::CellScene s = test::quietScene();
  SimHarness h;
  ASSERT_TRUE(h.init(s));
  ASSERT_TRUE(h.enable());
  const Vec3 miss(0.0, 0.004, -0.003);  // a grasp 4 mm aside and 3 mm low
  ASSERT_TRUE(h.moveTo(above(graspPose(s, miss), 0.08), 1.5));
  ASSERT_TRUE(h.moveTo(graspPose(s, miss), 1.0));
  const Pose T_b_p0 = h.world().penPose();
  const Pose T_b_g = h.world().toolPose();
  h.hal.gripper->setClosed(true);
  h.tick();
  ASSERT_EQ(h.world().penState(), sim::PenState::kInGripper);
  EXPECT_FALSE(h.world().inContact());  // the pen's tip is below the board's plane, but not over it
  const Pose expected_T_g_p = T_b_g.inverse() * T_b_p0;
  EXPECT_LT((h.world().truth().T_g_p.matrix() - expected_T_g_p.matrix()).cwiseAbs().maxCoeff(), 1e-6);
  // The truth: the gripper's pose in the holder's frame against the nominal grasp.
  const Vec3 err_o = h.world().truth().T_o_g.translation() - cell::graspInHolder().translation();
  EXPECT_LT((h.world().holderPose().linear() * err_o - miss).norm(), 1e-4);
  // The tip sits off the nominal tool axis by the miss, and moves with the gripper.
  const Vec3 tip_g = expected_T_g_p.translation();
  EXPECT_NEAR(tip_g.y(), -miss.y(), 1e-4);  // y_g = y_b at yaw 0
  ASSERT_TRUE(h.moveTo(above(graspPose(s, miss), 0.10), 1.0));
  const Pose now = h.world().toolPose() * expected_T_g_p;
  EXPECT_LT((h.world().penPose().translation() - now.translation()).norm(), 1e-9);
  EXPECT_GT(h.world().penPose().translation().z(), T_b_p0.translation().z() + 0.09);
}

TEST(SimCellGripper, MissesAPenOutOfReachAndReleasesIntoTheHolder) {
  const sim::CellScene s = test::quietScene();
  SimHarness h;
  ASSERT_TRUE(h.init(s));
  ASSERT_TRUE(h.enable());
  ASSERT_TRUE(h.moveTo(above(graspPose(s), 0.08), 1.5));
  h.hal.gripper->setClosed(true);  // 8 cm above the grasp: the fingers close on air
  h.tick();
  EXPECT_EQ(h.world().penState(), sim::PenState::kInHolder);
  h.hal.gripper->setClosed(false);
  ASSERT_TRUE(h.moveTo(graspPose(s), 1.0));
  h.hal.gripper->setClosed(true);
  h.tick();
  ASSERT_EQ(h.world().penState(), sim::PenState::kInGripper);
  ASSERT_TRUE(h.moveTo(above(graspPose(s), 0.02), 0.5));
  ASSERT_TRUE(h.moveTo(graspPose(s), 0.5));
  h.hal.gripper->setClosed(false);  // back over the hole: into the holder
  h.tick();
  EXPECT_EQ(h.world().penState(), sim::PenState::kInHolder);
  const Vec3 hole(s.pen_xy_m.x(), s.pen_xy_m.y(), cell::kTableZ_m + cell::kHolderHeight_m - cell::kPenDepthInHolder_m);
  EXPECT_LT((h.world().penPose().translation() - hole).norm(), 1e-12);
}

TEST(SimCellGripper, ReleasedElsewhereThePenDropsOntoTheTable) {
  const sim::CellScene s = test::quietScene();
  SimHarness h;
  ASSERT_TRUE(h.init(s));
  ASSERT_TRUE(h.enable());
  ASSERT_TRUE(h.moveTo(graspPose(s), 2.0));
  h.hal.gripper->setClosed(true);
  h.tick();
  ASSERT_TRUE(h.moveTo(above(graspPose(s, Vec3(0.0, -0.1, 0.0)), 0.05), 1.0));
  h.hal.gripper->setClosed(false);
  h.tick();
  EXPECT_EQ(h.world().penState(), sim::PenState::kLoose);
  EXPECT_NEAR(h.world().penPose().translation().z(), cell::kTableZ_m, 1e-9);  // tip down on the table
}

// Grasps the pen and brings its tip to (x, y) at `depth_m` below the board's surface, pointing
// down (the tool moves in steps small enough for the lag to settle).
void pressOnBoard(SimHarness& h, const sim::CellScene& s, const Vec2& xy, double depth_m, bool tare_above) {
  ASSERT_TRUE(h.moveTo(graspPose(s), 2.0));
  h.hal.gripper->setClosed(true);
  h.tick();
  ASSERT_EQ(h.world().penState(), sim::PenState::kInGripper);
  const double z_board = s.plane.height(xy.x(), xy.y());
  const Pose tool = cell::pointingDown(Vec3(xy.x(), xy.y(), z_board + cell::kGraspHeightAboveTip_m + 0.02), 0.0);
  ASSERT_TRUE(h.moveTo(tool, 1.5, 1.0));
  if (tare_above) {
    ASSERT_TRUE(h.hal.force->tare());
  }
  ASSERT_TRUE(h.moveTo(above(tool, -0.02 - depth_m), 1.5, 1.0));
}

TEST(SimContact, PressingReadsKzTimesTheDepthThroughTheJr3) {
  const sim::CellScene s = test::quietScene();
  SimHarness h;
  ASSERT_TRUE(h.init(s));
  ASSERT_TRUE(h.enable());
  const Vec2 xy(1.05, 0.05);
  pressOnBoard(h, s, xy, 0.005, true);
  // The tool point's true depth below the board, from the kinematics and the pen in the gripper.
  const Vec3 tip = (h.world().toolPose() * h.world().truth().T_g_p).translation();
  const double depth = s.plane.height(tip.x(), tip.y()) - tip.z();
  EXPECT_NEAR(depth, 0.005, 2e-4);
  // (2.46) at the contact point C, which sticks a few micrometres from under the tool point.
  const Vec3 c = h.world().contact().tip();
  EXPECT_LT((c - tip).head<2>().norm(), 1e-4);
  // The spring acts at the felt's sphere's touch point (r (1 - cos tilt) above the tool point).
  const Vec3 axis = (h.world().toolPose() * h.world().truth().T_g_p).linear().col(2);
  const Vec3 touch = h.world().contact().touchPoint(tip, axis);
  EXPECT_NEAR(touch.z() - tip.z(), sim::kPenTipRadius_m * (axis.z() - s.plane.upNormal().z()), 1e-12);
  EXPECT_NEAR(h.world().contactForce(), s.stiffness_n_per_m * (s.plane.height(c.x(), c.y()) - touch.z()), 1e-9);
  ASSERT_EQ(h.force_status, hal::ForceStatus::kOk);
  // Sensor axes are g's: z_g points down, the board pushes up: F_z = -F (JR3 count: 1/16384 of 400 N).
  EXPECT_NEAR(h.wrench.force_n.z(), -s.stiffness_n_per_m * depth, 0.03);
  EXPECT_NEAR(h.wrench.force_n.x(), 0.0, 0.1);  // the stuck tip's friction: k_t times its bend
  // Ink under the tip: the board texel there is the ink's grey.
  const Vec2 uv = h.world().baseToBoard(h.world().contact().tip().head<2>());
  const sim::RasterLayer layer = h.world().ink().layer();
  const int i = static_cast<int>(std::floor((uv.x() - layer.origin_m.x()) / layer.texel_m));
  const int j = static_cast<int>(std::floor((uv.y() - layer.origin_m.y()) / layer.texel_m));
  EXPECT_LT(h.world().ink().view().at(i, j), 160);
  EXPECT_GT(h.world().truth().trace_count, 0u);
}

TEST(SimContact, ServesEveryJr3FilterChannel) {
  // A sudden load at t = 9 s, once the tip rests on the board: a 20 N push along the sensor's x,
  // held. Filter 0 has it at once; filter k (cut-off 500 / 4^(k-1) Hz) lags behind, the more
  // the higher k.
  sim::CellScene s = test::quietScene();
  sim::FaultSpec spike;
  spike.kind = sim::FaultKind::kForceSpike;
  spike.from_s = 9.0;
  spike.to_s = 20.0;
  spike.force_n = Vec3(20, 0, 0);
  s.faults.push_back(spike);
  SimHarness h;
  ASSERT_TRUE(h.init(s));
  ASSERT_TRUE(h.enable());
  pressOnBoard(h, s, Vec2(1.05, 0.05), 0.0, false);
  ASSERT_LT(h.t(), 9.0);
  while (h.t() < 9.008 - 1e-9) h.tick();
  // Against the continuous step response of k first-order stages of time constants tau_i,
  // 1 - sum_i prod_{j != i} tau_i / (tau_i - tau_j) exp(-t / tau_i) (to 2.5 % of the step: the
  // DSP's 8 kHz discretisation), and against the DSP's recursion over the 65 samples from 9.000
  // to 9.008 s (to a count: 200 N / 16384).
  auto tau = [](int i) { return 1.0 / (2.0 * M_PI * 500.0 / std::pow(4.0, i - 1)); };
  auto cascade = [&](int k, double t) {
    double y = 1.0;
    for (int i = 1; i <= k; ++i) {
      double c = 1.0;
      for (int j = 1; j <= k; ++j)
        if (j != i) c *= tau(i) / (tau(i) - tau(j));
      y -= c * std::exp(-t / tau(i));
    }
    return y;
  };
  double stage[5] = {0, 0, 0, 0, 0};
  for (int n = 0; n < 65; ++n) {
    stage[0] = 1.0;
    for (int i = 1; i <= 4; ++i) {
      const double a = std::exp(-(1.0 / 8000.0) / tau(i));
      stage[i] = a * stage[i] + (1.0 - a) * stage[i - 1];
    }
  }
  double previous = 1e9;
  for (int c = 0; c <= 4; ++c) {
    ASSERT_TRUE(h.hal.force->setFilter(c));
    hal::WrenchSample w;
    ASSERT_EQ(h.hal.force->read(&w), hal::ForceStatus::kOk);
    const double fx = w.force_n.x();
    EXPECT_NEAR(fx, 20.0 * (c == 0 ? 1.0 : cascade(c, 0.008)), 0.5) << "channel " << c;
    EXPECT_NEAR(fx, 20.0 * stage[c], 200.0 / 16384) << "channel " << c;
    EXPECT_LT(fx, previous + 1e-9) << "channel " << c;
    previous = fx;
  }
}

// Also with floating-point traps on (the firmware's --trap-fp): a grasp, a lift, pressing and
// sliding on the board, frames of both cameras.
TEST(SimCell, AWholeRunAllocatesNothingAfterInit) {
  const sim::CellScene s = sim::defaultScene();
  SimHarness h;
  ASSERT_TRUE(h.init(s));
  ASSERT_TRUE(h.enable());
  ASSERT_TRUE(h.moveTo(graspPose(s), 1.0));  // warm: every code path once
  heap::Probe probe;
  feenableexcept(FE_INVALID | FE_DIVBYZERO | FE_OVERFLOW);
  h.hal.gripper->setClosed(true);
  ASSERT_TRUE(h.moveTo(above(graspPose(s), 0.1), 1.0));
  pressOnBoard(h, s, Vec2(1.0, 0.05), 0.004, true);
  hal::Frame f;
  for (int k = 0; k < 2; ++k) h.hal.cameras[static_cast<std::size_t>(k)]->grab(&f);
  ASSERT_TRUE(h.moveTo(cell::pointingDown(Vec3(1.05, 0.06, 1.24), 0.3), 1.0));  // slides, then lifts
  fedisableexcept(FE_INVALID | FE_DIVBYZERO | FE_OVERFLOW);
  EXPECT_EQ(probe.count(), 0u);
}

}  // namespace
}  // namespace vgfc
