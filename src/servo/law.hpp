// The image-based control law (thesis 2.24-2.25): a proportional law in image space,
//     u_i = K_v e,  e = y_r - y  (2.24),     r_dot = J_v^+ u_i  (2.25),
// on the stacked stereo Jacobian of servo/jacobian.hpp in one of four variants (6-DOF, 4-DOF of
// 2.20, 3-DOF translation, 3-DOF on the plane of 2.21-2.23), giving THE SCREW of math/pose.hpp.
// The sign is + because the features move with the gripper (ViSP's eye-to-hand sign).
//
// The pseudo-inverse is math/pinv.hpp's with kServoPinvPolicy. Its thresholds are singular
// values in pixels per metre: for the 6- and 4-DOF variants the rotation columns are first
// expressed as the speed of a point rotation_length_m from the tool point (J D^-1, D =
// diag(1, 1, 1, L, L, L)), so every column is px/m and the condition number is meaningful. A
// direction that moves the features less than 10 px per metre is damped (l up to 5 px/m, so
// the inverse stays below ~0.12 m/px and continuous), one below 1e-7 of the largest is dropped.
//
// Speed limits scale the whole screw (direction kept): by min(1, v_max/|v|, w_max/|w|).
// Optional adaptive gain after ViSP's vpAdaptiveGain (see AdaptiveGain).
//
// For the force module (2.48-2.51): constrainedLaw() gives J_v,c and the law's (X_dot, Y_dot),
// unconstrainedTranslation() the [J_v^3]^+ (y_r - y) of the plane estimator (2.51).
//
// 6-DOF drawing (the thesis' section 5.2): the pen's axis is a second task beside the image
// task. axisRate() is its law (w from the axis and its reference, the board's normal); the
// 3-DOF variants (k3, k3Plane) and constrainedLaw() take that w as given (a PrescribedTurn):
// its image motion is taken out of the image task's velocity and the translation is the
// velocity of the turn's centre (the pen's tip), so both tasks converge as each law says.
// docs/servo.md, "6-DOF drawing", derives it from (2.17)-(2.25).
// Nothing here allocates; a bad input gives a zero screw and a status, never a NaN.
#pragma once

#include <cstdint>

#include "base/named_enum.hpp"
#include "math/pinv.hpp"
#include "servo/jacobian.hpp"

