// On-line estimate of the board plane (thesis 2.50-2.51); the contact stiffness k_z its
// contact rows need is force/stiffness_estimator.hpp.
//
// Recursive least squares on two kinds of scalar rows, each weighted by its noise:
//   (2.50) contact:  Z_m + F / k_z = p1 X_m + p2 Y_m + p4      (tool point from the kinematics,
//          measured contact force F; the pen tip is F / k_z above the undeformed tool point;
//          the thesis writes Z_m - F_z / k_z with F_z along the downward gripper z),
//   (2.51) vision:   p1 dX + p2 dY - dZ = 0                   (the unconstrained 3-DOF motion
//          toward the next dot, d = [J^3_v]^+ (y_r - y), lies in the board while the pen draws;
//          the row is divided by |d|, so its residual is d's angle out of the plane).
// Parameters internally are (p1, p2, q), q the height at a centre point in the work area, so
// the covariance is well conditioned (p4 is the height at the base origin, ~1 m away).
// Exponential forgetting (a memory time), bounds on the covariance diagonal (no wind-up in
// directions the data leaves unexcited, e.g. across the first line; a floor keeps it adaptive),
// gating of outliers by their normalised innovation, and an automatic covariance reset when the
// board is not where the estimate says (it moved, or a second board): contact rows stay
// outliers for reset_after_s, or the running mean of their normalised innovations (an EWMA over
// drift_time_s) leaves drift_sigma of its own spread, which sees a shift well inside the gate
// (a 3 mm step is only 2.4 row sigmas at 0.5 N noise). Everything is fixed-size: no allocation.
#pragma once

#include "force/plane.hpp"
#include "math/types.hpp"

namespace vgfc::force {

struct PlaneEstimatorSettings {
  double forgetting_time_s = 120.0;      // lambda = exp(-h / t) per tick; 0 = no forgetting
  double max_slope_sigma = 0.1;          // covariance bound, slope (rad, per axis)
  double max_height_sigma_m = 0.05;      // covariance bound, height at the centre
  double min_slope_sigma = 2e-5;         // covariance floor
  double min_height_sigma_m = 2e-5;
  double contact_sigma_m = 2e-4;         // model error of a (2.50) row beyond the force noise
  double vision_sigma_rad = 0.01;        // noise floor of a (2.51) row (the screw's angle)
  double vision_correlation_s = 0.1;     // the vision noise's correlation time (tracked features)
  double min_vision_offset_m = 0.005;    // shorter tip-to-dot offsets give no direction
  double gate_sigma = 4.0;               // rows beyond this normalised innovation are outliers
  double reset_after_s = 0.25;           // contact rows all outliers this long: reset (0 = never)
  double drift_time_s = 0.2;             // memory of the innovation mean (0 = no drift test)
  double drift_sigma = 5.0;              // its alarm level, in its own standard deviations
  double reset_slope_sigma = 0.05;       // covariance after that reset
  double reset_height_sigma_m = 0.01;
};

// A plane with the covariance of (p1, p2, height at centre_xy).
struct PlanePrior {
  BoardPlane plane;
  Vec2 centre_xy = Vec2::Zero();
  Mat3 covariance = Mat3::Identity();
};

// A prior from a horizontal-ish guess: slope and height standard deviations.
PlanePrior planePrior(const BoardPlane& plane, const Vec2& centre_xy, double slope_sigma,
                      double height_sigma_m);

// The least-squares plane through n >= 3 stereo-triangulated board dots (base coordinates),
// with the covariance that their height error sigma_z_m gives: sigma_z^2 (A^T A)^-1, centred at
// the dots' centroid. Returns false (and leaves *out) for fewer than 3 points, more than
// kMaxPriorPoints, non-finite input or dots that are (nearly) collinear.
constexpr int kMaxPriorPoints = 64;
bool planePriorFromPoints(const Vec3* points_b, int n, double sigma_z_m, PlanePrior* out);

enum class RowResult { kUsed, kOutlier, kSkipped };

// (2.50) rows kept as sums until the k_z they need is known (the pen held on its first dot while
// the stiffness is probed): their mean is itself a (2.50) row, exactly (a row is linear in the
// tool point and the force), at the mean tool point, with the mean force over the k_z of the
// time it is taken and the noise of a mean of n rows, the weight of the n rows taken one by one.
// Rows at one place give the board's height there: beside the rows of the lines that start
// and end elsewhere, they are what pins the slope across them.
struct HeldContactRows {
  long n = 0;
  Vec3 tool_sum_b = Vec3::Zero();
  double force_sum_n = 0.0;
  double force_var_sum = 0.0;  // the rows' force noise variances (N^2)
  void add(const Vec3& tool_b, double force_n, double force_sigma_n);
  void clear() { *this = HeldContactRows{}; }
};

class PlaneEstimator {
 public:
  PlaneEstimator(const PlaneEstimatorSettings& settings, double period_s);

