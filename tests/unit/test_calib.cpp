// src/calib: the three steps of the calibration (thesis 2.2) against exact data, finite
// differences, degenerate pose sets, robust loss and distortion. The statistical claims (the
// Cramer-Rao bound, OpenCV as an oracle) are in test_calib_oracle.cpp.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "base/units.hpp"
#include "calib/diagnostics.hpp"
#include "calib/hand_target.hpp"
#include "calib/least_squares.hpp"
#include "calib/parameters.hpp"
#include "calib/rig.hpp"
#include "calib/system.hpp"
#include "calib/thesis_rig.hpp"
#include "calib/zhang.hpp"
#include "math/pose.hpp"
#include "math/rotation.hpp"
#include "support/random.hpp"

namespace vgfc::calib {
namespace {

SystemObservations thesisData(double sigma_px, unsigned seed) {
  std::mt19937 rng(seed);
  return virtualObservations(thesisRig(), thesisStudyPoses(), thesisTarget(), sigma_px, rng);
}

double rotErrDeg(const Pose& a, const Pose& b) { return rotationAngle(a.linear().transpose() * b.linear()) * kDegPerRad; }
double transErrM(const Pose& a, const Pose& b) { return (a.translation() - b.translation()).norm(); }

TEST(CalibParameters, RightJacobianMatchesFiniteDifferences) {
  test::Rng rng(1);
  for (int trial = 0; trial < 50; ++trial) {
    const Vec3 w = rng.unitVector() * rng.uniform(0.0, 2.5);
    const Vec3 p = rng.box(1.0);
    const Mat3 jr = rightJacobianSO3(w);
    const double h = 1e-6;
    for (int c = 0; c < 3; ++c) {
      const Vec3 dw = Vec3::Unit(c) * h;
      const Vec3 fd = (rotationFromAngleAxis(w + dw) * p - rotationFromAngleAxis(w - dw) * p) / (2 * h);
      const Vec3 an = -rotationFromAngleAxis(w) * skew(p) * jr.col(c);
      EXPECT_LT((fd - an).norm(), 1e-8);
    }
  }
}

TEST(CalibThesisRig, StudyPosesKeepTheTargetInBothImagesAt15To2m) {
  const SystemParameters rig = thesisRig();
  const auto model = modelPoints(thesisTarget());
  for (const Pose& p : thesisStudyPoses())
    for (int k = 0; k < 2; ++k) {
      const Pose T_c_b = k == 0 ? rig.T_c1_b : Pose(rig.T_c1_c2.inverse() * rig.T_c1_b);
      const Pose T_c_t = T_c_b * p * rig.T_t_g.inverse();
      const double d = (T_c_t * Vec3(0.056, 0.04, 0)).norm();
      EXPECT_GT(d, 1.45);
      EXPECT_LT(d, 2.05);
      EXPECT_GT(T_c_t.linear().col(2).dot(T_c_t.translation().normalized()), 0.5);  // printed side faces it
      for (const Vec3& m : model) {
        const Vec2 uv = predictCorner(rig, RigMode::kEyeToHand, p, k, m);
        EXPECT_TRUE(uv.x() > 5 && uv.y() > 5 && uv.x() < 315 && uv.y() < 235) << uv.transpose();
      }
    }
}

TEST(CalibZhang, ClosedFormIsExactOnNoiseFreeViews) {
  const SystemObservations obs = thesisData(0.0, 1);
  const SystemParameters rig = thesisRig();
  for (int k = 0; k < 2; ++k) {
    const CameraCalibration c = calibrateCameraClosedForm(obs.model, obs.corners[k]);
    EXPECT_LT((c.camera.K - rig.cam[k].K).norm(), 1e-5 * rig.cam[k].K.norm()) << c.camera.K;
    EXPECT_LT(c.rms_px, 1e-6);
    const Pose T_c_b = k == 0 ? rig.T_c1_b : Pose(rig.T_c1_c2.inverse() * rig.T_c1_b);
    for (std::size_t i = 0; i < obs.T_b_g.size(); ++i) {
      const Pose truth = T_c_b * obs.T_b_g[i] * rig.T_t_g.inverse();
      EXPECT_LT(transErrM(c.T_c_t[i], truth), 1e-7);
      EXPECT_LT(rotErrDeg(c.T_c_t[i], truth), 1e-6);
    }
  }
}

TEST(CalibZhang, RefinementLowersTheErrorOfTheClosedForm) {
  const SystemObservations obs = thesisData(0.3, 2);
  const CameraCalibration c0 = calibrateCameraClosedForm(obs.model, obs.corners[0]);
  RefineOptions thesis;
  thesis.model = thesisCameraModel();
  const CameraCalibration c1 = refineCamera(obs.model, obs.corners[0], c0, thesis);
  EXPECT_LT(c1.rms_px, c0.rms_px);
  // The RMS of the 2-D corner error: sigma sqrt(2) sqrt(1 - parameters / residuals).
  EXPECT_NEAR(c1.rms_px, 0.3 * std::sqrt(2.0) * std::sqrt(1.0 - 53.0 / 768.0), 0.03);
}

TEST(CalibZhang, TooFewOrIdenticalViewsAreErrors) {
  const SystemObservations obs = thesisData(0.0, 3);
  std::vector<ViewCorners> two(obs.corners[0].begin(), obs.corners[0].begin() + 2);
  try {
    calibrateCameraClosedForm(obs.model, two);
    FAIL();
  } catch (const CalibError& e) {
    EXPECT_NE(std::string(e.what()).find("at least 3 views"), std::string::npos) << e.what();
  }
  std::vector<ViewCorners> same(3, obs.corners[0][0]);
  EXPECT_THROW(calibrateCameraClosedForm(obs.model, same), CalibError);
}

TEST(CalibHandTarget, TsaiLenzIsExactOnNoiseFreePoses) {
  test::Rng rng(4);
  for (int trial = 0; trial < 20; ++trial) {
    const Pose X = rng.pose(0.4), T_c_b = rng.pose(2.0);
    std::vector<Pose> cam, robot;
    for (int i = 0; i < 5; ++i) {
      const Pose T_b_g = rng.pose(1.0);
      robot.push_back(T_b_g);
      cam.push_back(T_c_b * T_b_g * X.inverse());  // T_c_t = T_c_b T_b_g T_g_t
    }
    const HandTarget ht = handTargetCalibration(cam, robot);
    EXPECT_LT(transErrM(ht.T_t_g, X), 1e-9);
    EXPECT_LT(rotErrDeg(ht.T_t_g, X), 1e-7);
    EXPECT_LT(transErrM(ht.T_c_b, T_c_b), 1e-9);
    EXPECT_EQ(ht.pairs_used, 10);
  }
}

std::string handTargetError(const std::vector<Pose>& cam, const std::vector<Pose>& robot) {
  try {
    handTargetCalibration(cam, robot);
  } catch (const CalibError& e) {
    return e.what();
  }
  return "";
}

TEST(CalibHandTarget, UnobservablePoseSetsSayWhatIsMissing) {
  test::Rng rng(5);
  const Pose X = rng.pose(0.4), T_c_b = rng.pose(2.0);
  auto views = [&](const std::vector<Pose>& robot) {
    std::vector<Pose> cam;
    for (const Pose& p : robot) cam.push_back(T_c_b * p * X.inverse());
    return cam;
  };
  std::vector<Pose> two{rng.pose(1.0), rng.pose(1.0)};
  EXPECT_NE(handTargetError(views(two), two).find("at least 3 robot poses"), std::string::npos);
  // Rotations about one axis only (any translations): parallel axes.
  const Vec3 axis = rng.unitVector();
  std::vector<Pose> parallel;
  for (int i = 0; i < 6; ++i) parallel.push_back(makePose(rotationFromAngleAxis(axis * 0.3 * i), rng.box(0.5)));
  EXPECT_NE(handTargetError(views(parallel), parallel).find("parallel"), std::string::npos);
  // Pure translations: no rotation at all.
  std::vector<Pose> shifted;
  const Mat3 r = rng.rotation();
  for (int i = 0; i < 6; ++i) shifted.push_back(makePose(r, rng.box(0.5)));
  EXPECT_NE(handTargetError(views(shifted), shifted).find("too small"), std::string::npos);
}

TEST(CalibSystem, RecoversTheThesisRigFromNoiseFreeData) {
  const SystemObservations obs = thesisData(0.0, 6);
  const SystemParameters rig = thesisRig();
  const CalibrationRun run = calibrateSystem(obs, thesisOptions());
  const Eigen::VectorXd e = systemParameterError(obs, run.final.params, rig, thesisCameraModel());
  EXPECT_LT(e.cwiseAbs().maxCoeff(), 1e-6) << e.transpose();
  EXPECT_LT(run.final.rms_px, 1e-7);
  EXPECT_TRUE(run.final.converged);
  EXPECT_EQ(run.final.corners, 2 * 8 * 48);
}

TEST(CalibSystem, BothSolversReachTheSameMinimum) {
  const SystemObservations obs = thesisData(0.2, 11);
  const InitialEstimate init = initialiseSystem(obs, thesisOptions());
  SystemOptions a = thesisOptions(), b = thesisOptions();
  b.solver = LeastSquaresSolver::kEigenMinpack;
  const SystemCalibration ra = optimiseSystem(obs, init.params, a), rb = optimiseSystem(obs, init.params, b);
  EXPECT_NEAR(ra.rms_px, rb.rms_px, 1e-9);
  const Eigen::VectorXd d = systemParameterError(obs, ra.params, rb.params, thesisCameraModel());
  const Eigen::VectorXd sd = ra.covariance.diagonal().cwiseSqrt();
  for (int p = 0; p < d.size(); ++p) EXPECT_LT(std::abs(d(p)), 1e-4 * sd(p)) << systemParameterNames(obs, thesisCameraModel())[p];
}

// Outliers: 5% of the corners moved by 3-6 px. Huber and Cauchy stay near the truth; plain
// least squares does not.
TEST(CalibSystem, RobustLossResistsOutliers) {
  SystemObservations obs = thesisData(0.1, 12);
  test::Rng rng(13);
  for (int k = 0; k < 2; ++k)
    for (auto& v : obs.corners[k])
      for (Vec2& c : v)
        if (rng.uniform(0, 1) < 0.05) c += rng.unitVector().head<2>().normalized() * rng.uniform(3, 6);
  const SystemParameters truth = thesisRig();
  auto error = [&](RobustLoss loss) {
    SystemOptions o = thesisOptions();
    o.loss = loss;
    o.loss_scale_px = 0.3;
    const CalibrationRun run = calibrateSystem(obs, o);
    return poseDistance(run.final.params.T_c1_b, truth.T_c1_b).translation_m;
  };
  const double plain = error(RobustLoss::kNone), huber = error(RobustLoss::kHuber), cauchy = error(RobustLoss::kCauchy);
  std::printf("T_c1_b error with 5%% outliers: least squares %.1f mm, Huber %.1f mm, Cauchy %.1f mm\n", plain * 1e3,
              huber * 1e3, cauchy * 1e3);
  EXPECT_LT(huber, 0.5 * plain);
  EXPECT_LT(cauchy, 0.5 * plain);
}

// Radial distortion (k1, k2) in the data: estimated with the option, and the fit reaches the
// noise level, which it cannot without it.
TEST(CalibSystem, EstimatesRadialDistortion) {
  SystemParameters truth = thesisRig();
  truth.cam[0].k1 = -0.35, truth.cam[0].k2 = 0.2, truth.cam[1].k1 = -0.25, truth.cam[1].k2 = 0.1;
  std::mt19937 gen(14);
  const SystemObservations obs = virtualObservations(truth, thesisStudyPoses(), thesisTarget(), 0.05, gen);
  SystemOptions with = thesisOptions();
  with.camera.distortion = DistortionModel::kK1K2;
  const CalibrationRun run = calibrateSystem(obs, with);
  const CalibrationRun without = calibrateSystem(obs, thesisOptions());
  EXPECT_LT(run.final.rms_px, 0.08);
  EXPECT_GT(without.final.rms_px, run.final.rms_px);
  for (int k = 0; k < 2; ++k) {
    EXPECT_NEAR(run.final.params.cam[k].k1, truth.cam[k].k1, 4 * run.final.sigma.cam[k](5) + 1e-3);
    EXPECT_NEAR(run.final.params.cam[k].k2, truth.cam[k].k2, 4 * run.final.sigma.cam[k](6) + 1e-3);
  }
}

// Results no real rig has are named (the tool refuses them with exit 2): each spoiled from the
// true thesis rig, which passes.
TEST(CalibDiagnostics, ImplausibleResultsSayWhatIsWrong) {
  SystemObservations obs = thesisData(0.0, 1);
  obs.width = 320, obs.height = 240;
  SystemCalibration cal;
  cal.params = thesisRig();
  cal.rms_px = 0.1;
  EXPECT_EQ(implausibleResult(obs, cal), "");
  auto spoiled = [&](auto spoil) {
    SystemCalibration c = cal;
    spoil(&c);
    return implausibleResult(obs, c);
  };
  EXPECT_NE(spoiled([](SystemCalibration* c) { c->params.cam[1].K(1, 1) = -c->params.cam[1].K(1, 1); })
                .find("camera 2: a focal length is not positive"),
            std::string::npos);
  EXPECT_NE(spoiled([](SystemCalibration* c) { c->params.cam[0].K(0, 2) = -4.0; }).find("camera 1: the principal point"),
            std::string::npos);
  // d/dr r (1 + k1 r^2) = 1 + 3 k1 r^2 turns negative from r = 0.33 for k1 = -3, outside the
  // corners' radius, and from r = 0.09 for k1 = -40, inside it.
  EXPECT_EQ(spoiled([](SystemCalibration* c) { c->params.cam[0].k1 = -3.0; }), "");
  EXPECT_NE(spoiled([](SystemCalibration* c) { c->params.cam[0].k1 = -40.0; }).find("folds back"), std::string::npos);
  EXPECT_NE(spoiled([](SystemCalibration* c) { c->rms_px = 5.0; }).find("are the poses in image order"), std::string::npos);
  EXPECT_NE(spoiled([](SystemCalibration* c) { c->holdout_rms_px = 5.0; }).find("held-out rms 5.0 px"), std::string::npos);
}

}  // namespace
}  // namespace vgfc::calib
