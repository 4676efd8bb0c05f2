// The nominal thesis cell: the numbers the simulator's default scene is built from and the
// controller's default models of its own tools. One definition, so that the two agree by
// construction; a scene can perturb the simulator's truth (pen pose, grasp misalignment, rig),
// and the controller only ever learns the truth through its sensors and its calibration.
//
// Frames (DESIGN 2): b the robot base (z up, x forward), g the gripper's tool centre point
// (z_g along the tool, pointing down while grasping and drawing), o the pen holder (the grasp
// object of section 2.3), p the pen (origin at its tip, z_p from the tip to the cap).
//
// The rig: the cameras of section 3.1 (K1, K2, T_c1_c2 as calibrated there) 2 m from the work
// area in front of the robot, looking down 50 deg and back at it. The thesis' own T_b^{c1} is
// nearly horizontal and would see a horizontal board at a grazing angle.
//
// The grasp object: the pen stands tip-down in a holder block on the table, so that the 4-DOF
// servo (x, y, z, yaw: 2.20) can grasp it with the tool pointing down and the pen comes out
// pointing down, ready to draw. Four black marks on the holder's front face are the object of
// the homography (2.32-2.33); that face lies in the plane of the gripper's dotted front face
// at the grasp pose, so the planar model of (2.32) holds exactly.
#pragma once

#include <array>
#include <cmath>

#include "camera/pinhole.hpp"
#include "camera/stereo.hpp"
#include "math/pose.hpp"
#include "math/rotation.hpp"

