// Checks of a finished calibration (system.hpp) that a user acts on:
//   - implausibleResult: a result no real rig has (the message says why, and what to check):
//     a focal length <= 0, a principal point outside the image, a radial distortion that folds
//     back inside the radius the corners cover (OpenCV's documentation calls a non-monotonic
//     distortion a calibration failure), an RMS or held-out error above 1 % of the image
//     diagonal (shuffled or inverted robot poses, a wrong square size, images of another rig);
//   - unmodelledDistortion, unmodelledSkew: the score test of a larger camera model: one
//     Gauss-Newton step from the fit with the larger model's extra terms at zero predicts the
//     RMS that model would reach (at the fit the gradient is nonzero only along those terms, so
//     the predicted reduction is g^T A^{-1} g; away from it, the difference of the two models'
//     steps). The distortion on each camera's image fit (step 1): a radial pattern in the
//     residuals (the pinhole on a distorted lens, k1 k2 on a fish-eye) shows as a large one. The
//     skew on the final fit: a sheared pixel grid (the thesis' cameras, 1-2 px of skew) is
//     nearly invisible in one camera's image fit, where each view's pose and the principal
//     point take it up, but not once the views are tied together by the robot or the stereo rig.
// Host / init-time code (allocates).
#pragma once

#include <algorithm>
#include <string>
#include <vector>

#include "calib/system.hpp"

namespace vgfc::calib {

// Empty when plausible, else the reason (one sentence).
std::string implausibleResult(const SystemObservations& obs, const SystemCalibration& cal);

struct ModelTest {
  int camera = 0;
  CameraModel model;         // fitted
  CameraModel next;          // tested (== model: nothing above it)
  double rms_px = 0.0;       // the fit tested (a camera's image fit; the final fit for the skew)
  double next_rms_px = 0.0;  // predicted with `next`
  double statistic = 0.0;    // skew: the cost's predicted drop over the residual variance
  int dof = 0;               // skew: its degrees of freedom (the terms tested)
  bool tested() const { return next.distortion != model.distortion || next.skew != model.skew; }
  // Distortion: a reduction of more than 10 % and 0.02 px. Skew (one or two terms, which a
  // rigid rig cannot absorb): more than 5 % and a statistic above 20 (chi^2 with 2 degrees of
  // freedom exceeds 18.4 once in 10^4 when the skew is 0).
  bool significant() const {
    if (!tested()) return false;
    if (next.skew != model.skew) return rms_px - next_rms_px > 0.05 * rms_px && statistic > 20.0;
    return rms_px - next_rms_px > std::max(0.1 * rms_px, 0.02);
  }
};

// One test per camera, from the step-1 fits of `run`, of the next distortion model
// (none -> k1k2 -> k1k2k3 -> plumb_bob).
std::vector<ModelTest> unmodelledDistortion(const SystemObservations& obs, const CalibrationRun& run,
                                            const CameraModel& model);
// The skew of K (both cameras) on the final fit `cal` under `options` (camera -1: all cameras;
// untested when options.camera frees it).
ModelTest unmodelledSkew(const SystemObservations& obs, const SystemCalibration& cal, const SystemOptions& options);

}  // namespace vgfc::calib
