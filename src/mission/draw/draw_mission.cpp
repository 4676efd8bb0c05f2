#include "mission/draw/draw_mission.hpp"

#include <cstdio>
#include <limits>

#include "base/units.hpp"
#include "cell/thesis_cell.hpp"
#include "io/calib_file.hpp"
#include "io/error.hpp"

namespace vgfc::mission::draw {

DrawMission::DrawMission() : cfg_(defaultDrawConfig()) {}

bool DrawMission::init(const MissionContext& context, std::string* error) {
  StereoRig rig = cell::defaultRig();
  if (!context.calib_path.empty()) {
    try {
      const io::CalibrationFile c = io::readCalibration(context.calib_path);
      if (!c.isFixedStereoRig()) {
        *error = "draw mission: --calib: " + context.calib_path + " is a calibration of mode " + toString(c.mode) + " with " +
                 std::to_string(c.cameras) + (c.cameras == 1 ? " camera" : " cameras") +
                 "; the draw mission needs two fixed cameras and the target on the gripper (mode eye_to_hand, K1 and K2)";
        return false;
      }
      rig = c.rig;
    } catch (const io::IoError& e) {
      *error = std::string("draw mission: --calib: ") + e.what();
      return false;
    }
    calib_source_ = context.calib_path;
    if (context.image_width > 0 && (rig.width != context.image_width || rig.height != context.image_height)) {
      *error = "draw mission: --calib: " + context.calib_path + ": image_size " + std::to_string(rig.width) + " x " +
               std::to_string(rig.height) + " does not match the cameras' " + std::to_string(context.image_width) +
               " x " + std::to_string(context.image_height) + " (a calibration of other cameras)";
      return false;
    }
  } else {
    std::fprintf(stderr,
                 "vgfc: warning: draw mission without --calib: it uses the nominal rig of cell/thesis_cell, "
                 "not a calibration of this cell\n");
    calib_source_ = "nominal";
  }
  return initWith(context, rig, defaultDrawConfig(), error);
}

bool DrawMission::initWith(const MissionContext& context, const StereoRig& rig, const DrawConfig& config,
                           std::string* error) {
  if (context.params == nullptr || context.robot == nullptr || context.limits == nullptr) {
    *error = "draw mission: the firmware gave no parameter table, robot or joint limits";
    return false;
  }
  cfg_ = config;
  rig_ = rig;
  arm_.configure(context.robot, *context.limits);
  if (!params_.attach(context.params)) {
    *error = "draw mission: the parameter table refused its parameters (FORCE_REF_N ...)";
    return false;
  }
  if (const char* bad = checkLimits(cfg_.limits); bad[0] != '\0') {
    *error = std::string("draw mission: ") + bad;
    return false;
  }
  if (rig_.width <= 0 || rig_.height <= 0 || !rig_.T_c1_b.matrix().allFinite() || !rig_.T_c1_c2.matrix().allFinite()) {
    *error = "draw mission: the calibration's rig is not usable (image size or poses)";
    return false;
  }
  // The models: the gripper's dots, the pen, the holder's marks and the grasp (cell/thesis_cell).
  tool_.configure(cfg_);
  survey_.configure(cfg_, tool_.gripperDots());
  const char* bad_key = nullptr;
  rate_hz_ = context.rate_hz;
  if (!contact_.design(&cfg_.force, context.rate_hz, &bad_key)) {
    *error = std::string("draw mission: force settings: ") + bad_key;
    return false;
  }
  for (const TrackerConfig* c : {&cfg_.dot_tracking, &cfg_.band_tracking}) {
    if (const char* bad = checkConfig(*c); bad[0] != '\0') {
      *error = std::string("draw mission: tracker: ") + bad;
      return false;
    }
  }
  tracks_.configure(cfg_.dot_tracking, cfg_.band_tracking);
  machine_.configure(cfg_.limits);
  out_dir_ = context.out_dir;
  if (!records_.acquire_view.init(rig_.width, rig_.height)) {
    *error = "draw mission: the calibration's image size exceeds the frame buffers";
    return false;
  }
  return true;
}

DrawContext DrawMission::context(double t_s) {
  return DrawContext{cfg_,      rig_,    tool_,    params_,  machine_, arm_,  frames_,
                     tracks_,   survey_, contact_, records_, view_,    t_s};
}

// ---- start, stop ----------------------------------------------------------------------------

void DrawMission::start(const TickInputs& in) {
  t_s_ = in.t_s;
  arm_.start(in.joints->q_rad, in.dt_s);
  cfg_.force.mode = static_cast<force::ForceMode>(static_cast<int>(params_.get(kForceMode)));
  contact_.start(cfg_, params_.get(kForceRef), in.dt_s);
  PhaseLimits limits = cfg_.limits;
  limits.hold_timeout_s = params_.get(kHoldTimeout);
  machine_.configure(limits);
  tracks_.reset();
  frames_.reset();
  survey_.reset();
  records_.reset();
  records_.acquire_view.init(rig_.width, rig_.height);  // sized at init: no allocation
  drawing_.reset();
  view_ = ServoView{};
  stopped_ = false;
  machine_.start(in.t_s);
  seen_changes_ = machine_.changes();
  DrawContext c = context(in.t_s);
  beginPhase(DrawPhase::kAcquire, c);
}

void DrawMission::stop() {
  stopped_ = true;
  if (machine_.running()) machine_.fail(t_s_, "the robot was stopped by the firmware (a fault or the console)");
}

bool DrawMission::beginSafeExit(double t_s, const char* why) {
  if (!machine_.running() || safeExitOf(machine_.phase()) != SafeExit::kRetractThenFail) return false;
  machine_.abort(t_s, why);
  return true;
}

// ---- the phases -------------------------------------------------------------------------------

void DrawMission::beginPhase(DrawPhase p, DrawContext& c) {
  switch (p) {
    case DrawPhase::kAcquire: acquire_.begin(c); return;
    case DrawPhase::kGrasp: grasp_.begin(c); return;
    case DrawPhase::kLift: lift_.begin(c); return;
    case DrawPhase::kTransfer: transfer_.begin(c); return;
    case DrawPhase::kApproach: approach_.begin(c); return;
    case DrawPhase::kDraw: drawing_.begin(c); return;
    case DrawPhase::kRetract: retract_.begin(c); return;
    case DrawPhase::kHome: home_.begin(c); return;
  }
}

void DrawMission::stepPhase(DrawPhase p, DrawContext& c, const TickInputs& in) {
  switch (p) {
    case DrawPhase::kAcquire: acquire_.step(c, in); return;
    case DrawPhase::kGrasp: grasp_.step(c, in); return;
    case DrawPhase::kLift: lift_.step(c, in); return;
    case DrawPhase::kTransfer: transfer_.step(c, in); return;
    case DrawPhase::kApproach: approach_.step(c, in); return;
    case DrawPhase::kDraw: drawing_.step(c, in); return;
    case DrawPhase::kRetract: retract_.step(c, in); return;
    case DrawPhase::kHome: home_.step(c, in); return;
  }
}

void DrawMission::syncPhase(double t_s) {
  if (machine_.changes() == seen_changes_) return;
  seen_changes_ = machine_.changes();
  if (machine_.running()) {
    DrawContext c = context(t_s);
    beginPhase(machine_.phase(), c);
  }
  seen_changes_ = machine_.changes();  // beginPhase may itself have failed
}

// ---- the tick ---------------------------------------------------------------------------------

void DrawMission::step(const TickInputs& in, MissionOutput* out) {
  t_s_ = in.t_s;
  arm_.sense(in.joints->q_rad, in.dt_s);
  view_.points = 0;
  view_.screw.setZero();
  frames_.take(in);
  tracks_.process(frames_);
  // A timed-out acquisition says what it was still looking for.
  machine_.tick(in.t_s, machine_.phase() == DrawPhase::kAcquire ? records_.note.text : nullptr);
  syncPhase(in.t_s);
  if (machine_.running()) {
    DrawContext c = context(in.t_s);
    stepPhase(machine_.phase(), c, in);
    syncPhase(in.t_s);
  }
  // The acquisition is over (on to the grasp, or given up): keep what the cameras saw.
  if (!records_.acquire_view.frozen() &&
      (!machine_.running() || machine_.aborting() || machine_.phase() != DrawPhase::kAcquire))
    records_.acquire_view.freeze(frames_.image(0).view(), frames_.image(1).view());
  if (arm_.holdIfNotFinite()) machine_.fail(in.t_s, "a non-finite joint set-point");
  out->q_cmd_rad = arm_.command();
  out->gripper_closed = arm_.gripperClosed();
  const DrawPhase shown = machine_.state() == MachineState::kFailed ? machine_.failedIn() : machine_.phase();
  out->phase = toString(shown);
  switch (machine_.state()) {
    case MachineState::kDone: out->state = MissionState::kDone; break;
    case MachineState::kFailed:
      out->state = MissionState::kFailed;
      std::snprintf(out->failure, sizeof out->failure, "%.95s", machine_.failure());
      break;
    default: out->state = MissionState::kRunning; break;
  }
  writeChannels(out);
}

void DrawMission::writeChannels(MissionOutput* out) const {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  auto& c = out->channels;
  c.fill(kNaN);
  c[kChPhase] = static_cast<double>(machine_.phase());
  c[kChHolding] = machine_.holding() ? 1.0 : 0.0;
  for (int k = 0; k < kCameras; ++k)
    for (int i = 0; i < view_.points; ++i) {
      const int base = (k == 0 ? kChCam1 : kChCam2) + 2 * i;
      c[static_cast<std::size_t>(base)] = view_.y.uv[k][static_cast<std::size_t>(i)].x();
      c[static_cast<std::size_t>(base + 1)] = view_.y.uv[k][static_cast<std::size_t>(i)].y();
    }
  // The gripper's dots as measured in this tick's frames: what a replay of the recorded frames
  // (vgfc --record, vgfc-track) is compared with.
  const FeatureTracker& dots = tracks_.tracker(Tracked::kGripperDots);
  for (int k = 0; k < kCameras; ++k) {
    if (!frames_.fresh(k)) continue;
    for (int i = 0; i < kGripperFeatures; ++i) {
      const FeatureEstimate e = dots.predict(k, i, frames_.stamp(k));
      if (e.last_event != FrameEvent::kFound || e.last_measurement_t_s != frames_.stamp(k)) continue;
      const int base = (k == 0 ? kChMeasured1 : kChMeasured2) + 2 * i;
      c[static_cast<std::size_t>(base)] = e.last_measurement_px.x();
      c[static_cast<std::size_t>(base + 1)] = e.last_measurement_px.y();
    }
  }
  if (view_.points > 0) {
    c[kChRef + 0] = view_.y_ref.uv[0][0].x();
    c[kChRef + 1] = view_.y_ref.uv[0][0].y();
    c[kChRef + 2] = view_.y_ref.uv[1][0].x();
    c[kChRef + 3] = view_.y_ref.uv[1][0].y();
    c[kChImageError] = view_.image_err_px;
  }
  c[kChScrew + 0] = view_.screw(0);
  c[kChScrew + 1] = view_.screw(1);
  c[kChScrew + 2] = view_.screw(2);
  c[kChScrew + 3] = view_.screw(5);
  if (contact_.running()) {
    const force::ForceController& force = contact_.controller();
    c[kChForce] = force.reading().filtered_n;
    c[kChForceRef] = force.settings().force_ref_n;
    if (records_.estimation_started_s >= 0.0) {
      const force::BoardPlane p = force.plane();
      c[kChPlane + 0] = p.p1;
      c[kChPlane + 1] = p.p2;
      c[kChPlane + 2] = p.p4;
      const force::PlaneEstimator& e = force.planeEstimator();
      c[kChSlopeSigma] = e.slopeSigma() * kDegPerRad;
      c[kChHeightSigma] = e.heightSigma(e.centre().x(), e.centre().y()) * 1e3;
    }
    c[kChContact] = static_cast<double>(force.phase());
  }
  if (machine_.phase() == DrawPhase::kDraw || machine_.phase() == DrawPhase::kApproach) {
    const DotPath& path = survey_.scene().path;
    c[kChTarget] = path.order.empty() ? 0 : path.order[std::min(drawing_.segment(), path.order.size() - 1)];
  }
  const Pose& t_meas = arm_.pose();
  const Vec3 p = t_meas.translation();
  c[kChTool + 0] = p.x();
  c[kChTool + 1] = p.y();
  c[kChTool + 2] = p.z();
  c[kChTool + 3] = yawOf(t_meas);
}

void DrawMission::report(MissionReport* out) const {
  *out = MissionReport{};
  for (int k = 0; k < kCameras; ++k)
    for (int i = 0; i < view_.points && !out->features.full(); ++i) {
      console::FeatureEntry e;
      e.camera = k + 1;
      e.id = view_.points == 1 ? kTipFeature : i;
      e.u_px = view_.y.uv[k][static_cast<std::size_t>(i)].x();
      e.v_px = view_.y.uv[k][static_cast<std::size_t>(i)].y();
      e.valid = true;
      out->features.push_back(e);
    }
  if (contact_.running() && records_.estimation_started_s >= 0.0) {
    const force::BoardPlane p = contact_.controller().plane();
    out->plane_valid = true;
    out->plane = {p.p1, p.p2, p.p4};
  }
}

}  // namespace vgfc::mission::draw