namespace vgfc::cell {

// ---- the rig --------------------------------------------------------------------------------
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

// The default rig: aimed at (1.05, 0, 1.15) from 2.0 m, 50 deg down, the aim point at camera
// 1's pixel (100, 145), which puts the work volume below in both 320x240 images.
inline StereoRig defaultRig() {
  return downwardRig(thesisCamera(0), thesisCamera(1), thesisT_c1_c2(), Vec3(1.05, 0.0, 1.15),
                     Vec2(100.0, 145.0), 50.0 * M_PI / 180.0, 2.0);
}

// The tool-point volume in which defaultRig() sees all four gripperDots() in both images for a
// gripper pointing down with |yaw| <= 0.6 rad (base frame, m). The cameras' 22 x 16 deg fields
// of view (f ~ 816 px on 320x240) do not cover more at 2 m.
inline constexpr double kWorkXMin = 0.88, kWorkXMax = 1.22;
inline constexpr double kWorkYHalf = 0.12;
inline constexpr double kWorkZMin = 1.07, kWorkZMax = 1.23;
inline constexpr double kWorkYawMax = 0.6;

// ---- the gripper ----------------------------------------------------------------------------
// The gripper pointing down (z_g = -z_b) turned by yaw about the vertical: R = Rz(yaw) Ry(pi).
// At yaw 0 its x axis points back at the robot (x_g = -x_b), which the IRB 2000 reaches with
// q6 ~ 0 (docs/robot.md), so the yaw has J6's whole +-200 deg around it.
inline Pose pointingDown(const Vec3& p_b_g, double yaw_rad) {
  const Mat3 r = rotationFromAngleAxis(Vec3(0, 0, yaw_rad)) * rotationFromAngleAxis(Vec3(0, M_PI, 0));
  return makePose(r, p_b_g);
}

// Section 2.3's "four circular black dots on the front of the gripper": its front face
// x_g = -35 mm (facing the cameras, along +x_b, at yaw 0), a 40 mm square 60-100 mm above the
// tool centre point. Radius 2 mm.
inline constexpr int kGripperDotCount = 4;
inline constexpr double kGripperFrontX_m = -0.035;
inline constexpr double kDotRadius_m = 0.002;
inline std::array<Vec3, kGripperDotCount> gripperDots() {
  return {Vec3(kGripperFrontX_m, -0.020, -0.060), Vec3(kGripperFrontX_m, 0.020, -0.060),
          Vec3(kGripperFrontX_m, 0.020, -0.100), Vec3(kGripperFrontX_m, -0.020, -0.100)};
}
// The gripper's body (for rendering): a box in g from min to max, fingers below it to the tool
// centre point.
inline const Vec3 kGripperBoxMin_m(-0.035, -0.040, -0.120);
inline const Vec3 kGripperBoxMax_m(0.035, 0.040, -0.030);

// ---- the table, the pen and its holder ------------------------------------------------------
inline constexpr double kTableZ_m = 1.15;

// The holder: a block standing on the table, 70 x 70 x 30 mm, frame o at the centre of its
// front face (the face towards +x_b at yaw 0): x_o across the face (along +y_b at yaw 0), y_o
// down the face (along -z_b), z_o into the block (-x_b): the plane z_o = 0 is the marked face.
inline constexpr double kHolderSize_m = 0.070;
inline constexpr double kHolderHeight_m = 0.030;
// Its four black marks (radius 2.5 mm), a 40 x 20 mm rectangle in the face (o coordinates).
inline constexpr int kHolderMarkCount = 4;
inline constexpr double kHolderMarkRadius_m = 0.0025;
inline std::array<Vec2, kHolderMarkCount> holderMarks() {
  return {Vec2(-0.020, -0.010), Vec2(0.020, -0.010), Vec2(0.020, 0.010), Vec2(-0.020, 0.010)};
}
// The holder standing on the table with its pen at (x, y), turned by yaw about the vertical.
inline Pose holderOnTable(const Vec2& pen_xy_m, double yaw_rad) {
  const Mat3 r_yaw = rotationFromAngleAxis(Vec3(0, 0, yaw_rad));
  Mat3 r0;  // o axes in b at yaw 0
  r0.col(0) = Vec3(0, 1, 0);
  r0.col(1) = Vec3(0, 0, -1);
  r0.col(2) = Vec3(-1, 0, 0);
  const Vec3 centre(pen_xy_m.x(), pen_xy_m.y(), kTableZ_m + 0.5 * kHolderHeight_m);
  return makePose(r_yaw * r0, centre + r_yaw * Vec3(0.5 * kHolderSize_m, 0, 0));
}

// The pen: a whiteboard marker, a 16 mm square body 120 mm long (the tip included), standing
// tip-down 20 mm deep in the holder's centre. One black ring 25 mm above the tip is the feature
// the 3-DOF servo tracks while drawing (the tip itself touches the board and smears its ink).
inline constexpr double kPenLength_m = 0.120;
inline constexpr double kPenWidth_m = 0.016;
inline constexpr double kPenDepthInHolder_m = 0.020;
inline constexpr double kPenTipMarkHeight_m = 0.025;
// The grasp (controller's model): the tool centre point on the pen's axis 60 mm above its tip,
// the gripper pointing down, yaw as the holder's: T_o_g. At this pose the gripper's front face
// (x_g = -35 mm) lies in the holder's marked face (z_o = 0).
inline constexpr double kGraspHeightAboveTip_m = 0.060;
inline Pose graspInHolder() {
  // T_b_o at yaw 0 and the pen at the origin, and T_b_g there: T_o_g = T_b_o^-1 T_b_g.
  const Pose t_b_o = holderOnTable(Vec2::Zero(), 0.0);
  const double tip_z = kTableZ_m + kHolderHeight_m - kPenDepthInHolder_m;
  const Pose t_b_g = pointingDown(Vec3(0, 0, tip_z + kGraspHeightAboveTip_m), 0.0);
  return t_b_o.inverse() * t_b_g;
}
// The pen in the closed gripper at the nominal grasp: tip 60 mm down the tool axis (z_p = -z_g).
inline Pose penInGripper() {
  return makePose(rotationFromAngleAxis(Vec3(M_PI, 0, 0)), Vec3(0, 0, kGraspHeightAboveTip_m));
}
// Its tip mark in g (the point the drawing servo tracks).
inline Vec3 tipMarkInGripper() { return Vec3(0, 0, kGraspHeightAboveTip_m - kPenTipMarkHeight_m); }

// ---- the whiteboard -------------------------------------------------------------------------
// Section 3.4's estimate of the board: Z = p1 X + p2 Y + p4 (2.22 with p3 = -1).
inline Vec3 thesisBoardPlane() { return Vec3(-0.0478, 0.0155, 1.237); }

}  // namespace vgfc::cell
