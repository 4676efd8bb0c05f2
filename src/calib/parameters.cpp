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

const char* const kCameraEntryNames[kCameraEntries] = {"alpha", "beta", "gamma", "u0", "v0",
                                                       "k1",    "k2",   "p1",    "p2", "k3"};

CameraEntries cameraEntries(const Camera& c) {
  CameraEntries e;
  e << c.K(0, 0), c.K(1, 1), c.K(0, 1), c.K(0, 2), c.K(1, 2), c.k1, c.k2, c.p1, c.p2, c.k3;
  return e;
}

Camera cameraFromEntries(const CameraEntries& e) {
  Camera c;
  c.K = intrinsicMatrix(e(0), e(1), e(2), e(3), e(4));
  c.k1 = e(5), c.k2 = e(6), c.p1 = e(7), c.p2 = e(8), c.k3 = e(9);
  return c;
}

std::vector<int> cameraFreeEntries(const CameraModel& m) {
  std::vector<int> f{0, 1};
  if (m.skew) f.push_back(2);
  f.push_back(3);
  f.push_back(4);
  if (m.distortion != DistortionModel::kNone) {
    f.push_back(5);
    f.push_back(6);
  }
  if (m.distortion == DistortionModel::kPlumbBob) {
    f.push_back(7);
    f.push_back(8);
  }
  if (m.distortion == DistortionModel::kK1K2K3 || m.distortion == DistortionModel::kPlumbBob) f.push_back(9);
  return f;
}

int cameraParameterCount(const CameraModel& m) { return static_cast<int>(cameraFreeEntries(m).size()); }

void cameraToParameters(const Camera& cam, const CameraModel& m, double* p) {
  const CameraEntries e = cameraEntries(cam);
  int o = 0;
  for (int i : cameraFreeEntries(m)) p[o++] = e(i);
}

Camera cameraFromParameters(const double* p, const CameraModel& m, const Camera& base) {
  CameraEntries e = cameraEntries(base);
  int o = 0;
  for (int i : cameraFreeEntries(m)) e(i) = p[o++];
  return cameraFromEntries(e);
}

Eigen::Matrix<double, 2, kCameraEntries> intrinsicJacobian(const Camera& cam, const Vec3& x_c) {
  const double x = x_c.x() / x_c.z(), y = x_c.y() / x_c.z();
  const double r2 = x * x + y * y;
  const Vec2 xd = distort(cam, Vec2(x, y));
  const Mat2 kk = cam.K.topLeftCorner<2, 2>();
  Eigen::Matrix<double, 2, kCameraEntries> j = Eigen::Matrix<double, 2, kCameraEntries>::Zero();
  j(0, 0) = xd.x();  // u = alpha xd + gamma yd + u0
  j(1, 1) = xd.y();  // v = beta yd + v0
  j(0, 2) = xd.y();
  j(0, 3) = 1.0;
  j(1, 4) = 1.0;
  j.col(5) = kk * Vec2(x * r2, y * r2);
  j.col(6) = kk * Vec2(x * r2 * r2, y * r2 * r2);
  j.col(7) = kk * Vec2(2.0 * x * y, r2 + 2.0 * y * y);
  j.col(8) = kk * Vec2(r2 + 2.0 * x * x, 2.0 * x * y);
  j.col(9) = kk * Vec2(x * r2 * r2 * r2, y * r2 * r2 * r2);
  return j;
}

}  // namespace vgfc::calib
