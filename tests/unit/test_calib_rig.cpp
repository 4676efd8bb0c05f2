// src/calib/rig_problem: the joint problem (2.8) of every mode against finite differences of
// the prediction through predictCorner (an independent path through the chain), its normal
// equations against its dense Jacobian, and the first-order robot pose model.
#include <gtest/gtest.h>

#include "calib/rig_problem.hpp"
#include "calib/system.hpp"
#include "support/calib_scenes.hpp"

namespace vgfc::calib {
namespace {

// The corners of every seen view through decode() and predictCorner, in the problem's row order.
Eigen::VectorXd predictAll(const RigProblem& problem, const SystemObservations& obs, const Eigen::VectorXd& x) {
  const SystemParameters p = problem.decode(x);
  Eigen::VectorXd f(2 * problem.corners());
  int row = 0;
  for (int i = 0; i < obs.views(); ++i)
    for (int k = 0; k < obs.cameras; ++k)
      if (obs.seen(k, i))
        for (const Vec3& m : obs.model) {
          f.segment<2>(row) = predictCorner(p, obs, i, k, m) - obs.corners[k][i][row / 2 % obs.model.size()];
          row += 2;
        }
  return f;
}

struct Case {
  RigMode mode;
  int cameras;
  CameraModel model;
  bool scale, first_order, cameras_free;
};

TEST(CalibRigProblem, JacobianMatchesFiniteDifferencesInEveryMode) {
  const CameraModel plumb{DistortionModel::kPlumbBob, true}, k1k2{DistortionModel::kK1K2, false};
  const Case cases[] = {
      {RigMode::kCamera, 1, plumb, false, false, true},      {RigMode::kStereo, 2, k1k2, false, false, true},
      {RigMode::kEyeToHand, 2, thesisCameraModel(), false, false, true},
      {RigMode::kEyeToHand, 2, plumb, true, true, true},     {RigMode::kEyeToHand, 1, k1k2, false, false, false},
      {RigMode::kEyeInHand, 1, plumb, true, true, true},     {RigMode::kEyeInHand, 2, k1k2, false, true, true},
  };
  unsigned seed = 1;
  for (const Case& c : cases) {
    test::CalibSceneSpec spec;
    spec.mode = c.mode;
    spec.cameras = c.cameras;
    spec.views = 6;
    spec.plumb_bob = true;
    spec.pose_error_rad = 1e-3;
    spec.pose_error_m = 1e-3;
    const test::CalibScene s = test::calibScene(spec, seed++);
    SystemParameters start = s.truth;
    start.target_scale = 1.01;
    start.robot = robotPoseFrame(s.obs.T_b_g);
    start.robot.first_order = c.first_order;
    for (int a = 0; a < 6 && c.first_order; ++a)
      for (int b = 0; b < 6; ++b) start.robot.gains(a, b) = 1e-3 * std::sin(a + 2.0 * b);
    RigLayout layout;
    layout.camera = c.model;
    layout.target_scale = c.scale;
    layout.first_order = c.first_order;
    layout.cameras_free = c.cameras_free;
    const RigProblem problem(s.obs, start, layout);
    Eigen::VectorXd x = problem.initialVector();
    for (int q = 0; q < x.size(); ++q) x(q) += 1e-3 * std::cos(3.0 * q);  // away from w = 0
    Eigen::VectorXd f;
    Eigen::MatrixXd j;
    problem.evaluate(x, &f, &j);
    ASSERT_EQ(j.cols(), problem.parameters());
    EXPECT_LT((f.head(2 * problem.corners()) - predictAll(problem, s.obs, x)).norm(), 1e-9) << toString(c.mode);
    const std::vector<std::string> names = problem.names();
    for (int q = 0; q < problem.parameters(); ++q) {
      const double h = std::max(1e-7, 1e-7 * std::abs(x(q)));
      Eigen::VectorXd xp = x, xm = x;
      xp(q) += h;
      xm(q) -= h;
      const Eigen::VectorXd fd = (predictAll(problem, s.obs, xp) - predictAll(problem, s.obs, xm)) / (2 * h);
      const Eigen::VectorXd an = j.col(q).head(fd.size());
      EXPECT_LT((fd - an).norm(), 2e-5 * (1.0 + an.norm())) << toString(c.mode) << " " << c.cameras << " cameras: " << names[q];
    }
    // The normal equations are J^T J and J^T f of the dense problem, the prior included.
    Eigen::MatrixXd a;
    Eigen::VectorXd g;
    double cost;
    problem.normalEquations(x, &a, &g, &cost);
    EXPECT_LT((a - j.transpose() * j).norm(), 1e-8 * a.norm());
    EXPECT_LT((g - j.transpose() * f).norm(), 1e-8 * (1.0 + g.norm()));
    EXPECT_NEAR(cost, f.squaredNorm(), 1e-9 * (1.0 + cost));
    EXPECT_NEAR(problem.cost(x), cost, 1e-9 * (1.0 + cost));
  }
}

// The pose-error Jacobian is that of a perturbation of the reported flange pose T_b_g E(d).
TEST(CalibRigProblem, PoseErrorJacobianIsTheFlangePerturbation) {
  for (RigMode mode : {RigMode::kEyeToHand, RigMode::kEyeInHand}) {
    test::CalibSceneSpec spec;
    spec.mode = mode;
    spec.views = 4;
    const test::CalibScene s = test::calibScene(spec, 20);
    const RigProblem problem(s.obs, s.truth, RigLayout{});
    const ViewJacobian v = problem.view(problem.initialVector(), 0, true);
    for (int q = 0; q < 6; ++q) {
      const double h = 1e-7;
      auto shifted = [&](double e) {
        SystemObservations o = s.obs;
        Vec6 d = Vec6::Zero();
        d(q) = e;
        o.T_b_g[0] = o.T_b_g[0] * poseIncrement(d);
        const RigProblem pq(o, s.truth, RigLayout{});
        return Eigen::VectorXd(pq.view(pq.initialVector(), 0).r);
      };
      const Eigen::VectorXd fd = (shifted(h) - shifted(-h)) / (2 * h);
      EXPECT_LT((fd - v.j_pose.col(q)).norm(), 1e-5 * (1.0 + fd.norm())) << toString(mode) << " d" << q;
    }
  }
}

// corrected() applies E(G z) to the reported pose; z is the pose's normalised deviation from the
// mean, zero at the mean.
TEST(CalibRigProblem, FirstOrderModelCorrectsByTheGainsTimesTheDeviation) {
  test::Rng rng(3);
  std::vector<Pose> poses;
  for (int i = 0; i < 10; ++i) poses.push_back(makePose(rotationFromAngleAxis(0.3 * rng.box(1.0)), rng.box(0.2)));
  RobotPoseModel m = robotPoseFrame(poses);
  EXPECT_LT(m.features(m.mean).norm(), 1e-12);
  double zp = 0, zr = 0;
  for (const Pose& p : poses) zp += m.features(p).head<3>().squaredNorm(), zr += m.features(p).tail<3>().squaredNorm();
  EXPECT_NEAR(zp / 30, 1.0, 1e-9);  // unit RMS deviation per axis
  EXPECT_NEAR(zr / 30, 1.0, 1e-2);
  m.first_order = true;
  m.gains(3, 0) = 0.002;  // 2 mm of x error per unit position deviation in x
  const Pose p = poses[4];
  const Pose c = m.corrected(p);
  const Vec3 expected = p * Vec3(0.002 * m.features(p)(0), 0, 0);
  EXPECT_LT((c.translation() - expected).norm(), 1e-12);
}

}  // namespace
}  // namespace vgfc::calib
