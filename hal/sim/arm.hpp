// The simulated arm behind the six CiA 402 drives: each drive's motor follows the position
// set-point the drive took at its last SYNC through the first-order lag of (2.45),
// 1 / (s T_rob + 1), limited to the joint's top speed, and reports its position through the
// drive's encoder, quantised to whole counts (and its speed in counts per second). A drive in
// quick stop brings its motor to rest at its quick-stop deceleration (0x6085); in any other
// state than "operation enabled" (switched off, fault) it holds its motor where it is: the
// brakes hold the arm. Positions are the drives' own (joint 3 counted through the parallel
// linkage, hal/common/drive_convention.hpp); the serial joints and the tool pose T_b_g follow
// through the kinematics of src/robot. The true arm need not be the controller's model: its
// geometry (ArmConfig::geometry) may differ from the nominal one, its joint zeros from the
// encoders' (the encoders read q_true - joint_offset), and its encoders may carry white noise.
// Bounded work, no allocation.
#pragma once

#include <array>

#include "hal/common/drive_convention.hpp"
#include "hal/sim/gaussian_noise.hpp"
#include "hal/socketcan/drive_counts.hpp"
#include "hal/socketcan/fake_drive.hpp"
#include "robot/irb2000.hpp"

namespace vgfc::sim {

struct ArmConfig {
  double lag_s = 0.1;                           // T_rob of (2.45)
  std::array<hal::CountScale, 6> scales{};      // the drives' counts (the board file's)
  hal::DriveConvention convention;              // joint 2/3 linkage of the drives
  Joints max_speed_rad_s = irb2000Limits().max_speed_rad_s;  // per drive
  Irb2000Geometry geometry;                     // the true arm's
  Joints joint_offset_rad = Joints::Zero();     // q_true - q_encoder, serial joints
  double encoder_noise_counts = 0.0;            // standard deviation of each reported position
  std::uint64_t noise_seed = 1;
};

class SimArm {
 public:
  // The drives belong to the bus; q0 are the serial joint angles the encoders read at the start
  // (at rest).
  SimArm(const ArmConfig& config, const std::array<hal::FakeCia402Drive*, 6>& drives, const Joints& q0_rad);

  // Advances the motors by dt with each drive's set-point held (exact lag where the speed limit
  // is not reached, full speed where it is).
  void advance(double dt);
  // Writes the encoder counts and speeds into the drives (reported at their next SYNC).
  void report();

  // The motors' state in the encoders' coordinates (what the drives follow and report).
  const Joints& driveAngles() const { return q_drive_; }
  // The true serial joint angles: the encoders' plus the joint zeros' offsets.
  Joints joints() const { return config_.convention.fromDrive(q_drive_) + config_.joint_offset_rad; }
  Joints jointSpeeds() const { return config_.convention.fromDrive(qd_drive_); }
  Pose toolPose() const { return robot_.forward(joints()); }
  // Where the controller's model puts the tool: the nominal geometry at the encoders' joints
  // (what its forward kinematics compute from what the drives report, noise aside).
  Pose modelToolPose() const { return model_.forward(config_.convention.fromDrive(q_drive_)); }
  const Irb2000& robot() const { return robot_; }
  // The drive's set-point in its own radians (what it follows while enabled).
  double setpoint(int joint) const;
  bool following(int joint) const;

 private:
  ArmConfig config_;
  std::array<hal::FakeCia402Drive*, 6> drives_;
  Irb2000 robot_;
  Irb2000 model_;  // the nominal geometry: the controller's model
  Joints q_drive_ = Joints::Zero();
  Joints qd_drive_ = Joints::Zero();
  GaussianNoise noise_;
};

}  // namespace vgfc::sim
