#include "mission/draw/arm_motion.hpp"

namespace vgfc::mission::draw {

void ArmMotion::configure(const Irb2000* robot, const JointLimits& limits) {
  robot_ = robot;
  limits_ = limits;
}

void ArmMotion::start(const Joints& q_rad, double dt_s) {
  dt_s_ = dt_s;
  q_meas_ = q_cmd_ = q_rad;
  t_meas_ = robot_->forward(q_meas_);
  lag_.emplace(LagEstimatorSettings{}, dt_s);
  lag_->reset(q_rad);
  gripper_closed_ = false;
  refusals_ = 0;
}

void ArmMotion::sense(const Joints& q_rad, double dt_s) {
  dt_s_ = dt_s;
  q_meas_ = q_rad;
  t_meas_ = robot_->forward(q_meas_);
}

bool ArmMotion::holdIfNotFinite() {
  if (q_cmd_.allFinite()) return false;
  q_cmd_ = q_meas_;
  return true;
}

ArmMotion::Follow ArmMotion::follow(const Vec6& screw, Vec6* used) {
  TrajectoryConfig tc;
  tc.period_s = dt_s_;
  TrajectoryStep ts;
  trajectoryStep(*robot_, q_cmd_, robot_->forward(q_cmd_), screw, tc, &ts);
  if (refused(ts.status)) {
    used->setZero();
    last_refusal_ = ts.status;
    return ++refusals_ > kMaxRefusals ? Follow::kGaveUp : Follow::kRefused;
  }
  refusals_ = 0;
  q_cmd_ = ts.segment.q_end;
  *used = ts.screw;
  return Follow::kMoved;
}

void ArmMotion::startJointMove(const Joints& goal, double speed_fraction) {
  joint_move_.plan(q_cmd_, goal, limits_, JointMoveLimits{speed_fraction, 0.0, 0.5});
}

bool ArmMotion::stepJointMove(double t_s) {
  q_cmd_ = joint_move_.at(t_s);
  return joint_move_.finished(t_s);
}

void ArmMotion::startLine(const Vec3& to_b, double speed_m_s) { line_.plan(robot_->forward(q_cmd_), to_b, speed_m_s); }

MoveStatus ArmMotion::stepLine(double t_s) { return line_.step(*robot_, t_s, q_cmd_, &q_cmd_); }

}  // namespace vgfc::mission::draw