  void reset(const PlanePrior& prior);
  // Once per tick, before its rows: forgetting and the covariance bounds.
  void beginTick();
  // A (2.50) row: tool point (undeformed pen tip) from the kinematics, contact force F (N),
  // the stiffness k_z used and the force noise sigma.
  RowResult addContactRow(const Vec3& tool_b, double force_n, double stiffness_n_per_m,
                          double force_sigma_n);
  // The mean of held rows (above) as one (2.50) row with the stiffness known now; skipped when
  // empty.
  RowResult addHeldContactRows(const HeldContactRows& rows, double stiffness_n_per_m);
  // Every contact row taken so far moved by dz (m) along Z: a new k_z for rows at one force
  // F_r moves them all by F_r d(1/k_z), which moves the plane's height only.
  void shiftHeight(double dz_m) { theta_(2) += dz_m; }
  // A (2.51) row from the unconstrained 3-DOF vision offset d = [J^3_v]^+ (y_r - y) (or any
  // vector along it, e.g. the screw K_v d; base axes) whose components have the noise noise_m:
  // the row's sigma is hypot(vision_sigma_rad, noise / |d|), times sqrt(2 t_c / h) for noise
  // correlated over t_c (the variance of a mean of correlated samples), so that rows at every
  // tick do not count as independent.
  RowResult addVisionRow(const Vec3& offset_b, double noise_m = 0.0);

  BoardPlane plane() const;
  // Covariance of (p1, p2, q) and of the thesis' (p1, p2, p4).
  const Mat3& covariance() const { return p_; }
  Mat3 thesisCovariance() const;
  const Vec2& centre() const { return centre_; }
  // Standard deviation of the board height at (x, y) (m).
  double heightSigma(double x, double y) const;
  // The largest standard deviation of the slope over directions (rad).
  double slopeSigma() const;

  long usedRows() const { return used_; }
  long outlierRows() const { return outliers_; }
  long automaticResets() const { return auto_resets_; }
  // The running mean of the contact rows' normalised innovations (0 when all is well).
  double drift() const { return drift_; }
  const PlaneEstimatorSettings& settings() const { return s_; }

 private:
  RowResult update(const Vec3& phi, double y, double sigma, bool contact_row);
  void boundCovariance();
  void resetCovariance(double slope_sigma, double height_sigma);

  PlaneEstimatorSettings s_;
  double lambda_;
  int reset_ticks_;
  double vision_inflation_;
  double drift_pole_;
  double drift_limit_;
  double drift_ = 0.0;
  Vec3 theta_ = Vec3::Zero();   // p1, p2, q
  Mat3 p_ = Mat3::Identity();
  Vec2 centre_ = Vec2::Zero();
  long used_ = 0;
  long outliers_ = 0;
  long auto_resets_ = 0;
  int contact_outlier_ticks_ = 0;
};

}  // namespace vgfc::force
