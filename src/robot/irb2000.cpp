#include "robot/irb2000.hpp"
#include "base/units.hpp"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>

namespace vgfc {
namespace {

constexpr double kTwoPi = 2.0 * kPi;

// A target is rigid if its rotation block is orthonormal to this and its last row is (0 0 0 1).
constexpr double kRigidTol = 1e-9;
// The wrist centre this close to the joint 1 axis (m) is the shoulder singularity: q1 is free.
constexpr double kShoulderSingularTol_m = 1e-10;
// |sin q5| below this is the wrist singularity: q4 is free. Forcing q4 costs at most this
// much rotation error (rad).
constexpr double kWristSingularTol = 1e-10;
// A wrist centre this far (relative) beyond the stretched or folded arm still counts as the
// boundary of the reach (absorbs rounding at the elbow singularity).
constexpr double kReachTol = 1e-12;

Mat3 rotX(double c, double s) {
  Mat3 r;
  r << 1, 0, 0, 0, c, -s, 0, s, c;
  return r;
}
Mat3 rotY(double c, double s) {
  Mat3 r;
  r << c, 0, s, 0, 1, 0, -s, 0, c;
  return r;
}
Mat3 rotZ(double c, double s) {
  Mat3 r;
  r << c, -s, 0, s, c, 0, 0, 0, 1;
  return r;
}

bool isRigid(const Pose& t) {
  const Mat4& m = t.matrix();
  if (!m.allFinite()) return false;
  const Mat3 r = m.topLeftCorner<3, 3>();
  if ((r.transpose() * r - Mat3::Identity()).cwiseAbs().maxCoeff() > kRigidTol) return false;
  if (r.determinant() < 0.5) return false;
  return (m.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() <= kRigidTol;
}

// The representative v + 2 pi k within [lo, hi] nearest to `near`; if no representative is
// within the limits, the one nearest to `near`.
double wrapNear(double v, double near, double lo, double hi) {
  const double nearest = v + kTwoPi * std::round((near - v) / kTwoPi);
  if (nearest >= lo && nearest <= hi) return nearest;
  double c = v + kTwoPi * std::ceil((lo - v) / kTwoPi);  // the smallest representative >= lo
  if (c > hi) return nearest;
  double best = c;
  for (int i = 0; i < 8 && (c += kTwoPi) <= hi; ++i) {  // joint ranges span at most a few turns
    if (std::abs(c - near) < std::abs(best - near)) best = c;
  }
  return best;
}

// Positions and orientations along the chain for joints q (the zero pose and signs of the header).
// In the arm plane (rho along (cos q1, sin q1, 0), h up) the shoulder is at (a1, d1), the elbow
// at shoulder + a2 (sin q2, cos q2), and the forearm, inclined phi = q2 + q3 below the horizontal,
// carries the wrist centre a3 along its normal and d4 along its axis.
struct Irb2000Chain {
  double c1, s1, c4, s4;
  Mat3 r_b_3;  // the forearm frame: x along the forearm (joint 4) axis, y the joints 2/3 axis
  Mat3 r_b_6;  // the wrist frame: x along the tool (joint 6) axis
  Vec3 shoulder, elbow, wrist;

  Irb2000Chain(const Irb2000Geometry& g, const Joints& q) {
    c1 = std::cos(q(0));
    s1 = std::sin(q(0));
    const double c2 = std::cos(q(1)), s2 = std::sin(q(1));
    const double phi = q(1) + q(2);
    const double cp = std::cos(phi), sp = std::sin(phi);
    c4 = std::cos(q(3));
    s4 = std::sin(q(3));
    const double c5 = std::cos(q(4)), s5 = std::sin(q(4));
    const double c6 = std::cos(q(5)), s6 = std::sin(q(5));
    r_b_3 = rotZ(c1, s1) * rotY(cp, sp);
    r_b_6 = r_b_3 * rotX(c4, s4) * rotY(c5, s5) * rotX(c6, s6);
    const double rho_e = g.a1_m + g.a2_m * s2, h_e = g.d1_m + g.a2_m * c2;
    const double rho_w = rho_e + g.a3_m * sp + g.d4_m * cp, h_w = h_e + g.a3_m * cp - g.d4_m * sp;
    shoulder = Vec3(g.a1_m * c1, g.a1_m * s1, g.d1_m);
    elbow = Vec3(rho_e * c1, rho_e * s1, h_e);
    wrist = Vec3(rho_w * c1, rho_w * s1, h_w);
  }
};

// T_b_g of a chain. The flange frame: z along the tool axis (x_6), y = y_6, x = -z_6.
Pose gripperPose(const Irb2000Geometry& g, const Irb2000Chain& c) {
  Pose t_b_f = Pose::Identity();
  t_b_f.linear().col(0) = -c.r_b_6.col(2);
  t_b_f.linear().col(1) = c.r_b_6.col(1);
  t_b_f.linear().col(2) = c.r_b_6.col(0);
  t_b_f.translation() = c.wrist + g.d6_m * c.r_b_6.col(0);
  return t_b_f * g.T_flange_g;
}

}  // namespace

JointLimits irb2000Limits() {
  JointLimits l;
  l.max_rad << 180, 100, 60, 200, 120, 200;
  l.max_rad *= kRadPerDeg;
  l.min_rad = -l.max_rad;
  l.max_speed_rad_s << 150, 150, 150, 360, 360, 450;
  l.max_speed_rad_s *= kRadPerDeg;
  return l;
}

Irb2000::Irb2000(const Irb2000Geometry& geometry, const JointLimits& limits)
    : geometry_(geometry),
      limits_(limits),
      t_g_flange_(geometry.T_flange_g.inverse()),
      forearm_m_(std::hypot(geometry.a3_m, geometry.d4_m)),
      forearm_rad_(std::atan2(geometry.a3_m, geometry.d4_m)) {}

Pose Irb2000::forward(const Joints& q) const { return gripperPose(geometry_, Irb2000Chain(geometry_, q)); }

Vec3 Irb2000::wristCentre(const Joints& q) const { return Irb2000Chain(geometry_, q).wrist; }

ArmConfiguration Irb2000::configuration(const Joints& q) const {
  const Irb2000Chain c(geometry_, q);
  ArmConfiguration a;
  a.shoulder_back = c.wrist.x() * c.c1 + c.wrist.y() * c.s1 < 0.0;
  a.elbow_down = std::cos(q(2) - forearm_rad_) < 0.0;
  a.wrist_flipped = std::sin(q(4)) < 0.0;
  return a;
}

namespace {

// The closed-form branches of the IK, one implementation for inverseAll() (every branch) and
// inverse() (the nearest one). Each branch's joints are computed by the same expressions either
// way, so both give the same numbers. With `prune` set, a branch is abandoned as soon as the
// joints it has so far (each already at its representative nearest q_near) are farther from
// q_near, in jointDistance()'s metric, than the nearest solution within the limits found so
// far: it cannot be the nearest. The alternatives at each level are visited nearest first, so
// the branch q_near is in usually comes first and the other seven stop after a joint or three.
struct IkWalk {
  const Irb2000Geometry& g;
  const JointLimits& limits;
  const Pose& t_g_flange;
  double forearm_m, forearm_rad;
  const Joints& q_near;
  bool prune;
  IkSolutions* all;  // every branch (prune off), or null
  Joints best = Joints::Zero();
  double best_d2 = HUGE_VAL;  // squared distance of the nearest within the limits
  bool any_solution = false, any_within = false;

