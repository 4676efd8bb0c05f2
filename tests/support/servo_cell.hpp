// The nominal thesis cell (cell/thesis_cell.hpp) in the servo's types, for the servo tests.
#pragma once

#include <cmath>

#include "camera/stereo.hpp"
#include "cell/thesis_cell.hpp"
#include "math/pose.hpp"
#include "math/rotation.hpp"
#include "servo/jacobian.hpp"

namespace vgfc::test {

using cell::thesisCamera;
using cell::thesisT_c1_c2;
using cell::downwardRig;
using cell::pointingDown;
using cell::kWorkXMin;
using cell::kWorkXMax;
using cell::kWorkYHalf;
using cell::kWorkZMin;
using cell::kWorkZMax;
using cell::kWorkYawMax;
inline StereoRig thesisLikeRig() { return cell::defaultRig(); }

inline GripperPoints gripperDots() {
  GripperPoints g;
  const auto dots = cell::gripperDots();
  g.count = cell::kGripperDotCount;
  for (int i = 0; i < g.count; ++i) g.p_g[static_cast<std::size_t>(i)] = dots[static_cast<std::size_t>(i)];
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
