// Step 2 of the calibration (thesis 2.2, 2.5-2.7): the hand-target transform T_t_g from the
// target poses seen by one camera and the robot poses, as AX = XB (2.5) over all pose pairs
// i < j (2.6):
//     A = T_c_t,j^{-1} T_c_t,i,   X = T_t_g,   B = T_b_g,j^{-1} T_b_g,i,
// and, with the target fixed in the cell and the camera on the gripper (eye-in-hand: T_c_t,i =
// T_c_g T_b_g,i^{-1} T_b_t), the same equation with
//     A = T_c_t,j T_c_t,i^{-1},   X = T_c_g,   B = T_b_g,j^{-1} T_b_g,i,
// solved by Tsai-Lenz: the rotation from the modified Rodrigues vectors P = 2 sin(theta/2) n of
// A and B (2.7), skew(P_a + P_b) x = P_b - P_a in least squares for x = tan(theta_x/2) n_x
// (the sign of the thesis' printed equation is for the opposite convention R_x n_a = n_b), then
// the translation from (R_a - I) t_x = R_x t_b - t_a, all pairs stacked.
// Pairs whose relative robot rotation is below kMinPairRotationRad are left out (Tsai-Lenz
// divides by it; OpenCV's fix #24897 does the same).
// Host / init-time code: allocates; unobservable pose sets throw CalibError saying what is
// missing.
#pragma once

#include <vector>

#include "calib/target.hpp"
#include "math/types.hpp"

namespace vgfc::calib {

constexpr double kMinPairRotationRad = 0.035;  // 2 deg
constexpr double kMinAxisSpreadRad = 0.087;    // 5 deg between two relative rotation axes

// X of AX = XB from the pairs (A_k, B_k) by Tsai-Lenz.
Pose solveAxXb(const std::vector<Pose>& a, const std::vector<Pose>& b);

struct HandTarget {
  Pose T_t_g = Pose::Identity();  // target on the gripper: gripper -> target
  Pose T_c_b = Pose::Identity();  //   base -> camera: the mean over the views of T_c_t,i T_t_g T_b_g,i^{-1}
  Pose T_c_g = Pose::Identity();  // target in the cell: gripper -> camera
  Pose T_b_t = Pose::Identity();  //   target -> base: the mean of T_b_g,i T_c_g^{-1} T_c_t,i
  int pairs_used = 0;
};

// T_t_g and T_c_b (or T_c_g and T_b_t) of one camera from its view poses T_c_t[i] and the robot
// poses T_b_g[i]. Throws CalibError for fewer than 3 poses, relative rotations too small, or
// rotation axes (nearly) parallel.
HandTarget handTargetCalibration(const std::vector<Pose>& T_c_t, const std::vector<Pose>& T_b_g,
                                 TargetMount mount = TargetMount::kGripper);

// The mean of rigid transforms: translations averaged, rotations by the SVD projection of the
// sum of their matrices.
Pose meanPose(const std::vector<Pose>& poses);

}  // namespace vgfc::calib
