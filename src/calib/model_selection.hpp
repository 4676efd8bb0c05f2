// The robot error model of step 3 (system.hpp) chosen by the data, its held-out figure and the
// sigmas' second source:
//   - k-fold cross-validation: the poses are dealt into k folds (pose i into fold i mod k); each
//     candidate is fitted on all poses but a fold and predicts that fold's corners through the
//     robot poses alone (no image of the fold is used); its figure is the RMS over all folds.
//     Steps 1-2 are re-run on every fold; step 3 starts from the candidate's fit on all poses.
//   - one-standard-error rule: the simplest candidate (closed form, images, exact, first order
//     with the strongest prior first) whose mean fold error exceeds the best's by at most the
//     standard error of the paired fold differences;
//   - grouped jackknife: the spread of the chosen candidate's fold fits,
//     var = (k - 1) / k sum_f (p_f - p_mean)^2, an uncertainty that holds whatever the errors'
//     correlation between the corners of a pose; each reported sigma is the larger of this and
//     the model's (the sandwich covariance of optimiseSystem).
//   - the half-vs-half check (checkHalves): calibrate on the poses at even positions, predict
//     the others' corners through their robot poses alone, and the reverse; each parameter's
//     disagreement between the halves in units of its combined sigma,
//     z = |p_0 - p_1| / sqrt(s_0^2 + s_1^2): honest sigmas keep every z below 3.
// Host / init-time code (allocates).
#pragma once

#include <array>
#include <string>
#include <vector>

#include "calib/system.hpp"

namespace vgfc::calib {

// `run` holds steps 1-2 and the exact step 3 on all poses; on return run->final is the chosen
// candidate's calibration with holdout_rms_px, folds and candidates filled. Without enough poses
// for the folds (fewer than 4, or options.folds < 2) the requested model is fitted without them.
void chooseRobotErrorModel(const SystemObservations& obs, const SystemOptions& options, CalibrationRun* run);

struct HalvesCheck {
  std::array<SystemCalibration, 2> half;  // [h]: fitted on the poses at positions i % 2 == h
  double holdout_rms_px = 0.0;            // both halves' predictions of the other, over all corners
  std::vector<std::string> names;         // the compared parameters (systemParameterNames)
  Eigen::VectorXd z;                      // in names' order; 0 where neither half has a sigma
  int worst() const;                      // the index of the largest z
};
// Robot modes, at least 8 poses (3 per half and more); throws CalibError otherwise.
HalvesCheck checkHalves(const SystemObservations& obs, const SystemOptions& options);

}  // namespace vgfc::calib
