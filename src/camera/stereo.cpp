#include "camera/stereo.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>

namespace vgfc {

StereoError stereoError(const StereoErrorCase& c) {
  const double f = c.f_px, b = c.baseline_m;
  const double x = c.point_m.x(), y = c.point_m.y(), z = c.point_m.z();
  // (2.40)-(2.41): the error-free images.
  const double u1 = f * (x + b / 2) / z, v1 = f * y / z, u2 = f * (x - b / 2) / z;
  const double u1e = u1 + c.du1_px, v1e = v1 + c.dv_px, u2e = u2 + c.du2_px;
  // The linear system below (2.43) in (dX, dY, dZ).
  Mat3 a;
  a << -f, 0.0, u1e, 0.0, -f, v1e, -f, 0.0, u2e;
  const Vec3 rhs((b / 2 + x) * f - u1e * z, y * f - v1e * z, (-b / 2 + x) * f - u2e * z);
  StereoError e;
  e.exact_m = a.partialPivLu().solve(rhs);
  e.dz_approx_m = (c.du2_px - c.du1_px) / (f * b) * z * z;
  e.dx_approx_m = (c.du1_px + c.du2_px) / (2 * f) * z;
  return e;
}

StereoWorstCase stereoWorstCase(double f_px, double baseline_m, const Vec3& point_m, double du_px) {
  // The errors are monotone in each image error, so the worst case is at a corner of the box.
  StereoWorstCase w{0, 0, 0};
  for (int s1 : {-1, 1})
    for (int s2 : {-1, 1})
      for (int sv : {-1, 1}) {
        const StereoError e = stereoError({f_px, baseline_m, point_m, s1 * du_px, s2 * du_px, sv * du_px});
        w.dx_m = std::max(w.dx_m, std::abs(e.exact_m.x()));
        w.dy_m = std::max(w.dy_m, std::abs(e.exact_m.y()));
        w.dz_m = std::max(w.dz_m, std::abs(e.exact_m.z()));
      }
  return w;
}

Vec3 stereoErrorStd(double f_px, double baseline_m, double z_m, double sigma_px) {
  return Vec3(z_m * sigma_px / (f_px * std::sqrt(2.0)), z_m * sigma_px / f_px,
              std::sqrt(2.0) * z_m * z_m * sigma_px / (f_px * baseline_m));
}

}  // namespace vgfc
