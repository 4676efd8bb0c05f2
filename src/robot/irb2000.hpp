// Kinematics of the ABB IRB 2000: forward kinematics, closed-form inverse kinematics with every
// configuration, the geometric Jacobian, a singularity measure, joint position and speed
// limits, and the joint 2/3 parallel-linkage convention of the drives.
//
// The geometry is approximate: ABB publishes no DH table for the IRB 2000. The defaults are
// the MRcore teaching model of the arm (d1 = 0.78, a2 = 0.71, a3 = 0.125, d4 = 0.85, flange
// 0.15 m past the wrist centre), extended by a tool offset for the JR3 and the gripper; see
// docs/robot.md and ../shared/reference/hardware.md 1.1.
//
// Joint angles q are the "serial" angles of the kinematic chain. The drives of an arm with a
// parallel linkage report joint 3 relative to the horizontal instead; DriveConvention converts.
// The gripper frame g is the tool centre point: z along the tool (pointing down when drawing).
#pragma once

#include <array>
#include <cstdint>

#include "math/types.hpp"

namespace vgfc {

struct Irb2000Geometry {
  double d1_m = 0.78;    // base to shoulder (joint 2 axis) height
  double a1_m = 0.0;     // shoulder offset from the joint 1 axis
  double a2_m = 0.71;    // upper arm: joint 2 to joint 3
  double a3_m = 0.125;   // forearm offset perpendicular to d4
  double d4_m = 0.85;    // forearm: joint 3 to the wrist centre
  double d6_m = 0.15;    // wrist centre to the flange (joint 6 face)
  Pose T_flange_g = Pose::Identity();  // flange -> gripper/tool centre point (sensor + gripper)
};

struct JointLimits {
  Joints min_rad;
  Joints max_rad;
  Joints max_speed_rad_s;
};

// The IRB 2000 limits (MRcore / data sheet, hardware.md 1.1): J1 +-180, J2 +-100, J3 +-60,
// J4 +-200, J5 +-120, J6 +-200 deg; speeds 150, 150, 150, 360, 360, 450 deg/s.
JointLimits irb2000Limits();

// How the drives count joint 3: q3_drive = q3 + coupling * q2 (coupling = 1 for an arm whose
// axis-3 motor drives the forearm's absolute angle through the parallel bar, 0 for a serial
// count).
struct DriveConvention {
  double coupling = 0.0;
  Joints toDrive(const Joints& q) const;
  Joints fromDrive(const Joints& q_drive) const;
};

// A configuration: the three binary choices of the closed form.
struct ArmConfiguration {
  bool shoulder_back = false;  // the wrist centre behind joint 1 (q1 flipped by pi)
  bool elbow_down = false;
  bool wrist_flipped = false;  // q5 < 0 branch
  int index() const { return (shoulder_back ? 4 : 0) | (elbow_down ? 2 : 0) | (wrist_flipped ? 1 : 0); }
};

enum class IkStatus : std::uint8_t {
  kOk,
  kUnreachable,     // the wrist centre is out of the arm's reach
  kOutsideLimits,   // solutions exist but none within the joint limits
  kInvalidInput,    // a non-finite or non-rigid target
};
const char* toString(IkStatus s);

struct IkSolutions {
  std::array<Joints, 8> q;
  std::array<ArmConfiguration, 8> config;
  std::array<bool, 8> within_limits;
  int count = 0;  // valid solutions in q[0..count)
};

class Irb2000 {
 public:
  explicit Irb2000(const Irb2000Geometry& geometry = {}, const JointLimits& limits = irb2000Limits());

  const Irb2000Geometry& geometry() const { return geometry_; }
  const JointLimits& limits() const { return limits_; }

  // T_b_g: the gripper pose in the base frame.
  Pose forward(const Joints& q) const;
  // The wrist centre in base coordinates (used by IK and tests).
  Vec3 wristCentre(const Joints& q) const;

  // Every closed-form solution for T_b_g (up to 8; joints 4 and 6 are wrapped into their
  // limits by 2 pi where that helps). Solutions outside the limits are returned but marked.
  IkStatus inverseAll(const Pose& t_b_g, IkSolutions* out) const;
  // The solution within the limits nearest to q_near (weighted joint distance; the wrist
  // singularity's free sum q4 + q6 is split to stay near q_near).
  IkStatus inverse(const Pose& t_b_g, const Joints& q_near, Joints* q_out) const;

  // The geometric Jacobian in the screw convention of math/pose.hpp: (v, w) of the tool centre
  // point in base coordinates = J(q) q_dot.
  Mat6 jacobian(const Joints& q) const;
  // Singularity measure: the smallest singular value of the Jacobian with its angular rows
  // scaled by a characteristic length (1 m), so 0 at a singularity.
  double singularityMeasure(const Joints& q) const;

  bool withinLimits(const Joints& q, double margin_rad = 0.0) const;
  // The largest |q_dot_i| / max_speed_i of a joint velocity (> 1: too fast).
  double speedRatio(const Joints& q_dot) const;

 private:
  Irb2000Geometry geometry_;
  JointLimits limits_;
};

}  // namespace vgfc
