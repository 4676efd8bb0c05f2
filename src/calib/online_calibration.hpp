// On-line calibration of the rig from the gripper's own dots (the thesis' future work, section
// 5.2: "use a model of the gripper itself ... the calibration could be run on-line, using data
// obtained during servoing"), with a test for a camera that has moved.
//
// An observation is one frame of camera k with the gripper's dots measured in it, the points'
// positions in g (the cell's model) and T_b_g from the forward kinematics of the measured
// joints: the structure of the chessboard views of (2.8), known points on the gripper and known
// robot poses. With the points known in g, the cost of (2.8) over the rig's poses separates per
// camera: camera k's residuals depend on T_ck_b alone (T_c2_b = T_c1_c2^-1 T_c1_b), so the
// estimator is two 6-DOF resections of the camera in the base frame from every frame, and
// T_c1_c2 = T_c1_b T_c2_b^-1 follows. The intrinsics are held.
//
// Residual of point i in an observation (pixels):
//   r_i = project(K_k, X_c) - uv_i,   X_c = T_ck_b T_b_g p_i
// The pose is perturbed on the left, in the camera's own frame: T_ck_b = [Exp(phi), rho] T^,
// so X_c = Exp(phi) X^_c + rho and
//   dr_i / d(rho, phi) = P(X^_c) [ I   -[X^_c]x ]            (2 x 6)
// with P = d project / d X_c (camera/pinhole projectionJacobian). The tests check it against
// finite differences of exactly this perturbation.
//
// The estimator (OnlineCameraPose): a sliding window of the last kWindow observations and a
// Gaussian prior that holds everything older. Each new observation is first tested (below),
// then enters the window; the one it pushes out is folded into the prior, linearised at the
// current estimate (for this problem, whose only states are the 6 pose parameters, that is the
// exact marginalisation of a linear model: the prior's information gains J^T J / sigma^2 and its
// mean the Gauss-Newton step of the combined quadratic). Then one Levenberg-Marquardt iteration
// on prior + window. The work per call is bounded by the window (kWindow x kMaxPoints points, a
// 6 x 6 solve) and nothing allocates. Iterated to convergence on a window that still holds
// every observation, the estimate is the batch solution of prior + observations (a test solves
// that batch apart, by brute force, and compares).
//
// The change test: the normalised predictive residual of each new observation at the current
// estimate, z = |r|^2 / (m sigma^2) with m the residual's rows and sigma^2 the residuals' own
// variance (an exponentially weighted mean of |r|^2 / m over accepted observations, so no pixel
// threshold is tuned to a scene). Under "no change" m z is chi^2 with m degrees of freedom; a
// moved camera scales it. A CUSUM of the log-likelihood ratio of a variance grown by kappa
// (Page's test for a scale change):
//   l = (m / 2) [ (1 - 1/kappa) z - ln kappa ],   S = max(0, S + l),  alarm when S > h
// with h = ln(ARL0) and each l capped at h / persistence (one outlier does not fire it, a
// moved camera fires it after `persistence` observations): by Lorden's bound the mean number of observations between false alarms is
// at least ARL0 = 1 / false_alarm_rate. An observation whose dots were not found where the
// estimate puts them (the caller's miss) counts as z = z_miss. On an alarm the window is
// forgotten, the prior widened to its initial sigmas around the current estimate, and the
// estimate re-converges from the observations that follow.
#pragma once

#include <array>
#include <cstdint>

#include "camera/pinhole.hpp"
#include "camera/stereo.hpp"
#include "math/types.hpp"

