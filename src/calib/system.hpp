// The whole calibration (thesis 2.2) in every mode of rig.hpp:
//   step 1: each camera by Zhang's method (zhang.hpp), ML-refined under the CameraModel;
//   step 2 (robot modes): T_t_g and T_c_b (eye-to-hand) or T_c_g and T_b_t (eye-in-hand) of
//           each camera by Tsai-Lenz AX = XB (hand_target.hpp), the target end the mean of the
//           cameras', T_c1_c2 from the two cameras' camera ends; (stereo) T_c1_c2 the mean of
//           the views' T_c1_t T_c2_t^{-1};
//   step 3: the joint optimisation (2.8) (rig_problem.hpp) by Levenberg-Marquardt with
//           analytic derivatives, an optional robust loss (Huber or Cauchy, by iteratively
//           reweighted least squares).
// The robot modes fit step 3 under a model of the robot's pose error (RobotErrorModel) and,
// with kAuto, let the data choose it: every candidate is scored by k-fold cross-validation (fit
// on the views outside a fold, predict the fold's corners through the robot poses alone) and the
// simplest within one standard error of the best wins. That k-fold figure is holdout_rms_px.
// Uncertainty: the parameter covariance is the sandwich A^{-1} (sum_i J_i^T S_i J_i) A^{-1} with
// S_i = s^2 I + J_d,i S_d J_d,i^T the covariance of view i's residuals: corner noise s^2 and the
// robot's pose error S_d, both estimated from the residuals (S_d = 0 when the poses are exact
// to within the corner noise, a chi-square test); the reported sigma of each parameter is the
// larger of that and the spread of the k-fold fits (the grouped jackknife).
// Host / init-time code: allocates; throws CalibError when the data cannot determine the rig.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "base/named_enum.hpp"
#include "calib/least_squares.hpp"
#include "calib/parameters.hpp"
#include "calib/rig.hpp"
#include "calib/rig_problem.hpp"
#include "calib/target.hpp"
#include "calib/zhang.hpp"
#include "camera/pinhole.hpp"
#include "math/types.hpp"