namespace vgfc {

enum class ServoDof : std::uint8_t {
  k6,       // (v, w)
  k4,       // (v, w_z): the gripper keeps pointing down (2.20)
  k3,       // v: the orientation is kept (J_v^3)
  k3Plane,  // (X_dot, Y_dot) with Z_dot = p1 X_dot + p2 Y_dot: motion on the board (2.21-2.23)
};
const char* toString(ServoDof d);
int columns(ServoDof d);

// Kermorgant's adaptive gain as ViSP's vpAdaptiveGain computes it:
//     lambda(x) = (l0 - l_inf) exp(-l0' x / (l0 - l_inf)) + l_inf,
// lambda(0) = l0, lambda(inf) = l_inf, d lambda / dx (0) = -l0'. ViSP documents x = |e| but its
// vpServo passes |J^+ e|_inf (a velocity; anchors.md 1.1). Here x is |e|_inf, the largest image
// error component in pixels, as documented: the schedule then speaks of how far the features
// are from their references, the same for every DOF variant and Jacobian scale.
struct AdaptiveGain {
  double at_zero_per_s = 8.0;           // l0: the gain near convergence
  double at_infinity_per_s = 2.0;       // l_inf: the gain for large errors
  double slope_at_zero_per_s_px = 0.1;  // l0': how fast the gain falls from l0, 1/(s px)
  double value(double error_inf_px) const;
};

inline constexpr PinvPolicy kServoPinvPolicy{kMinTruncation, 10.0, 5.0};

// A rotation that another task decides (the pen's axis, axisRate()), for the 3-DOF variants:
// the gripper turns at w_b (base axes) about the point `centre_from_tcp_b` (base axes, from the
// tool centre point p_b_g: the pen's tip). The translation the law solves for is then the
// centre's velocity v_P, and the screw is (v_P - w x centre_from_tcp, w).
struct PrescribedTurn {
  Vec3 w_b = Vec3::Zero();
  Vec3 centre_from_tcp_b = Vec3::Zero();
};

struct ServoLawConfig {
  ServoDof dof = ServoDof::k4;
  Redundancy redundancy = Redundancy::kEpipolar;
  double gain_per_s = 4.0;  // K_v of (2.24), when not adaptive
  bool adaptive = false;
  AdaptiveGain adaptive_gain{};
  double max_speed_m_s = 0.2;    // |v| of the tool point
  double max_rate_rad_s = 0.5;   // |w|
  double rotation_length_m = 0.1;  // L of the column scaling above
  PinvPolicy pinv = kServoPinvPolicy;
  double plane_p1 = 0.0;  // the board Z = p1 X + p2 Y + p4, for k3Plane
  double plane_p2 = 0.0;
  PrescribedTurn turn{};  // k3 and k3Plane: the rotation of another task (zero: none)
};

#define VGFC_SERVO_STATUS(X)                                                                             \
  X(kOk, "ok")                                                                                           \
  X(kDamped, "damped") /* near-singular: some direction damped (the screw is bounded and smaller) */     \
  X(kRankDeficient, "rank-deficient") /* singular: some direction truncated (no motion along it) */      \
  X(kBehindCamera, "behind-camera") /* a point (nearly) behind a camera: zero screw */                   \
  X(kInvalidInput, "invalid-input") /* counts, non-finite pose, features or configuration: zero screw */
VGFC_NAMED_ENUM(ServoStatus, std::uint8_t, VGFC_SERVO_STATUS)
inline bool moves(ServoStatus s) { return s == ServoStatus::kOk || s == ServoStatus::kDamped || s == ServoStatus::kRankDeficient; }

struct ServoOutput {
  Vec6 screw = Vec6::Zero();  // THE SCREW after the speed limits
  ServoStatus status = ServoStatus::kInvalidInput;
  JacobianStatus jacobian_status = JacobianStatus::kInvalidInput;
  PinvReport conditioning{};  // of the (column-scaled) Jacobian that was inverted
  double gain_per_s = 0.0;    // the K_v used
  double speed_scale = 1.0;   // the factor the speed limits applied (<= 1)
  double error_inf_px = 0.0;  // |e|_inf of the stacked error
  int rows = 0;
};

// Scales the whole screw by min(1, v_max/|v|, w_max/|w|); returns the factor.
double limitScrew(Vec6* screw, double max_speed_m_s, double max_rate_rad_s);

// (2.24)-(2.25) on a Jacobian and the error stacked in its basis (imageError()).
ServoStatus servoScrew(const StereoJacobian& jac, const ImageVector& error,
                       const ServoLawConfig& config, ServoOutput* out);
// One complete step: the Jacobian of the gripper points at T_b_g in the model rig, the error
// between the reference y_r and the measured y, and the screw.
ServoStatus servoStep(const StereoRig& model, const Pose& t_b_g, const GripperPoints& points,
                      const StereoFeatures& reference, const StereoFeatures& measured,
                      const ServoLawConfig& config, ServoOutput* out);

// The vision term of (2.49) for the plane Z = p1 X + p2 Y + p4: J_v,c of (2.23) and
// (X_dot, Y_dot) = K_v J_v,c^+ (y_r - y) (a pseudo-inverse: J_v,c has more rows than two, the
// thesis' inverse in 2.49 is a slip). No speed limit; the screw is screwFromPlane().
struct ConstrainedLaw {
  ImageJacobian<2> J_vc;
  Vec2 xy_dot_m_s = Vec2::Zero();
  PinvReport conditioning{};
  ServoStatus status = ServoStatus::kInvalidInput;
};
// With a PrescribedTurn: (X_dot, Y_dot) of the turn's centre, K_v J_v,c^+ (y_r - y) less the
// turn's own image motion (J_v,c^+ J_w,P w, see turnImageJacobian()).
ServoStatus constrainedLaw(const StereoJacobian& jac, const ImageVector& error, double p1, double p2,
                           double gain_per_s, const PinvPolicy& policy, ConstrainedLaw* out,
                           const PrescribedTurn& turn = PrescribedTurn{});

// [J_v^3]^+ (y_r - y) of (2.51): the translation the image error asks for, without gain or
// constraint (its direction lies in the board when the error is a motion within it).
ServoStatus unconstrainedTranslation(const StereoJacobian& jac, const ImageVector& error,
                                     const PinvPolicy& policy, Vec3* translation,
                                     PinvReport* conditioning = nullptr);

// ---- the pen's axis (6-DOF drawing) ---------------------------------------------------------
// The task: the unit axis a (base) onto its reference a_r. It moves with the screw's rotation as
// a_dot = w x a = -S(a) w (rank 2: a turn about a itself does not move it). The error is the
// rotation vector theta u that takes a to a_r (theta the angle, u = a x a_r / |a x a_r|), and the
// law w = K_a theta u, scaled to |w| <= max_rate, turns a along the great circle toward a_r:
// theta_dot = -|w| exactly (u stays fixed and normal to a), the minimum-norm w (no turn about a).
struct AxisLaw {
  double gain_per_s = 2.0;        // K_a
  double max_rate_rad_s = 0.25;   // the rate limit |w|
};
// The angle between two directions (rad, 0..pi; atan2 of the cross and dot products).
double axisAngle(const Vec3& a, const Vec3& b);
// w for the axis a toward a_r (both need not be unit; zero for a non-finite or zero input, and
// for a_r opposite a, where the great circle is not defined). *angle_rad: theta.
Vec3 axisRate(const Vec3& axis_b, const Vec3& reference_b, const AxisLaw& law, double* angle_rad = nullptr);

// The image motion of a turn about a point: y_dot = J_w,P w with J_w,P = J_w + J_v S(c),
// c = centre_from_tcp (the screw (v, w) about the TCP moves the point at v + w x c; 2.17 with
// the screw referred to the point instead of the base origin).
ImageJacobian<3> turnImageJacobian(const StereoJacobian& jac, const Vec3& centre_from_tcp_b);
// The TCP's screw of a motion of the point c (from the TCP) at v_point while turning at w.
Vec6 screwAboutPoint(const Vec3& v_point_b, const Vec3& w_b, const Vec3& centre_from_tcp_b);

}  // namespace vgfc
