#include "calib/thesis_rig.hpp"

#include <cmath>

#include "base/units.hpp"
#include "math/pose.hpp"
#include "math/rotation.hpp"

namespace vgfc::calib {

namespace {

Pose printedPose(const double (&m)[12]) {
  Mat3 r;
  r << m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10];
  return makePose(projectToRotation(r), Vec3(m[3], m[7], m[11]));
}

double deg(double d) { return d * kRadPerDeg; }

}  // namespace

SystemParameters thesisRig() {
  SystemParameters p;
  p.cam[0].K = intrinsicMatrix(816.5573, 854.2631, -1.2822, 78.2626, 96.6541);
  p.cam[1].K = intrinsicMatrix(814.9845, 846.9191, 2.2944, 175.0039, 139.9104);
  p.T_c1_b = printedPose({-0.9996, 0.0089, 0.0286, 1.2825, -0.0275, 0.1107, -0.9935, 1.2439, -0.0120, -0.9938,
                          -0.1104, 1.6403});
  p.T_c1_c2 = printedPose({0.9156, 0.0240, -0.4013, 0.7192, 0.0056, 0.9974, 0.0725, 0.0128, 0.4020, -0.0686,
                           0.9131, 0.1944});
  p.T_t_g = printedPose({-0.7762, 0.6303, -0.0151, 0.0747, -0.0088, 0.0130, 0.9999, -0.3087, 0.6304, 0.7763,
                         -0.0045, -0.0245});
  return p;
}

ChessboardTarget thesisTarget() { return ChessboardTarget{8, 6, 0.016}; }

std::vector<Pose> thesisStudyPoses() {
  const SystemParameters rig = thesisRig();
  const ChessboardTarget tgt = thesisTarget();
  const Pose T_b_c1 = rig.T_c1_b.inverse();
  const Pose T_b_c2 = (rig.T_c1_c2.inverse() * rig.T_c1_b).inverse();
  const Vec3 c1 = T_b_c1.translation(), c2 = T_b_c2.translation();
  auto centreRay = [](const Camera& cam, const Pose& T_b_c) {
    return Vec3(T_b_c.linear() * (cam.K.inverse() * Vec3(kThesisImageWidth / 2.0, kThesisImageHeight / 2.0, 1.0))
                    .normalized());
  };
  const Vec3 d1 = centreRay(rig.cam[0], T_b_c1), d2 = centreRay(rig.cam[1], T_b_c2);
  const double reach_m = 1.75;
  const Vec3 centre = 0.5 * ((c1 + reach_m * d1) + (c2 + reach_m * d2));
  Vec3 z = (centre - c1).normalized() + (centre - c2).normalized();
  z.normalize();
  Vec3 x = T_b_c1.linear().col(0);
  x = (x - z * x.dot(z)).normalized();
  Mat3 r0;
  r0 << x, z.cross(x), z;
  const Vec3 centre_t(0.5 * (tgt.cols - 1) * tgt.square_m, 0.5 * (tgt.rows - 1) * tgt.square_m, 0.0);
  struct Spec {
    Vec3 tilt_axis;
    double tilt_deg, turn_deg;
    Vec3 shift_m;
  };
  const Spec specs[8] = {
      {Vec3(1, 0, 0), 25, 0, Vec3(0, 0, 0.1)},           {Vec3(1, 0, 0), -25, 30, Vec3(0.1, -0.22, 0)},
      {Vec3(0, 1, 0), 25, -30, Vec3(0, 0.22, 0)},         {Vec3(0, 1, 0), -25, 60, Vec3(-0.1, -0.15, 0)},
      {Vec3(1, 1, 0), 30, 90, Vec3(0, 0.25, 0.1)},        {Vec3(1, -1, 0), 30, -90, Vec3(0.1, -0.27, -0.1)},
      {Vec3(-1, 1, 0), 30, 150, Vec3(0, 0.15, -0.1)},     {Vec3(1, 1, 0), -30, -150, Vec3(-0.1, -0.27, 0.1)},
  };
  std::vector<Pose> poses;
  for (const Spec& s : specs) {
    const Mat3 r = r0 * rotationFromAngleAxis(s.tilt_axis.normalized() * deg(s.tilt_deg)) *
                   rotationFromAngleAxis(Vec3(0, 0, deg(s.turn_deg)));
    const Pose T_b_t = makePose(r, centre + s.shift_m - r * centre_t);
    poses.push_back(T_b_t * rig.T_t_g);
  }
  return poses;
}

SystemObservations virtualObservations(const SystemParameters& rig, const std::vector<Pose>& T_b_g,
                                       const ChessboardTarget& target, double sigma_px, std::mt19937& rng) {
  SystemObservations obs;
  obs.model = modelPoints(target);
  obs.T_b_g = T_b_g;
  obs.width = kThesisImageWidth;
  obs.height = kThesisImageHeight;
  std::normal_distribution<double> noise(0.0, 1.0);
  for (int k = 0; k < 2; ++k)
    for (const Pose& p : T_b_g) {
      ViewCorners v;
      for (const Vec3& m : obs.model) {
        const Vec2 e(noise(rng), noise(rng));
        v.push_back(predictCorner(rig, RigMode::kEyeToHand, p, k, m) + sigma_px * e);
      }
      obs.corners[k].push_back(v);
    }
  return obs;
}

}  // namespace vgfc::calib
