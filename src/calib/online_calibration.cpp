#include "calib/online_calibration.hpp"

#include <algorithm>
#include <cmath>

#include "math/rotation.hpp"

namespace vgfc::calib {

namespace {

constexpr int kMaxRows = 2 * kOnlineMaxPoints;
using RowVec = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxRows, 1>;
using RowMat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxRows, kMaxRows>;
using RowJac = Eigen::Matrix<double, Eigen::Dynamic, 6, 0, kMaxRows, 6>;

}  // namespace

const char* checkSettings(const OnlineSettings& s) {
  if (!(s.prior_sigma_m > 0.0) || !(s.prior_sigma_rad > 0.0) || !(s.moved_sigma_m > 0.0) || !(s.moved_sigma_rad > 0.0))
    return "the prior's sigmas must be positive";
  if (!(s.pixel_sigma_px > 0.0) || !(s.min_sigma_px > 0.0)) return "the pixel sigmas must be positive";
  if (!(s.false_alarm_rate > 0.0 && s.false_alarm_rate < 0.5)) return "false_alarm_rate must be in (0, 0.5)";
  if (!(s.kappa > 1.0)) return "kappa must exceed 1";
  if (!(s.z_miss > 0.0)) return "z_miss must be positive";
  if (!(s.sigma_forget > 0.0 && s.sigma_forget <= 1.0)) return "sigma_forget must be in (0, 1]";
  if (!(s.persistence >= 1.0)) return "persistence must be at least 1";
  if (s.warmup < 1 || s.warmup > kOnlineWindow) return "warmup must be 1 .. the window";
  if (!(s.lm_lambda >= 0.0)) return "lm_lambda must not be negative";
  return "";
}

bool resectionResidual(const Camera& cam, const Pose& t_c_b, const Pose& t_b_g, const Vec3& p_g, const Vec2& uv,
                       Vec2* r, Mat26* j) {
  const Vec3 x_c = t_c_b * (t_b_g * p_g);
  if (!inFront(x_c)) return false;
  *r = project(cam, x_c) - uv;
  if (j != nullptr) {
    const Mat23 p = projectionJacobian(cam, x_c);
    j->leftCols<3>() = p;                  // d/d rho
    j->rightCols<3>() = -p * skew(x_c);    // d/d phi: d(Exp(phi) x)/d phi = -[x]x at 0
  }
  return true;
}

Pose perturbLeft(const Pose& t, const Vec6& rho_phi) {
  Pose d = Pose::Identity();
  d.linear() = rotationFromAngleAxis(rho_phi.tail<3>());
  d.translation() = rho_phi.head<3>();
  return d * t;
}

Vec6 differenceLeft(const Pose& a, const Pose& b) {
  const Mat3 r = a.rotation() * b.rotation().transpose();
  Vec6 out;
  out.tail<3>() = angleAxisFromRotation(r);
  out.head<3>() = a.translation() - r * b.translation();
  return out;
}

// ---- one camera -----------------------------------------------------------------------------

void OnlineCameraPose::configure(const Camera& cam, const std::array<Vec3, kOnlineMaxPoints>& p_g, int points,
                                 const Pose& t_c_b, const OnlineSettings& s) {
  cam_ = cam;
  p_g_ = p_g;
  points_ = std::clamp(points, 0, kOnlineMaxPoints);
  s_ = s;
  start_ = t_c_b;
  reset();
}

void OnlineCameraPose::reset() {
  t_c_b_ = start_;
  updates_ = 0;
  alarms_ = 0;
  alarm_t_s_ = -1.0;
  test_ = ChangeTest{};
  forget(s_.prior_sigma_m, s_.prior_sigma_rad);
}

void OnlineCameraPose::forget(double sigma_m, double sigma_rad) {
  prior_mean_ = t_c_b_;
  prior_info_.setZero();
  const double im = 1.0 / (sigma_m * sigma_m);
  const double ir = 1.0 / (sigma_rad * sigma_rad);
  prior_info_.diagonal() << im, im, im, ir, ir, ir;
  start_info_ = prior_info_;
  folded_info_.setZero();
  head_ = 0;
  count_ = 0;
  test_.s = 0.0;
  test_.seen = 0;
}

double OnlineCameraPose::weight() const { return 1.0 / (s_.pixel_sigma_px * s_.pixel_sigma_px); }

void OnlineCameraPose::accumulate(const OnlineObservation& o, Mat6* h, Vec6* g, double* cost) const {
  for (int i = 0; i < points_; ++i) {
    if (!o.valid[static_cast<std::size_t>(i)]) continue;
    Vec2 r;
    Mat26 j;
    if (!resectionResidual(cam_, t_c_b_, o.t_b_g, p_g_[static_cast<std::size_t>(i)], o.uv[static_cast<std::size_t>(i)],
                           &r, &j))
      continue;
    h->noalias() += j.transpose() * j;
    g->noalias() += j.transpose() * r;
    *cost += r.squaredNorm();
  }
}

void OnlineCameraPose::fold(const OnlineObservation& o) {
  // The prior absorbs the observation linearised at the current estimate: the minimum of
  // (e + d)^T L (e + d) + w |r + J d|^2 is the new mean, L + w J^T J the new information.
  Mat6 h = Mat6::Zero();
  Vec6 g = Vec6::Zero();
  double cost = 0.0;
  accumulate(o, &h, &g, &cost);
  const double w = weight();
  const Vec6 e = differenceLeft(t_c_b_, prior_mean_);
  const Mat6 info = prior_info_ + w * h;
  const Vec6 d = info.ldlt().solve(-(prior_info_ * e + w * g));
  if (!d.allFinite()) return;
  prior_mean_ = perturbLeft(t_c_b_, d);
  prior_info_ = 0.5 * (info + info.transpose());
  folded_info_ += h;
}

void OnlineCameraPose::step() {
  // One Levenberg-Marquardt iteration on prior + window (the prior's residual e, de/dd = I to
  // first order).
  Mat6 h = Mat6::Zero();
  Vec6 g = Vec6::Zero();
  double cost = 0.0;
  for (int n = 0; n < count_; ++n) accumulate(window_[static_cast<std::size_t>(n)], &h, &g, &cost);
  const double w = weight();
  const Vec6 e = differenceLeft(t_c_b_, prior_mean_);
  Mat6 a = prior_info_ + w * h;
  a.diagonal() *= 1.0 + s_.lm_lambda;
  const Vec6 d = a.ldlt().solve(-(prior_info_ * e + w * g));
  if (!d.allFinite() || d.tail<3>().norm() > 0.2 || d.head<3>().norm() > 0.2) return;  // a wild step: keep
  t_c_b_ = perturbLeft(t_c_b_, d);
}

void OnlineCameraPose::iterate(int n) {
  for (int k = 0; k < n; ++k) step();
}

Mat6 OnlineCameraPose::covariance() const {
  Mat6 h = Mat6::Zero();
  Vec6 g = Vec6::Zero();
  double cost = 0.0;
  for (int n = 0; n < count_; ++n) accumulate(window_[static_cast<std::size_t>(n)], &h, &g, &cost);
  const double s2 = test_.sigma2 > 0.0 ? test_.sigma2 : s_.pixel_sigma_px * s_.pixel_sigma_px;
  // The starting prior, and every observation's rows (folded or in the window) at sigma^2.
  return (start_info_ + (folded_info_ + h) / s2).inverse();
}

double OnlineCameraPose::residual2(const OnlineObservation& o, int* rows) const {
  double sum = 0.0;
  *rows = 0;
  for (int i = 0; i < points_; ++i) {
    if (!o.valid[static_cast<std::size_t>(i)]) continue;
    Vec2 r;
    if (!resectionResidual(cam_, t_c_b_, o.t_b_g, p_g_[static_cast<std::size_t>(i)], o.uv[static_cast<std::size_t>(i)],
                           &r, nullptr))
      continue;
    sum += r.squaredNorm();
    *rows += 2;
  }
  return sum;
}

double OnlineCameraPose::rms_px() const {
  double sum = 0.0;
  int rows = 0;
  for (int n = 0; n < count_; ++n) {
    int m = 0;
    sum += residual2(window_[static_cast<std::size_t>(n)], &m);
    rows += m;
  }
  return rows > 0 ? std::sqrt(sum / rows) : 0.0;
}

double OnlineCameraPose::threshold() const { return std::log(1.0 / s_.false_alarm_rate); }

bool OnlineCameraPose::alarm(double z, double t_s) {
  test_.last_z = z;
  const double m = 2.0 * points_;
  // One observation adds at most h / persistence: a lone outlier (a dot half hidden) cannot
  // fire the test, a moved camera (every observation after it) does within `persistence`.
  const double l = std::min(0.5 * m * ((1.0 - 1.0 / s_.kappa) * z - std::log(s_.kappa)), threshold() / s_.persistence);
  test_.s = std::max(0.0, test_.s + l);
  if (test_.s <= threshold()) return false;
  ++alarms_;
  alarm_t_s_ = t_s;
  forget(s_.moved_sigma_m, s_.moved_sigma_rad);
  return true;
}

bool OnlineCameraPose::miss(double t_s) {
  if (test_.learnt < s_.warmup || test_.seen <= s_.warmup) return false;
  return alarm(s_.z_miss, t_s);
}

bool OnlineCameraPose::add(const OnlineObservation& o) {
  // The predictive residual and its covariance S = sigma^2 I + J C J^T (C the estimate's).
  RowVec r(kMaxRows);
  RowJac j(kMaxRows, 6);
  int m = 0;
  for (int i = 0; i < points_; ++i) {
    if (!o.valid[static_cast<std::size_t>(i)]) continue;
    Vec2 ri;
    Mat26 ji;
    if (!resectionResidual(cam_, t_c_b_, o.t_b_g, p_g_[static_cast<std::size_t>(i)], o.uv[static_cast<std::size_t>(i)],
                           &ri, &ji))
      continue;
    r.segment<2>(m) = ri;
    j.middleRows<2>(m) = ji;
    m += 2;
  }
  if (m < 6) return false;  // fewer than three points: not an observation
  r.conservativeResize(m);
  j.conservativeResize(m, 6);
  bool fired = false;
  ++test_.seen;
  const Mat6 c = covariance();
  const RowMat jcj = j * c * j.transpose();
  // The variance per row of the residual itself, without the estimate's share tr(J C J^T).
  const double v = std::max(s_.min_sigma_px * s_.min_sigma_px, (r.squaredNorm() - jcj.trace()) / m);
  if (test_.learnt < s_.warmup) {
    ++test_.learnt;
    test_.sigma2 += (v - test_.sigma2) / test_.learnt;  // the plain mean while it is learnt
  } else if (test_.seen > s_.warmup) {
    RowMat s = jcj;
    s.diagonal().array() += test_.sigma2;
    const double z = r.dot(s.ldlt().solve(r)) / m;
    fired = alarm(z, o.t_s);
    if (!fired && z < s_.kappa) test_.sigma2 += s_.sigma_forget * (v - test_.sigma2);
  }
  if (fired) return true;
  if (count_ == kOnlineWindow) {
    fold(window_[static_cast<std::size_t>(head_)]);
    window_[static_cast<std::size_t>(head_)] = o;
    head_ = (head_ + 1) % kOnlineWindow;
  } else {
    window_[static_cast<std::size_t>(count_++)] = o;
  }
  step();
  ++updates_;
  return false;
}

// ---- both cameras ---------------------------------------------------------------------------

void OnlineCalibration::configure(const StereoRig& rig, const std::array<Vec3, kOnlineMaxPoints>& p_g, int points,
                                  const OnlineSettings& s) {
  start_ = rig;
  for (int k = 0; k < 2; ++k) cam_[k].configure(rig.cam[k], p_g, points, rig.T_c_b(k), s);
}

void OnlineCalibration::reset() {
  for (auto& c : cam_) c.reset();
}

StereoRig OnlineCalibration::rig() const {
  StereoRig r = start_;
  r.T_c1_b = cam_[0].pose();
  r.T_c1_c2 = cam_[0].pose() * cam_[1].pose().inverse();
  return r;
}

}  // namespace vgfc::calib
