#include "mission/calibrate/calibrate_mission.hpp"

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "base/units.hpp"
#include "cell/thesis_cell.hpp"
#include "io/dataset.hpp"
#include "io/error.hpp"

namespace vgfc::mission::calibrate {

const ParamDef kCalibrateParams[kCalParamCount] = {
    {"CAL_POSES", ParamType::kInt, 3.0, CalibrateMission::kMaxPoses, 25.0, "",
     "calibrate mission: poses to visit (the most informative first)", false},
    {"CAL_SPEED", ParamType::kFloat, 0.05, 0.95, 0.6, "",
     "calibrate mission: fraction of the supervisor's speed limit the moves use", false},
    {"CAL_SETTLE_S", ParamType::kFloat, 0.0, 5.0, 0.2, "s",
     "calibrate mission: time at rest before the exposure may start", false},
};

namespace {


// The reference joints for the IK branch of the plan: the sim board's start, tool down over the
// work area (elbow up, wrist not flipped, the arm in front).
Joints referenceJoints() {
  Joints q;
  q << 0.0, 3.6, -0.7, 0.0, 87.1, 0.0;
  return q * kRadPerDeg;
}

}  // namespace

bool CalibrateMission::init(const MissionContext& context, std::string* error) {
  params_ = context.params;
  robot_ = context.robot;
  limits_ = *context.limits;
  param_base_ = params_->find(kCalibrateParams[0].name);
  if (param_base_ < 0) param_base_ = params_->add(kCalibrateParams, kCalParamCount);
  ws_param_ = params_->find("SAFE_WS_XMIN");  // XMIN XMAX YMIN YMAX ZMIN ZMAX in a row
  speed_scale_param_ = params_->find("SAFE_SPEED_SCALE");
  stop_decel_param_ = params_->find("SAFE_STOP_DECEL");
  joint_margin_param_ = params_->find("SAFE_JLIM_MARGIN");
  if (param_base_ < 0 || ws_param_ < 0 || speed_scale_param_ < 0 || stop_decel_param_ < 0 || joint_margin_param_ < 0) {
    *error = "calibrate mission: cannot register CAL_* or find the SAFE_* parameters";
    return false;
  }
  if (context.out_dir.empty()) {
    *error = "--mission calibrate: --out DIR is required (the dataset goes to DIR/dataset)";
    return false;
  }
  dataset_dir_ = context.out_dir + "/dataset";
  std::error_code ec;
  if (std::filesystem::exists(dataset_dir_, ec)) {
    *error = "--mission calibrate: " + dataset_dir_ + " already exists (a dataset is written into a new directory)";
    return false;
  }
  // The plan, from the nominal cell: the controller's model of its rig and of the target mount.
  const StereoRig rig = cell::defaultRig();
  mount_ = nominalTargetMount();
  config_ = PlanConfig{};
  config_.pose_count = kMaxPoses;
  config_.q_reference = referenceJoints();
  try {
    plan_ = planCalibrationPoses(rig, mount_, *robot_, config_);
  } catch (const calib::CalibError& e) {
    *error = e.what();
    return false;
  }
  width_ = rig.width;
  height_ = rig.height;
  pixels_.assign(static_cast<std::size_t>(kMaxPoses) * 2 * width_ * height_, 0);  // init-only allocation
  stage_ = Stage::kFailed;
  return true;
}

void CalibrateMission::planMove(const Joints a, const Joints b) {  // copies: a may be the old target
  JointMoveLimits budget;
  budget.speed_fraction = params_->get(speed_scale_param_) * params_->get(param_base_ + kCalSpeed);
  budget.max_accel_rad_s2 = kMaxAccel_rad_s2;
  budget.min_duration_s = kMinMove_s;
  move_.plan(a, b, limits_, budget, MoveProfile::kMinimumJerk);
  // The supervisor's range check includes the stopping distance v |v| / (2 decel): slow down
  // until every sample's stopping point is inside the range (bounded: the moves end inside).
  const double decel = params_->get(stop_decel_param_);
  const double margin = params_->get(joint_margin_param_) * kRadPerDeg;
  for (int attempt = 0; attempt < 8; ++attempt) {
    bool inside = true;
    for (int i = 0; i <= 32 && inside; ++i) {
      const double t = move_.duration() * i / 32.0;
      const Joints q = move_.at(t), v = move_.velocity(t);
      for (int j = 0; j < 6; ++j) {
        const double q_stop = q[j] + v[j] * std::abs(v[j]) / (2.0 * decel);
        if (q_stop < limits_.min_rad[j] + margin || q_stop > limits_.max_rad[j] - margin) inside = false;
      }
    }
    if (inside) break;
    move_.setDuration(1.5 * move_.duration());
  }
}

bool CalibrateMission::moveInsideWorkspace(const Joints& a, const Joints& b) const {
  for (int i = 0; i <= config_.segment_samples; ++i) {
    const Vec3 p = robot_->forward(Joints(a + (static_cast<double>(i) / config_.segment_samples) * (b - a))).translation();
    for (int k = 0; k < 3; ++k)
      if (p[k] < params_->get(ws_param_ + 2 * k) || p[k] > params_->get(ws_param_ + 2 * k + 1)) return false;
  }
  return true;
}

const Joints& CalibrateMission::visitedPose(int n) const {
  return plan_.poses[static_cast<std::size_t>(order_[n])].q;
}

void CalibrateMission::beginMove(const Joints& from, const Joints& to, double t_s) {
  move_start_s_ = t_s;
  planMove(from, to);
}

void CalibrateMission::start(const TickInputs& in) {
  order_.resize(std::min({static_cast<int>(params_->get(param_base_ + kCalPoses)), static_cast<int>(plan_.poses.size()),
                          order_.capacity()}));
  q_start_ = in.joints->q_rad;
  t_start_s_ = in.t_s;
  t_last_s_ = in.t_s;
  captured_ = 0;
  visit_ = 0;
  failure_[0] = '\0';
  orderNearestFirst(*robot_, mount_, plan_.poses.data(), order_.size(), q_start_, config_, order_.data());
  // The moves this order makes: the first from the start and the last back to it may not go
  // lower than the start's lowest point or the floor; every move keeps the tool point inside
  // the supervisor's workspace box (SAFE_WS_*).
  const double start_low = lowestPoint(*robot_, mount_, q_start_) - kStartTolerance_m;
  const double floor_z = std::min(config_.floor_z_m, start_low);
  start_failed_ = false;
  const Joints& first = visitedPose(0);
  const Joints& last = visitedPose(order_.size() - 1);
  if (!segmentClear(*robot_, mount_, q_start_, first, floor_z, config_.segment_samples) ||
      !segmentClear(*robot_, mount_, last, q_start_, floor_z, config_.segment_samples)) {
    std::snprintf(failure_, sizeof failure_, "calibrate: the move between the start and the poses would pass below %.2f m",
                  floor_z);
    start_failed_ = true;
  }
  for (int n = 0; n <= order_.size() && !start_failed_; ++n) {
    const Joints& a = n == 0 ? q_start_ : visitedPose(n - 1);
    const Joints& b = n == order_.size() ? q_start_ : visitedPose(n);
    if (!moveInsideWorkspace(a, b)) {
      std::snprintf(failure_, sizeof failure_, "calibrate: the move to pose %d leaves the workspace box SAFE_WS_*", n + 1);
      start_failed_ = true;
    }
  }
  beginMove(q_start_, first, in.t_s);
  stage_ = Stage::kMove;
  stage_start_s_ = in.t_s;
}

void CalibrateMission::stop() {
  if (stage_ != Stage::kDone) stage_ = Stage::kFailed;
}

void CalibrateMission::fail(MissionOutput* out, const char* fmt, ...) {
  va_list args;
  va_start(args, fmt);
  std::vsnprintf(failure_, sizeof failure_, fmt, args);
  va_end(args);
  std::snprintf(out->failure, sizeof out->failure, "%s", failure_);
  out->state = MissionState::kFailed;
  stage_ = Stage::kFailed;
}

bool CalibrateMission::settled(const TickInputs& in) const {
  return (in.joints->q_rad - move_.target()).cwiseAbs().maxCoeff() < kSettleTol_rad;
}

std::size_t CalibrateMission::imageOffset(int n, int camera) const {
  return (static_cast<std::size_t>(n) * 2 + static_cast<std::size_t>(camera)) * static_cast<std::size_t>(width_) *
         static_cast<std::size_t>(height_);
}

GrayView CalibrateMission::image(int n, int camera) const {
  return {pixels_.data() + imageOffset(n, camera), width_, height_, width_};
}

void CalibrateMission::copyFrame(const hal::Frame& frame, int n, int camera) {
  std::uint8_t* out = pixels_.data() + imageOffset(n, camera);
  for (int y = 0; y < height_; ++y) std::memcpy(out + static_cast<std::ptrdiff_t>(y) * width_, frame.image.row(y), width_);
}

void CalibrateMission::step(const TickInputs& in, MissionOutput* out) {
  out->phase = "calibrate";
  out->gripper_closed = false;
  out->q_cmd_rad = move_.target();
  settle_err_rad_ = (in.joints->q_rad - move_.target()).cwiseAbs().maxCoeff();
  t_last_s_ = in.t_s;
  if (start_failed_) stage_ = Stage::kFailed;  // failure_ says why
  switch (stage_) {
    case Stage::kMove:
    case Stage::kReturn: {
      out->q_cmd_rad = move_.at(in.t_s - move_start_s_);
      if (move_.finished(in.t_s - move_start_s_)) {
        stage_ = stage_ == Stage::kMove ? Stage::kSettle : Stage::kReturnSettle;
        stage_start_s_ = in.t_s;
        rest_since_s_ = -1.0;
      }
      break;
    }
    case Stage::kSettle:
    case Stage::kReturnSettle: {
      if (settled(in)) {
        if (rest_since_s_ < 0.0) rest_since_s_ = in.t_s;
      } else {
        rest_since_s_ = -1.0;
      }
      if (rest_since_s_ >= 0.0 && in.t_s - rest_since_s_ >= params_->get(param_base_ + kCalSettle)) {
        if (stage_ == Stage::kReturnSettle) {
          stage_ = Stage::kDone;
          break;
        }
        stage_ = Stage::kCapture;
        stage_start_s_ = in.t_s;
        window_ns_ = in.t_ns;
        have_frame_ = {false, false};
        q_sum_.setZero();
        q_samples_ = 0;
      } else if (in.t_s - stage_start_s_ > kSettleTimeout_s) {
        fail(out, "calibrate: pose %d: the arm did not settle within %.0f s (%.2g rad off)", visit_ + 1,
             kSettleTimeout_s, settle_err_rad_);
      }
      break;
    }
    case Stage::kCapture: {
      if (!settled(in)) {
        fail(out, "calibrate: pose %d: the arm moved during the capture (%.2g rad off)", visit_ + 1, settle_err_rad_);
        break;
      }
      q_sum_ += in.joints->q_rad;
      ++q_samples_;
      for (int k = 0; k < 2; ++k) {
        const hal::Frame* f = in.frames[static_cast<std::size_t>(k)];
        if (have_frame_[static_cast<std::size_t>(k)] || f == nullptr || f->stamp_ns < window_ns_) continue;
        if (f->image.width != width_ || f->image.height != height_) {
          fail(out, "calibrate: camera %d delivers %dx%d images, the rig model is %dx%d", k + 1, f->image.width,
               f->image.height, width_, height_);
          return;
        }
        copyFrame(*f, visit_, k);
        have_frame_[static_cast<std::size_t>(k)] = true;
      }
      if (have_frame_[0] && have_frame_[1]) {
        reported_[static_cast<std::size_t>(visit_)] = robot_->forward(Joints(q_sum_ / q_samples_));
        captured_ = ++visit_;
        if (visit_ < order_.size()) {
          beginMove(move_.target(), visitedPose(visit_), in.t_s);
          stage_ = Stage::kMove;
        } else {
          beginMove(move_.target(), q_start_, in.t_s);
          stage_ = Stage::kReturn;
        }
        stage_start_s_ = in.t_s;
      } else if (in.t_s - stage_start_s_ > kCaptureTimeout_s) {
        fail(out, "calibrate: pose %d: no frame from camera %d within %.0f s", visit_ + 1, have_frame_[0] ? 2 : 1,
             kCaptureTimeout_s);
      }
      break;
    }
    case Stage::kDone:
      out->state = MissionState::kDone;
      break;
    case Stage::kFailed:
      out->q_cmd_rad = *in.q_cmd_prev;
      out->state = MissionState::kFailed;
      std::snprintf(out->failure, sizeof out->failure, "%s", failure_[0] ? failure_ : "calibrate: stopped");
      break;
  }
  if (stage_ == Stage::kDone) out->state = MissionState::kDone;
  out->channels[0] = visit_ + 1;
  out->channels[1] = static_cast<double>(stage_);
  out->channels[2] = stage_ == Stage::kMove || stage_ == Stage::kReturn
                         ? std::min(1.0, (in.t_s - move_start_s_) / move_.duration())
                         : 1.0;
  out->channels[3] = settle_err_rad_ * 1e3;
  out->channels[4] = captured_;
}

const char* const* CalibrateMission::channelNames() const {
  static const char* const kNames[telemetry::kMissionChannels] = {
      "cal_pose", "cal_stage", "cal_move_frac", "cal_settle_err_mrad", "cal_captured"};
  return kNames;
}

void CalibrateMission::summarize(nlohmann::json* summary) const {
  using nlohmann::json;
  const calib::SystemSigma s = predictedSigma(plan_, order_.size(), 0.05);
  auto v = [](const Vec3& x, double scale) { return json::array({x.x() * scale, x.y() * scale, x.z() * scale}); };
  json cal = {{"poses", order_.size()},
              {"captured", captured_},
              {"time_s", t_last_s_ - t_start_s_},
              {"plan",
               {{"candidates", plan_.candidates},
                {"visible", plan_.visible},
                {"unreachable", plan_.unreachable},
                {"low", plan_.low},
                {"hidden", plan_.hidden},
                {"feasible", plan_.feasible}}},
              {"predicted_sigma_at_0.05px",
               {{"alpha1_px", s.cam[0][0]},
                {"beta1_px", s.cam[0][1]},
                {"u01_px", s.cam[0][3]},
                {"v01_px", s.cam[0][4]},
                {"alpha2_px", s.cam[1][0]},
                {"beta2_px", s.cam[1][1]},
                {"u02_px", s.cam[1][3]},
                {"v02_px", s.cam[1][4]},
                {"T_c1_b_rotation_deg", v(s.hand_eye.rotation_rad, kDegPerRad)},
                {"T_c1_b_translation_mm", v(s.hand_eye.translation_m, 1e3)},
                {"T_c1_c2_rotation_deg", v(s.T_c1_c2.rotation_rad, kDegPerRad)},
                {"T_c1_c2_translation_mm", v(s.T_c1_c2.translation_m, 1e3)}}},
              {"dataset", nullptr}};
  if (stage_ == Stage::kDone && captured_ == order_.size()) {
    try {
      io::DatasetWriter w(dataset_dir_, mount_.target);
      for (int n = 0; n < order_.size(); ++n) w.add(n, reportedPose(n), image(n, 0), image(n, 1));
      w.commit();
      cal["dataset"] = dataset_dir_;
      std::fprintf(stderr, "calibrate: %d poses written to %s\n", order_.size(), dataset_dir_.c_str());
    } catch (const io::IoError& e) {
      cal["error"] = e.what();
      std::fprintf(stderr, "calibrate: %s\n", e.what());
    }
  } else {
    cal["error"] = failure_[0] ? failure_ : "the mission did not finish: no dataset";
  }
  (*summary)["calibrate"] = cal;
}

}  // namespace vgfc::mission::calibrate
