// The drawing laws of thesis 2.4, as pure functions in base coordinates (z up).
//
// (2.47) the proportional motion-rate force law Z' = K_F (F_r - F). The thesis' Z is the
//        downward gripper z, so in base axes it reads v_z = -K_F (F_r - F): push down while the
//        force is short of F_r. The result is limited to [-max_push, +max_release] so that the
//        pen never moves into the board faster than the contact speed (this is what makes the
//        hand-over from the approach free of a force spike).
// (2.48) the vision feed-forward Z' = p1 X' + p2 Y': the velocity that keeps a motion (X', Y')
//        on the estimated board.
// (2.49) the combined law r'_H = (0, 0, v_z) + (X', Y', p1 X' + p2 Y'), with (X', Y') =
//        K_v [J^3_v,c]^+ (y_r - y) from the constrained servo (2.23-2.25; J^3_v,c is 3x2 for
//        two cameras, so a pseudo-inverse, not the thesis' inverse).
#pragma once

#include <algorithm>

#include "force/plane.hpp"
#include "math/types.hpp"

namespace vgfc::force {

inline double forceLawVelocity(double force_ref_n, double force_n, double gain_m_per_n_s,
                               double max_push_m_s, double max_release_m_s) {
  return std::clamp(-gain_m_per_n_s * (force_ref_n - force_n), -max_push_m_s, max_release_m_s);
}

inline double visionFeedForward(const BoardPlane& plane, const Vec2& xy_dot) {
  return plane.p1 * xy_dot.x() + plane.p2 * xy_dot.y();
}

inline Vec3 combinedLaw(double force_velocity_z, const Vec2& xy_dot, const BoardPlane& plane) {
  return Vec3(xy_dot.x(), xy_dot.y(), visionFeedForward(plane, xy_dot) + force_velocity_z);
}

}  // namespace vgfc::force
