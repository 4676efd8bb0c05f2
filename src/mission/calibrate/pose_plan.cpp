#include "mission/calibrate/pose_plan.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "base/units.hpp"
#include "calib/thesis_rig.hpp"
#include "cell/thesis_cell.hpp"
#include "math/pose.hpp"
#include "math/rotation.hpp"

namespace vgfc::mission::calibrate {
namespace {

constexpr int kParams = 28;  // step 3 without distortion: K1, K2 (5 each), T_c1_b, T_c1_c2, T_t_g (6 each)

// The candidate grid: the target centre's direction from the cameras' midpoint (offsets of the
// mean central ray, in radians) and distance, then a tilt about one of four axes in the target
// plane and a turn about its normal.
constexpr double kOffsetsU[] = {-0.10, -0.05, 0.0, 0.05, 0.10};
constexpr double kOffsetsV[] = {-0.07, -0.035, 0.0, 0.035, 0.07};
constexpr double kDepths_m[] = {1.4, 1.55, 1.7, 1.85, 2.0, 2.15};
constexpr double kTilts_deg[] = {-45, -30, 30, 45};
constexpr double kTiltAxes_deg[] = {0, 45, 90, 135};
constexpr double kTurns_deg[] = {-90, -60, -30, 0, 30, 60, 90};

// The weights of the criterion: one over the squared acceptance tolerance (docs/calibration.md) of focal
// lengths (0.5%), principal points (3 px), T_c1_b (0.3 deg, 5 mm) and T_c1_c2 (0.2 deg, 3 mm),
// per axis; skew and T_t_g are estimated but not judged (weight 0).
Eigen::VectorXd criterionWeights(const StereoRig& rig) {
  Eigen::VectorXd w = Eigen::VectorXd::Zero(kParams);
  for (int k = 0; k < 2; ++k) {
    const int o = 5 * k;
    w(o + 0) = 1.0 / std::pow(0.005 * rig.cam[k].K(0, 0), 2);
    w(o + 1) = 1.0 / std::pow(0.005 * rig.cam[k].K(1, 1), 2);
    w(o + 3) = w(o + 4) = 1.0 / (3.0 * 3.0);
  }
  w.segment<3>(10).setConstant(1.0 / std::pow(0.3 * kRadPerDeg, 2));
  w.segment<3>(13).setConstant(1.0 / std::pow(0.005, 2));
  w.segment<3>(16).setConstant(1.0 / std::pow(0.2 * kRadPerDeg, 2));
  w.segment<3>(19).setConstant(1.0 / std::pow(0.003, 2));
  return w;
}

// J^T J of one view (both cameras, every corner, unit pixel noise) at the nominal parameters.
Eigen::MatrixXd viewInformation(const calib::SystemParameters& p, const Pose& T_b_g,
                                const calib::ChessboardTarget& target, int width, int height) {
  std::mt19937 rng(1);
  calib::SystemObservations obs = calib::virtualObservations(p, {T_b_g}, target, 0.0, rng);
  obs.width = width;
  obs.height = height;
  const Eigen::MatrixXd j = calib::systemJacobian(obs, p, calib::thesisCameraModel());
  return j.transpose() * j;
}

// sum_i w_i (information^-1)_ii.
double weightedTrace(const Eigen::MatrixXd& information, const Eigen::VectorXd& w) {
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(information);
  if (ldlt.info() != Eigen::Success) return std::numeric_limits<double>::infinity();
  double sum = 0.0;
  for (int i = 0; i < w.size(); ++i) {
    if (w(i) == 0.0) continue;
    const Eigen::VectorXd c = ldlt.solve(Eigen::VectorXd::Unit(w.size(), i));
    sum += w(i) * c(i);
  }
  return sum;
}

// The elbow (joint 3 axis) at joints q: docs/robot.md, E = (a1 + a2 sin q2, d1 + a2 cos q2) in
// the arm plane.
Vec3 elbow(const Irb2000Geometry& g, const Joints& q) {
  const double rho = g.a1_m + g.a2_m * std::sin(q[1]);
  return Vec3(rho * std::cos(q[0]), rho * std::sin(q[0]), g.d1_m + g.a2_m * std::cos(q[1]));
}

Vec3 cameraCentre(const StereoRig& rig, int k) { return rig.T_c_b(k).inverse().translation(); }

// Whether the segment a -> b (strictly between its ends) passes through the box (slab method).
bool segmentHitsBox(const Vec3& a, const Vec3& b, const ToolBox& box) {
  double lo = 1e-6, hi = 1.0 - 1e-6;
  const Vec3 d = b - a;
  for (int i = 0; i < 3; ++i) {
    if (std::abs(d(i)) < 1e-12) {
      if (a(i) < box.min_g(i) || a(i) > box.max_g(i)) return false;
      continue;
    }
    double t0 = (box.min_g(i) - a(i)) / d(i), t1 = (box.max_g(i) - a(i)) / d(i);
    if (t0 > t1) std::swap(t0, t1);
    lo = std::max(lo, t0);
    hi = std::min(hi, t1);
    if (lo > hi) return false;
  }
  return true;
}

// The smallest distance between the segments p0-p1 and q0-q1 (clamped closest points).
double segmentDistance(const Vec3& p0, const Vec3& p1, const Vec3& q0, const Vec3& q1) {
  const Vec3 u = p1 - p0, v = q1 - q0, w = p0 - q0;
  const double a = u.dot(u), b = u.dot(v), c = v.dot(v), d = u.dot(w), e = v.dot(w);
  const double den = a * c - b * b;
  double s = den > 1e-12 ? std::clamp((b * e - c * d) / den, 0.0, 1.0) : 0.0;
  const double t = c > 1e-12 ? std::clamp((b * s + e) / c, 0.0, 1.0) : 0.0;
  s = a > 1e-12 ? std::clamp((b * t - d) / a, 0.0, 1.0) : 0.0;
  return (p0 + s * u - (q0 + t * v)).norm();
}

calib::SystemSigma sigmaFromInformation(const Eigen::MatrixXd& information, double sigma_px) {
  const Eigen::MatrixXd cov = information.inverse() * sigma_px * sigma_px;
  auto sd = [&](int i) { return std::sqrt(cov(i, i)); };
  calib::SystemSigma s;
  for (int k = 0; k < 2; ++k)
    for (int q = 0; q < 5; ++q) s.cam[k][q] = sd(5 * k + q);
  auto v3 = [&](int o) { return Vec3(sd(o), sd(o + 1), sd(o + 2)); };
  s.hand_eye = {v3(10), v3(13)};  // T_c1_b
  s.T_c1_c2 = {v3(16), v3(19)};
  s.target = {v3(22), v3(25)};     // T_t_g
  return s;
}

}  // namespace

TargetMount nominalTargetMount() {
  TargetMount m;
  m.target = calib::ChessboardTarget{cell::kTargetCols, cell::kTargetRows, cell::kTargetSquare_m};
  m.border_m = cell::kTargetBorder_m;
  m.T_g_t = cell::targetOnGripper();
  return m;
}

std::array<Vec3, 4> plateCorners(const TargetMount& mount) {
  const double s = mount.target.square_m, b = mount.border_m;
  const double x0 = -s - b, y0 = -s - b;
  const double x1 = mount.target.cols * s + b, y1 = mount.target.rows * s + b;
  return {Vec3(x0, y0, 0), Vec3(x1, y0, 0), Vec3(x1, y1, 0), Vec3(x0, y1, 0)};
}

bool targetVisible(const StereoRig& rig, const TargetMount& mount, const Pose& T_b_t, const PlanConfig& config) {
  const Vec3 n_b = -T_b_t.linear().col(2);  // the printed side's normal
  const double cos_max = std::cos(config.max_view_angle_deg * kRadPerDeg);
  auto seen = [&](const Camera& cam, const Vec3& x_c) {
    return x_c.z() > 0.1 && rig.inImage(project(cam, x_c), config.image_margin_px);
  };
  for (int k = 0; k < 2; ++k) {
    if ((cameraCentre(rig, k) - T_b_t.translation()).normalized().dot(n_b) < cos_max) return false;
    const Pose T_c_t = rig.T_c_b(k) * T_b_t;
    for (const Vec3& c : plateCorners(mount))
      if (!seen(rig.cam[k], T_c_t * c)) return false;
    for (const Vec3& m : calib::modelPoints(mount.target))
      if (!seen(rig.cam[k], T_c_t * m)) return false;
  }
  return true;
}

double lowestPoint(const Irb2000& robot, const TargetMount& mount, const Joints& q) {
  const Pose T_b_g = robot.forward(q);
  double z = std::min(T_b_g.translation().z(), robot.wristCentre(q).z());
  const Pose T_b_t = T_b_g * mount.T_g_t;
  for (const Vec3& c : plateCorners(mount)) z = std::min(z, (T_b_t * c).z());
  return z;
}

bool segmentClear(const Irb2000& robot, const TargetMount& mount, const Joints& a, const Joints& b,
                  double floor_z_m, int samples) {
  for (int i = 0; i <= samples; ++i) {
    const double s = static_cast<double>(i) / samples;
    if (lowestPoint(robot, mount, Joints(a + s * (b - a))) < floor_z_m) return false;
  }
  return true;
}

std::vector<ToolBox> toolBodies() {
  return {
      {cell::kGripperBoxMin_m, cell::kGripperBoxMax_m},
      {Vec3(-0.012, -0.045, -0.030), Vec3(0.012, 0.045, 0.012)},  // the fingers, open
      {Vec3(-0.050, -0.050, -0.360), Vec3(0.050, 0.050, -0.110)},  // flange, JR3, wrist
  };
}

bool targetUnoccluded(const StereoRig& rig, const Irb2000& robot, const TargetMount& mount, const Joints& q) {
  const Pose T_b_g = robot.forward(q), T_g_b = T_b_g.inverse();
  const Vec3 wrist_b = robot.wristCentre(q), elbow_b = elbow(robot.geometry(), q);
  const std::vector<ToolBox> boxes = toolBodies();
  std::vector<Vec3> points = calib::modelPoints(mount.target);
  for (const Vec3& c : plateCorners(mount)) points.push_back(c);
  for (int k = 0; k < 2; ++k) {
    const Vec3 cam_b = cameraCentre(rig, k), cam_g = T_g_b * cam_b;
    for (const Vec3& m : points) {
      const Vec3 x_g = mount.T_g_t * m;
      for (const ToolBox& box : boxes)
        if (segmentHitsBox(cam_g, x_g, box)) return false;
      if (segmentDistance(cam_b, T_b_g * x_g, wrist_b, elbow_b) < kForearmRadius_m) return false;
    }
  }
  return true;
}

CalibrationPlan planCalibrationPoses(const StereoRig& rig, const TargetMount& mount, const Irb2000& robot,
                                     const PlanConfig& config) {
  if (config.pose_count < 1 || config.pose_count > kMaxPlanPoses)
    throw calib::CalibError("calibrate: pose_count " + std::to_string(config.pose_count) + " outside 1.." +
                            std::to_string(kMaxPlanPoses));
  CalibrationPlan plan;
  // The cyclopean view: from the cameras' midpoint along their mean central ray; e1 along
  // camera 1's image x, e2 down its image.
  const Vec3 o = 0.5 * (cameraCentre(rig, 0) + cameraCentre(rig, 1));
  auto centreRay = [&](int k) {
    const Vec2 centre(0.5 * (rig.width - 1), 0.5 * (rig.height - 1));
    return Vec3(rig.T_c_b(k).inverse().linear() * pixelRay(rig.cam[k], centre));
  };
  const Vec3 e3 = (centreRay(0) + centreRay(1)).normalized();
  const Vec3 right = rig.T_c_b(0).inverse().linear().col(0);
  const Vec3 e1 = (right - e3 * right.dot(e3)).normalized();
  const Vec3 e2 = e3.cross(e1);

  calib::SystemParameters p;
  p.cam = {rig.cam[0], rig.cam[1]};
  p.T_c1_b = rig.T_c1_b;
  p.T_c1_c2 = rig.T_c1_c2;
  p.T_t_g = mount.T_g_t.inverse();
  const Vec3 centre_t(0.5 * (mount.target.cols - 1) * mount.target.square_m,
                      0.5 * (mount.target.rows - 1) * mount.target.square_m, 0.0);
  const ArmConfiguration branch = robot.configuration(config.q_reference);

  std::vector<PlannedPose> feasible;
  std::vector<Eigen::MatrixXd> infos;
  for (double depth : kDepths_m)
    for (double du : kOffsetsU)
      for (double dv : kOffsetsV) {
        const Vec3 centre = o + depth * (e3 + du * e1 + dv * e2).normalized();
        const Vec3 z = (centre - o).normalized();  // into the board: the printed side faces o
        Mat3 r0;
        r0.col(0) = (e1 - z * e1.dot(z)).normalized();
        r0.col(2) = z;
        r0.col(1) = z.cross(r0.col(0));
        for (int t = -1; t < 16; ++t) {  // -1: no tilt
          Mat3 tilt = Mat3::Identity();
          if (t >= 0) {
            const double a = kTiltAxes_deg[t / 4] * kRadPerDeg;
            tilt = rotationFromAngleAxis(Vec3(std::cos(a), std::sin(a), 0.0) * kTilts_deg[t % 4] * kRadPerDeg);
          }
          for (double turn : kTurns_deg) {
            const Mat3 r = r0 * tilt * rotationFromAngleAxis(Vec3(0, 0, turn * kRadPerDeg));
            const Pose T_b_t = makePose(r, centre - r * centre_t);
            ++plan.candidates;
            if (!targetVisible(rig, mount, T_b_t, config)) continue;
            ++plan.visible;
            const Pose T_b_g = T_b_t * mount.T_g_t.inverse();
            Joints q;
            if (robot.inverse(T_b_g, config.q_reference, &q) != IkStatus::kOk ||
                !robot.withinLimits(q, config.joint_margin_rad) || !(robot.configuration(q) == branch)) {
              ++plan.unreachable;
              continue;
            }
            if (lowestPoint(robot, mount, q) < config.floor_z_m) {
              ++plan.low;
              continue;
            }
            if (!targetUnoccluded(rig, robot, mount, q)) {
              ++plan.hidden;
              continue;
            }
            feasible.push_back({T_b_g, q});
            infos.push_back(viewInformation(p, T_b_g, mount.target, rig.width, rig.height));
          }
        }
      }
  plan.feasible = static_cast<int>(feasible.size());
  if (plan.feasible < config.pose_count)
    throw calib::CalibError("calibrate: only " + std::to_string(plan.feasible) + " of " +
                            std::to_string(plan.candidates) + " candidate poses are usable (" +
                            std::to_string(plan.candidates - plan.visible) + " not seen by both cameras, " +
                            std::to_string(plan.unreachable) + " out of reach, " + std::to_string(plan.low) +
                            " too low, " + std::to_string(plan.hidden) + " hidden by the tool); " +
                            std::to_string(config.pose_count) + " wanted");

  // Greedy selection along a clear path. A weak prior (1e-6 of the tolerances' information)
  // makes the first steps' information invertible.
  const Eigen::VectorXd w = criterionWeights(rig);
  Eigen::MatrixXd info = Eigen::MatrixXd::Zero(kParams, kParams);
  for (int i = 0; i < kParams; ++i) info(i, i) = 1e-6 * (w(i) > 0 ? w(i) : 1e4);
  std::vector<bool> used(feasible.size(), false);
  for (int n = 0; n < config.pose_count; ++n) {
    int best = -1;
    double best_value = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < feasible.size(); ++i) {
      if (used[i]) continue;
      if (n > 0 && !segmentClear(robot, mount, plan.poses.back().q, feasible[i].q, config.floor_z_m,
                                 config.segment_samples))
        continue;
      const double v = weightedTrace(info + infos[i], w);
      if (v < best_value) {
        best_value = v;
        best = static_cast<int>(i);
      }
    }
    if (best < 0)
      throw calib::CalibError("calibrate: no clear move from pose " + std::to_string(n) + " to any of the " +
                              std::to_string(plan.feasible - n) + " usable poses left");
    used[best] = true;
    info += infos[best];
    plan.poses.push_back(feasible[best]);
    plan.information.push_back(infos[best]);
  }
  return plan;
}

