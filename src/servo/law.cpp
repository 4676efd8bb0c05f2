#include "servo/law.hpp"

#include <cmath>

#include "math/rotation.hpp"

namespace vgfc {

const char* toString(ServoDof d) {
  switch (d) {
    case ServoDof::k6: return "6dof";
    case ServoDof::k4: return "4dof";
    case ServoDof::k3: return "3dof";
    case ServoDof::k3Plane: return "3dof-plane";
  }
  return "?";
}

int columns(ServoDof d) {
  switch (d) {
    case ServoDof::k6: return 6;
    case ServoDof::k4: return 4;
    case ServoDof::k3: return 3;
    case ServoDof::k3Plane: return 2;
  }
  return 0;
}

double AdaptiveGain::value(double error_inf_px) const {
  const double range = at_zero_per_s - at_infinity_per_s;
  if (!(range > 0.0)) return at_zero_per_s;  // degenerate schedule: a constant gain
  return range * std::exp(-slope_at_zero_per_s_px / range * error_inf_px) + at_infinity_per_s;
}

double limitScrew(Vec6* screw, double max_speed_m_s, double max_rate_rad_s) {
  const double v = screw->head<3>().norm();
  const double w = screw->tail<3>().norm();
  double scale = 1.0;
  if (v > max_speed_m_s) scale = std::min(scale, max_speed_m_s / v);
  if (w > max_rate_rad_s) scale = std::min(scale, max_rate_rad_s / w);
  *screw *= scale;
  return scale;
}

namespace {

ServoStatus fromReport(const PinvReport& r, int cols) {
  if (r.rank < cols) return ServoStatus::kRankDeficient;
  return r.damped ? ServoStatus::kDamped : ServoStatus::kOk;
}

ServoStatus fromJacobian(JacobianStatus s) {
  return s == JacobianStatus::kBehindCamera ? ServoStatus::kBehindCamera : ServoStatus::kInvalidInput;
}

bool usable(JacobianStatus s) { return s == JacobianStatus::kOk || s == JacobianStatus::kEpipolarDegenerate; }

// J^+ u for a Jacobian with C columns, the singular values reported.
template <int C>
Eigen::Matrix<double, C, 1> solve(const ImageJacobian<C>& j, const ImageVector& u, const PinvPolicy& policy,
                                  PinvReport* report) {
  const PinvOf<ImageJacobian<C>> jp = pseudoInverse(j, policy, report);
  Eigen::Matrix<double, C, 1> x = jp * u;
  return x;
}

}  // namespace

ServoStatus servoScrew(const StereoJacobian& jac, const ImageVector& error, const ServoLawConfig& config,
                       ServoOutput* out) {
  out->screw.setZero();
  out->speed_scale = 1.0;
  out->conditioning = PinvReport{};
  out->jacobian_status = jac.status;
  out->rows = jac.rows();
  out->error_inf_px = 0.0;
  out->gain_per_s = 0.0;
  if (!usable(jac.status)) return out->status = fromJacobian(jac.status);
  const double length = config.rotation_length_m;
  if (error.size() != jac.rows() || jac.rows() == 0 || !error.allFinite() || !(length > 0.0) ||
      !std::isfinite(config.gain_per_s) || !(config.max_speed_m_s >= 0.0) ||
      !(config.max_rate_rad_s >= 0.0)) {
    return out->status = ServoStatus::kInvalidInput;
  }

  out->error_inf_px = error.cwiseAbs().maxCoeff();
  out->gain_per_s = config.adaptive ? config.adaptive_gain.value(out->error_inf_px) : config.gain_per_s;
  const ImageVector u = out->gain_per_s * error;  // (2.24)

  Vec6 screw = Vec6::Zero();  // (2.25) in the chosen variant
  switch (config.dof) {
    case ServoDof::k6: {
      ImageJacobian<6> js = jac.J;
      js.rightCols<3>() /= length;
      const Vec6 x = solve<6>(js, u, config.pinv, &out->conditioning);
      screw << x.head<3>(), x.tail<3>() / length;
      break;
    }
    case ServoDof::k4: {
      ImageJacobian<4> js = jacobian4Dof(jac.J);
      js.col(3) /= length;
      const Vec4 x = solve<4>(js, u, config.pinv, &out->conditioning);
      screw = screwFrom4Dof(Vec4(x(0), x(1), x(2), x(3) / length));
      break;
    }
    case ServoDof::k3: {
      const PrescribedTurn& turn = config.turn;
      const Vec3 x = solve<3>(jacobian3Dof(jac.J), ImageVector(u - turnImageJacobian(jac, turn.centre_from_tcp_b) * turn.w_b),
                              config.pinv, &out->conditioning);
      screw = screwAboutPoint(x, turn.w_b, turn.centre_from_tcp_b);
      break;
    }
    case ServoDof::k3Plane: {
      const double p1 = config.plane_p1, p2 = config.plane_p2;
      if (!std::isfinite(p1) || !std::isfinite(p2)) return out->status = ServoStatus::kInvalidInput;
      const PrescribedTurn& turn = config.turn;
      const Vec2 x = solve<2>(constrainedJacobian(jac.J, p1, p2),
                              ImageVector(u - turnImageJacobian(jac, turn.centre_from_tcp_b) * turn.w_b), config.pinv,
                              &out->conditioning);
      screw = screwAboutPoint(screwFromPlane(x, p1, p2).head<3>(), turn.w_b, turn.centre_from_tcp_b);
      break;
    }
  }
  if (!screw.allFinite()) {
    out->conditioning = PinvReport{};
    return out->status = ServoStatus::kInvalidInput;
  }
  out->speed_scale = limitScrew(&screw, config.max_speed_m_s, config.max_rate_rad_s);
  out->screw = screw;
  return out->status = fromReport(out->conditioning, columns(config.dof));
}

ServoStatus servoStep(const StereoRig& model, const Pose& t_b_g, const GripperPoints& points,
                      const StereoFeatures& reference, const StereoFeatures& measured,
                      const ServoLawConfig& config, ServoOutput* out) {
  StereoJacobian jac;
  stereoJacobian(model, t_b_g, points, config.redundancy, &jac);
  return servoScrew(jac, imageError(jac, reference, measured), config, out);
}

ServoStatus constrainedLaw(const StereoJacobian& jac, const ImageVector& error, double p1, double p2,
                           double gain_per_s, const PinvPolicy& policy, ConstrainedLaw* out,
                           const PrescribedTurn& turn) {
  out->xy_dot_m_s.setZero();
  out->conditioning = PinvReport{};
  out->J_vc.resize(0, 2);
  if (!usable(jac.status)) return out->status = fromJacobian(jac.status);
  if (error.size() != jac.rows() || jac.rows() == 0 || !error.allFinite() || !std::isfinite(p1) ||
      !std::isfinite(p2) || !std::isfinite(gain_per_s) || !turn.w_b.allFinite() ||
      !turn.centre_from_tcp_b.allFinite()) {
    return out->status = ServoStatus::kInvalidInput;
  }
  out->J_vc = constrainedJacobian(jac.J, p1, p2);  // (2.23)
  // (2.24), less the image motion of the axis task's turn (zero in 3-DOF drawing).
  const ImageVector u = gain_per_s * error - turnImageJacobian(jac, turn.centre_from_tcp_b) * turn.w_b;
  const Vec2 xy = solve<2>(out->J_vc, u, policy, &out->conditioning);
  if (!xy.allFinite()) return out->status = ServoStatus::kInvalidInput;
  out->xy_dot_m_s = xy;
  return out->status = fromReport(out->conditioning, 2);
}

ImageJacobian<3> turnImageJacobian(const StereoJacobian& jac, const Vec3& centre_from_tcp_b) {
  ImageJacobian<3> j = jac.J.rightCols<3>();
  j.noalias() += jac.J.leftCols<3>() * skew(centre_from_tcp_b);
  return j;
}

Vec6 screwAboutPoint(const Vec3& v_point_b, const Vec3& w_b, const Vec3& centre_from_tcp_b) {
  Vec6 screw;
  screw << v_point_b - w_b.cross(centre_from_tcp_b), w_b;
  return screw;
}

double axisAngle(const Vec3& a, const Vec3& b) { return std::atan2(a.cross(b).norm(), a.dot(b)); }

Vec3 axisRate(const Vec3& axis_b, const Vec3& reference_b, const AxisLaw& law, double* angle_rad) {
  if (angle_rad != nullptr) *angle_rad = 0.0;
  const double na = axis_b.norm(), nr = reference_b.norm();
  if (!axis_b.allFinite() || !reference_b.allFinite() || !(na > 0.0) || !(nr > 0.0) || !std::isfinite(law.gain_per_s) ||
      !(law.max_rate_rad_s >= 0.0))
    return Vec3::Zero();
  const Vec3 a = axis_b / na, r = reference_b / nr;
  const Vec3 c = a.cross(r);
  const double s = c.norm();
  const double theta = std::atan2(s, a.dot(r));
  if (angle_rad != nullptr) *angle_rad = theta;
  if (!(s > 1e-12)) return Vec3::Zero();  // aligned (or opposite: no great circle)
  Vec3 w = law.gain_per_s * theta * (c / s);
  const double rate = w.norm();
  if (rate > law.max_rate_rad_s) w *= law.max_rate_rad_s / rate;
  return w;
}

ServoStatus unconstrainedTranslation(const StereoJacobian& jac, const ImageVector& error,
                                     const PinvPolicy& policy, Vec3* translation, PinvReport* conditioning) {
  translation->setZero();
  PinvReport report;
  if (conditioning != nullptr) *conditioning = report;
  if (!usable(jac.status)) return fromJacobian(jac.status);
  if (error.size() != jac.rows() || jac.rows() == 0 || !error.allFinite()) return ServoStatus::kInvalidInput;
  const Vec3 x = solve<3>(jacobian3Dof(jac.J), error, policy, &report);
  if (conditioning != nullptr) *conditioning = report;
  if (!x.allFinite()) return ServoStatus::kInvalidInput;
  *translation = x;
  return fromReport(report, 3);
}

}  // namespace vgfc
