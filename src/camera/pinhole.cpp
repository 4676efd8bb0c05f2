#include "camera/pinhole.hpp"

namespace vgfc {

Mat3 intrinsicMatrix(double alpha, double beta, double gamma, double u0, double v0) {
  Mat3 k;
  k << alpha, gamma, u0, 0.0, beta, v0, 0.0, 0.0, 1.0;
  return k;
}

namespace {
// Distortion factor and the pixel of a normalised point.
inline Vec2 toPixel(const Mat3& k, const Vec2& xd) {
  return Vec2(k(0, 0) * xd.x() + k(0, 1) * xd.y() + k(0, 2), k(1, 1) * xd.y() + k(1, 2));
}
}  // namespace

Vec2 project(const Camera& cam, const Vec3& x_c) {
  const Vec2 xn(x_c.x() / x_c.z(), x_c.y() / x_c.z());
  if (!cam.distorted()) return toPixel(cam.K, xn);
  const double r2 = xn.squaredNorm();
  return toPixel(cam.K, xn * (1.0 + cam.k1 * r2 + cam.k2 * r2 * r2));
}

Mat23 projectionJacobian(const Camera& cam, const Vec3& x_c) {
  const double iz = 1.0 / x_c.z();
  const Vec2 xn(x_c.x() * iz, x_c.y() * iz);
  // d x_n / d X = [1/Z 0 -X/Z^2; 0 1/Z -Y/Z^2]
  Mat23 dn;
  dn << iz, 0.0, -xn.x() * iz, 0.0, iz, -xn.y() * iz;
  Mat2 dd = Mat2::Identity();  // d x_d / d x_n
  if (cam.distorted()) {
    const double r2 = xn.squaredNorm();
    const double f = 1.0 + cam.k1 * r2 + cam.k2 * r2 * r2;
    const double df = cam.k1 + 2.0 * cam.k2 * r2;  // d f / d (r^2)
    dd = f * Mat2::Identity() + 2.0 * df * xn * xn.transpose();
  }
  const Mat2 kk = cam.K.topLeftCorner<2, 2>();
  return kk * dd * dn;
}

Vec2 normalise(const Camera& cam, const Vec2& uv) {
  const Mat3& k = cam.K;
  const double y = (uv.y() - k(1, 2)) / k(1, 1);
  const double x = (uv.x() - k(0, 2) - k(0, 1) * y) / k(0, 0);
  const Vec2 xd(x, y);
  if (!cam.distorted()) return xd;
  Vec2 xn = xd;
  for (int i = 0; i < 20; ++i) {
    const double r2 = xn.squaredNorm();
    xn = xd / (1.0 + cam.k1 * r2 + cam.k2 * r2 * r2);
  }
  return xn;
}

Vec3 pixelRay(const Camera& cam, const Vec2& uv) {
  const Vec2 xn = normalise(cam, uv);
  return Vec3(xn.x(), xn.y(), 1.0).normalized();
}

}  // namespace vgfc