calib::SystemSigma predictedSigma(const CalibrationPlan& plan, int count, double sigma_px) {
  Eigen::MatrixXd info = Eigen::MatrixXd::Zero(kParams, kParams);
  for (int i = 0; i < count && i < static_cast<int>(plan.information.size()); ++i) info += plan.information[i];
  return sigmaFromInformation(info, sigma_px);
}

bool orderNearestFirst(const Irb2000& robot, const TargetMount& mount, const PlannedPose* poses, int count,
                       const Joints& q_from, const PlanConfig& config, int* order) {
  std::array<bool, kMaxPlanPoses> used{};
  Joints from = q_from;
  bool clear = true;
  for (int n = 0; n < count && clear; ++n) {
    int best = -1;
    double d_best = std::numeric_limits<double>::infinity();
    for (int i = 0; i < count; ++i) {
      const double d = robot.jointDistance(from, poses[i].q);
      if (!used[static_cast<std::size_t>(i)] && d < d_best) {
        d_best = d;
        best = i;
      }
    }
    const double floor_z =
        n == 0 ? std::min(config.floor_z_m, lowestPoint(robot, mount, from) - kStartTolerance_m) : config.floor_z_m;
    clear = segmentClear(robot, mount, from, poses[best].q, floor_z, config.segment_samples);
    used[static_cast<std::size_t>(best)] = true;
    order[n] = best;
    from = poses[best].q;
  }
  if (!clear)
    for (int n = 0; n < count; ++n) order[n] = n;
  return clear;
}

}  // namespace vgfc::mission::calibrate
