#include "force/plane_estimator.hpp"

#include <algorithm>
#include <cmath>

#include "math/filters.hpp"

namespace vgfc::force {

PlanePrior planePrior(const BoardPlane& plane, const Vec2& centre_xy, double slope_sigma,
                      double height_sigma_m) {
  PlanePrior prior;
  prior.plane = plane;
  prior.centre_xy = centre_xy;
  prior.covariance = Vec3(slope_sigma * slope_sigma, slope_sigma * slope_sigma,
                          height_sigma_m * height_sigma_m)
                         .asDiagonal();
  return prior;
}

bool planePriorFromPoints(const Vec3* points_b, int n, double sigma_z_m, PlanePrior* out) {
  if (points_b == nullptr || n < 3 || n > kMaxPriorPoints || !(sigma_z_m > 0.0)) return false;
  Vec2 centre = Vec2::Zero();
  for (int i = 0; i < n; ++i) {
    if (!points_b[i].allFinite()) return false;
    centre += points_b[i].head<2>();
  }
  centre /= n;
  // Normal equations of Z = p1 (X - cx) + p2 (Y - cy) + q.
  Mat3 ata = Mat3::Zero();
  Vec3 atz = Vec3::Zero();
  double extent = 0.0;
  for (int i = 0; i < n; ++i) {
    const Vec3 phi(points_b[i].x() - centre.x(), points_b[i].y() - centre.y(), 1.0);
    ata += phi * phi.transpose();
    atz += phi * points_b[i].z();
    extent = std::max(extent, phi.head<2>().norm());
  }
  // Collinear dots leave the slope across their line unknown: the smaller eigenvalue of the
  // XY scatter must be a fair fraction of the larger.
  const double sxx = ata(0, 0), sxy = ata(0, 1), syy = ata(1, 1);
  const double half_gap = std::sqrt(0.25 * (sxx - syy) * (sxx - syy) + sxy * sxy);
  const double big = 0.5 * (sxx + syy) + half_gap, small = 0.5 * (sxx + syy) - half_gap;
  if (!(extent > 0.0) || small < 1e-4 * big) return false;
  const Mat3 inv = ata.inverse();
  const Vec3 theta = inv * atz;
  PlanePrior prior;
  prior.centre_xy = centre;
  prior.plane.p1 = theta(0);
  prior.plane.p2 = theta(1);
  prior.plane.p4 = theta(2) - theta(0) * centre.x() - theta(1) * centre.y();
  prior.covariance = sigma_z_m * sigma_z_m * inv;
  *out = prior;
  return true;
}

PlaneEstimator::PlaneEstimator(const PlaneEstimatorSettings& settings, double period_s)
    : s_(settings),
      lambda_(settings.forgetting_time_s > 0.0 ? std::exp(-period_s / settings.forgetting_time_s) : 1.0),
      reset_ticks_(settings.reset_after_s > 0.0
                       ? std::max(1, static_cast<int>(std::lround(settings.reset_after_s / period_s)))
                       : 0),
      vision_inflation_(std::sqrt(std::max(1.0, 2.0 * settings.vision_correlation_s / period_s))),
      drift_pole_(lagPole(settings.drift_time_s, period_s)),
      // The EWMA of unit white noise has the variance (1 - a) / (1 + a).
      drift_limit_(settings.drift_time_s > 0.0
                       ? settings.drift_sigma * std::sqrt((1.0 - drift_pole_) / (1.0 + drift_pole_))
                       : HUGE_VAL) {
  reset(planePrior(BoardPlane{}, Vec2::Zero(), settings.max_slope_sigma, settings.max_height_sigma_m));
}

void PlaneEstimator::reset(const PlanePrior& prior) {
  centre_ = prior.centre_xy;
  theta_ = Vec3(prior.plane.p1, prior.plane.p2, prior.plane.height(centre_.x(), centre_.y()));
  p_ = 0.5 * (prior.covariance + prior.covariance.transpose());
  contact_outlier_ticks_ = 0;
  drift_ = 0.0;
  boundCovariance();
}

void PlaneEstimator::resetCovariance(double slope_sigma, double height_sigma) {
  p_ = Vec3(slope_sigma * slope_sigma, slope_sigma * slope_sigma, height_sigma * height_sigma).asDiagonal();
  boundCovariance();
}

void PlaneEstimator::boundCovariance() {
  const double max_var[3] = {s_.max_slope_sigma * s_.max_slope_sigma, s_.max_slope_sigma * s_.max_slope_sigma,
                             s_.max_height_sigma_m * s_.max_height_sigma_m};
  const double min_var[3] = {s_.min_slope_sigma * s_.min_slope_sigma, s_.min_slope_sigma * s_.min_slope_sigma,
                             s_.min_height_sigma_m * s_.min_height_sigma_m};
  // P <- D P D with D_ii = min(1, sqrt(max_i / P_ii)) keeps P positive semi-definite.
  Vec3 d = Vec3::Ones();
  for (int i = 0; i < 3; ++i) {
    if (p_(i, i) > max_var[i]) d(i) = std::sqrt(max_var[i] / p_(i, i));
  }
  p_ = d.asDiagonal() * p_ * d.asDiagonal();
  for (int i = 0; i < 3; ++i) p_(i, i) = std::max(p_(i, i), min_var[i]);
}

void PlaneEstimator::beginTick() {
  p_ /= lambda_;
  boundCovariance();
}

RowResult PlaneEstimator::update(const Vec3& phi, double y, double sigma, bool contact_row) {
  Vec3 pphi = p_ * phi;
  double s = phi.dot(pphi) + sigma * sigma;
  const double innovation = y - phi.dot(theta_);
  if (!std::isfinite(innovation) || !(s > 0.0)) return RowResult::kSkipped;
  if (contact_row) {
    const double nu = std::clamp(innovation / std::sqrt(s), -s_.gate_sigma, s_.gate_sigma);
    drift_ = drift_pole_ * drift_ + (1.0 - drift_pole_) * nu;
    if (std::abs(drift_) > drift_limit_) {
      // The rows agree with each other, not with the estimate: the board has moved.
      ++auto_resets_;
      drift_ = 0.0;
      contact_outlier_ticks_ = 0;
      resetCovariance(s_.reset_slope_sigma, s_.reset_height_sigma_m);
      pphi = p_ * phi;
      s = phi.dot(pphi) + sigma * sigma;
    }
  }
  if (innovation * innovation > s_.gate_sigma * s_.gate_sigma * s) {
    ++outliers_;
    if (!contact_row) return RowResult::kOutlier;
    if (reset_ticks_ == 0 || ++contact_outlier_ticks_ < reset_ticks_) return RowResult::kOutlier;
    // Contact rows have disagreed for reset_after_s: the board is not where the estimate says.
    // Reset the covariance and take this row ungated.
    ++auto_resets_;
    resetCovariance(s_.reset_slope_sigma, s_.reset_height_sigma_m);
    pphi = p_ * phi;
    s = phi.dot(pphi) + sigma * sigma;
  }
  if (contact_row) contact_outlier_ticks_ = 0;
  const Vec3 k = pphi / s;
  theta_ += k * innovation;
  p_ -= k * pphi.transpose();
  p_ = 0.5 * (p_ + p_.transpose());
  ++used_;
  return RowResult::kUsed;
}

RowResult PlaneEstimator::addContactRow(const Vec3& tool_b, double force_n, double stiffness_n_per_m,
                                        double force_sigma_n) {
  if (!(stiffness_n_per_m > 0.0) || !tool_b.allFinite() || !std::isfinite(force_n)) return RowResult::kSkipped;
  const Vec3 phi(tool_b.x() - centre_.x(), tool_b.y() - centre_.y(), 1.0);
  const double y = tool_b.z() + force_n / stiffness_n_per_m;
  const double sf = force_sigma_n / stiffness_n_per_m;
  const double sigma = std::sqrt(sf * sf + s_.contact_sigma_m * s_.contact_sigma_m);
  return update(phi, y, sigma, true);
}

void HeldContactRows::add(const Vec3& tool_b, double force_n, double force_sigma_n) {
  if (!tool_b.allFinite() || !std::isfinite(force_n) || !std::isfinite(force_sigma_n)) return;
  ++n;
  tool_sum_b += tool_b;
  force_sum_n += force_n;
  force_var_sum += force_sigma_n * force_sigma_n;
}

RowResult PlaneEstimator::addHeldContactRows(const HeldContactRows& rows, double stiffness_n_per_m) {
  if (rows.n <= 0 || !(stiffness_n_per_m > 0.0)) return RowResult::kSkipped;
  const double n = static_cast<double>(rows.n);
  const Vec3 tool = rows.tool_sum_b / n;
  const Vec3 phi(tool.x() - centre_.x(), tool.y() - centre_.y(), 1.0);
  const double y = tool.z() + rows.force_sum_n / n / stiffness_n_per_m;
  // Each row's variance (force noise over k_z, the model error) summed, over n^2: the mean's.
  const double k2 = stiffness_n_per_m * stiffness_n_per_m;
  const double variance = (rows.force_var_sum / k2 + n * s_.contact_sigma_m * s_.contact_sigma_m) / (n * n);
  return update(phi, y, std::sqrt(variance), true);
}

RowResult PlaneEstimator::addVisionRow(const Vec3& offset_b, double noise_m) {
  if (!offset_b.allFinite() || !std::isfinite(noise_m)) return RowResult::kSkipped;
  const double length = offset_b.norm();
  if (offset_b.head<2>().norm() < s_.min_vision_offset_m) return RowResult::kSkipped;
  const Vec3 phi(offset_b.x() / length, offset_b.y() / length, 0.0);
  const double sigma = std::hypot(s_.vision_sigma_rad, noise_m / length) * vision_inflation_;
  return update(phi, offset_b.z() / length, sigma, false);
}

BoardPlane PlaneEstimator::plane() const {
  BoardPlane p;
  p.p1 = theta_(0);
  p.p2 = theta_(1);
  p.p4 = theta_(2) - theta_(0) * centre_.x() - theta_(1) * centre_.y();
  return p;
}

Mat3 PlaneEstimator::thesisCovariance() const {
  Mat3 j = Mat3::Identity();
  j(2, 0) = -centre_.x();
  j(2, 1) = -centre_.y();
  return j * p_ * j.transpose();
}

double PlaneEstimator::heightSigma(double x, double y) const {
  const Vec3 phi(x - centre_.x(), y - centre_.y(), 1.0);
  return std::sqrt(std::max(0.0, phi.dot(p_ * phi)));
}

double PlaneEstimator::slopeSigma() const {
  // Largest eigenvalue of the 2x2 slope block, closed form.
  const double a = p_(0, 0), b = p_(0, 1), c = p_(1, 1);
  const double mean = 0.5 * (a + c);
  const double half_gap = std::sqrt(0.25 * (a - c) * (a - c) + b * b);
  return std::sqrt(std::max(0.0, mean + half_gap));
}

}  // namespace vgfc::force
