#include "force/force_controller.hpp"

#include <algorithm>
#include <cmath>

namespace vgfc::force {

namespace {
bool positive(double x) { return std::isfinite(x) && x > 0.0; }
bool nonNegative(double x) { return std::isfinite(x) && x >= 0.0; }
}  // namespace

bool checkForceSettings(const ForceSettings& s, const char** bad_key) {
  struct Check {
    bool ok;
    const char* key;
  };
  const Check checks[] = {
      {positive(s.period_s) && s.period_s <= 1.0, "period_s (0, 1]"},
      {positive(s.force_ref_n), "force_ref_n > 0"},
      {positive(s.gain_m_per_n_s), "gain_m_per_n_s > 0"},
      {positive(s.stiffness_n_per_m), "stiffness_n_per_m > 0"},
      {positive(s.robot_lag_s), "robot_lag_s > 0"},
      {nonNegative(s.max_loop_gain_per_s), "max_loop_gain_per_s >= 0"},
      {positive(s.contact_speed_m_s), "contact_speed_m_s > 0"},
      {positive(s.contact_coast_fraction), "contact_coast_fraction > 0"},
      {positive(s.approach_speed_m_s) && s.approach_speed_m_s >= s.contact_speed_m_s,
       "approach_speed_m_s >= contact_speed_m_s"},
      {nonNegative(s.approach_gain_per_s), "approach_gain_per_s >= 0"},
      {positive(s.release_speed_m_s), "release_speed_m_s > 0"},
      {nonNegative(s.guard_m), "guard_m >= 0"},
      {positive(s.max_speed_m_s) && s.max_speed_m_s >= s.approach_speed_m_s,
       "max_speed_m_s >= approach_speed_m_s"},
      {nonNegative(s.vision_height_sigma_m), "vision_height_sigma_m >= 0"},
      {nonNegative(s.vision_noise_m), "vision_noise_m >= 0"},
      {positive(s.plane_rows_band), "plane_rows_band > 0"},
      {positive(s.stiffness_probe_period_s) && s.stiffness_probe_period_s <= s.stiffness_probe_max_s,
       "0 < stiffness_probe_period_s <= stiffness_probe_max_s"},
      {nonNegative(s.stiffness_probe_settle_s), "stiffness_probe_settle_s >= 0"},
      {nonNegative(s.stiffness_probe_fraction) && s.stiffness_probe_fraction <= 0.6, "stiffness_probe_fraction 0..0.6"},
      {s.signal.jr3_filter >= 0 && s.signal.jr3_filter <= kJr3MaxFilter, "signal.jr3_filter 0..6"},
      {nonNegative(s.signal.lowpass_hz), "signal.lowpass_hz >= 0"},
      {positive(s.signal.tare_s), "signal.tare_s > 0"},
      {positive(s.signal.noise_memory_s), "signal.noise_memory_s > 0"},
      {positive(s.signal.force_limit_n) && s.signal.force_limit_n > s.force_ref_n,
       "signal.force_limit_n > force_ref_n"},
      {positive(s.detector.onset_drift_sigma), "detector.onset_drift_sigma > 0"},
      {positive(s.detector.onset_threshold_sigma), "detector.onset_threshold_sigma > 0"},
      {positive(s.detector.loss_level_fraction) && s.detector.loss_level_fraction < 1.0,
       "detector.loss_level_fraction (0, 1)"},
      {positive(s.detector.loss_threshold_sigma), "detector.loss_threshold_sigma > 0"},
      {positive(s.detector.sigma_floor_n), "detector.sigma_floor_n > 0"},
      {nonNegative(s.plane.forgetting_time_s), "plane.forgetting_time_s >= 0"},
      {positive(s.plane.max_slope_sigma) && positive(s.plane.min_slope_sigma) &&
           s.plane.min_slope_sigma < s.plane.max_slope_sigma,
       "plane.min_slope_sigma < plane.max_slope_sigma"},
      {positive(s.plane.max_height_sigma_m) && positive(s.plane.min_height_sigma_m) &&
           s.plane.min_height_sigma_m < s.plane.max_height_sigma_m,
       "plane.min_height_sigma_m < plane.max_height_sigma_m"},
      {positive(s.plane.contact_sigma_m), "plane.contact_sigma_m > 0"},
      {positive(s.plane.vision_sigma_rad), "plane.vision_sigma_rad > 0"},
      {nonNegative(s.plane.min_vision_offset_m), "plane.min_vision_offset_m >= 0"},
      {nonNegative(s.plane.vision_correlation_s), "plane.vision_correlation_s >= 0"},
      {positive(s.plane.gate_sigma), "plane.gate_sigma > 0"},
      {nonNegative(s.plane.reset_after_s), "plane.reset_after_s >= 0"},
      {nonNegative(s.plane.drift_time_s), "plane.drift_time_s >= 0"},
      {positive(s.plane.drift_sigma), "plane.drift_sigma > 0"},
      {positive(s.plane.reset_slope_sigma), "plane.reset_slope_sigma > 0"},
      {positive(s.plane.reset_height_sigma_m), "plane.reset_height_sigma_m > 0"},
      {positive(s.stiffness.min_n_per_m) && s.stiffness.min_n_per_m <= s.stiffness_n_per_m &&
           s.stiffness_n_per_m <= s.stiffness.max_n_per_m,
       "stiffness.min_n_per_m <= stiffness_n_per_m <= stiffness.max_n_per_m"},
      {positive(s.stiffness.prior_sigma_n_per_m), "stiffness.prior_sigma_n_per_m > 0"},
      {positive(s.stiffness.slope_prior), "stiffness.slope_prior > 0"},
      {positive(s.stiffness.intercept_prior_n), "stiffness.intercept_prior_n > 0"},
      {positive(s.stiffness.use_below_relative_sigma), "stiffness.use_below_relative_sigma > 0"},
      {s.mode == ForceMode::kDirect || s.mode == ForceMode::kImpedance, "mode direct or impedance"},
      {positive(s.impedance.damping_ratio), "impedance.damping_ratio > 0"},
      {positive(s.impedance.bandwidth_lag_fraction), "impedance.bandwidth_lag_fraction > 0"},
      {nonNegative(s.impedance.stiffness_ratio), "impedance.stiffness_ratio >= 0"},
  };
  for (const Check& c : checks) {
    if (!c.ok) {
      if (bad_key != nullptr) *bad_key = c.key;
      return false;
    }
  }
  return true;
}

ForceController::ForceController(const ForceSettings& settings)
    : s_(settings),
      signal_(settings.signal, settings.period_s),
      detector_(settings.detector),
      plane_(settings.plane, settings.period_s),
      stiffness_(settings.stiffness),
      lag_s_(settings.robot_lag_s),
      probe_period_ticks_(std::max(2, static_cast<int>(std::lround(settings.stiffness_probe_period_s / settings.period_s)))),
      probe_max_ticks_(static_cast<int>(std::lround(settings.stiffness_probe_max_s / settings.period_s))),
      probe_settle_ticks_(static_cast<int>(std::lround(settings.stiffness_probe_settle_s / settings.period_s))) {
  stiffness_.reset(settings.stiffness_n_per_m);
}

void ForceController::resetPlane(const PlanePrior& prior) {
  plane_.reset(prior);
  plane_resets_seen_ = plane_.automaticResets();
  rows_stiffness_ = 0.0;
  held_rows_.clear();
  stiffness_.reset(s_.stiffness_n_per_m);
  probed_ = probe_raised_ = false;
  probe_settle_left_ = 0;
}

void ForceController::startApproach() {
  if (phase_ == ContactPhase::kFault) return;
  signal_.startTare();
  detector_.reset();
  phase_ = ContactPhase::kTare;
}

void ForceController::stop() {
  if (phase_ != ContactPhase::kFault) phase_ = ContactPhase::kIdle;
}

void ForceController::clearFault() {
  fault_ = ForceStatus::kOk;
  phase_ = ContactPhase::kIdle;
}

double ForceController::stiffness() const {
  return s_.estimate_stiffness ? stiffness_.stiffness() : s_.stiffness_n_per_m;
}

void ForceController::setRobotLag(double lag_s) {
  if (std::isfinite(lag_s) && lag_s > 0.0) lag_s_ = lag_s;
}

double ForceController::gain() const {
  // The loop K_F k_z / (s (s T_rob + 1)) (2.45-2.47) depends on K_F k_z T_rob only (with the
  // sampling and the filters, on K_F k_z at a given T_rob): holding the design's product keeps
  // its damping (critical for K_F k_z T_rob = 1/4) whatever the pen and the arm are.
  double loop_gain = s_.gain_m_per_n_s * s_.stiffness_n_per_m * s_.robot_lag_s / lag_s_;
  if (s_.max_loop_gain_per_s > 0.0) loop_gain = std::min(loop_gain, s_.max_loop_gain_per_s);
  return loop_gain / gainStiffness();
}

double ForceController::gainStiffness() const {
  return s_.estimate_stiffness ? stiffness_.nearestAdmitted(s_.stiffness_n_per_m) : s_.stiffness_n_per_m;
}

double ForceController::coastSafeSpeed() const {
  const double k = s_.estimate_stiffness ? stiffness_.upperBound() : s_.stiffness_n_per_m;
  return s_.contact_coast_fraction * s_.force_ref_n / (k * lag_s_);
}

double ForceController::contactSpeed() const { return std::min(s_.contact_speed_m_s, coastSafeSpeed()); }

double ForceController::pushLimit() const {
  // A soft contact needs a deeper push for the same force: the limit gives the force rate the
  // contact speed gives on the nominal contact (4 N/s at 1 cm/s and 400 N/m), no more.
  if (!s_.estimate_stiffness) return s_.contact_speed_m_s;
  const double softer = std::max(1.0, s_.stiffness_n_per_m / stiffness_.upperBound());
  return std::min(contactSpeed() * softer, s_.approach_speed_m_s);
}

ForceCommand ForceController::faultCommand(ForceStatus status) {
  fault_ = status;
  phase_ = ContactPhase::kFault;
  ForceCommand c;
  c.status = status;
  c.phase = phase_;
  return c;
}

Vec3 ForceController::tangentialMotion(const ForceInput& in) const {
  if (!in.vision_valid) return Vec3::Zero();
  if (!s_.vision_feed_forward) return Vec3(in.vision_xy_dot.x(), in.vision_xy_dot.y(), 0.0);
  return combinedLaw(0.0, in.vision_xy_dot, plane_.plane());  // (2.48): stay parallel to the board
}

double ForceController::approachSpeed(double height_m, double height_sigma_m) const {
  const double guard = s_.guard_m + 3.0 * height_sigma_m;
  const double contact = contactSpeed();
  const double extra = std::clamp(s_.approach_gain_per_s * (height_m - guard), 0.0, s_.approach_speed_m_s - contact);
  return contact + extra;
}

Vec3 ForceController::approachVelocity(const ForceInput& in) const {
  const BoardPlane p = plane_.plane();
  const Vec3 n = p.upNormal();
  const double height = p.distanceAbove(in.tool_b);
  const double sigma = plane_.heightSigma(in.tool_b.x(), in.tool_b.y()) * n.z();
  return tangentialMotion(in) - approachSpeed(height, sigma) * n;
}

Vec3 ForceController::returnVelocity(const ForceInput& in) const {
  const BoardPlane p = plane_.plane();
  const Vec3 n = p.upNormal();
  double height, sigma;
  if (in.vision_valid) {
    // The displacement toward the dot on the board: its normal component is the height.
    height = -n.dot(in.vision_offset_b);
    sigma = s_.vision_height_sigma_m;
  } else {
    height = p.distanceAbove(in.tool_b);
    sigma = plane_.heightSigma(in.tool_b.x(), in.tool_b.y()) * n.z();
  }
  return tangentialMotion(in) - approachSpeed(height, sigma) * n;
}

double ForceController::probeReference() {
  // A square wave about F_r: the excitation is +- fraction F_r whatever k_z and the gain are
  // (a one-sided step would give half of it), and it ends at a whole period.
  if (probe_raised_) {
    const int phase = probe_tick_ % probe_period_ticks_;
    if (phase == 0 && probe_tick_ > 0 && (stiffness_.usable() || probe_tick_ >= probe_max_ticks_)) {
      probe_raised_ = false;
      // The last step of the wave settles like the critically damped loop: 10 T_rob leave
      // (1 + 5) e^-5 = 4 % of it.
      probe_settle_left_ = std::max(probe_settle_ticks_, static_cast<int>(std::lround(10.0 * lag_s_ / s_.period_s)));
    } else {
      ++probe_tick_;
      // Low first: the touch-down's transient, with the gain still the nominal's, meets the low half.
      const double step = 2 * phase < probe_period_ticks_ ? -s_.stiffness_probe_fraction : s_.stiffness_probe_fraction;
      return s_.force_ref_n * (1.0 + step);
    }
  }
  if (probe_settle_left_ > 0) --probe_settle_left_;
  return s_.force_ref_n;
}

Vec3 ForceController::contactVelocity(const ForceInput& in) {
  const double force_ref = probeReference();
  const Vec2 xy = in.vision_valid ? in.vision_xy_dot : Vec2::Zero();
  // The touch-down's stiffness probe runs the direct law: the impedance's reference lies
  // F_r / k_z deep, so it needs the k_z the probe identifies (with the nominal's 400 N/m on a
  // 150 N/m contact the reference is 8 mm short, and the probe's steps excite the estimate too
  // little to correct it). The impedance takes over at the probe's end, its rate continuous.
  if (s_.mode == ForceMode::kImpedance && !probing()) {
    if (!impedance_active_) startImpedance(in);
    impedance_active_ = true;
    // The reference path moves with the vision along the estimated board (2.48); the set-point
    // leaves it along the normal by the target impedance's z.
    const Vec3 along = s_.vision_feed_forward ? combinedLaw(0.0, xy, plane_.plane()) : Vec3(xy.x(), xy.y(), 0.0);
    return along + impedanceNormalVelocity(in, force_ref) * plane_.plane().upNormal();
  }
  const double vz = forceLawVelocity(force_ref, signal_.last().filtered_n, gain(),
                                     pushLimit(), s_.release_speed_m_s);  // (2.47)
  if (!s_.vision_feed_forward) return Vec3(xy.x(), xy.y(), vz);
  return combinedLaw(vz, xy, plane_.plane());  // (2.49)
}

double ForceController::impedanceDepth(double force_ref_n, const BoardPlane& plane) const {
  // The spring of (2.46) along base z gives F_r F_r / k_z below the surface (the k_z the
  // plane's (2.50) rows carry, so that the reference and the surface agree); along the normal
  // that is n_z times as far.
  return force_ref_n * plane.upNormal().z() / stiffness();
}

void ForceController::startImpedance(const ForceInput& in) {
  // The set-point, not the tool, is what the admittance moves: the arm's lag (2.45) leaves it
  // v T_rob ahead of the tool moving at the last command's v. The rate is the last command's,
  // so the command does not jump at the hand-over.
  impedance_k_ = gainStiffness();
  impedance_lag_ = lag_s_;
  impedance_.setDesign(designImpedance(impedance_k_, s_.impedance.bandwidth_lag_fraction / lag_s_,
                                       s_.impedance.damping_ratio, s_.impedance.stiffness_ratio),
                       s_.period_s);
  impedance_plane_ = plane_.plane();
  impedance_depth_ = impedanceDepth(s_.force_ref_n, impedance_plane_);
  const double rate = last_velocity_b_.dot(impedance_plane_.upNormal());
  impedance_.reset(impedance_plane_.distanceAbove(in.tool_b) + impedance_depth_ + rate * lag_s_, rate);
}

double ForceController::impedanceNormalVelocity(const ForceInput& in, double force_ref_n) {
  // The design follows the k_z the gain uses (the nominal until the estimate departs from it)
  // and the identified lag.
  const double k = gainStiffness();
  if (std::abs(k - impedance_k_) > 1e-3 * impedance_k_ || lag_s_ != impedance_lag_) {
    impedance_k_ = k;
    impedance_lag_ = lag_s_;
    impedance_.setDesign(designImpedance(k, s_.impedance.bandwidth_lag_fraction / lag_s_, s_.impedance.damping_ratio,
                                         s_.impedance.stiffness_ratio),
                         s_.period_s);
  }
  // The reference is F_r / k_z below the estimated surface: as the estimate (2.50-2.51), k_z or
  // F_r (the probe) change, it moves, and the set-point's deviation from it with it.
  const BoardPlane plane = plane_.plane();
  const double depth = impedanceDepth(force_ref_n, plane);
  const double surface_up = impedance_plane_.distanceAbove(in.tool_b) - plane.distanceAbove(in.tool_b);
  impedance_.shift(-(surface_up - (depth - impedance_depth_)));
  impedance_plane_ = plane;
  impedance_depth_ = depth;
  // M z'' + D z' + K z = F - F_r, F the same filtered force as the direct law's, within the
  // direct law's speed limits toward and away from the board.
  impedance_.step(signal_.last().filtered_n - force_ref_n);
  impedance_.limitRate(-pushLimit(), s_.release_speed_m_s);
  return impedance_.rate();
}

void ForceController::updateEstimates(const ForceInput& in) {
  const ForceReading& r = signal_.last();
  const double sigma = std::max(r.noise_sigma_n, s_.detector.sigma_floor_n);
  // Rows of the spring of (2.46) only where the pen surely presses. The plane takes them one by
  // one only near F_r: there an error in k_z shifts every row alike (an offset of F_r dk / k^2)
  // instead of tilting the plane toward the touch-down transient.
  // With the estimate on, the rows of the probe (the pen held on its first dot) wait for it,
  // summed: rows with a wrong k_z would stay in the plane for its memory time. At the probe's
  // end their mean enters as one row with the k_z then known: the board's height at the first
  // dot, which the lines' rows alone would leave as uncertain as the slope across them.
  if (plane_.automaticResets() != plane_resets_seen_) {  // another board: its slope and height
    plane_resets_seen_ = plane_.automaticResets();
    rows_stiffness_ = 0.0;
    held_rows_.clear();
    stiffness_.forgetBoard();
  }
  if (r.filtered_n > 0.3 * s_.force_ref_n) {
    if (s_.estimate_stiffness) stiffness_.addRow(in.tool_b, r.contact_n, sigma);
    const bool k_known = !s_.estimate_stiffness || stiffness_.usable() || (probed_ && !probing());
    if (!k_known || probing()) {
      held_rows_.add(in.tool_b, r.contact_n, sigma);
    } else {
      // The estimate keeps learning while the pen draws: rows taken with the k_z of their
      // time would carry offsets F_r / k_z that differ from line to line, a tilt. The rows
      // already in the plane are moved to the present k_z (near F_r they all move alike, so
      // only the height does), and every row carries the same one.
      const double k = stiffness();
      if (rows_stiffness_ > 0.0 && k != rows_stiffness_)
        plane_.shiftHeight(s_.force_ref_n * (1.0 / k - 1.0 / rows_stiffness_));
      rows_stiffness_ = k;
      if (held_rows_.n > 0) {
        plane_.addHeldContactRows(held_rows_, k);  // (2.50), their mean
        held_rows_.clear();
      }
      if (std::abs(r.filtered_n - s_.force_ref_n) < s_.plane_rows_band * s_.force_ref_n)
        plane_.addContactRow(in.tool_b, r.contact_n, k, sigma);  // (2.50)
    }
  }
  if (in.vision_valid) plane_.addVisionRow(in.vision_offset_b, s_.vision_noise_m);  // (2.51)
}

ForceCommand ForceController::step(const ForceInput& in) {
  if (phase_ == ContactPhase::kFault) return faultCommand(fault_);
  if (!in.tool_b.allFinite() ||
      (in.vision_valid && !(in.vision_xy_dot.allFinite() && in.vision_offset_b.allFinite()))) {
    return faultCommand(ForceStatus::kNonFiniteInput);
  }
  ForceReading r;
  switch (signal_.update(in.wrench, &r)) {
    case SignalStatus::kOk: break;
    case SignalStatus::kNonFinite: return faultCommand(ForceStatus::kNonFiniteWrench);
    case SignalStatus::kSaturated: return faultCommand(ForceStatus::kSensorSaturated);
    case SignalStatus::kOverLimit: return faultCommand(ForceStatus::kForceLimit);
  }
  plane_.beginTick();

  Vec3 v = Vec3::Zero();
  switch (phase_) {
    case ContactPhase::kIdle:
    case ContactPhase::kFault:
      break;
    case ContactPhase::kTare:
      if (!signal_.taring()) {
        detector_.reset();
        phase_ = ContactPhase::kApproach;
      }
      break;
    case ContactPhase::kApproach:
    case ContactPhase::kLost:
      if (detector_.onset(r.contact_n, r.noise_sigma_n)) {
        detector_.reset();
        phase_ = ContactPhase::kContact;
        signal_.keepTaring(false);
        if (s_.estimate_stiffness) {
          stiffness_.touchDown(in.tool_b);
          if (!probed_) {
            probe_raised_ = true;
            probe_tick_ = 0;
          }
          probed_ = true;
        }
        impedance_active_ = false;
        v = contactVelocity(in);
      } else if (phase_ == ContactPhase::kApproach) {
        // Far from the board the pen is surely free: every sample refines the tare.
        const BoardPlane p = plane_.plane();
        const double sigma = plane_.heightSigma(in.tool_b.x(), in.tool_b.y()) * p.upNormal().z();
        signal_.keepTaring(p.distanceAbove(in.tool_b) > s_.guard_m + 3.0 * sigma);
        v = approachVelocity(in);
      } else {
        v = returnVelocity(in);
      }
      break;
    case ContactPhase::kContact:
      if (detector_.loss(r.contact_n, r.noise_sigma_n, s_.force_ref_n)) {
        detector_.reset();
        phase_ = ContactPhase::kLost;
        ++losses_;
        v = returnVelocity(in);
      } else {
        updateEstimates(in);
        v = contactVelocity(in);
      }
      break;
  }
  const double speed = v.norm();
  if (speed > s_.max_speed_m_s) v *= s_.max_speed_m_s / speed;
  if (!v.allFinite()) return faultCommand(ForceStatus::kNonFiniteCommand);
  last_velocity_b_ = v;
  ForceCommand c;
  c.velocity_b = v;
  c.phase = phase_;
  return c;
}

}  // namespace vgfc::force
