#include "math/rotation.hpp"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>

namespace vgfc {

Mat3 skew(const Vec3& t) {
  Mat3 s;
  s << 0.0, -t.z(), t.y(),  //
      t.z(), 0.0, -t.x(),   //
      -t.y(), t.x(), 0.0;
  return s;
}

Vec3 vee(const Mat3& m) {
  return 0.5 * Vec3(m(2, 1) - m(1, 2), m(0, 2) - m(2, 0), m(1, 0) - m(0, 1));
}

Mat3 rotationFromAngleAxis(const Vec3& k) {
  // (2.27) written as R = I + (sin th / th) S(K) + ((1 - cos th) / th^2) S(K)^2, which is the
  // thesis' element form with K = th * k_hat; the coefficients switch to their Taylor series
  // where the closed forms lose precision.
  const double th2 = k.squaredNorm();
  const double th = std::sqrt(th2);
  double a, b;
  if (th < 1e-4) {
    a = 1.0 - th2 / 6.0 + th2 * th2 / 120.0;
    b = 0.5 - th2 / 24.0 + th2 * th2 / 720.0;
  } else {
    a = std::sin(th) / th;
    b = (1.0 - std::cos(th)) / th2;
  }
  const Mat3 s = skew(k);
  return Mat3::Identity() + a * s + b * s * s;
}

Mat3 rotationBetween(const Vec3& a, const Vec3& b) {
  const Vec3 u = a.normalized(), v = b.normalized();
  const Vec3 c = u.cross(v);
  const double s = c.norm(), d = u.dot(v);
  if (s < 1e-12 && d < 0.0) return rotationFromAngleAxis(M_PI * u.unitOrthogonal());
  if (s < 1e-300) return Mat3::Identity();
  return rotationFromAngleAxis(std::atan2(s, d) / s * c);
}

double rotationAngle(const Mat3& r) {
  const double s = vee(r).norm();                 // sin(theta)
  const double c = 0.5 * (r.trace() - 1.0);       // cos(theta)
  return std::atan2(s, c);
}

Vec3 angleAxisFromRotation(const Mat3& r) {
  const Vec3 w = vee(r);  // sin(theta) * axis
  const double s = w.norm();
  const double c = 0.5 * (r.trace() - 1.0);
  const double th = std::atan2(s, c);
  if (c > 0.0) {
    // theta < pi/2: the antisymmetric part is well conditioned; theta / sin(theta) -> 1.
    const double f = (s < 1e-12) ? 1.0 + s * s / 6.0 : th / s;
    return f * w;
  }
  // theta >= pi/2: (R + R^T)/2 - cos(theta) I = (1 - cos(theta)) k k^T; read k off the column
  // with the largest diagonal entry, and orient it along the antisymmetric part.
  const Mat3 b = 0.5 * (r + r.transpose()) - c * Mat3::Identity();
  int i = 0;
  b.diagonal().maxCoeff(&i);
  Vec3 axis = b.col(i) / std::sqrt(std::max(b(i, i), 1e-300));
  axis.normalize();
  if (axis.dot(w) < 0.0) axis = -axis;
  return th * axis;
}

Mat3 projectToRotation(const Mat3& m) {
  Eigen::JacobiSVD<Mat3> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3 u = svd.matrixU();
  const Mat3& v = svd.matrixV();
  if ((u * v.transpose()).determinant() < 0.0) u.col(2) = -u.col(2);
  return u * v.transpose();
}

Vec3 eulerXYZFromRotation(const Mat3& r) {
  // atan2 rather than asin: well conditioned up to the lock itself.
  const double cy = std::hypot(r(0, 0), r(1, 0));
  const double ty = std::atan2(-r(2, 0), cy);
  if (cy < 1e-12) {
    // Gimbal lock: only theta_z -/+ theta_x is defined; put it all in theta_z.
    return Vec3(0.0, ty, std::atan2(-r(0, 1), r(1, 1)));
  }
  return Vec3(std::atan2(r(2, 1), r(2, 2)), ty, std::atan2(r(1, 0), r(0, 0)));
}

Mat3 rotationFromEulerXYZ(const Vec3& a) {
  return (Eigen::AngleAxisd(a.z(), Vec3::UnitZ()) * Eigen::AngleAxisd(a.y(), Vec3::UnitY()) *
          Eigen::AngleAxisd(a.x(), Vec3::UnitX()))
      .toRotationMatrix();
}

}  // namespace vgfc
