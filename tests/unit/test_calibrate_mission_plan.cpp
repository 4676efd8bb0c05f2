// calibmission/pose_plan: the calibrate mission's poses from the nominal cell, checked
// independently of the checks that chose them:
//   - every pose is what the robot reaches (forward kinematics of its joints), inside the joint
//     limits, in one arm configuration, above the floor, and every move between consecutive
//     poses stays above it on a ten times finer sampling;
//   - observability: large rotations between the poses about axes that span all three
//     directions, the target spread over both images;
//   - rendered by the sim's renderer (hal/sim/render.hpp), the target is found by vgfc-calibrate's
//     detector in (nearly) every planned image, its corners within a fraction of a pixel;
//   - the Cramer-Rao bound the selection minimises is the spread of the calibration's estimates
//     (steps 1-3 of src/calib on virtual corners, Monte Carlo), and it is inside the acceptance
//     tolerances with a margin;
//   - the occlusion check sees the tool in front of a target mounted behind it; the ordering and
//     the errors.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include <Eigen/Eigenvalues>

#include "base/units.hpp"
#include "calib/chessboard.hpp"
#include "calib/system.hpp"
#include "calib/thesis_rig.hpp"
#include "mission/calibrate/pose_plan.hpp"
#include "cell/thesis_cell.hpp"
#include "hal/sim/render.hpp"
#include "math/pose.hpp"
#include "math/rotation.hpp"
#include "base/image.hpp"

namespace vgfc::mission::calibrate {
namespace {


Joints referenceJoints() {
  Joints q;
  q << 0.0, 3.6, -0.7, 0.0, 87.1, 0.0;  // the sim board's start, tool down over the work area
  return q * kRadPerDeg;
}

class CalibrationPlanTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    config_ = new PlanConfig;
    config_->q_reference = referenceJoints();
    robot_ = new Irb2000;
    plan_ = new CalibrationPlan(planCalibrationPoses(cell::defaultRig(), nominalTargetMount(), *robot_, *config_));
  }
  static void TearDownTestSuite() {
    delete plan_;
    delete robot_;
    delete config_;
  }
  static PlanConfig* config_;
  static Irb2000* robot_;
  static CalibrationPlan* plan_;
};
PlanConfig* CalibrationPlanTest::config_ = nullptr;
Irb2000* CalibrationPlanTest::robot_ = nullptr;
CalibrationPlan* CalibrationPlanTest::plan_ = nullptr;

TEST_F(CalibrationPlanTest, EveryPoseIsReachableAndEveryMoveClear) {
  const CalibrationPlan& plan = *plan_;
  ASSERT_EQ(static_cast<int>(plan.poses.size()), config_->pose_count);
  std::printf("candidates %d, seen by both cameras %d, out of reach %d, too low %d, hidden %d, usable %d\n",
              plan.candidates, plan.visible, plan.unreachable, plan.low, plan.hidden, plan.feasible);
  const TargetMount mount = nominalTargetMount();
  const ArmConfiguration branch = robot_->configuration(config_->q_reference);
  for (std::size_t i = 0; i < plan.poses.size(); ++i) {
    const PlannedPose& p = plan.poses[i];
    const PoseDistance d = poseDistance(robot_->forward(p.q), p.T_b_g);
    EXPECT_LT(d.translation_m, 1e-9) << i;
    EXPECT_LT(d.rotation_rad, 1e-9) << i;
    EXPECT_TRUE(robot_->withinLimits(p.q, config_->joint_margin_rad)) << i;
    EXPECT_TRUE(robot_->configuration(p.q) == branch) << i;
    // The lowest point by brute force: the plate's corners, the tool point and the wrist.
    const Pose T_b_t = p.T_b_g * mount.T_g_t;
    double low = std::min(p.T_b_g.translation().z(), robot_->wristCentre(p.q).z());
    for (const Vec3& c : plateCorners(mount)) low = std::min(low, (T_b_t * c).z());
    EXPECT_GE(low, config_->floor_z_m) << i;
    if (i > 0) {
      EXPECT_TRUE(segmentClear(*robot_, mount, plan.poses[i - 1].q, p.q, config_->floor_z_m, 240)) << i;
    }
  }
}

