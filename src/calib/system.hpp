// The whole calibration of the stereo rig with the target on the gripper (thesis 2.2):
//   step 1: each camera by Zhang's method (zhang.hpp), ML-refined;
//   step 2: T_t_g and T_c_b of each camera by Tsai-Lenz AX = XB (hand_target.hpp), T_t_g the
//           mean of the two cameras', T_c1_c2 = T_c1_b T_c2_b^{-1};
//   step 3: the joint optimisation (2.8) over K1, K2, T_c1_b, T_c1_c2, T_t_g with the robot
//           poses T_b_g,i known:
//             x_c1 = T_c1_b T_b_g,i T_t_g^{-1} M_j,   x_c2 = T_c1_c2^{-1} x_c1,
//             min sum_ijk rho(|m_ijk - project(K_k, x_ck)|^2)
//           by Levenberg-Marquardt (least_squares.hpp) with analytic derivatives, rotations as
//           R0 Exp(w) (parameters.hpp), optional k1, k2 per camera, an optional robust loss
//           (Huber or Cauchy, by iteratively reweighted least squares), the parameter
//           covariance sigma^2 (J^T J)^{-1} and the RMS reprojection error.
// Host / init-time code: allocates; throws CalibError when the data cannot determine the rig.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "calib/least_squares.hpp"
#include "calib/target.hpp"
#include "calib/zhang.hpp"
#include "camera/pinhole.hpp"
#include "math/types.hpp"

namespace vgfc::calib {

struct SystemObservations {
  std::vector<Vec3> model;                      // M_j, target frame
  std::vector<Pose> T_b_g;                      // robot pose of view i
  std::array<std::vector<ViewCorners>, 2> corners;  // [camera][view]; empty: target not seen
  int width = 0, height = 0;  // image size, if known (conditions step 1's closed form)
};

struct SystemParameters {
  std::array<Camera, 2> cam;
  Pose T_c1_b = Pose::Identity();   // base -> camera 1
  Pose T_c1_c2 = Pose::Identity();  // camera 2 -> camera 1
  Pose T_t_g = Pose::Identity();    // gripper -> target
};

enum class RobustLoss { kNone, kHuber, kCauchy };

struct SystemOptions {
  bool distortion = false;  // estimate k1, k2 of both cameras (steps 1 and 3)
  RobustLoss loss = RobustLoss::kNone;
  double loss_scale_px = 1.0;  // Huber's threshold / Cauchy's scale
  int max_iterations = 100;
  LeastSquaresSolver solver = LeastSquaresSolver::kNormalEquations;
};

// One standard deviation of every step-3 parameter. Rotations: of w in R = R_est Exp(w) (rad,
// about the axes of the pose's source frame).
struct SystemSigma {
  std::array<std::array<double, 7>, 2> cam{};  // alpha, beta, gamma, u0, v0, k1, k2 (0 if fixed)
  Vec3 T_c1_b_rot_rad = Vec3::Zero(), T_c1_b_trans_m = Vec3::Zero();
  Vec3 T_c1_c2_rot_rad = Vec3::Zero(), T_c1_c2_trans_m = Vec3::Zero();
  Vec3 T_t_g_rot_rad = Vec3::Zero(), T_t_g_trans_m = Vec3::Zero();
};

struct SystemCalibration {
  SystemParameters params;
  double rms_px = 0.0;
  int corners = 0;  // corner observations used (both cameras)
  int iterations = 0;
  bool converged = false;
  Eigen::MatrixXd covariance;  // parameter order of systemParameterNames()
  SystemSigma sigma;
};

// The step-3 parameter vector's names: K1 (alpha1 beta1 gamma1 u01 v01 [k1_1 k2_1]), K2 (...),
// T_c1_b (w x3, t x3), T_c1_c2 (w, t), T_t_g (w, t).
std::vector<std::string> systemParameterNames(bool distortion);

// The pixel of model point M in camera k (0, 1) at robot pose T_b_g, by (2.8).
Vec2 predictCorner(const SystemParameters& p, const Pose& T_b_g, int k, const Vec3& M);

// Steps 1 and 2.
struct InitialEstimate {
  SystemParameters params;
  std::array<CameraCalibration, 2> step1;  // per camera, over the views it saw
  std::array<Pose, 2> T_t_g_per_camera;
};
InitialEstimate initialiseSystem(const SystemObservations& obs, const SystemOptions& options = {});

// Step 3 from `initial`.
SystemCalibration optimiseSystem(const SystemObservations& obs, const SystemParameters& initial,
                                 const SystemOptions& options = {});

// Steps 1-3.
struct CalibrationRun {
  InitialEstimate initial;
  SystemCalibration final;
};
CalibrationRun calibrateSystem(const SystemObservations& obs, const SystemOptions& options = {});

// The unweighted Jacobian of the step-3 residuals at `p` (w = 0): sigma^2 (J^T J)^{-1} is the
// Cramer-Rao bound of the parameters for pixel noise sigma.
Eigen::MatrixXd systemJacobian(const SystemObservations& obs, const SystemParameters& p, bool distortion);

// The step-3 parameter error of `estimate` against `truth` in the order of
// systemParameterNames(): intrinsic differences, and for each pose Log(R_truth^T R_est) and
// t_est - t_truth.
Eigen::VectorXd systemParameterError(const SystemParameters& estimate, const SystemParameters& truth,
                                     bool distortion);

}  // namespace vgfc::calib
