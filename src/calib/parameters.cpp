#include "calib/parameters.hpp"

#include <cmath>

namespace vgfc::calib {

Mat3 rightJacobianSO3(const Vec3& w) {
  const double a2 = w.squaredNorm();
  const Mat3 s = skew(w);
  double c1, c2;  // (1 - cos a)/a^2 and (a - sin a)/a^3
  if (a2 < 1e-8) {
    c1 = 0.5 - a2 / 24.0;
    c2 = 1.0 / 6.0 - a2 / 120.0;
  } else {
    const double a = std::sqrt(a2);
    c1 = (1.0 - std::cos(a)) / a2;
    c2 = (a - std::sin(a)) / (a2 * a);
  }
  return Mat3::Identity() - c1 * s + c2 * s * s;
}

void cameraToParameters(const Camera& cam, bool distortion, double* p) {
  p[0] = cam.K(0, 0);
  p[1] = cam.K(1, 1);
  p[2] = cam.K(0, 1);
  p[3] = cam.K(0, 2);
  p[4] = cam.K(1, 2);
  if (distortion) {
    p[5] = cam.k1;
    p[6] = cam.k2;
  }
}

Camera cameraFromParameters(const double* p, bool distortion) {
  Camera cam;
  cam.K = intrinsicMatrix(p[0], p[1], p[2], p[3], p[4]);
  if (distortion) {
    cam.k1 = p[5];
    cam.k2 = p[6];
  }
  return cam;
}

Eigen::Matrix<double, 2, 7> intrinsicJacobian(const Camera& cam, const Vec3& x_c) {
  const Vec2 xn(x_c.x() / x_c.z(), x_c.y() / x_c.z());
  const double r2 = xn.squaredNorm();
  const Vec2 xd = xn * (1.0 + cam.k1 * r2 + cam.k2 * r2 * r2);
  const Mat2 kk = cam.K.topLeftCorner<2, 2>();
  Eigen::Matrix<double, 2, 7> j = Eigen::Matrix<double, 2, 7>::Zero();
  j(0, 0) = xd.x();  // u = alpha xd + gamma yd + u0
  j(1, 1) = xd.y();  // v = beta yd + v0
  j(0, 2) = xd.y();
  j(0, 3) = 1.0;
  j(1, 4) = 1.0;
  j.col(5) = kk * xn * r2;
  j.col(6) = kk * xn * (r2 * r2);
  return j;
}

}  // namespace vgfc::calib
