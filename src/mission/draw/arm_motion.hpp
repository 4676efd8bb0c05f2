// What the mission commands the arm: the joint set-point it integrates and the gripper. The
// drives follow a set-point with the lag of (2.45), so every screw goes through one sample of
// the trajectory (2.26-2.31) from the previous set-point, not from the measured joints (which
// lag by T_rob: a set-point one sample ahead of them would give 4 % of the commanded speed);
// the servo's Jacobians use the measured pose. Besides the screws, the two moves of servo/moves:
// a smooth joint move and a straight Cartesian line at the tool's orientation. No allocation.
#pragma once

#include <optional>

#include "math/types.hpp"
#include "robot/lag_estimator.hpp"
#include "robot/irb2000.hpp"
#include "servo/moves.hpp"
#include "servo/trajectory.hpp"

namespace vgfc::mission::draw {

class ArmMotion {
 public:
  static constexpr int kMaxRefusals = 25;  // trajectory steps refused in a row before giving up

  // Init: the firmware's robot model (outlives the mission) and joint limits.
  void configure(const Irb2000* robot, const JointLimits& limits);
  const Irb2000& robot() const { return *robot_; }

  // The set-point at the measured joints, the gripper open.
  void start(const Joints& q_rad, double dt_s);
  // This tick's measured joints (their pose by the forward kinematics) and period.
  void sense(const Joints& q_rad, double dt_s);
  const Joints& measured() const { return q_meas_; }
  const Pose& pose() const { return t_meas_; }  // measured
  const Joints& command() const { return q_cmd_; }
  Pose commandPose() const { return robot_->forward(q_cmd_); }
  // Never: but a NaN must not reach the drives. A non-finite set-point becomes the measured
  // joints; true if it had to.
  bool holdIfNotFinite();
  // T_rob of (2.45) from this tick's set-point and measured joints (robot/lag_estimator); the
  // mission feeds it during its first motion.
  void observeLag() { lag_->step(q_cmd_, q_meas_); }
  const LagEstimator& lagEstimator() const { return *lag_; }
  bool lagReady() const { return lag_.has_value(); }

  void closeGripper() { gripper_closed_ = true; }
  bool gripperClosed() const { return gripper_closed_; }

  enum class Follow : std::uint8_t {
    kMoved,    // the set-point moved on by the screw (perhaps scaled down)
    kRefused,  // the trajectory refused the step: the set-point holds
    kGaveUp,   // refused kMaxRefusals times in a row: lastRefusal() says why
  };
  // The screw through one trajectory sample; *used is the screw sent (zero when refused).
  Follow follow(const Vec6& screw, Vec6* used);
  TrajectoryStatus lastRefusal() const { return last_refusal_; }

  // A joint move from the set-point to goal (the fastest joint at speed_fraction of its limit).
  void startJointMove(const Joints& goal, double speed_fraction);
  // The move's set-point t_s into it; true once it has arrived.
  bool stepJointMove(double t_s);
  // A straight move of the tool point from the set-point's pose to to_b at most speed_m_s.
  void startLine(const Vec3& to_b, double speed_m_s);
  // The line's set-point t_s into it (kUnreachable leaves the set-point where it was).
  MoveStatus stepLine(double t_s);
  double lineDuration() const { return line_.duration(); }

 private:
  const Irb2000* robot_ = nullptr;
  JointLimits limits_;
  double dt_s_ = 0.004;
  Joints q_meas_ = Joints::Zero();
  Pose t_meas_ = Pose::Identity();
  Joints q_cmd_ = Joints::Zero();
  std::optional<LagEstimator> lag_;
  bool gripper_closed_ = false;
  int refusals_ = 0;  // trajectory steps refused in a row
  TrajectoryStatus last_refusal_ = TrajectoryStatus::kOk;
  JointMove joint_move_;
  CartesianMove line_;
};

}  // namespace vgfc::mission::draw
