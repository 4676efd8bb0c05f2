#include "vision/rigid.hpp"

#include <Eigen/SVD>
#include <cmath>

namespace vgfc {

bool fitRigidTransform(const Vec3* model, const Vec3* measured, int n, Pose* t, double* rms_m) {
  if (n < 3) return false;
  Vec3 cm = Vec3::Zero(), cd = Vec3::Zero();
  for (int i = 0; i < n; ++i) {
    if (!model[i].allFinite() || !measured[i].allFinite()) return false;
    cm += model[i];
    cd += measured[i];
  }
  cm /= n;
  cd /= n;
  Mat3 s = Mat3::Zero(), spread = Mat3::Zero();
  for (int i = 0; i < n; ++i) {
    s += (measured[i] - cd) * (model[i] - cm).transpose();
    spread += (model[i] - cm) * (model[i] - cm).transpose();
  }
  // Collinear (or coincident) model points: the second principal spread vanishes.
  const Eigen::JacobiSVD<Mat3> spread_svd(spread);
  const Vec3 sv = spread_svd.singularValues();
  if (!(sv(1) > 1e-12 * std::max(sv(0), 1e-300))) return false;
  const Eigen::JacobiSVD<Mat3> svd(s, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3 d = Mat3::Identity();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0) d(2, 2) = -1;  // no reflection
  const Mat3 r = svd.matrixU() * d * svd.matrixV().transpose();
  Pose out = Pose::Identity();
  out.linear() = r;
  out.translation() = cd - r * cm;
  if (rms_m != nullptr) {
    double e = 0;
    for (int i = 0; i < n; ++i) e += (out * model[i] - measured[i]).squaredNorm();
    *rms_m = std::sqrt(e / n);
  }
  *t = out;
  return true;
}

}  // namespace vgfc
