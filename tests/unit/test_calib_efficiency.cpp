// src/calib: the step-3 estimator of (2.8) is efficient (its errors reach the Cramer-Rao bound)
// and meets the thesis' accuracy on its rig (section 3.1). Its own binary: 400 calibrations.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "base/units.hpp"
#include "calib/least_squares.hpp"
#include "calib/system.hpp"
#include "calib/thesis_rig.hpp"
#include "math/pose.hpp"
#include "math/rotation.hpp"

namespace vgfc::calib {
namespace {

SystemObservations thesisData(double sigma_px, unsigned seed) {
  std::mt19937 rng(seed);
  return virtualObservations(thesisRig(), thesisStudyPoses(), thesisTarget(), sigma_px, rng);
}

// Over many seeds at sigma = 0.1 px, the RMS error of every step-3 parameter is within 15% of
// its Cramer-Rao bound sigma sqrt(diag (J^T J)^{-1}) from the Jacobian at the truth. The RMS
// of n Gaussian errors has a relative spread of 1/sqrt(2n); 400 seeds make that 3.5%, so 15%
// is a 4-sigma bound for each of the 28 parameters (50 seeds would give 10% and fail by
// chance). The covariance the estimator reports is checked against the same bound.
TEST(CalibOracle, Step3IsEfficientAndWithinTheThesisAccuracy) {
  const double sigma = 0.1;
  const int seeds = 400;
  const SystemParameters truth = thesisRig();
  const SystemObservations exact = thesisData(0.0, 0);
  const Eigen::VectorXd crb = (sigma * sigma * inverseNormalMatrix(systemJacobian(exact, truth, thesisCameraModel()))).diagonal().cwiseSqrt();
  const std::vector<std::string> names = systemParameterNames(exact, thesisCameraModel());
  Eigen::VectorXd sum2 = Eigen::VectorXd::Zero(crb.size());
  Eigen::VectorXd reported = Eigen::VectorXd::Zero(crb.size());
  // Mean absolute errors over the first 50 seeds, per translation component and Euler angle
  // (the measure of Figures 3.3-3.5), for T_c1_b, T_c1_c2, T_t_g.
  Eigen::Matrix<double, 6, 3> mean_abs = Eigen::Matrix<double, 6, 3>::Zero();
  for (int s = 0; s < seeds; ++s) {
    const CalibrationRun run = calibrateSystem(thesisData(sigma, 1000 + s), thesisOptions());
    ASSERT_TRUE(run.final.converged) << "seed " << s;
    sum2 += systemParameterError(exact, run.final.params, truth, thesisCameraModel()).cwiseAbs2();
    reported += run.final.covariance.diagonal().cwiseSqrt();
    if (s < 50) {
      const Pose* est[3] = {&run.final.params.T_c1_b, &run.final.params.T_c1_c2, &run.final.params.T_t_g};
      const Pose* tru[3] = {&truth.T_c1_b, &truth.T_c1_c2, &truth.T_t_g};
      for (int q = 0; q < 3; ++q) {
        mean_abs.col(q).head<3>() += (est[q]->translation() - tru[q]->translation()).cwiseAbs() / 50.0;
        mean_abs.col(q).tail<3>() += (eulerXYZFromRotation(est[q]->linear()) - eulerXYZFromRotation(tru[q]->linear()))
                                         .cwiseAbs() * (kDegPerRad / 50.0);
      }
    }
  }
  const Eigen::VectorXd rms = (sum2 / seeds).cwiseSqrt();
  reported /= seeds;
  double lo = 1e9, hi = 0;
  for (int p = 0; p < crb.size(); ++p) {
    lo = std::min(lo, rms(p) / crb(p));
    hi = std::max(hi, rms(p) / crb(p));
    std::printf("%-12s rms %.4g  crb %.4g  ratio %.3f  reported sigma / crb %.3f\n", names[p].c_str(), rms(p), crb(p),
                rms(p) / crb(p), reported(p) / crb(p));
    EXPECT_NEAR(rms(p) / crb(p), 1.0, 0.15) << names[p] << " rms " << rms(p) << " crb " << crb(p);
    EXPECT_NEAR(reported(p) / crb(p), 1.0, 0.05) << names[p];
  }
  std::printf("rms / crb over %d seeds: %.3f .. %.3f\n", seeds, lo, hi);
  std::printf("mean |error| over 50 seeds (rows tx ty tz [m], theta x y z [deg]; columns T_c1_b T_c1_c2 T_t_g):\n");
  for (int r = 0; r < 6; ++r)
    std::printf("  %.4g %.4g %.4g\n", mean_abs(r, 0), mean_abs(r, 1), mean_abs(r, 2));
  // The thesis' "< 1 cm, < 1 deg" (section 4) for every pose.
  EXPECT_LT(mean_abs.topRows<3>().maxCoeff(), 0.01) << mean_abs;
  EXPECT_LT(mean_abs.bottomRows<3>().maxCoeff(), 1.0) << mean_abs;
}

}  // namespace
}  // namespace vgfc::calib
