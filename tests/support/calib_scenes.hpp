// Synthetic calibration scenes in every mode of calib/rig.hpp, for the calibration's tests: a
// 640 x 480 camera pair 25 cm apart, a 9 x 6 board of 30 mm squares 0.7-1.2 m in front of them,
// tilted by up to 35 deg about random axes in its plane and turned about its normal, and (robot
// modes) the robot poses that put it there, optionally with pose errors: a random part (each
// reported pose off the true one by E(d), d ~ N(0, diag(s_r^2 I, s_t^2 I)), flange frame) and a
// systematic first-order part (RobotPoseModel with random gains: what an arm's kinematic errors
// do over a small workspace).
#pragma once

#include <random>
#include <vector>

#include "calib/rig.hpp"
#include "calib/target.hpp"
#include "math/pose.hpp"
#include "math/rotation.hpp"
#include "support/random.hpp"

namespace vgfc::test {

struct CalibScene {
  calib::SystemObservations obs;   // T_b_g: the poses as the robot reports them
  calib::SystemParameters truth;   // T_c1_t: every view's true target pose in camera 1
  std::vector<Pose> true_T_b_g;    // robot modes: the true flange poses
};

struct CalibSceneSpec {
  calib::RigMode mode = calib::RigMode::kEyeToHand;
  int cameras = 2;
  int views = 12;
  double noise_px = 0.1;
  bool distortion = true;       // k1 k2 (and a little k3, p1, p2 with plumb_bob)
  bool plumb_bob = false;
  double pose_error_rad = 0.0;  // random robot pose error, per axis
  double pose_error_m = 0.0;
  double systematic = 0.0;      // scale of the first-order gains (rad and m per unit z)
};

inline calib::ChessboardTarget sceneTarget() { return calib::ChessboardTarget{9, 6, 0.03, calib::TargetMount::kGripper}; }

inline CalibScene calibScene(const CalibSceneSpec& spec, unsigned seed) {
  Rng rng(seed);
  CalibScene s;
  calib::SystemObservations& obs = s.obs;
  obs.mode = spec.mode;
  obs.cameras = spec.cameras;
  obs.width = 640;
  obs.height = 480;
  const calib::ChessboardTarget target = sceneTarget();
  obs.model = calib::modelPoints(target);
  calib::SystemParameters& p = s.truth;
  for (int k = 0; k < 2; ++k) {
    p.cam[k].K = intrinsicMatrix(rng.uniform(780, 860), rng.uniform(780, 860), 0.0, rng.uniform(300, 340), rng.uniform(220, 260));
    if (spec.distortion) {
      p.cam[k].k1 = rng.uniform(-0.3, -0.1);
      p.cam[k].k2 = rng.uniform(0.0, 0.15);
    }
    if (spec.plumb_bob) {
      p.cam[k].p1 = rng.uniform(-2e-3, 2e-3);
      p.cam[k].p2 = rng.uniform(-2e-3, 2e-3);
      p.cam[k].k3 = rng.uniform(-0.05, 0.05);
    }
  }
  // Camera 2 25 cm to the right of camera 1, turned 8 deg towards it.
  p.T_c1_c2 = makePose(rotationFromAngleAxis(Vec3(0, -8.0 * M_PI / 180, 0) + 0.02 * rng.box(1.0)), Vec3(0.25, 0.0, 0.01) + 0.01 * rng.box(1.0));
  const Vec3 centre_t(0.5 * (target.cols - 1) * target.square_m, 0.5 * (target.rows - 1) * target.square_m, 0.0);
  for (int i = 0; i < spec.views; ++i) {
    // The board centre on the midline of the pair, facing it, then tilted and turned.
    const Vec3 where(0.125 + rng.uniform(-0.12, 0.12), rng.uniform(-0.08, 0.08), rng.uniform(0.7, 1.2));
    const Vec3 tilt_axis(std::cos(rng.uniform(0, 2 * M_PI)), std::sin(rng.uniform(0, 2 * M_PI)), 0.0);
    const Mat3 r = rotationFromAngleAxis(tilt_axis.normalized() * rng.uniform(0.15, 0.6)) *
                   rotationFromAngleAxis(Vec3(0, 0, rng.uniform(-0.8, 0.8)));
    p.T_c1_t.push_back(makePose(r, where - r * centre_t));
  }
  // Robot modes: the chain ends and the robot poses that put the board there.
  calib::RobotPoseModel error;
  if (calib::hasRobot(spec.mode)) {
    p.T_c1_b = makePose(rng.rotation(), rng.box(1.5));
    p.T_t_g = makePose(rng.rotation(), rng.box(0.15));
    p.T_c1_g = makePose(rng.rotation(), rng.box(0.15));
    p.T_b_t = makePose(rng.rotation(), rng.box(1.0));
    for (const Pose& T_c1_t : p.T_c1_t)
      s.true_T_b_g.push_back(spec.mode == calib::RigMode::kEyeInHand ? Pose(p.T_b_t * T_c1_t.inverse() * p.T_c1_g)
                                                                     : Pose(p.T_c1_b.inverse() * T_c1_t * p.T_t_g));
    error = calib::robotPoseFrame(s.true_T_b_g);
    error.first_order = spec.systematic > 0;
    for (int a = 0; a < 6; ++a)
      for (int b = 0; b < 6; ++b) error.gains(a, b) = spec.systematic * rng.uniform(-1, 1) * (a < 3 ? 1.0 : 0.5);
    std::normal_distribution<double> g(0.0, 1.0);
    std::mt19937 gen(seed + 7);
    for (const Pose& t : s.true_T_b_g) {
      // reported E(d) = true, so reported = true E(d)^{-1}: the systematic part first.
      Vec6 d;
      for (int q = 0; q < 3; ++q) d(q) = spec.pose_error_rad * g(gen), d(q + 3) = spec.pose_error_m * g(gen);
      const Pose noisy = t * calib::poseIncrement(d).inverse();
      obs.T_b_g.push_back(error.first_order ? Pose(noisy * calib::poseIncrement(error.gains * error.features(noisy)).inverse()) : noisy);
    }
  }
  std::normal_distribution<double> noise(0.0, spec.noise_px);
  std::mt19937 gen(seed + 11);
  for (int k = 0; k < spec.cameras; ++k)
    for (int i = 0; i < spec.views; ++i) {
      calib::ViewCorners v;
      bool inside = true;
      const Pose T_ck_t = p.cameraFromCamera1(k) * p.T_c1_t[i];
      for (const Vec3& m : obs.model) {
        const Vec3 x = T_ck_t * m;
        const Vec2 uv = project(p.cam[k], x) + Vec2(noise(gen), noise(gen));
        inside = inside && x.z() > 0.1 && uv.x() > 5 && uv.y() > 5 && uv.x() < obs.width - 6 && uv.y() < obs.height - 6;
        v.push_back(uv);
      }
      obs.corners[k].push_back(inside ? v : calib::ViewCorners{});
    }
  return s;
}

}  // namespace vgfc::test
