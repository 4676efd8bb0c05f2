// The pinhole camera with skew (App. A, A.1) and optional radial distortion (k1, k2; section
// 2.2 suggests it): projection, normalisation and the 2x3 derivative of the projection.
//
//   x_n = (X/Z, Y/Z),  x_d = x_n (1 + k1 r^2 + k2 r^4), r^2 = |x_n|^2,  (u v 1)^T = K (x_d 1)^T
//   K = [alpha gamma u0; 0 beta v0; 0 0 1]
#pragma once

#include "math/types.hpp"

namespace vgfc {

struct Camera {
  Mat3 K = Mat3::Identity();
  double k1 = 0.0;
  double k2 = 0.0;

  bool distorted() const { return k1 != 0.0 || k2 != 0.0; }
};

// K from its five parameters (alpha, beta, gamma, u0, v0) and back.
Mat3 intrinsicMatrix(double alpha, double beta, double gamma, double u0, double v0);

// Pixel coordinates of a point X_c in camera coordinates (Z > 0 is the caller's concern: see
// inFront()).
Vec2 project(const Camera& cam, const Vec3& x_c);
// d(u, v) / d(X_c): the 2x3 derivative of project().
Mat23 projectionJacobian(const Camera& cam, const Vec3& x_c);
// The normalised image point (X/Z, Y/Z) of a pixel: K^{-1} and, with distortion, its inverse
// by fixed-point iteration (converges for the small distortions of real lenses).
Vec2 normalise(const Camera& cam, const Vec2& uv);
// The unit ray direction of a pixel in camera coordinates.
Vec3 pixelRay(const Camera& cam, const Vec2& uv);

inline bool inFront(const Vec3& x_c, double min_depth_m = 1e-3) { return x_c.z() > min_depth_m; }

}  // namespace vgfc
