// A thesis-like servo cell for tests (and a default the mission can reuse): the cameras of
// section 3.1 (K1, K2, T_c1_c2 as calibrated there) mounted about 2 m from the work area in
// front of the robot and looking down at it (the thesis' own T_b^{c1} is nearly horizontal),
// and the gripper's four black dots (section 2.3: "four circular black dots on the front of the
// gripper"), a 4 cm square on the gripper's front face.
#pragma once

#include <cmath>

#include "camera/stereo.hpp"
#include "math/pose.hpp"
#include "math/rotation.hpp"
#include "servo/jacobian.hpp"

namespace vgfc::test {

inline Camera thesisCamera(int k) {
  Camera c;
  c.K = k == 0 ? intrinsicMatrix(816.5573, 854.2631, -1.2822, 78.2626, 96.6541)
               : intrinsicMatrix(814.9845, 846.9191, 2.2944, 175.0039, 139.9104);
  return c;
}

// T_c1_c2 of section 3.1, its rotation block projected onto SO(3) (it is printed to 4 digits).
inline Pose thesisT_c1_c2() {
  Mat3 r;
  r << 0.9156, 0.0240, -0.4013, 0.0056, 0.9974, 0.0725, 0.4020, -0.0686, 0.9131;
  return makePose(projectToRotation(r), Vec3(0.7192, 0.0128, 0.1944));
}

// Camera 1 looks from `distance_m` at `aim_b` so that `aim_b` appears at pixel `aim_px`; the
// line of sight is pitched down by `elevation_rad` while looking along -x of the base (back
// towards the robot), the image x axis horizontal. Camera 2 follows by T_c1_c2.
inline StereoRig downwardRig(const Camera& k1, const Camera& k2, const Pose& t_c1_c2, const Vec3& aim_b,
                             const Vec2& aim_px, double elevation_rad, double distance_m) {
  const Vec3 view(-std::cos(elevation_rad), 0.0, -std::sin(elevation_rad));  // camera z
  const Vec3 right(0.0, 1.0, 0.0);                                            // camera x
  Mat3 r0;
  r0.col(0) = right;
  r0.col(1) = view.cross(right);
  r0.col(2) = view;
  const Vec3 ray = pixelRay(k1, aim_px);
  const Mat3 q = Eigen::Quaterniond::FromTwoVectors(ray, Vec3::UnitZ()).toRotationMatrix();
  const Mat3 r_b_c1 = r0 * q;  // r_b_c1 * ray = view
  const Pose t_b_c1 = makePose(r_b_c1, aim_b - distance_m * view);
  StereoRig rig;
  rig.cam[0] = k1;
  rig.cam[1] = k2;
  rig.T_c1_b = t_b_c1.inverse();
  rig.T_c1_c2 = t_c1_c2;
  rig.width = 320;
  rig.height = 240;
  return rig;
}

// The default test rig: aimed at (1.05, 0, 1.15) from 2.0 m, 50 deg down, the aim point at
// camera 1's pixel (100, 145), which puts the work volume below in both 320x240 images.
inline StereoRig thesisLikeRig() {
  return downwardRig(thesisCamera(0), thesisCamera(1), thesisT_c1_c2(), Vec3(1.05, 0.0, 1.15),
                     Vec2(100.0, 145.0), 50.0 * M_PI / 180.0, 2.0);
}

// The tool-point volume in which thesisLikeRig() sees all four gripperDots() in both images
// for a gripper pointing down with |yaw| <= 0.6 rad (base frame, m): 0.88-1.22 m in front of
// the robot, +-0.12 m across, around the board's height (the thesis' board is at Z ~ 1.24 m).
// The cameras' 22 x 16 deg fields of view (f ~ 816 px on 320x240) do not cover more at 2 m.
inline constexpr double kWorkXMin = 0.88, kWorkXMax = 1.22;
inline constexpr double kWorkYHalf = 0.12;
inline constexpr double kWorkZMin = 1.07, kWorkZMax = 1.23;
inline constexpr double kWorkYawMax = 0.6;

// The gripper pointing down (z_g = -z_b) turned by yaw about the vertical: R = Rz(yaw) Ry(pi).
// At yaw 0 its x axis points back at the robot (x_g = -x_b), which the IRB 2000 reaches with
// q6 ~ 0 (docs/robot.md), so the yaw has J6's whole +-200 deg around it.
inline Pose pointingDown(const Vec3& p_b_g, double yaw_rad) {
  const Mat3 r = rotationFromAngleAxis(Vec3(0, 0, yaw_rad)) * rotationFromAngleAxis(Vec3(0, M_PI, 0));
  return makePose(r, p_b_g);
}

// The four dots on the gripper's front face x_g = -35 mm (facing the cameras, along +x_b, at
// yaw 0), a 40 mm square 60-100 mm above the tool centre point (z_g points down the tool).
inline GripperPoints gripperDots() {
  GripperPoints g;
  g.count = 4;
  g.p_g[0] = Vec3(-0.035, -0.020, -0.060);
  g.p_g[1] = Vec3(-0.035, 0.020, -0.060);
  g.p_g[2] = Vec3(-0.035, 0.020, -0.100);
  g.p_g[3] = Vec3(-0.035, -0.020, -0.100);
  return g;
}

// The pixels of gripper points at T_b_g in a rig.
inline StereoFeatures projectPoints(const StereoRig& rig, const Pose& t_b_g, const GripperPoints& g) {
  StereoFeatures f;
  f.count = g.count;
  for (int i = 0; i < g.count; ++i) {
    const Vec3 x_b = t_b_g * g.p_g[i];
    f.uv[0][i] = rig.projectBase(0, x_b);
    f.uv[1][i] = rig.projectBase(1, x_b);
  }
  return f;
}

// All points in both images, margin_px inside the border, and in front of both cameras.
inline bool visible(const StereoRig& rig, const Pose& t_b_g, const GripperPoints& g, double margin_px = 5.0) {
  for (int i = 0; i < g.count; ++i) {
    const Vec3 x_b = t_b_g * g.p_g[i];
    for (int k = 0; k < 2; ++k) {
      if (!inFront(rig.T_c_b(k) * x_b, 0.5)) return false;
      if (!rig.inImage(rig.projectBase(k, x_b), margin_px)) return false;
    }
  }
  return true;
}

}  // namespace vgfc::test
