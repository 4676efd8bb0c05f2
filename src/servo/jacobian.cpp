#include "servo/jacobian.hpp"

#include <cmath>

#include "math/pose.hpp"
#include "math/rotation.hpp"

namespace vgfc {

Mat26 pointInteraction(const Camera& cam, const Vec3& x_c) {
  // (2.11)-(2.13): X_c_dot = T + Omega x X_c = [I, -S(X_c)] (T, Omega); then d(u, v)/dX_c.
  Eigen::Matrix<double, 3, 6> dx;
  dx.leftCols<3>().setIdentity();
  dx.rightCols<3>() = -skew(x_c);
  return projectionJacobian(cam, x_c) * dx;
}

Mat6 cameraTwist(const Pose& t_c_b, const Vec3& p_b_g) {
  return twistTransform(t_c_b.linear(), t_c_b * p_b_g);
}

namespace {

bool finiteCamera(const Camera& c) {
  return c.K.allFinite() && std::isfinite(c.k1) && std::isfinite(c.k2) && std::isfinite(c.p1) && std::isfinite(c.p2) &&
         std::isfinite(c.k3) && c.K(0, 0) != 0.0 &&
         c.K(1, 1) != 0.0;
}

}  // namespace

JacobianStatus stereoJacobian(const StereoRig& rig, const Vec3& p_b_g, std::span<const Vec3> x_b,
                              Redundancy redundancy, StereoJacobian* out) {
  const int n = static_cast<int>(x_b.size());
  out->points = 0;
  out->redundancy = redundancy;
  out->cam2_rows_per_point = redundancy == Redundancy::kNone ? 2 : 1;
  out->J.resize(0, 6);
  out->status = JacobianStatus::kInvalidInput;
  if (n < 1 || n > kMaxServoPoints || !p_b_g.allFinite() || !finiteCamera(rig.cam[0]) ||
      !finiteCamera(rig.cam[1]) || !rig.T_c1_b.matrix().allFinite() ||
      !rig.T_c1_c2.matrix().allFinite()) {
    return out->status;
  }
  for (const Vec3& x : x_b) {
    if (!x.allFinite()) return out->status;
  }

  const Pose t_c_b[2] = {rig.T_c_b(0), rig.T_c_b(1)};
  const Mat3 r_c2_c1 = rig.T_c1_c2.linear().transpose();

  const int rows2 = out->cam2_rows_per_point;
  out->J.resize(2 * n + rows2 * n, 6);
  JacobianStatus status = JacobianStatus::kOk;
  for (int i = 0; i < n; ++i) {
    const Vec3 x_c1 = t_c_b[0] * x_b[i];
    const Vec3 x_c2 = t_c_b[1] * x_b[i];
    if (x_c1.z() < kMinServoDepth_m || x_c2.z() < kMinServoDepth_m) {
      out->J.resize(0, 6);
      out->status = JacobianStatus::kBehindCamera;
      return out->status;
    }
    // L(X_c) M_c of (2.16)-(2.18), multiplied out: with P = d(u, v)/dX_c and d = X_b - p_b_g,
    // X_c_dot = R_c_b (v + w x d), so the two rows are P R_c_b [I, -S(d)] (pointInteraction()
    // times cameraTwist() is the same product; the tests compare them).
    const Vec3 d = x_b[i] - p_b_g;
    const Mat23 p1 = projectionJacobian(rig.cam[0], x_c1);
    const Mat23 p2 = projectionJacobian(rig.cam[1], x_c2);
    const Mat23 a1 = p1 * t_c_b[0].linear();
    const Mat23 a2 = p2 * t_c_b[1].linear();
    Eigen::Matrix<double, 2, 6> j2;
    out->J.block<2, 3>(2 * i, 0) = a1;
    j2.leftCols<3>() = a2;
    for (int r = 0; r < 2; ++r) {  // -a^T S(d) = (d x a)^T
      out->J.block<1, 3>(2 * i + r, 3) = d.cross(Vec3(a1.row(r).transpose())).transpose();
      j2.block<1, 3>(r, 3) = d.cross(Vec3(a2.row(r).transpose())).transpose();
    }

    Mat2 basis = Mat2::Identity();
    if (redundancy == Redundancy::kEpipolar) {
      // Camera 1's ray through the point, seen from camera 2: its image is the epipolar line.
      const Vec3 ray = r_c2_c1 * x_c1;
      const Vec2 e = p2 * ray;
      if (e.norm() > 1e-9 * p2.norm() * ray.norm()) {
        const Vec2 along = e.normalized();
        basis << along.x(), along.y(), -along.y(), along.x();
      } else {
        status = JacobianStatus::kEpipolarDegenerate;
      }
    }
    out->cam2_basis[i] = basis;
    if (rows2 == 2) {
      out->J.middleRows<2>(2 * n + 2 * i) = basis * j2;
    } else {
      out->J.row(2 * n + i) = basis.row(0) * j2;
    }
  }
  out->points = n;
  out->status = status;
  return status;
}

JacobianStatus stereoJacobian(const StereoRig& rig, const Pose& t_b_g, const GripperPoints& points,
                              Redundancy redundancy, StereoJacobian* out) {
  std::array<Vec3, kMaxServoPoints> x_b;
  const int n = points.count;
  if (n < 1 || n > kMaxServoPoints || !t_b_g.matrix().allFinite()) {
    out->points = 0;
    out->J.resize(0, 6);
    out->status = JacobianStatus::kInvalidInput;
    return out->status;
  }
  for (int i = 0; i < n; ++i) x_b[i] = t_b_g * points.p_g[i];
  return stereoJacobian(rig, Vec3(t_b_g.translation()), std::span<const Vec3>(x_b.data(), n),
                        redundancy, out);
}

ImageVector stackFeatures(const StereoJacobian& jac, const StereoFeatures& f) {
  ImageVector y;
  const int n = jac.points;
  if (n < 1 || f.count != n) {
    y.resize(0);
    return y;
  }
  const int rows2 = jac.cam2_rows_per_point;
  y.resize(2 * n + rows2 * n);
  for (int i = 0; i < n; ++i) {
    y.segment<2>(2 * i) = f.uv[0][i];
    const Vec2 b = jac.cam2_basis[i] * f.uv[1][i];
    y.segment(2 * n + rows2 * i, rows2) = b.head(rows2);
  }
  return y;
}

ImageVector imageError(const StereoJacobian& jac, const StereoFeatures& reference,
                       const StereoFeatures& measured) {
  ImageVector e;
  if (jac.points < 1 || reference.count != jac.points || measured.count != jac.points) {
    e.resize(0);
    return e;
  }
  e = stackFeatures(jac, reference);
  e -= stackFeatures(jac, measured);
  return e;
}

ImageJacobian<4> jacobian4Dof(const ImageJacobian<6>& j) {
  ImageJacobian<4> j4(j.rows(), 4);
  j4.leftCols<3>() = j.leftCols<3>();
  j4.col(3) = j.col(5);
  return j4;
}

ImageJacobian<3> jacobian3Dof(const ImageJacobian<6>& j) {
  ImageJacobian<3> j3 = j.leftCols<3>();
  return j3;
}

ImageJacobian<2> constrainedJacobian(const ImageJacobian<6>& j, double p1, double p2) {
  ImageJacobian<2> jc(j.rows(), 2);
  jc.col(0) = j.col(0) + p1 * j.col(2);  // (2.23)
  jc.col(1) = j.col(1) + p2 * j.col(2);
  return jc;
}

Vec6 screwFrom4Dof(const Vec4& v_wz) {
  Vec6 s;
  s << v_wz(0), v_wz(1), v_wz(2), 0.0, 0.0, v_wz(3);
  return s;
}

Vec6 screwFromPlane(const Vec2& xy_dot, double p1, double p2) {
  Vec6 s;
  s << xy_dot(0), xy_dot(1), p1 * xy_dot(0) + p2 * xy_dot(1), 0.0, 0.0, 0.0;  // (2.22), (2.48)
  return s;
}

}  // namespace vgfc
