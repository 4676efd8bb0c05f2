// The parameter vectors of the calibration optimisers.
//
// Rotations: minimal, R = R0 Exp(w) with w in R^3 starting at 0 (Exp = rotationFromAngleAxis),
// so the three parameters stay small and far from the pi singularity. Derivatives through the
// right Jacobian of SO(3):
//   d(R p)/dw   = -R [p]x Jr(w)      (a "forward" pose  x' = R p + t)
//   d(R^T q)/dw = [R^T q]x Jr(w)     (an "inverse" pose x' = R^T (q - t))
// A camera: (alpha, beta, gamma, u0, v0) of K (App. A) and, with distortion, (k1, k2).
#pragma once

#include "camera/pinhole.hpp"
#include "math/rotation.hpp"
#include "math/types.hpp"

namespace vgfc::calib {

// Jr(w) = I - (1 - cos a)/a^2 [w]x + (a - sin a)/a^3 [w]x^2, a = |w| (series near 0).
Mat3 rightJacobianSO3(const Vec3& w);

constexpr int kIntrinsicCount = 5;   // alpha, beta, gamma, u0, v0
constexpr int kDistortionCount = 2;  // k1, k2

inline int cameraParameterCount(bool distortion) { return kIntrinsicCount + (distortion ? kDistortionCount : 0); }
void cameraToParameters(const Camera& cam, bool distortion, double* p);
Camera cameraFromParameters(const double* p, bool distortion);

// d(u, v) / d(alpha, beta, gamma, u0, v0, k1, k2) at the camera point x_c.
Eigen::Matrix<double, 2, 7> intrinsicJacobian(const Camera& cam, const Vec3& x_c);

}  // namespace vgfc::calib
