// The rig of thesis section 3.1 and the "virtual images" of its error analysis (3.1)-(3.2):
// the printed K1, K2, T_b^{c1}, T_{c2}^{c1}, T_g^t (rotations projected onto SO(3), since the
// thesis rounds them to four digits), the 6 x 8-corner target of about 10 x 15 cm, and the 8
// robot poses of vgfc's study (the thesis does not list its own):
//   the target centre on the bisector of the two cameras' image-centre rays 1.75 m out, its
//   z axis along the mean viewing direction, then per pose a tilt of 25-30 deg about an axis in
//   the target plane (x, y, and the two diagonals, both signs), an in-plane turn of 0 to
//   +-150 deg, and a shift of 10 cm across and up to 30 cm along the view, so that the target
//   is 1.45-2.05 m from both cameras, spread over the whole field of both 320 x 240 images
//   (which the principal point needs, section 4), and the relative rotations turn about many axes.
// The second camera follows (2.8): x_c2 = T_c1_c2^{-1} x_c1 (the printed (3.2) omits the
// inverse).
#pragma once

#include <random>
#include <vector>

#include "calib/system.hpp"
#include "calib/target.hpp"

namespace vgfc::calib {

SystemParameters thesisRig();
ChessboardTarget thesisTarget();  // 8 x 6 inner corners, 16 mm squares
constexpr int kThesisImageWidth = 320;
constexpr int kThesisImageHeight = 240;

// The 8 poses T_b_g of the study (see above).
std::vector<Pose> thesisStudyPoses();

// Corners of every pose in both cameras by (2.8), plus white Gaussian noise of sigma px in
// each coordinate (3.1)-(3.2).
SystemObservations virtualObservations(const SystemParameters& rig, const std::vector<Pose>& T_b_g,
                                       const ChessboardTarget& target, double sigma_px, std::mt19937& rng);

}  // namespace vgfc::calib
