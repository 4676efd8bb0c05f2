#include "calib/diagnostics.hpp"

#include <cmath>
#include <cstdio>

#include "calib/rig_problem.hpp"

namespace vgfc::calib {

namespace {

std::string fmt(const char* f, double a, double b = 0.0, double c = 0.0) {
  char buf[256];
  std::snprintf(buf, sizeof buf, f, a, b, c);
  return buf;
}

DistortionModel nextModel(DistortionModel m) {
  switch (m) {
    case DistortionModel::kNone: return DistortionModel::kK1K2;
    case DistortionModel::kK1K2: return DistortionModel::kK1K2K3;
    case DistortionModel::kK1K2K3:
    case DistortionModel::kPlumbBob: return DistortionModel::kPlumbBob;
  }
  return m;
}

}  // namespace

std::string implausibleResult(const SystemObservations& obs, const SystemCalibration& cal) {
  const double diagonal = std::hypot(obs.width, obs.height);
  // The fit first: poses out of order also bend the intrinsics, and the fit says why.
  if (diagonal > 0 && cal.rms_px > 0.01 * diagonal)
    return fmt("the corners do not fit the model: rms %.1f px, more than 1 %% of the image diagonal (%.0f px)", cal.rms_px,
               diagonal) +
           (hasRobot(obs.mode) ? ": are the poses in image order, and T_b_g (the flange in the base), not its inverse?"
                               : ": is target.json's inner_corners the board's (inner corners, not squares)?");
  if (diagonal > 0 && cal.holdout_rms_px > 0.01 * diagonal)
    return fmt("the robot poses do not predict the images they were left out of: held-out rms %.1f px, more than 1 %% of "
               "the image diagonal (%.0f px): are the poses in image order, and T_b_g, not its inverse?",
               cal.holdout_rms_px, diagonal);
  for (int k = 0; k < obs.cameras; ++k) {
    const Camera& c = cal.params.cam[k];
    const std::string cam = "camera " + std::to_string(k + 1);
    if (!c.K.allFinite() || !(c.K(0, 0) > 0) || !(c.K(1, 1) > 0))
      return cam + ": a focal length is not positive (" + fmt("alpha %.1f, beta %.1f px", c.K(0, 0), c.K(1, 1)) + ")";
    if (obs.width > 0 && (c.K(0, 2) < 0 || c.K(1, 2) < 0 || c.K(0, 2) > obs.width - 1 || c.K(1, 2) > obs.height - 1))
      return cam + ": the principal point " + fmt("(%.1f, %.1f)", c.K(0, 2), c.K(1, 2)) + " is outside the " +
             std::to_string(obs.width) + "x" + std::to_string(obs.height) + " image";
    // d/dr of r (1 + k1 r^2 + k2 r^4 + k3 r^6) over the radii the corners cover.
    double r_max = 0.0;
    for (int i = 0; i < obs.views(); ++i)
      for (std::size_t j = 0; obs.seen(k, i) && j < obs.corners[k][i].size(); ++j)
        r_max = std::max(r_max, normalise(c, obs.corners[k][i][j]).norm());
    for (int s = 1; s <= 100; ++s) {
      const double r2 = std::pow(r_max * s / 100.0, 2);
      if (1.0 + r2 * (3.0 * c.k1 + r2 * (5.0 * c.k2 + 7.0 * c.k3 * r2)) <= 0.0)
        return cam + ": the radial distortion " + fmt("(k1 %.3g, k2 %.3g, k3 %.3g)", c.k1, c.k2, c.k3) +
               " folds back inside the corners' radius, a failed fit: use a simpler --distortion-model or views with the "
               "target near the image corners";
    }
  }
  return "";
}

namespace {

// The score test of `next` on each camera's step-1 fit under `model`.
std::vector<ModelTest> scoreTests(const SystemObservations& obs, const CalibrationRun& run, const CameraModel& model,
                                  const CameraModel& next) {
  std::vector<ModelTest> out;
  for (int k = 0; k < obs.cameras; ++k) {
    const CameraCalibration& s1 = run.initial.step1[k];
    ModelTest t;
    t.camera = k;
    t.model = model;
    t.next = next;
    t.rms_px = t.next_rms_px = s1.rms_px;
    if (t.tested() && !s1.T_c_t.empty()) {
      SystemObservations one;
      one.mode = RigMode::kCamera;
      one.cameras = 1;
      one.model = obs.model;
      for (int i = 0; i < obs.views(); ++i)
        if (obs.seen(k, i)) one.corners[0].push_back(obs.corners[k][i]);
      SystemParameters p;
      p.cam[0] = s1.camera;
      p.T_c1_t = s1.T_c_t;
      RigLayout l;
      l.camera = next;
      const RigProblem problem(one, p, l);
      Eigen::MatrixXd a;
      Eigen::VectorXd g;
      double cost = 0.0;
      problem.normalEquations(problem.initialVector(), &a, &g, &cost);
      const double drop = g.dot(invertNormalMatrix(a) * g);
      t.rms_px = std::sqrt(cost / problem.corners());
      t.next_rms_px = std::sqrt(std::max(0.0, cost - drop) / problem.corners());
    }
    out.push_back(t);
  }
  return out;
}

}  // namespace

std::vector<ModelTest> unmodelledDistortion(const SystemObservations& obs, const CalibrationRun& run,
                                            const CameraModel& model) {
  CameraModel next = model;
  next.distortion = nextModel(model.distortion);
  return scoreTests(obs, run, model, next);
}

// The reduction of the cost one Gauss-Newton step from `p` predicts under `layout`, and the cost.
double predictedDrop(const SystemObservations& obs, const SystemParameters& p, const RigLayout& layout, double* cost) {
  const RigProblem problem(obs, p, layout);
  Eigen::MatrixXd a;
  Eigen::VectorXd g;
  problem.normalEquations(problem.initialVector(), &a, &g, cost);
  *cost -= problem.priorCost(problem.initialVector());
  return g.dot(invertNormalMatrix(a) * g);
}

ModelTest unmodelledSkew(const SystemObservations& obs, const SystemCalibration& cal, const SystemOptions& options) {
  ModelTest t;
  t.camera = -1;
  t.model = options.camera;
  t.next = options.camera;
  t.next.skew = true;
  t.rms_px = t.next_rms_px = cal.rms_px;
  if (!t.tested() || cal.corners <= 0) return t;
  SystemOptions o = options;
  o.robot_error = cal.robot_error;
  RigLayout without = layoutFor(obs, o);
  without.cameras_free = true;  // `images` holds the intrinsics: the test frees them in both models
  RigLayout with = without;
  with.camera.skew = true;
  double cost = 0.0, unused = 0.0;
  const double drop = predictedDrop(obs, cal.params, with, &cost) - predictedDrop(obs, cal.params, without, &unused);
  const double n = cal.corners;
  const RigProblem problem(obs, cal.params, without);
  const double variance = cost / std::max(1, 2 * cal.corners - problem.parameters());  // per coordinate
  t.rms_px = std::sqrt(cost / n);
  t.next_rms_px = std::sqrt(std::max(0.0, cost - std::max(0.0, drop)) / n);
  t.dof = obs.cameras;
  t.statistic = variance > 0 ? std::max(0.0, drop) / variance : 0.0;
  return t;
}

}  // namespace vgfc::calib