TEST_F(CalibrationPlanTest, PosesTurnTheTargetAboutEveryAxisAndSpreadItOverBothImages) {
  const CalibrationPlan& plan = *plan_;
  const TargetMount mount = nominalTargetMount();
  const StereoRig rig = cell::defaultRig();
  // Relative rotations between every pair of poses (what AX = XB of 2.5-2.7 is made of).
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  double largest = 0.0;
  int large = 0;
  for (std::size_t i = 0; i < plan.poses.size(); ++i)
    for (std::size_t j = i + 1; j < plan.poses.size(); ++j) {
      const Vec3 w = angleAxisFromRotation(plan.poses[i].T_b_g.linear().transpose() * plan.poses[j].T_b_g.linear());
      largest = std::max(largest, w.norm());
      if (w.norm() < 20 * kRadPerDeg) continue;
      ++large;
      const Vec3 axis = w.normalized();
      scatter += axis * axis.transpose();
    }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(scatter / large);
  std::printf("largest relative rotation %.0f deg; %d pairs over 20 deg, axis spread (eigenvalues) %.2f %.2f %.2f\n",
              largest / kRadPerDeg, large, eig.eigenvalues()(0), eig.eigenvalues()(1), eig.eigenvalues()(2));
  EXPECT_GT(largest, 60 * kRadPerDeg);
  EXPECT_GT(eig.eigenvalues()(0), 0.1);  // the axes are not (nearly) parallel nor in one plane
  // The target centre over both images.
  const Vec3 centre_t(0.5 * (mount.target.cols - 1) * mount.target.square_m,
                      0.5 * (mount.target.rows - 1) * mount.target.square_m, 0.0);
  for (int k = 0; k < 2; ++k) {
    Vec2 lo(1e9, 1e9), hi(-1e9, -1e9);
    for (const PlannedPose& p : plan.poses) {
      const Vec2 uv = rig.projectBase(k, p.T_b_g * mount.T_g_t * centre_t);
      lo = lo.cwiseMin(uv);
      hi = hi.cwiseMax(uv);
    }
    std::printf("camera %d: target centre over u %.0f-%.0f, v %.0f-%.0f px\n", k + 1, lo.x(), hi.x(), lo.y(), hi.y());
    EXPECT_GT(hi.x() - lo.x(), 0.4 * rig.width);
    EXPECT_GT(hi.y() - lo.y(), 0.4 * rig.height);
  }
}

TEST_F(CalibrationPlanTest, RenderedTargetIsFoundWithSubPixelCornersInEveryPlannedImage) {
  const CalibrationPlan& plan = *plan_;
  const TargetMount mount = nominalTargetMount();
  const StereoRig rig = cell::defaultRig();
  sim::Scene scene;
  const int gripper = scene.addBody();
  sim::Chessboard cb;
  cb.cols = mount.target.cols;
  cb.rows = mount.target.rows;
  cb.square_m = mount.target.square_m;
  cb.border_m = mount.border_m;
  scene.addChessboardTarget(gripper, mount.T_g_t, cb);
  sim::Renderer cams[2] = {sim::Renderer(rig.cam[0], rig.width, rig.height),
                           sim::Renderer(rig.cam[1], rig.width, rig.height)};
  GrayImage img(rig.width, rig.height);
  const std::vector<Vec3> model = calib::modelPoints(mount.target);
  int found = 0, images = 0;
  double sum2 = 0.0, worst = 0.0;
  int n = 0;
  for (std::size_t i = 0; i < plan.poses.size(); ++i) {
    scene.setBodyPose(gripper, plan.poses[i].T_b_g);
    for (int k = 0; k < 2; ++k) {
      ++images;
      ASSERT_EQ(cams[k].render(scene, rig.T_c_b(k), sim::SensorModel{}, 10 * i + k, img.mutableView()),
                sim::RenderStatus::kOk);
      const calib::Chessboard c = calib::detectChessboard(img.view(), mount.target);
      if (!c.found) continue;
      ++found;
      const Pose T_c_t = rig.T_c_b(k) * plan.poses[i].T_b_g * mount.T_g_t;
      for (std::size_t j = 0; j < model.size(); ++j) {
        const double e = (c.corners[j] - project(rig.cam[k], T_c_t * model[j])).norm();
        sum2 += e * e;
        worst = std::max(worst, e);
        ++n;
      }
    }
  }
  const double rms = std::sqrt(sum2 / (2.0 * n));
  std::printf("rendered plan: target found in %d of %d images, corner rms %.3f px, worst %.3f px\n", found, images,
              rms, worst);
  EXPECT_GE(found, images * 95 / 100);
  EXPECT_LT(rms, 0.1);
  EXPECT_LT(worst, 0.5);
}

