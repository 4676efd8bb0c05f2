#include "camera/pinhole.hpp"

#include <Eigen/LU>

namespace vgfc {

Mat3 intrinsicMatrix(double alpha, double beta, double gamma, double u0, double v0) {
  Mat3 k;
  k << alpha, gamma, u0, 0.0, beta, v0, 0.0, 0.0, 1.0;
  return k;
}

namespace {
inline Vec2 toPixel(const Mat3& k, const Vec2& xd) {
  return Vec2(k(0, 0) * xd.x() + k(0, 1) * xd.y() + k(0, 2), k(1, 1) * xd.y() + k(1, 2));
}
}  // namespace

Vec2 distort(const Camera& c, const Vec2& xn) {
  const double x = xn.x(), y = xn.y(), r2 = x * x + y * y;
  const double s = 1.0 + r2 * (c.k1 + r2 * (c.k2 + r2 * c.k3));
  return Vec2(x * s + 2.0 * c.p1 * x * y + c.p2 * (r2 + 2.0 * x * x),
              y * s + c.p1 * (r2 + 2.0 * y * y) + 2.0 * c.p2 * x * y);
}

Mat2 distortionJacobian(const Camera& c, const Vec2& xn) {
  const double x = xn.x(), y = xn.y(), r2 = x * x + y * y;
  const double s = 1.0 + r2 * (c.k1 + r2 * (c.k2 + r2 * c.k3));
  const double ds = c.k1 + r2 * (2.0 * c.k2 + 3.0 * c.k3 * r2);  // d s / d (r^2)
  Mat2 d;
  d(0, 0) = s + 2.0 * x * x * ds + 2.0 * c.p1 * y + 6.0 * c.p2 * x;
  d(0, 1) = 2.0 * x * y * ds + 2.0 * c.p1 * x + 2.0 * c.p2 * y;
  d(1, 0) = 2.0 * x * y * ds + 2.0 * c.p1 * x + 2.0 * c.p2 * y;
  d(1, 1) = s + 2.0 * y * y * ds + 6.0 * c.p1 * y + 2.0 * c.p2 * x;
  return d;
}

Vec2 project(const Camera& cam, const Vec3& x_c) {
  const Vec2 xn(x_c.x() / x_c.z(), x_c.y() / x_c.z());
  return toPixel(cam.K, cam.distorted() ? distort(cam, xn) : xn);
}

Mat23 projectionJacobian(const Camera& cam, const Vec3& x_c) {
  const double iz = 1.0 / x_c.z();
  const Vec2 xn(x_c.x() * iz, x_c.y() * iz);
  // d x_n / d X = [1/Z 0 -X/Z^2; 0 1/Z -Y/Z^2]
  Mat23 dn;
  dn << iz, 0.0, -xn.x() * iz, 0.0, iz, -xn.y() * iz;
  const Mat2 kk = cam.K.topLeftCorner<2, 2>();
  if (!cam.distorted()) return kk * dn;
  return kk * distortionJacobian(cam, xn) * dn;
}

Vec2 normalise(const Camera& cam, const Vec2& uv) {
  const Mat3& k = cam.K;
  const double y = (uv.y() - k(1, 2)) / k(1, 1);
  const double x = (uv.x() - k(0, 2) - k(0, 1) * y) / k(0, 0);
  const Vec2 xd(x, y);
  if (!cam.distorted()) return xd;
  Vec2 xn = xd;
  for (int i = 0; i < 20; ++i) {
    const Vec2 e = distort(cam, xn) - xd;
    if (e.squaredNorm() < 1e-30) break;
    xn -= distortionJacobian(cam, xn).inverse() * e;
  }
  return xn;
}

Vec3 pixelRay(const Camera& cam, const Vec2& uv) {
  const Vec2 xn = normalise(cam, uv);
  return Vec3(xn.x(), xn.y(), 1.0).normalized();
}

}  // namespace vgfc
