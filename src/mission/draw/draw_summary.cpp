// The draw mission's telemetry channel names and its keys of summary.json from its records
// (after the loop: these allocate).
#include <cmath>
#include <nlohmann/json.hpp>

#include "base/units.hpp"
#include "mission/draw/draw_mission.hpp"
#include "mission/draw/pen_axis.hpp"
#include "mission/draw/summary.hpp"

namespace vgfc::mission::draw {

const char* const* DrawMission::channelNames() const {
  static const char* const kNames[telemetry::kMissionChannels] = {
      "mission_phase", "holding",
      "c1_f0_u_px", "c1_f0_v_px", "c1_f1_u_px", "c1_f1_v_px", "c1_f2_u_px", "c1_f2_v_px", "c1_f3_u_px", "c1_f3_v_px",
      "c2_f0_u_px", "c2_f0_v_px", "c2_f1_u_px", "c2_f1_v_px", "c2_f2_u_px", "c2_f2_v_px", "c2_f3_u_px", "c2_f3_v_px",
      "c1_r0_u_px", "c1_r0_v_px", "c2_r0_u_px", "c2_r0_v_px", "img_err_px",
      "screw_vx_m_s", "screw_vy_m_s", "screw_vz_m_s", "screw_wz_rad_s",
      "force_n", "force_ref_n", "plane_p1", "plane_p2", "plane_p4_m", "target_dot", "contact_phase",
      "tool_x_m", "tool_y_m", "tool_z_m", "tool_yaw_rad", "plane_slope_sigma_deg", "plane_height_sigma_mm",
      "c1_m0_u_px", "c1_m0_v_px", "c1_m1_u_px", "c1_m1_v_px", "c1_m2_u_px", "c1_m2_v_px", "c1_m3_u_px", "c1_m3_v_px",
      "c2_m0_u_px", "c2_m0_v_px", "c2_m1_u_px", "c2_m1_v_px", "c2_m2_u_px", "c2_m2_v_px", "c2_m3_u_px", "c2_m3_v_px"};
  return kNames;
}

namespace {
nlohmann::json vec(const Vec3& v) { return nlohmann::json::array({v.x(), v.y(), v.z()}); }
nlohmann::json uvList(const std::array<Vec2, kGripperFeatures>& uv, int n) {
  nlohmann::json a = nlohmann::json::array();
  for (int i = 0; i < n; ++i) a.push_back({uv[static_cast<std::size_t>(i)].x(), uv[static_cast<std::size_t>(i)].y()});
  return a;
}
nlohmann::json orNull(double v) { return v >= 0.0 ? nlohmann::json(v) : nlohmann::json(nullptr); }
}  // namespace

void DrawMission::summarize(nlohmann::json* summary) const {
  using nlohmann::json;
  json& s = *summary;
  const DrawRecords& r = records_;
  const Scene& scene = survey_.scene();
  const PhaseRecord& grasp = machine_.record(DrawPhase::kGrasp);
  // grasp.time_s: from the start of the grasp phase to the gripper's closing.
  s["grasp"]["image_err_px"] = orNull(r.grasp_image_err_px);
  s["grasp"]["time_s"] = r.grasp_closed_s >= 0.0 ? json(r.grasp_closed_s - grasp.start_s) : json(nullptr);
  // The servo and the force law run every tick: their sample time is the loop's.
  s["controller"]["servo_rate_hz"] = rate_hz_;
  s["controller"]["force_rate_hz"] = rate_hz_;
  s["controller"]["draw_dof"] = drawDof(params_);  // the run's settings beside its results
  s["controller"]["force_mode"] = toString(contact_.running() ? contact_.controller().settings().mode
                                                              : static_cast<force::ForceMode>(static_cast<int>(params_.get(kForceMode))));
  s["draw"]["force_ref_n"] = contact_.running() ? contact_.controller().settings().force_ref_n : params_.get(kForceRef);
  s["draw"]["time_s"] =
      r.draw_started_s >= 0.0 && r.draw_ended_s >= 0.0 ? json(r.draw_ended_s - r.draw_started_s) : json(nullptr);
  std::vector<PlaneSampleRow> rows;
  rows.reserve(static_cast<std::size_t>(r.plane_samples.size()));
  for (const DrawRecords::PlaneSample& p : r.plane_samples) rows.push_back({p.t_s, force::BoardPlane{p.p1, p.p2, p.p4}});
  if (contact_.running() && r.estimation_started_s >= 0.0) {
    const force::BoardPlane p = contact_.controller().plane();
    s["plane"]["estimate"] = {p.p1, p.p2, p.p4};
    const Vec2 centre = contact_.controller().planeEstimator().centre();
    const double t = convergedTime(rows, centre, kConvergedSlopeRad, kConvergedHeightM);
    s["plane"]["converged_s"] = orNull(t);
    s["plane"]["started_s"] = r.estimation_started_s;
  } else {
    s["plane"]["estimate"] = nullptr;
    s["plane"]["converged_s"] = nullptr;
  }

  json m;
  m["calibration"] = calib_source_;
  m["state"] = toString(machine_.state());
  m["failure"] = machine_.state() == MachineState::kFailed ? json(machine_.failure()) : json(nullptr);
  m["stopped_by_firmware"] = stopped_;
  if (!r.note.empty()) m["last_note"] = r.note.text;
  json phases = json::object();
  for (int i = 0; i < kDrawPhaseCount; ++i) {
    const PhaseRecord& pr = machine_.record(static_cast<DrawPhase>(i));
    if (pr.start_s < 0.0) continue;
    phases[toString(static_cast<DrawPhase>(i))] = {
        {"start_s", pr.start_s}, {"end_s", orNull(pr.end_s)}, {"held_s", pr.held_s}, {"holds", pr.holds}};
  }
  m["phases"] = phases;
  json dots = json::array();
  for (const BoardDot& d : scene.dots.dot) dots.push_back(vec(d.X_b));
  m["board_dots_m"] = dots;
  json order = json::array();
  for (int i : scene.path.order) order.push_back(i);
  m["dot_order"] = order;
  m["path_length_m"] = scene.path.length_m;
  m["dots_reached"] = r.dots_reached;
  m["pen_xy_m"] = {scene.pen_xy.x(), scene.pen_xy.y()};
  m["plane_prior"] = {scene.prior.plane.p1, scene.prior.plane.p2, scene.prior.plane.p4};
  json refs = json::array();
  for (const DrawRecords::Reference& ref : r.references)
    refs.push_back({{"what", ref.what}, {"t_s", ref.t_s}, {"cam1_px", uvList(ref.uv1, ref.points)}, {"cam2_px", uvList(ref.uv2, ref.points)}});
  m["references"] = refs;
  json samples = json::array();
  for (const DrawRecords::PlaneSample& p : r.plane_samples)
    samples.push_back({p.t_s, p.p1, p.p2, p.p4, p.slope_sigma_rad * kDegPerRad, p.height_sigma_m * 1e3});
  m["plane_samples"] = samples;
  m["plane_samples_columns"] = {"t_s", "p1", "p2", "p4_m", "slope_sigma_deg", "height_sigma_mm"};
  m["contact_losses"] = r.contact_losses;
  m["measured_force_rms_err_n"] = r.force_samples > 0 ? json(std::sqrt(r.force_err_sq / r.force_samples)) : json(nullptr);
  m["reacquired"] = {{"tip_mark", r.tip_reacquired}, {"gripper_dots", r.gripper_reacquired}};
  m["force_gain_m_per_n_s"] = contact_.running() ? contact_.controller().gain() : cfg_.force.gain_m_per_n_s;
  const bool lag_known = arm_.lagReady() && arm_.lagEstimator().identified();
  m["robot_lag_s"] = lag_known ? arm_.lagEstimator().lag() : cfg_.force.robot_lag_s;
  m["robot_lag_identified"] = lag_known;
  m["robot_lag_delay_ticks"] = lag_known ? json(arm_.lagEstimator().delayTicks()) : json(nullptr);
  if (contact_.running()) {
    const force::ForceController& f = contact_.controller();
    m["stiffness_n_per_m"] = f.stiffness();
    m["stiffness_estimated"] = f.settings().estimate_stiffness && f.stiffnessEstimator().usable();
    m["stiffness_relative_sigma"] = f.settings().estimate_stiffness ? json(f.stiffnessEstimator().relativeSigma()) : json(nullptr);
  }
  s["mission_draw"] = m;
  // The acquisition's overlays beside summary.json (after the loop: host code).
  if (!out_dir_.empty()) records_.acquire_view.write(out_dir_);
}

}  // namespace vgfc::mission::draw