  double term(double q, int i) const {
    const double d = (q - q_near(i)) / limits.max_speed_rad_s(i);
    return d * d;
  }
  bool cut(double partial_d2) const { return prune && partial_d2 >= best_d2; }
  double wrap(double q, int i) const { return wrapNear(q, q_near(i), limits.min_rad(i), limits.max_rad(i)); }

  IkStatus run(const Pose& t_b_g, const Irb2000& robot) {
    if (!isRigid(t_b_g) || !q_near.allFinite()) return IkStatus::kInvalidInput;
    const Pose t_b_f = t_b_g * t_g_flange;
    const Mat3& r_b_f = t_b_f.linear();
    Mat3 r_b_6;  // the inverse of the column shuffle in forward()
    r_b_6.col(0) = r_b_f.col(2);
    r_b_6.col(1) = r_b_f.col(1);
    r_b_6.col(2) = -r_b_f.col(0);
    const Vec3 w = t_b_f.translation() - g.d6_m * r_b_6.col(0);

    // The robot's own body: below the mounting plane, or inside the base column.
    const auto in_body = [&](const Vec3& p) {
      return p.z() < 0.0 || (p.z() < g.d1_m && std::hypot(p.x(), p.y()) < g.column_radius_m);
    };
    if (in_body(t_b_g.translation()) || in_body(w)) return IkStatus::kUnreachable;

    const double r_xy = std::hypot(w.x(), w.y());
    const double a2 = g.a2_m, dd = forearm_m, beta = forearm_rad;
    const double q1_front = r_xy < kShoulderSingularTol_m ? q_near(0) : std::atan2(w.y(), w.x());
    // Shoulder: front (0) and back (1), the one nearer q_near first (when pruning).
    double q1w[2] = {wrap(q1_front, 0), wrap(q1_front + kPi, 0)};
    int order1[2] = {0, 1};
    if (prune && term(q1w[1], 0) < term(q1w[0], 0)) std::swap(order1[0], order1[1]);
    for (const int shoulder : order1) {
      const bool back = shoulder == 1;
      const double q1 = q1_front + (back ? kPi : 0.0);
      const double d1 = term(q1w[shoulder], 0);
      if (cut(d1)) continue;
      const double rho = (back ? -r_xy : r_xy) - g.a1_m;
      const double h = w.z() - g.d1_m;
      // Law of cosines at the elbow: sin(beta - q3) = s.
      double s = (rho * rho + h * h - a2 * a2 - dd * dd) / (2.0 * a2 * dd);
      if (std::abs(s) > 1.0 + kReachTol) continue;
      any_solution = true;
      s = std::clamp(s, -1.0, 1.0);
      const double ce = std::sqrt(std::max(0.0, 1.0 - s * s));
      const double c1 = std::cos(q1), s1 = std::sin(q1);
      double q3r[2], q3w[2];
      for (int e = 0; e < 2; ++e) {
        q3r[e] = beta - std::atan2(s, e == 1 ? -ce : ce);
        q3w[e] = wrap(q3r[e], 2);
      }
      int order3[2] = {0, 1};
      if (prune && term(q3w[1], 2) < term(q3w[0], 2)) std::swap(order3[0], order3[1]);
      for (const int elbow : order3) {
        const bool down = elbow == 1;
        const double q3 = q3r[elbow];
        const double d13 = d1 + term(q3w[elbow], 2);
        if (cut(d13)) continue;
        const double gamma = q3 - beta;
        const double a = a2 - dd * std::sin(gamma), b = dd * std::cos(gamma);
        const double q2 = std::atan2(a * rho - b * h, a * h + b * rho);
        const double q2w = wrap(q2, 1);
        const double d123 = d13 + term(q2w, 1);
        if (cut(d123)) continue;
        // The spherical wrist: R_3_6 = Rx(q4) Ry(q5) Rx(q6).
        const double phi = q2 + q3;
        const Mat3 r_b_3 = rotZ(c1, s1) * rotY(std::cos(phi), std::sin(phi));
        const Mat3 m = r_b_3.transpose() * r_b_6;
        const double sin5 = std::hypot(m(1, 0), m(2, 0));
        const double q4_base = sin5 < kWristSingularTol ? q_near(3) : std::atan2(m(1, 0), -m(2, 0));
        double q4w[2] = {wrap(q4_base, 3), wrap(q4_base + kPi, 3)};
        int order4[2] = {0, 1};
        if (prune && term(q4w[1], 3) < term(q4w[0], 3)) std::swap(order4[0], order4[1]);
        for (const int wrist : order4) {
          const bool flipped = wrist == 1;
          const double d1234 = d123 + term(q4w[wrist], 3);
          if (cut(d1234)) continue;
          const double q4 = q4_base + (flipped ? kPi : 0.0);
          // q5 and q6 from what remains once q4 (then q5) is taken out, so every solution
          // reproduces the target exactly whatever q4 is (also near q5 = 0).
          const Mat3 n1 = rotX(std::cos(q4), -std::sin(q4)) * m;
          const double q5 = std::atan2(-n1(2, 0), n1(0, 0));
          const Mat3 n2 = rotY(std::cos(q5), -std::sin(q5)) * n1;
          const double q6 = std::atan2(n2(2, 1) - n2(1, 2), n2(1, 1) + n2(2, 2));

          Joints q;
          q << q1w[shoulder], q2w, q3w[elbow], q4w[wrist], wrap(q5, 4), wrap(q6, 5);
          const bool within = robot.withinLimits(q);
          if (all != nullptr) all->push_back(IkSolution{q, ArmConfiguration{back, down, flipped}, within});
          if (!within) continue;
          any_within = true;
          const double d2 = d1234 + term(q(4), 4) + term(q(5), 5);
          if (d2 < best_d2) {
            best_d2 = d2;
            best = q;
          }
        }
      }
    }
    if (!any_solution) return IkStatus::kUnreachable;
    return any_within ? IkStatus::kOk : IkStatus::kOutsideLimits;
  }
};

}  // namespace

IkStatus Irb2000::inverseAll(const Pose& t_b_g, IkSolutions* out, const Joints& q_near) const {
  out->clear();
  IkWalk walk{geometry_, limits_, t_g_flange_, forearm_m_, forearm_rad_, q_near, false, out};
  const IkStatus status = walk.run(t_b_g, *this);
  if (status != IkStatus::kOk && status != IkStatus::kOutsideLimits) out->clear();
  return status;
}

IkStatus Irb2000::inverse(const Pose& t_b_g, const Joints& q_near, Joints* q_out) const {
  IkWalk walk{geometry_, limits_, t_g_flange_, forearm_m_, forearm_rad_, q_near, true, nullptr};
  const IkStatus status = walk.run(t_b_g, *this);
  if (status != IkStatus::kOk) return status;
  *q_out = walk.best;  // kOk: one within the limits
  return IkStatus::kOk;
}

double Irb2000::jointDistance(const Joints& a, const Joints& b) const {
  return (a - b).cwiseQuotient(limits_.max_speed_rad_s).norm();
}

Mat6 Irb2000::jacobian(const Joints& q) const {
  const Irb2000Chain c(geometry_, q);
  const Vec3 p = gripperPose(geometry_, c).translation();
  Vec3 axis[6];
  Vec3 point[6];
  axis[0] = Vec3::UnitZ();
  point[0] = Vec3::Zero();
  axis[1] = axis[2] = Vec3(-c.s1, c.c1, 0.0);
  point[1] = c.shoulder;
  point[2] = c.elbow;
  axis[3] = c.r_b_3.col(0);
  axis[4] = c.r_b_3 * Vec3(0.0, c.c4, c.s4);
  axis[5] = c.r_b_6.col(0);
  point[3] = point[4] = point[5] = c.wrist;
  Mat6 j;
  for (int i = 0; i < 6; ++i) {
    j.block<3, 1>(0, i) = axis[i].cross(p - point[i]);
    j.block<3, 1>(3, i) = axis[i];
  }
  return j;
}

double Irb2000::singularityMeasure(const Joints& q) const {
  Mat6 j = jacobian(q);
  j.bottomRows<3>() *= kSingularityLength_m;
  const Eigen::JacobiSVD<Mat6> svd(j);
  return svd.singularValues()(5);
}

bool Irb2000::withinLimits(const Joints& q, double margin_rad) const {
  for (int i = 0; i < 6; ++i) {
    if (!(q(i) >= limits_.min_rad(i) + margin_rad && q(i) <= limits_.max_rad(i) - margin_rad)) return false;
  }
  return true;
}

double Irb2000::speedRatio(const Joints& q_dot) const {
  if (!q_dot.allFinite()) return std::numeric_limits<double>::infinity();
  return q_dot.cwiseAbs().cwiseQuotient(limits_.max_speed_rad_s).maxCoeff();
}

}  // namespace vgfc