namespace vgfc::calib {

enum class RobustLoss { kNone, kHuber, kCauchy };

// How step 3 treats the robot's reported poses:
//   closed_form  no step 3: steps 1-2 (intrinsics from the images, Tsai-Lenz);
//   images       the intrinsics from the images alone (step 1), the transforms by (2.8): for
//                poses with large random errors, which would bend the intrinsics;
//   exact        (2.8) as printed: the poses exact;
//   first_order  (2.8) with the first-order pose error model of rig.hpp (its gains' prior
//                chosen by cross-validation along kFirstOrderPriors);
//   auto         the one of these the cross-validation picks.
#define VGFC_ROBOT_ERROR_MODELS(X) \
  X(kAuto, "auto") X(kClosedForm, "closed_form") X(kImages, "images") X(kExact, "exact") X(kFirstOrder, "first_order")
VGFC_NAMED_ENUM(RobotErrorModel, std::uint8_t, VGFC_ROBOT_ERROR_MODELS)

// The priors tried for the first-order gains, tau_r (rad) per unit z; tau_t = kGainLeverM tau_r.
inline constexpr double kFirstOrderPriorsRad[] = {5.2e-6, 1.75e-5, 5.2e-5, 1.75e-4};  // 0.0003 .. 0.01 deg
inline constexpr double kGainLeverM = 0.57;

struct SystemOptions {
  CameraModel camera;  // k1, k2, no skew
  RobotErrorModel robot_error = RobotErrorModel::kAuto;
  bool target_scale = false;  // robot modes: also estimate the target's scale
  RobustLoss loss = RobustLoss::kNone;
  double loss_scale_px = 1.0;  // Huber's threshold / Cauchy's scale
  int max_iterations = 100;
  double first_order_prior_rad = kFirstOrderPriorsRad[1];  // robot_error = first_order: tau_r
  int folds = 8;  // k of the cross-validation (at most the number of poses; 0: none)
  LeastSquaresSolver solver = LeastSquaresSolver::kNormalEquations;
};
// The thesis' own step 3: the camera of (2.1)-(2.4) (skew, no distortion), the poses exact.
SystemOptions thesisOptions();

struct PoseSigma {
  Vec3 rotation_rad = Vec3::Zero();  // of w in R = R_est Exp(w), about the source frame's axes
  Vec3 translation_m = Vec3::Zero();
};

// One standard deviation of every estimated parameter (0 where not estimated).
struct SystemSigma {
  std::array<CameraEntries, 2> cam{CameraEntries::Zero(), CameraEntries::Zero()};
  PoseSigma T_c1_c2;
  PoseSigma hand_eye;  // T_c1_b (eye-to-hand) or T_c1_g (eye-in-hand)
  PoseSigma target;    // T_t_g (eye-to-hand) or T_b_t (eye-in-hand)
  double target_scale = 0.0;
};

// One candidate of the robot error models and its k-fold figure.
struct CandidateScore {
  RobotErrorModel model = RobotErrorModel::kExact;
  double prior_rad = 0.0;       // first_order: tau_r
  double holdout_rms_px = 0.0;  // k-fold
  bool chosen = false;
};

struct SystemCalibration {
  SystemParameters params;
  double rms_px = 0.0;
  int corners = 0;  // corner observations used (all cameras)
  int iterations = 0;
  bool converged = false;
  std::vector<std::string> names;  // of the step-3 parameters (empty for the closed form)
  Eigen::MatrixXd covariance;      // in that order
  SystemSigma sigma;
  std::array<std::vector<double>, 2> view_rms_px;  // [camera][view]; -1 where not seen
  // Robot modes:
  RobotErrorModel robot_error = RobotErrorModel::kExact;  // the model fitted
  double holdout_rms_px = -1.0;                           // its k-fold figure; -1 without a robot
  int folds = 0;
  std::vector<CandidateScore> candidates;                 // every model scored (auto)
  Mat6 pose_error_covariance = Mat6::Zero();              // S_d (rotation, translation; flange frame)
};

// The step-3 parameter vector's names in `obs`'s mode (RigProblem::names).
std::vector<std::string> systemParameterNames(const SystemObservations& obs, const CameraModel& model);

// The step-3 problem's layout (which parameters are free) under `options`.
RigLayout layoutFor(const SystemObservations& obs, const SystemOptions& options);

// Steps 1 and 2.
struct InitialEstimate {
  SystemParameters params;
  std::array<CameraCalibration, 2> step1;  // per camera, over the views it saw
};
InitialEstimate initialiseSystem(const SystemObservations& obs, const SystemOptions& options = {});

// Step 3 from `initial` under one robot error model (kAuto is kExact here; kClosedForm returns
// `initial` with its residuals).
SystemCalibration optimiseSystem(const SystemObservations& obs, const SystemParameters& initial,
                                 const SystemOptions& options = {});

// Steps 1-3, the robot error model chosen (robot modes), the k-fold figure and the sigmas.
struct CalibrationRun {
  InitialEstimate initial;
  SystemCalibration final;
};
CalibrationRun calibrateSystem(const SystemObservations& obs, const SystemOptions& options = {});

// The observations of the listed views only.
SystemObservations selectViews(const SystemObservations& obs, const std::vector<int>& views);

// The unweighted Jacobian of the step-3 residuals at `p` (w = 0): sigma^2 (J^T J)^{-1} is the
// Cramer-Rao bound of the parameters for pixel noise sigma.
Eigen::MatrixXd systemJacobian(const SystemObservations& obs, const SystemParameters& p, const CameraModel& model);

// The step-3 parameter error of `estimate` against `truth` in the order of
// systemParameterNames(): intrinsic differences, and for each pose Log(R_truth^T R_est) and
// t_est - t_truth (eye-to-hand and eye-in-hand).
Eigen::VectorXd systemParameterError(const SystemObservations& obs, const SystemParameters& estimate,
                                     const SystemParameters& truth, const CameraModel& model);

}  // namespace vgfc::calib