namespace vgfc::calib {

constexpr int kOnlineMaxPoints = 4;  // points per observation (the gripper's four dots)
constexpr int kOnlineWindow = 24;    // observations per camera in the sliding window

struct OnlineObservation {
  Pose t_b_g = Pose::Identity();             // forward kinematics at the frame's exposure
  std::array<Vec2, kOnlineMaxPoints> uv{};   // measured pixels of the points
  std::array<bool, kOnlineMaxPoints> valid{};
  double t_s = 0.0;
};

struct OnlineSettings {
  double prior_sigma_m = 0.02;     // the starting calibration's sigma per axis (translation)
  double prior_sigma_rad = 0.035;  // ... and rotation (2 deg)
  double moved_sigma_m = 0.02;     // the prior's sigmas around the estimate after an alarm: a
  double moved_sigma_rad = 0.035;  // moved camera is where the bump put it, not near the start
  double pixel_sigma_px = 0.3;     // the weight of a pixel residual before sigma^2 is estimated
  double false_alarm_rate = 1e-6;  // per observation: h = ln(1 / rate)
  double kappa = 4.0;              // the variance ratio the CUSUM is tuned to detect
  double z_miss = 25.0;            // z of an observation whose points were not found
  double persistence = 3.0;        // observations in a row a change needs at least to fire
  double sigma_forget = 0.02;      // the weight of one observation in the sigma^2 mean
  double min_sigma_px = 0.1;       // floor of the estimated residual sigma (see below)
  int warmup = 10;                 // observations before the test runs (sigma^2 is learnt)
  double lm_lambda = 1e-6;         // Levenberg-Marquardt damping, relative to the diagonal
};
// Empty if usable, else what is wrong.
const char* checkSettings(const OnlineSettings& s);

// r (2) and dr/d(rho, phi) (2 x 6) of one point, camera pose t_c_b (see the header's comment).
// False if the point is not in front of the camera.
bool resectionResidual(const Camera& cam, const Pose& t_c_b, const Pose& t_b_g, const Vec3& p_g, const Vec2& uv,
                       Vec2* r, Mat26* j);
// The left perturbation of the pose: [Exp(phi), rho] T.
Pose perturbLeft(const Pose& t, const Vec6& rho_phi);
// Its inverse to first order: (rho, phi) with a = [Exp(phi), rho] b.
Vec6 differenceLeft(const Pose& a, const Pose& b);

struct ChangeTest {
  double s = 0.0;        // the CUSUM
  double last_z = 0.0;   // the last observation's normalised residual
  double sigma2 = 0.0;   // the residuals' variance per row (px^2); 0 until learnt
  int seen = 0;          // observations since the last reset or alarm
  int learnt = 0;        // observations in sigma^2's first mean (up to the warm-up)
};

class OnlineCameraPose {
 public:
  // Init: the camera, the points in g, the starting pose and the settings (checkSettings).
  void configure(const Camera& cam, const std::array<Vec3, kOnlineMaxPoints>& p_g, int points, const Pose& t_c_b,
                 const OnlineSettings& s);
  // Back to the starting pose and prior, the window empty.
  void reset();

  // A new observation: the change test on its predictive residual, then the window and one
  // LM iteration. Returns true if the test fired on it (the window was forgotten).
  bool add(const OnlineObservation& o);
  // The points were not found where the estimate puts them: evidence for the change test only.
  bool miss(double t_s);
  // More LM iterations on the current window and prior (tests; bounded by n).
  void iterate(int n);

  const Pose& pose() const { return t_c_b_; }
  // The estimate's covariance of (rho, phi) (m, rad), sigma^2 (H)^-1 with the estimated
  // residual variance (or the set pixel sigma before it is learnt).
  Mat6 covariance() const;
  // The predictive residual of one observation at the current estimate: |r|^2 and its rows.
  double residual2(const OnlineObservation& o, int* rows) const;
  const ChangeTest& test() const { return test_; }
  double threshold() const;
  int updates() const { return updates_; }
  int windowSize() const { return count_; }
  double alarmAt() const { return alarm_t_s_; }  // the last alarm's observation time (-1: none)
  int alarms() const { return alarms_; }
  double rms_px() const;  // of the window at the current estimate

 private:
  // H and g of the window (and of one observation) at the current estimate, unit weights.
  void accumulate(const OnlineObservation& o, Mat6* h, Vec6* g, double* cost) const;
  void fold(const OnlineObservation& o);
  void step();
  bool alarm(double z, double t_s);
  void forget(double sigma_m, double sigma_rad);
  double weight() const;  // 1 / sigma^2 of a pixel residual

  Camera cam_;
  std::array<Vec3, kOnlineMaxPoints> p_g_{};
  int points_ = 0;
  OnlineSettings s_;
  Pose start_ = Pose::Identity();

  Pose t_c_b_ = Pose::Identity();
  // The prior: mean pose and information (of the left perturbation about the mean).
  Pose prior_mean_ = Pose::Identity();
  Mat6 prior_info_ = Mat6::Zero();
  Mat6 start_info_ = Mat6::Zero();   // the prior's share from the start (or the last alarm)
  Mat6 folded_info_ = Mat6::Zero();  // sum J^T J of the observations folded in (unit weight)
  std::array<OnlineObservation, kOnlineWindow> window_{};
  int head_ = 0, count_ = 0;
  ChangeTest test_;
  int updates_ = 0;
  int alarms_ = 0;
  double alarm_t_s_ = -1.0;
};

// Both cameras: the rig with T_c1_b and T_c1_c2 from the two resections.
class OnlineCalibration {
 public:
  void configure(const StereoRig& rig, const std::array<Vec3, kOnlineMaxPoints>& p_g, int points,
                 const OnlineSettings& s);
  void reset();
  OnlineCameraPose& camera(int k) { return cam_[k]; }
  const OnlineCameraPose& camera(int k) const { return cam_[k]; }
  // The starting rig with the estimated poses.
  StereoRig rig() const;
  int updates() const { return cam_[0].updates() + cam_[1].updates(); }

 private:
  StereoRig start_;
  OnlineCameraPose cam_[2];
};

}  // namespace vgfc::calib
