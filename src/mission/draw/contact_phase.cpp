#include "mission/draw/contact_phase.hpp"

#include <algorithm>
#include <cmath>

#include "force/gain_design.hpp"
#include "mission/draw/arm_motion.hpp"
#include "mission/draw/feature_tracks.hpp"
#include "mission/draw/records.hpp"
#include "mission/draw/scene_survey.hpp"
#include "mission/draw/tool_view.hpp"
#include "servo/law.hpp"

namespace vgfc::mission::draw {

// ---- the force step ---------------------------------------------------------------------------

bool ContactControl::design(force::ForceSettings* settings, double rate_hz, const char** bad_key) {
  settings->period_s = 1.0 / rate_hz;
  force::ForceLoopModel model;
  model.period_s = settings->period_s;
  model.stiffness_n_per_m = settings->stiffness_n_per_m;
  model.robot_lag_s = settings->robot_lag_s;
  model.jr3_filter = settings->signal.jr3_filter;
  model.lowpass_hz = settings->signal.lowpass_hz;
  designed_rate_hz_ = rate_hz;
  designed_gain_ = force::chooseGain(model, 0.5, 0.1);
  settings->gain_m_per_n_s = designed_gain_;
  return force::checkForceSettings(*settings, bad_key);
}

void ContactControl::start(const DrawConfig& config, double force_ref_n, double dt_s) {
  force::ForceSettings fs = config.force;
  fs.period_s = dt_s;
  // The gain was designed for the rate the context announced; another rate gets the design
  // rule's value (K_F k_z T_rob = 1/4), which is stable at every rate from 15 Hz up.
  if (std::abs(1.0 / dt_s - designed_rate_hz_) > 0.01 * designed_rate_hz_)
    fs.gain_m_per_n_s = std::min(designed_gain_, 1.0 / (4.0 * fs.stiffness_n_per_m * fs.robot_lag_s));
  fs.force_ref_n = force_ref_n;
  // A slow loop (the thesis' 15 Hz) sees the contact later and has fewer force samples per
  // centimetre of line: the speeds toward the board and along it are bounded per tick.
  const double rate_hz = 1.0 / dt_s;
  fs.contact_speed_m_s = std::min(fs.contact_speed_m_s, config.contact_step_m * rate_hz);
  draw_speed_cap_m_s_ = config.draw_step_m * rate_hz;
  force_.emplace(fs);
  free_load_b_.setZero();
  free_load_seen_ = false;
}

void ContactControl::observeFreeLoad(const TickInputs& in, const Pose& t_b_g) {
  if (in.force_status != hal::ForceStatus::kOk || !in.wrench->force_n.allFinite()) return;
  const Vec3 f_b = t_b_g.rotation() * in.wrench->force_n;
  const double a = std::min(1.0, in.dt_s / 0.5);
  free_load_b_ = free_load_seen_ ? Vec3(free_load_b_ + a * (f_b - free_load_b_)) : f_b;
  free_load_seen_ = true;
}

void ContactControl::beginApproach(const force::PlanePrior& prior) {
  force_->resetPlane(prior);
  force_->startApproach();
}

void ContactControl::stop() {
  if (force_) force_->stop();
}

bool ContactControl::step(DrawContext& c, const TickInputs& in, const Vec3& target_dot, bool* at_dot) {
  *at_dot = false;
  const Pose& t_meas = c.arm.pose();
  const hal::WrenchSample& wrench = *in.wrench;
  const Vec3 tip = c.tool.tip(t_meas);
  const force::BoardPlane plane = force_->plane();
  force::ForceInput fi;
  // Sensor axes = gripper axes. Relative to the load seen while the pen hung free during the
  // transfer, so that even the samples before the force controller's own tare is done are
  // near zero (the tool's weight, 12 N, would otherwise meet its 15 N limit in 1 N of noise).
  fi.wrench.force_b = t_meas.rotation() * wrench.force_n - free_load_b_;
  fi.wrench.saturated = wrench.saturated_mask != 0;
  fi.tool_b = tip;
  const bool vision = c.tracks.ok(Tracked::kTipMark) && !c.machine.holding();
  if (vision) {
    ServoView& v = c.view;
    // The reference: the tip mark moved parallel to the board from where the cameras see it
    // now to above the dot. So it never asks for a motion off the plane, which the cameras,
    // both looking down at about 50 deg, would mistake for a motion along it (the plane's
    // estimate gives the slope only; the height is the band's own, from both images through
    // the band's model, not the kinematics, which the pen's place in the gripper would bias).
    c.tracks.predict(Tracked::kTipMark, in.t_s, &v.y);
    Vec3 mark = t_meas * c.tool.tipMark();
    c.tool.markFromImages(c.rig, t_meas, v.y, &mark);
    const Vec3 to_dot = target_dot - (mark - t_meas.rotation() * (c.cfg.tip_mark_g - c.cfg.tip_g));
    const Vec3 target(mark.x() + to_dot.x(), mark.y() + to_dot.y(), mark.z() + plane.p1 * to_dot.x() + plane.p2 * to_dot.y());
    c.tool.bandReference(c.rig, t_meas, target, &v.y_ref);
    // The full target of (2.51): the band where it will be when the tip presses on the dot as
    // hard as it presses now (the undeformed tip F / k_z below the surface, F the filtered
    // force in contact); the unconstrained translation toward it lies in the board, whatever
    // the plane's estimate says, and a force error does not tilt it.
    const double pressing_n =
        force_->phase() == force::ContactPhase::kContact ? std::max(0.0, force_->reading().filtered_n) : 0.0;
    StereoFeatures y_contact;
    c.tool.bandReference(c.rig, t_meas, c.tool.markTarget(t_meas, target_dot, -pressing_n / force_->stiffness()),
                         &y_contact);
    v.points = 1;
    v.image_err_px = meanAbsError(v.y_ref, v.y, 1);
    StereoJacobian jac;
    ConstrainedLaw cl;
    Vec3 offset = Vec3::Zero();
    const double gain = c.params.get(kDrawGain);
    const bool ok =
        stereoJacobian(c.rig, t_meas, c.tool.points(Tracked::kTipMark), Redundancy::kEpipolar, &jac) ==
            JacobianStatus::kOk &&
        moves(constrainedLaw(jac, imageError(jac, v.y_ref, v.y), plane.p1, plane.p2, gain, kServoPinvPolicy, &cl)) &&
        moves(unconstrainedTranslation(jac, imageError(jac, y_contact, v.y), kServoPinvPolicy, &offset));
    if (ok) {
      Vec2 xy = cl.xy_dot_m_s;  // K_v [J^3_v,c]^+ (y_r - y) of (2.49)
      const double v_max = std::min(c.params.get(kDrawSpeed), draw_speed_cap_m_s_);
      if (xy.norm() > v_max) xy *= v_max / xy.norm();
      fi.vision_valid = true;
      fi.vision_xy_dot = xy;
      fi.vision_offset_b = offset;  // [J^3_v]^+ (y_r - y) of (2.51)
      // Reached: the motion in the plane that the image error asks for is shorter than
      // dot_reached_m. (Not the unconstrained offset: the two cameras look down at about the
      // same angle, so a v error is explained as much by height as by X.)
      *at_dot = cl.xy_dot_m_s.norm() / gain < c.cfg.dot_reached_m;
    }
  }
  const force::ForceCommand fc = force_->step(fi);
  if (!fc.ok()) {
    c.abort("force control: %s", force::toString(fc.status));
    return false;
  }
  const bool free = force_->phase() == force::ContactPhase::kTare ||
                    (c.machine.holding() && force_->phase() != force::ContactPhase::kContact);
  Vec6 screw = Vec6::Zero();
  if (!free) screw.head<3>() = fc.velocity_b;  // (2.49): the 3-DOF screw, the orientation held
  Vec6 used;
  if (!c.follow(screw, &used)) return false;
  c.view.screw = used;
  if (c.tracks.ok(Tracked::kTipMark)) c.tracks.feed(Tracked::kTipMark, c.rig, c.tool, t_meas, used, in.t_s);
  c.records.samplePlane(*force_, in.t_s);
  return true;
}

// ---- approach ---------------------------------------------------------------------------------

void ApproachPhase::begin(DrawContext& c) {
  c.contact.beginApproach(c.scene().prior);
  c.records.estimation_started_s = c.t_s;
  clock_.enter(Stage::kTare, c.t_s);
}

void ApproachPhase::step(DrawContext& c, const TickInputs& in) {
  if (!c.tracks.ok(Tracked::kTipMark)) c.lookFor(Tracked::kTipMark);
  bool at_dot = false;
  if (!c.contact.step(c, in, c.scene().pathDot(0), &at_dot)) return;
  const force::ContactPhase contact = c.contact.controller().phase();
  if (clock_.stage() == Stage::kTare && contact != force::ContactPhase::kTare) clock_.enter(Stage::kDescend, in.t_s);
  // On the first dot until the stiffness probe is over (docs/force-control.md).
  if (clock_.stage() == Stage::kDescend && contact == force::ContactPhase::kContact && !c.contact.controller().probing())
    c.machine.next(in.t_s);
}

// ---- draw -------------------------------------------------------------------------------------

void DrawingPhase::begin(DrawContext& c) {
  segment_ = 1;
  c.records.draw_started_s = c.t_s;
  c.records.dots_reached = 1;
}

void DrawingPhase::step(DrawContext& c, const TickInputs& in) {
  const double t = in.t_s;
  const DotPath& path = c.scene().path;
  if (path.order.size() < 2) {  // one dot: nothing to draw
    c.machine.next(t);
    return;
  }
  if (!c.tracks.ok(Tracked::kTipMark)) c.lookFor(Tracked::kTipMark);
  const force::ForceController& force = c.contact.controller();
  const long losses = force.contactLosses();
  bool at_dot = false;
  if (!c.contact.step(c, in, c.scene().pathDot(segment_), &at_dot)) return;
  c.records.contact_losses += force.contactLosses() - losses;
  if (force.phase() != force::ContactPhase::kContact) return;
  const double e = force.reading().filtered_n - force.settings().force_ref_n;
  c.records.force_err_sq += e * e;
  ++c.records.force_samples;
  if (!at_dot) return;
  ++c.records.dots_reached;
  if (++segment_ >= path.order.size()) {
    c.records.draw_ended_s = t;
    c.machine.next(t);
  }
}

}  // namespace vgfc::mission::draw
