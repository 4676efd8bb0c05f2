#include "hal/sim/truth.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <nlohmann/json.hpp>

#include "base/units.hpp"
#include "cell/thesis_cell.hpp"
#include "io/error.hpp"
#include "io/file.hpp"
#include "io/pgm.hpp"

namespace vgfc::sim {
namespace {

using nlohmann::json;

double segmentDistance(const Vec2& p, const Vec2& a, const Vec2& b) {
  const Vec2 ab = b - a;
  const double l2 = ab.squaredNorm();
  const double s = l2 > 0.0 ? std::clamp((p - a).dot(ab) / l2, 0.0, 1.0) : 0.0;
  return (p - (a + s * ab)).norm();
}

bool readTriple(const json& j, Vec3* out) {
  if (!j.is_array() || j.size() != 3) return false;
  for (std::size_t i = 0; i < 3; ++i) {
    if (!j[i].is_number()) return false;
    (*out)[static_cast<int>(i)] = j[i].get<double>();
  }
  return out->allFinite();
}

}  // namespace

void summarizeTruth(const SimCell& cell, json* summary) {
  json& s = *summary;
  const CellScene& scene = cell.scene();
  const TruthLog& t = cell.truth();

  // The grasp.
  json& grasp = s["grasp"];
  grasp["grasped"] = t.grasped;
  if (t.grasped) {
    const Pose nominal = cell::graspInHolder();
    const Vec3 dp = (t.T_o_g.translation() - nominal.translation()) * 1e3;
    grasp["pos_err_mm"] = {dp.x(), dp.y(), dp.z()};
    const Mat3 r_b_act = cell.holderPose().linear() * t.T_o_g.linear();
    const Mat3 r_b_nom = cell.holderPose().linear() * nominal.linear();
    const Mat3 rel = r_b_act * r_b_nom.transpose();
    grasp["yaw_err_deg"] = std::atan2(rel(1, 0), rel(0, 0)) * kDegPerRad;
    const Vec3 tip = (t.T_g_p.translation() - cell::penInGripper().translation()) * 1e3;
    grasp["tip_offset_mm"] = {tip.x(), tip.y(), tip.z()};
    grasp["closed_at_s"] = t.grasp_t_s;
  } else {
    grasp["pos_err_mm"] = nullptr;
    grasp["yaw_err_deg"] = nullptr;
  }

  // The force over the draw phase.
  json& draw = s["draw"];
  double f_ref = scene.force_ref_n;
  if (draw.is_object() && draw.contains("force_ref_n") && draw["force_ref_n"].is_number())
    f_ref = draw["force_ref_n"].get<double>();
  else
    draw["force_ref_n"] = f_ref;
  draw["truth_draw_s"] = t.draw_s;
  if (t.draw_s > 0.0) {
    const double mean = t.draw_f_dt / t.draw_s, mean2 = t.draw_f2_dt / t.draw_s;
    draw["force_rms_err_n"] = std::sqrt(std::max(0.0, mean2 - 2.0 * f_ref * mean + f_ref * f_ref));
    draw["force_max_overshoot_n"] = std::max(0.0, t.draw_f_max - f_ref);
    draw["force_mean_n"] = mean;
  } else {
    draw["force_rms_err_n"] = nullptr;
    draw["force_max_overshoot_n"] = nullptr;
  }
  draw["contact_lost_s"] = t.draw_lost_s;
  // The true pen's axis against the true board's normal while it draws in contact.
  if (t.draw_axis_s > 0.0)
    draw["pen_axis_err_deg"] = {{"rms", std::sqrt(t.draw_axis2_dt / t.draw_axis_s) * kDegPerRad},
                                {"max", t.draw_axis_max_rad * kDegPerRad}};
  else
    draw["pen_axis_err_deg"] = nullptr;

  // The ink against the segments between consecutive listed dots, in board coordinates.
  std::vector<Vec2> dots;
  for (const Vec2& d : scene.dots_xy_m) dots.push_back(cell.baseToBoard(d));
  if (t.trace_count > 0 && dots.size() >= 2) {
    double sum2 = 0.0, worst = 0.0;
    std::vector<double> nearest(dots.size(), std::numeric_limits<double>::infinity());
    for (std::size_t i = 0; i < t.trace_count; ++i) {
      const Vec2 p = cell.baseToBoard(t.trace[i]);
      double d = std::numeric_limits<double>::infinity();
      for (std::size_t k = 0; k + 1 < dots.size(); ++k) d = std::min(d, segmentDistance(p, dots[k], dots[k + 1]));
      sum2 += d * d;
      worst = std::max(worst, d);
      for (std::size_t k = 0; k < dots.size(); ++k) nearest[k] = std::min(nearest[k], (p - dots[k]).norm());
    }
    draw["line_rms_dev_mm"] = std::sqrt(sum2 / static_cast<double>(t.trace_count)) * 1e3;
    draw["line_max_dev_mm"] = worst * 1e3;
    draw["dot_max_err_mm"] = *std::max_element(nearest.begin(), nearest.end()) * 1e3;
    json per_dot = json::array();
    for (double n : nearest) per_dot.push_back(n * 1e3);
    draw["dot_err_mm"] = per_dot;
  } else {
    draw["line_rms_dev_mm"] = nullptr;
    draw["line_max_dev_mm"] = nullptr;
    draw["dot_max_err_mm"] = nullptr;
  }
  draw["ink_points"] = t.trace_count;

  // The pen's peak true contact force over the whole run.
  s["pen"]["max_force_n"] = t.max_force_n;

  // The drives after the master fell silent (a stalled controller).
  json& drives = s["drives"];
  drives["quick_stop_after_s"] = nullptr;
  drives["max_speed_after_stall_rad_s"] = nullptr;
  if (t.silence_seen) {
    if (t.silence_all_stopped_s >= 0.0) drives["quick_stop_after_s"] = t.silence_all_stopped_s - t.silence_last_frame_s;
    drives["max_speed_after_stall_rad_s"] = t.silence_max_speed_rad_s;
    drives["silent_from_s"] = t.silence_last_frame_s - std::max(0.0, t.first_tick_s);
  }

  // The plane.
  json& plane = s["plane"];
  const force::BoardPlane truth = scene.plane;
  plane["truth"] = {truth.p1, truth.p2, truth.p4};
  Vec3 est;
  if (plane.is_object() && plane.contains("estimate") && readTriple(plane["estimate"], &est)) {
    const force::BoardPlane e{est.x(), est.y(), est.z()};
    plane["slope_err_deg"] = force::slopeAngleBetween(e, truth) * kDegPerRad;
    Vec2 c = Vec2::Zero();
    for (const Vec2& d : scene.dots_xy_m) c += d;
    if (!scene.dots_xy_m.empty()) c /= static_cast<double>(scene.dots_xy_m.size());
    // The estimate is judged in the frame the controller measures in: its contact points carry
    // the arm's kinematic error, which no estimate from them can see (nor remove without a
    // calibration of the arm), so the board it should find is the true one moved by that error.
    const double arm_offset_m = t.model_offset_count > 0
                                    ? t.model_offset_sum_m / static_cast<double>(t.model_offset_count)
                                    : 0.0;
    const double world_err_m = e.height(c.x(), c.y()) - truth.height(c.x(), c.y());
    plane["arm_model_offset_mm"] = arm_offset_m * 1e3;
    plane["offset_world_err_mm"] = std::abs(world_err_m) * 1e3;
    plane["offset_err_mm"] = std::abs(world_err_m - arm_offset_m) * 1e3;
  } else {
    plane["slope_err_deg"] = nullptr;
    plane["offset_err_mm"] = nullptr;
    plane["offset_world_err_mm"] = nullptr;
    plane["arm_model_offset_mm"] = nullptr;
  }
}

bool writeTrueForce(const SimCell& cell, const std::string& path, std::string* error) {
  const TruthLog& log = cell.truth();
  std::string csv = "t_s,true_force_n\n";
  csv.reserve(csv.size() + 24 * log.force_count);
  char row[64];
  for (std::size_t i = 0; i < log.force_count; ++i) {
    const TruthLog::ForceSample& s = log.force_trace[i];
    const int n = std::snprintf(row, sizeof row, "%.3f,%.4f\n", s.t_s, s.force_n);
    csv.append(row, static_cast<std::size_t>(n));
  }
  try {
    io::writeFileAtomic(path, csv);
    return true;
  } catch (const io::IoError& e) {
    *error = e.what();
    return false;
  }
}

bool writeBoardImage(const SimCell& cell, const std::string& path, std::string* error) {
  try {
    io::writePgm(path, cell.ink().view());
    return true;
  } catch (const io::IoError& e) {
    *error = e.what();
    return false;
  }
}

}  // namespace vgfc::sim
