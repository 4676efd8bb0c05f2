// The pinhole camera with skew (App. A, A.1) and optional lens distortion: radial k1, k2
// (section 2.2 suggests it), k3 and tangential p1, p2 (OpenCV's "plumb_bob", Brown-Conrady):
// projection, normalisation and the 2x3 derivative of the projection.
//
//   x_n = (X/Z, Y/Z),  r^2 = |x_n|^2,  s = 1 + k1 r^2 + k2 r^4 + k3 r^6
//   x_d = x s + 2 p1 x y + p2 (r^2 + 2 x^2),  y_d = y s + p1 (r^2 + 2 y^2) + 2 p2 x y
//   (u v 1)^T = K (x_d y_d 1)^T,  K = [alpha gamma u0; 0 beta v0; 0 0 1]
// The coefficients are OpenCV's (calibrateCamera's distCoeffs k1 k2 p1 p2 k3), so a camera
// calibrated here projects as cv::projectPoints does with the same K (gamma = 0) and coefficients.
#pragma once

#include "math/types.hpp"

namespace vgfc {

struct Camera {
  Mat3 K = Mat3::Identity();
  double k1 = 0.0;
  double k2 = 0.0;
  double p1 = 0.0;
  double p2 = 0.0;
  double k3 = 0.0;

  bool distorted() const { return k1 != 0.0 || k2 != 0.0 || p1 != 0.0 || p2 != 0.0 || k3 != 0.0; }
};

// K from its five parameters (alpha, beta, gamma, u0, v0) and back.
Mat3 intrinsicMatrix(double alpha, double beta, double gamma, double u0, double v0);

// The distorted normalised point x_d of an undistorted one x_n, and d x_d / d x_n.
Vec2 distort(const Camera& cam, const Vec2& xn);
Mat2 distortionJacobian(const Camera& cam, const Vec2& xn);

// Pixel coordinates of a point X_c in camera coordinates (Z > 0 is the caller's concern: see
// inFront()).
Vec2 project(const Camera& cam, const Vec3& x_c);
// d(u, v) / d(X_c): the 2x3 derivative of project().
Mat23 projectionJacobian(const Camera& cam, const Vec3& x_c);
// The normalised image point (X/Z, Y/Z) of a pixel: K^{-1} and, with distortion, its inverse
// by Gauss-Newton from x_d (converges for the distortions of real lenses inside the image).
Vec2 normalise(const Camera& cam, const Vec2& uv);
// The unit ray direction of a pixel in camera coordinates.
Vec3 pixelRay(const Camera& cam, const Vec2& uv);

inline bool inFront(const Vec3& x_c, double min_depth_m = 1e-3) { return x_c.z() > min_depth_m; }

}  // namespace vgfc
