// Benchmarks of src/servo: one full stereo servo step (BM_StereoServoStep: the Jacobian of four
// points in two cameras, the epipolar row removal, the damped pseudo-inverse, the screw, the
// IRB 2000's IK and the joint segment) and its parts, on inputs recorded from a closed 4-DOF
// loop on the thesis-like cell (256 states cycled, so every call sees new numbers).
#include <benchmark/benchmark.h>

#include <array>

#include "math/pose.hpp"
#include "robot/irb2000.hpp"
#include "servo/jacobian.hpp"
#include "servo/law.hpp"
#include "servo/trajectory.hpp"
#include "tests/support/servo_cell.hpp"

namespace {
using namespace vgfc;

struct Recorded {
  StereoRig rig = test::thesisLikeRig();
  GripperPoints dots = test::gripperDots();
  Irb2000 robot;
  ServoLawConfig law;
  StereoFeatures reference;
  static constexpr int kStates = 256;
  std::array<Joints, kStates> q;
  std::array<StereoFeatures, kStates> measured;

  Recorded() {
    law.dof = ServoDof::k4;
    const Pose goal = test::pointingDown(Vec3(1.10, 0.05, 1.12), 0.2);
    reference = test::projectPoints(rig, goal, dots);
    Joints near;
    near << 0.0, 0.35, 0.17, 0.0, 1.05, 0.0;
    Joints j;
    robot.inverse(test::pointingDown(Vec3(0.95, -0.08, 1.20), -0.4), near, &j);
    for (int i = 0; i < kStates; ++i) {  // the first second of the approach, every 4th tick
      for (int k = 0; k < 4; ++k) {
        const Pose t = robot.forward(j);
        ServoOutput out;
        servoStep(rig, t, dots, reference, test::projectPoints(rig, t, dots), law, &out);
        TrajectoryStep step;
        trajectoryStep(robot, j, out.screw, TrajectoryConfig{}, &step);
        j = step.segment.q_end;
      }
      q[i] = j;
      measured[i] = test::projectPoints(rig, robot.forward(j), dots);
    }
  }
};

const Recorded& recorded() {
  static const Recorded r;
  return r;
}

void BM_StereoServoStep(benchmark::State& state) {
  const Recorded& r = recorded();
  int i = 0;
  for (auto _ : state) {
    const Joints& q = r.q[i];
    const Pose t = r.robot.forward(q);
    ServoOutput out;
    servoStep(r.rig, t, r.dots, r.reference, r.measured[i], r.law, &out);
    TrajectoryStep step;
    trajectoryStep(r.robot, q, t, out.screw, TrajectoryConfig{}, &step);
    benchmark::DoNotOptimize(step.segment.q_end.data());
    i = (i + 1) % Recorded::kStates;
  }
}
BENCHMARK(BM_StereoServoStep);

void BM_StereoJacobian4x2(benchmark::State& state) {
  const Recorded& r = recorded();
  int i = 0;
  for (auto _ : state) {
    StereoJacobian jac;
    stereoJacobian(r.rig, r.robot.forward(r.q[i]), r.dots, Redundancy::kEpipolar, &jac);
    const ImageVector e = imageError(jac, r.reference, r.measured[i]);
    benchmark::DoNotOptimize(jac.J.data());
    benchmark::DoNotOptimize(e.data());
    i = (i + 1) % Recorded::kStates;
  }
}
BENCHMARK(BM_StereoJacobian4x2);

void BM_ServoLaw(benchmark::State& state) {
  const Recorded& r = recorded();
  ServoLawConfig law = r.law;
  law.dof = static_cast<ServoDof>(state.range(0));
  std::array<StereoJacobian, Recorded::kStates> jac;
  std::array<ImageVector, Recorded::kStates> err;
  for (int i = 0; i < Recorded::kStates; ++i) {
    stereoJacobian(r.rig, r.robot.forward(r.q[i]), r.dots, Redundancy::kEpipolar, &jac[i]);
    err[i] = imageError(jac[i], r.reference, r.measured[i]);
  }
  int i = 0;
  for (auto _ : state) {
    ServoOutput out;
    servoScrew(jac[i], err[i], law, &out);
    benchmark::DoNotOptimize(out.screw.data());
    i = (i + 1) % Recorded::kStates;
  }
  state.SetLabel(toString(law.dof));
}
BENCHMARK(BM_ServoLaw)->DenseRange(0, 3);

void BM_TrajectoryStep(benchmark::State& state) {
  const Recorded& r = recorded();
  Vec6 screw;
  screw << 0.05, -0.03, 0.02, 0.0, 0.0, 0.2;
  int i = 0;
  for (auto _ : state) {
    TrajectoryStep step;
    trajectoryStep(r.robot, r.q[i], screw, TrajectoryConfig{}, &step);
    benchmark::DoNotOptimize(step.segment.q_end.data());
    i = (i + 1) % Recorded::kStates;
  }
}
BENCHMARK(BM_TrajectoryStep);

}  // namespace
