// The calibrated stereo rig (K1, K2, T_c1_b, T_c1_c2) and the stereo error analysis of
// section 2.3 (2.40-2.44).
#pragma once

#include "camera/pinhole.hpp"
#include "math/types.hpp"

namespace vgfc {

struct StereoRig {
  Camera cam[2];
  Pose T_c1_b = Pose::Identity();   // thesis T_b^{c1}: base -> camera 1
  Pose T_c1_c2 = Pose::Identity();  // thesis T_{c2}^{c1}: camera 2 -> camera 1
  int width = 320;
  int height = 240;

  // base -> camera k (k = 0, 1): T_c1_b, and T_c2_b = T_c1_c2^{-1} T_c1_b (as in 2.8).
  Pose T_c_b(int k) const { return k == 0 ? T_c1_b : Pose(T_c1_c2.inverse() * T_c1_b); }
  // The pixel of a base-frame point in camera k.
  Vec2 projectBase(int k, const Vec3& x_b) const { return project(cam[k], T_c_b(k) * x_b); }
  bool inImage(const Vec2& uv, double margin_px = 0.0) const {
    return uv.x() >= margin_px && uv.y() >= margin_px && uv.x() <= width - 1 - margin_px &&
           uv.y() <= height - 1 - margin_px;
  }
};

// The simplified rig of Figure 2.3: two identical parallel cameras, focal length f (px),
// baseline b (m), a point at (X, Y, Z) in the frame midway between them, and image errors
// du1, du2, dv (px; dv common to both cameras, the footnote's epipolar assumption).
struct StereoErrorCase {
  double f_px, baseline_m;
  Vec3 point_m;
  double du1_px, du2_px, dv_px;
};

struct StereoError {
  Vec3 exact_m;        // (dX, dY, dZ) solving the linear system after (2.43) exactly
  double dz_approx_m;  // (2.44): (du2 - du1) Z^2 / (f b)
  double dx_approx_m;  // (2.44): (du1 + du2) Z / (2 f)
};

StereoError stereoError(const StereoErrorCase& c);

// The worst case over |du1|, |du2|, |dv| <= du (px) of |dX| and |dZ|, exact.
struct StereoWorstCase {
  double dx_m, dy_m, dz_m;
};
StereoWorstCase stereoWorstCase(double f_px, double baseline_m, const Vec3& point_m, double du_px);

// The standard deviations of (dX, dY, dZ) for independent image errors of sigma px, to first
// order (the linearisation of 2.44): Z sigma / (f sqrt 2), Z sigma / f, sqrt 2 Z^2 sigma / (f b).
Vec3 stereoErrorStd(double f_px, double baseline_m, double z_m, double sigma_px);

}  // namespace vgfc