TEST_F(CalibrationPlanTest, PredictedBoundIsTheCalibrationsSpreadAndInsideTheTolerances) {
  const CalibrationPlan& plan = *plan_;
  const TargetMount mount = nominalTargetMount();
  const StereoRig rig = cell::defaultRig();
  constexpr int kPoses = 25, kSeeds = 20;
  constexpr double kSigmaPx = 0.05;  // the rendered corners' accuracy (test above)
  calib::SystemParameters truth;
  truth.cam = {rig.cam[0], rig.cam[1]};
  truth.T_c1_b = rig.T_c1_b;
  truth.T_c1_c2 = rig.T_c1_c2;
  truth.T_t_g = mount.T_g_t.inverse();
  std::vector<Pose> poses;
  for (int i = 0; i < kPoses; ++i) poses.push_back(plan.poses[static_cast<std::size_t>(i)].T_b_g);
  Eigen::VectorXd sum2 = Eigen::VectorXd::Zero(28);
  std::mt19937 rng(5);
  for (int s = 0; s < kSeeds; ++s) {
    calib::SystemObservations obs = calib::virtualObservations(truth, poses, mount.target, kSigmaPx, rng);
    obs.width = rig.width;
    obs.height = rig.height;
    const calib::CalibrationRun run = calib::calibrateSystem(obs, calib::thesisOptions());
    sum2 += calib::systemParameterError(obs, run.final.params, truth, calib::thesisCameraModel()).cwiseAbs2();
  }
  const Eigen::VectorXd rms = (sum2 / kSeeds).cwiseSqrt();
  const calib::SystemSigma p = predictedSigma(plan, kPoses, kSigmaPx);
  const double predicted[] = {p.cam[0](0), p.cam[0](3), p.cam[0](4), p.hand_eye.translation_m.norm(), p.hand_eye.rotation_rad.norm(),
                              p.T_c1_c2.translation_m.norm(), p.T_c1_c2.rotation_rad.norm()};
  const double measured[] = {rms(0), rms(3), rms(4), rms.segment<3>(13).norm(), rms.segment<3>(10).norm(),
                             rms.segment<3>(19).norm(), rms.segment<3>(16).norm()};
  const char* names[] = {"alpha1 px", "u01 px", "v01 px", "T_c1_b t m", "T_c1_b w rad", "T_c1_c2 t m", "T_c1_c2 w rad"};
  for (int i = 0; i < 7; ++i) {
    std::printf("%-14s predicted %.3g  Monte Carlo rms %.3g (%d seeds, %.2f px)\n", names[i], predicted[i], measured[i],
                kSeeds, kSigmaPx);
    EXPECT_GT(measured[i], 0.6 * predicted[i]) << names[i];
    EXPECT_LT(measured[i], 1.6 * predicted[i]) << names[i];
  }
  // Three standard deviations inside the acceptance tolerances.
  EXPECT_LT(3 * p.cam[0][0], 0.005 * rig.cam[0].K(0, 0));
  EXPECT_LT(3 * std::max(p.cam[0][3], p.cam[0][4]), 3.0);
  EXPECT_LT(3 * p.hand_eye.translation_m.norm(), 0.005);
  EXPECT_LT(3 * p.hand_eye.rotation_rad.norm(), 0.3 * kRadPerDeg);
  EXPECT_LT(3 * p.T_c1_c2.translation_m.norm(), 0.003);
  EXPECT_LT(3 * p.T_c1_c2.rotation_rad.norm(), 0.2 * kRadPerDeg);
}

TEST_F(CalibrationPlanTest, TheToolInFrontOfTheTargetHidesIt) {
  const TargetMount mount = nominalTargetMount();
  const StereoRig rig = cell::defaultRig();
  const Joints& q = plan_->poses[0].q;
  EXPECT_TRUE(targetUnoccluded(rig, *robot_, mount, q));
  // The same plate 25 cm further along its own z (away from the cameras): the gripper is now
  // between them and it.
  TargetMount behind = mount;
  behind.T_g_t.translation() += mount.T_g_t.linear().col(2) * 0.25;
  EXPECT_FALSE(targetUnoccluded(rig, *robot_, behind, q));
}

TEST_F(CalibrationPlanTest, NearestFirstOrderIsAPermutationNoLongerThanThePlansOrder) {
  const TargetMount mount = nominalTargetMount();
  constexpr int kCount = 12;
  int order[kCount];
  const bool nearest = orderNearestFirst(*robot_, mount, plan_->poses.data(), kCount, config_->q_reference, *config_, order);
  std::vector<int> sorted(order, order + kCount);
  std::sort(sorted.begin(), sorted.end());
  for (int i = 0; i < kCount; ++i) EXPECT_EQ(sorted[static_cast<std::size_t>(i)], i);
  auto length = [&](const int* o) {
    double t = robot_->jointDistance(config_->q_reference, plan_->poses[static_cast<std::size_t>(o[0])].q);
    for (int i = 1; i < kCount; ++i)
      t += robot_->jointDistance(plan_->poses[static_cast<std::size_t>(o[i - 1])].q,
                                 plan_->poses[static_cast<std::size_t>(o[i])].q);
    return t;
  };
  int given[kCount];
  for (int i = 0; i < kCount; ++i) given[i] = i;
  if (nearest) {
    EXPECT_LE(length(order), length(given));
  }
  // A floor above everything: no move is clear, the given order comes back.
  PlanConfig high = *config_;
  high.floor_z_m = 5.0;
  EXPECT_FALSE(orderNearestFirst(*robot_, mount, plan_->poses.data(), kCount, config_->q_reference, high, order));
  for (int i = 0; i < kCount; ++i) EXPECT_EQ(order[i], i);
}

TEST(CalibrationPlan, ImpossibleRequirementsSayWhichCheckFailed) {
  PlanConfig config;
  config.q_reference = referenceJoints();
  config.floor_z_m = 3.0;
  try {
    planCalibrationPoses(cell::defaultRig(), nominalTargetMount(), Irb2000(), config);
    FAIL() << "no error";
  } catch (const calib::CalibError& e) {
    EXPECT_NE(std::string(e.what()).find("too low"), std::string::npos) << e.what();
  }
  config.floor_z_m = 1.3;
  config.pose_count = kMaxPlanPoses + 1;
  EXPECT_THROW(planCalibrationPoses(cell::defaultRig(), nominalTargetMount(), Irb2000(), config), calib::CalibError);
}

}  // namespace
}  // namespace vgfc::mission::calibrate
