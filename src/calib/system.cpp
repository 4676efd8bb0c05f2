#include "calib/system.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>

#include "calib/hand_target.hpp"
#include "calib/model_selection.hpp"
#include "calib/rig_problem.hpp"
#include "math/pose.hpp"
#include "math/rotation.hpp"

namespace vgfc::calib {

SystemOptions thesisOptions() {
  SystemOptions o;
  o.camera = thesisCameraModel();
  o.robot_error = RobotErrorModel::kExact;
  o.folds = 0;
  return o;
}

namespace {

std::string cameraName(int k) { return "camera " + std::to_string(k + 1); }

void checkObservations(const SystemObservations& obs) {
  const int n = obs.views();
  if (obs.model.size() < 4) throw CalibError("the target has fewer than 4 corners");
  if (obs.cameras < 1 || obs.cameras > 2) throw CalibError("expected 1 or 2 cameras");
  if ((obs.mode == RigMode::kCamera) != (obs.cameras == 1) && !hasRobot(obs.mode))
    throw CalibError(std::string("mode ") + toString(obs.mode) + " with " + std::to_string(obs.cameras) + " cameras");
  if (hasRobot(obs.mode) && static_cast<int>(obs.T_b_g.size()) != n)
    throw CalibError("the robot has " + std::to_string(obs.T_b_g.size()) + " poses, the cameras " + std::to_string(n) +
                     " views");
  for (int k = 0; k < 2; ++k) {
    const int expected = k < obs.cameras ? n : 0;
    if (static_cast<int>(obs.corners[k].size()) != expected && !(k >= obs.cameras && obs.corners[k].empty()))
      throw CalibError(cameraName(k) + " has corner lists for " + std::to_string(obs.corners[k].size()) + " views, expected " +
                       std::to_string(expected));
    for (int i = 0; k < obs.cameras && i < n; ++i)
      if (obs.seen(k, i) && obs.corners[k][i].size() != obs.model.size())
        throw CalibError(cameraName(k) + ", view " + std::to_string(i) + ": " + std::to_string(obs.corners[k][i].size()) +
                         " corners, the target has " + std::to_string(obs.model.size()));
  }
}

std::vector<int> seenViews(const SystemObservations& obs, int k) {
  std::vector<int> seen;
  for (int i = 0; i < obs.views(); ++i)
    if (obs.seen(k, i)) seen.push_back(i);
  return seen;
}

// The model has an exact symmetry per camera: K D with D = diag(-1, -1, 1) and D applied to the
// camera's poses (the camera turned by a half turn about its optical axis; the tangential
// coefficients change sign) project every point alike, and the optimiser can cross into it at
// high noise. Returns the member with alpha > 0 for both cameras.
SystemParameters canonicalSigns(const SystemObservations& obs, SystemParameters p) {
  const Pose d = makePose(Vec3(-1, -1, 1).asDiagonal(), Vec3::Zero());
  for (int k = 0; k < obs.cameras; ++k) {
    if (p.cam[k].K(0, 0) >= 0) continue;
    p.cam[k].K = p.cam[k].K * d.linear();
    p.cam[k].p1 = -p.cam[k].p1;
    p.cam[k].p2 = -p.cam[k].p2;
    if (k == 1) {
      p.T_c1_c2 = p.T_c1_c2 * d;
      continue;
    }
    p.T_c1_c2 = d * p.T_c1_c2;
    p.T_c1_b = d * p.T_c1_b;
    p.T_c1_g = d * p.T_c1_g;
    for (Pose& t : p.T_c1_t) t = d * t;
  }
  return p;
}

// The last resort when no closed form is physical (very noisy corners): K = [f 0 c; 0 f c]
// with the principal point at the image centre and f the best of a logarithmic grid by the
// reprojection error of the extrinsics (2.2) it gives. Always physical.
Mat3 focalSearch(const std::vector<Vec3>& model, const std::vector<ViewCorners>& views, const std::vector<Mat3>& hs,
                 const Vec2& centre) {
  Mat3 best = Mat3::Identity();
  double best_rms = std::numeric_limits<double>::infinity();
  const double f_min = 0.5 * centre.norm(), f_max = 100.0 * centre.norm();
  for (int i = 0; i <= 60; ++i) {
    const double f = f_min * std::pow(f_max / f_min, i / 60.0);
    const Mat3 k = intrinsicMatrix(f, f, 0.0, centre.x(), centre.y());
    Camera cam;
    cam.K = k;
    std::vector<Pose> poses;
    for (const Mat3& h : hs) poses.push_back(extrinsicsFromHomography(k, h));
    const double rms = reprojectionRms(cam, poses, model, views);
    if (rms < best_rms) best_rms = rms, best = k;
  }
  return best;
}

// Step 1 for one camera. Each closed form that gives a physical K is a candidate start (the
// last, the focal search, always is); calibrateSystem refines them in order until step 3 fits.
// On the small, distant target of section 3.1 the closed form with skew is poorly determined
// at high noise, and a refinement from a bad K can run off to the weak-perspective limit
// (focal length and distance to 0): such results are implausible and skipped.
std::vector<CameraCalibration> closedFormCandidates(const SystemObservations& obs, const std::vector<ViewCorners>& views) {
  const bool sized = obs.width > 0 && obs.height > 0;
  const Vec2 centre(0.5 * (obs.width - 1), 0.5 * (obs.height - 1));
  std::vector<CameraCalibration> out;
  std::string why;
  std::vector<Mat3> hs;
  for (const ViewCorners& v : views) hs.push_back(targetHomography(obs.model, v));
  for (ClosedForm form : {ClosedForm::kSkew, ClosedForm::kZeroSkew, ClosedForm::kCentredNoSkew, ClosedForm::kFocalSearch}) {
    if ((form == ClosedForm::kCentredNoSkew || form == ClosedForm::kFocalSearch) && !sized) break;
    try {
      CameraCalibration c;
      c.camera.K = form == ClosedForm::kFocalSearch ? focalSearch(obs.model, views, hs, centre)
                                                    : intrinsicsFromHomographies(hs, form, sized ? &centre : nullptr);
      c.closed_form = form;
      for (const Mat3& h : hs) c.T_c_t.push_back(extrinsicsFromHomography(c.camera.K, h));
      c.rms_px = reprojectionRms(c.camera, c.T_c_t, obs.model, views);
      out.push_back(c);
    } catch (const CalibError& e) {
      if (why.empty()) why = e.what();
    }
  }
  if (out.empty()) throw CalibError(why);
  return out;
}

// The ML refinement of a candidate; false if the result is implausible (focal lengths
// collapsed, aspect beyond 2, skew beyond alpha / 2).
bool refineCandidate(const SystemObservations& obs, const std::vector<ViewCorners>& views, const SystemOptions& options,
                     CameraCalibration* c) {
  RefineOptions ro;
  ro.model = options.camera;
  ro.max_iterations = options.max_iterations;
  const ClosedForm form = c->closed_form;
  *c = refineCamera(obs.model, views, *c, ro);
  c->closed_form = form;
  const double min_focal_px = obs.width > 0 ? 0.25 * std::max(obs.width, obs.height) : 1.0;
  const Mat3& K = c->camera.K;
  return K.allFinite() && K(0, 0) > min_focal_px && K(1, 1) > min_focal_px && K(0, 0) < 2.0 * K(1, 1) &&
         K(1, 1) < 2.0 * K(0, 0) && std::abs(K(0, 1)) < 0.5 * K(0, 0);
}

// Step 2 from the step-1 results of the cameras.
void secondStep(const SystemObservations& obs, InitialEstimate* out) {
  std::array<std::vector<int>, 2> seen{seenViews(obs, 0), obs.cameras == 2 ? seenViews(obs, 1) : std::vector<int>{}};
  SystemParameters& p = out->params;
  for (int k = 0; k < obs.cameras; ++k) p.cam[k] = out->step1[k].camera;
  if (!hasRobot(obs.mode)) {
    // Each view's target pose in camera 1; camera 2 by the mean of the views both saw.
    std::vector<Pose> c1c2;
    std::array<std::vector<int>, 2> where;  // view -> index into step1[k].T_c_t, or -1
    for (int k = 0; k < obs.cameras; ++k) {
      where[k].assign(obs.views(), -1);
      for (std::size_t v = 0; v < seen[k].size(); ++v) where[k][seen[k][v]] = static_cast<int>(v);
    }
    for (int i = 0; obs.cameras == 2 && i < obs.views(); ++i)
      if (where[0][i] >= 0 && where[1][i] >= 0)
        c1c2.push_back(out->step1[0].T_c_t[where[0][i]] * out->step1[1].T_c_t[where[1][i]].inverse());
    if (obs.cameras == 2) {
      if (c1c2.empty()) throw CalibError("no view shows the target in both cameras: T_c1_c2 is unobservable");
      p.T_c1_c2 = meanPose(c1c2);
    }
    p.T_c1_t.resize(obs.views());
    for (int i = 0; i < obs.views(); ++i)
      p.T_c1_t[i] = where[0][i] >= 0 ? out->step1[0].T_c_t[where[0][i]] : Pose(p.T_c1_c2 * out->step1[1].T_c_t[where[1][i]]);
    return;
  }
  const TargetMount mount = obs.mode == RigMode::kEyeInHand ? TargetMount::kWorld : TargetMount::kGripper;
  std::array<HandTarget, 2> ht;
  for (int k = 0; k < obs.cameras; ++k) {
    std::vector<Pose> robot;
    for (int i : seen[k]) robot.push_back(obs.T_b_g[i]);
    try {
      ht[k] = handTargetCalibration(out->step1[k].T_c_t, robot, mount);
    } catch (const CalibError& e) {
      throw CalibError(cameraName(k) + ": " + e.what());
    }
  }
  // The target end: the mean of the cameras'; each camera end again as the mean over its views
  // with that target end; camera 2 relative to camera 1.
  std::array<Pose, 2> cam_end;
  if (mount == TargetMount::kWorld) {
    std::vector<Pose> bt;
    for (int k = 0; k < obs.cameras; ++k) bt.push_back(ht[k].T_b_t);
    p.T_b_t = meanPose(bt);
    for (int k = 0; k < obs.cameras; ++k) {
      std::vector<Pose> cg;
      for (std::size_t v = 0; v < seen[k].size(); ++v)
        cg.push_back(out->step1[k].T_c_t[v] * p.T_b_t.inverse() * obs.T_b_g[seen[k][v]]);
      cam_end[k] = meanPose(cg);
    }
    p.T_c1_g = cam_end[0];
  } else {
    std::vector<Pose> tg;
    for (int k = 0; k < obs.cameras; ++k) tg.push_back(ht[k].T_t_g);
    p.T_t_g = meanPose(tg);
    for (int k = 0; k < obs.cameras; ++k) {
      std::vector<Pose> cb;
      for (std::size_t v = 0; v < seen[k].size(); ++v)
        cb.push_back(out->step1[k].T_c_t[v] * p.T_t_g * obs.T_b_g[seen[k][v]].inverse());
      cam_end[k] = meanPose(cb);
    }
    p.T_c1_b = cam_end[0];
  }
  if (obs.cameras == 2) p.T_c1_c2 = cam_end[0] * cam_end[1].inverse();
}

// Step 1's candidates for the cameras, unrefined, and the views each camera saw.
struct Step1 {
  std::array<std::vector<CameraCalibration>, 2> candidates;
  std::array<std::vector<ViewCorners>, 2> views;
  std::array<std::size_t, 2> next{0, 0};  // the next candidate to refine
};

Step1 step1Candidates(const SystemObservations& obs) {
  checkObservations(obs);
  Step1 s;
  for (int k = 0; k < obs.cameras; ++k) {
    for (int i : seenViews(obs, k)) s.views[k].push_back(obs.corners[k][i]);
    if (s.views[k].size() < 3)
      throw CalibError(cameraName(k) + " sees the target in " + std::to_string(s.views[k].size()) +
                       (hasRobot(obs.mode) ? " poses" : " views") + ", need at least 3");
    try {
      s.candidates[k] = closedFormCandidates(obs, s.views[k]);
    } catch (const CalibError& e) {
      throw CalibError(cameraName(k) + ": " + e.what());
    }
  }
  return s;
}

// The next plausible refined candidate of camera k whose intrinsics differ from those already
// tried (two starts that refine to the same intrinsics are one start), or false when none is
// left. The unrefined focal search stands in when nothing else is plausible.
bool nextRefined(const SystemObservations& obs, const SystemOptions& options, Step1* s, int k,
                 const std::vector<CameraCalibration>& tried, CameraCalibration* out) {
  auto& cands = s->candidates[k];
  while (s->next[k] < cands.size()) {
    CameraCalibration c = cands[s->next[k]++];
    const bool plausible = refineCandidate(obs, s->views[k], options, &c);
    if (!plausible && !(s->next[k] == cands.size() && c.closed_form == ClosedForm::kFocalSearch && tried.empty())) continue;
    if (!plausible) c = cands.back();
    bool repeat = false;
    for (const CameraCalibration& t : tried)
      repeat = repeat || (cameraEntries(t.camera) - cameraEntries(c.camera)).head<5>().norm() < 1e-6 * c.camera.K.norm();
    if (repeat) continue;
    *out = c;
    return true;
  }
  return false;
}

double lossWeight(RobustLoss loss, double scale, double r) {
  switch (loss) {
    case RobustLoss::kNone: return 1.0;
    case RobustLoss::kHuber: return r <= scale ? 1.0 : scale / r;
    case RobustLoss::kCauchy: return 1.0 / (1.0 + (r * r) / (scale * scale));
  }
  return 1.0;
}

// rho'(r^2) of every corner's residual at x (iteratively reweighted least squares).
std::vector<double> robustWeights(const RigProblem& problem, const SystemObservations& obs, const Eigen::VectorXd& x,
                                  const SystemOptions& o) {
  std::vector<double> w;
  for (int i = 0; i < obs.views(); ++i) {
    const ViewJacobian v = problem.view(x, i);
    for (int q = 0; q < v.r.size() / 2; ++q) w.push_back(lossWeight(o.loss, o.loss_scale_px, v.r.segment<2>(2 * q).norm()));
  }
  return w;
}

// The chi-square quantile by Wilson and Hilferty's approximation (z the normal quantile).
double chiSquareQuantile(double dof, double z) {
  const double a = 2.0 / (9.0 * dof);
  return dof * std::pow(1.0 - a + z * std::sqrt(a), 3);
}


// Residual statistics, the pose-error covariance and the sandwich covariance at x.
void fillStatistics(const SystemObservations& obs, const RigProblem& problem, const Eigen::VectorXd& x,
                    SystemCalibration* out) {
  const int n = problem.parameters(), views = obs.views();
  const bool robot = hasRobot(obs.mode);
  std::vector<ViewJacobian> vs;
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(n, n);
  double cost = 0.0, cleaned = 0.0;
  std::vector<Vec6> d(views, Vec6::Zero());
  std::vector<Mat6> info(views, Mat6::Zero());
  for (int i = 0; i < views; ++i) {
    vs.push_back(problem.view(x, i, robot));
    const ViewJacobian& v = vs.back();
    const Eigen::MatrixXd jtj = v.j.transpose() * v.j;
    for (std::size_t p = 0; p < v.cols.size(); ++p)
      for (std::size_t q = 0; q < v.cols.size(); ++q) a(v.cols[p], v.cols[q]) += jtj(p, q);
    cost += v.r.squaredNorm();
    if (!robot) continue;
    // The view's pose error by linear least squares on its residuals.
    info[i] = v.j_pose.transpose() * v.j_pose;
    d[i] = -info[i].ldlt().solve(v.j_pose.transpose() * v.r);
    cleaned += (v.r + v.j_pose * d[i]).squaredNorm();
  }
  const Eigen::VectorXd prior = problem.priorInformation();
  const Eigen::MatrixXd a_full = a + Eigen::MatrixXd(prior.asDiagonal());
  const Eigen::MatrixXd a_inv = invertNormalMatrix(a_full);
  const int m = 2 * problem.corners();
  const double eff = n - (a_inv * Eigen::MatrixXd(prior.asDiagonal())).trace();  // parameters the data determine
  double s2 = cost / std::max(1.0, m - eff);
  Mat6 s_d = Mat6::Zero();
  if (robot && m > eff + 6 * views) {
    const double s2_clean = cleaned / (m - eff - 6 * views);
    double chi2 = 0.0;
    Mat6 sum = Mat6::Zero();
    for (int i = 0; i < views; ++i) {
      chi2 += d[i].dot(info[i] * d[i]) / s2_clean;
      sum += d[i] * d[i].transpose() - s2_clean * info[i].inverse();
    }
    // Poses exact to within the corner noise unless the pose errors are significant (99.9 %).
    if (chi2 > chiSquareQuantile(6.0 * views, 3.09)) {
      const Eigen::SelfAdjointEigenSolver<Mat6> es(sum / views);
      s_d = es.eigenvectors() * es.eigenvalues().cwiseMax(0.0).asDiagonal() * es.eigenvectors().transpose();
      s2 = s2_clean;
    }
  }
  Eigen::MatrixXd meat = s2 * a;
  if (!s_d.isZero()) {
    for (const ViewJacobian& v : vs) {
      const Eigen::MatrixXd jp = v.j.transpose() * v.j_pose;  // cols x 6
      const Eigen::MatrixXd add = jp * s_d * jp.transpose();
      for (std::size_t p = 0; p < v.cols.size(); ++p)
        for (std::size_t q = 0; q < v.cols.size(); ++q) meat(v.cols[p], v.cols[q]) += add(p, q);
    }
  }
  out->covariance = a_inv * meat * a_inv;
  out->pose_error_covariance = s_d;
  out->corners = problem.corners();
  out->rms_px = std::sqrt(cost / std::max(1, out->corners));
  out->names = problem.names();
  // Per view and camera.
  for (int k = 0; k < 2; ++k) out->view_rms_px[k].assign(views, -1.0);
  const int mc = static_cast<int>(obs.model.size());
  for (int i = 0; i < views; ++i) {
    int row = 0;
    for (int k = 0; k < obs.cameras; ++k) {
      if (!obs.seen(k, i)) continue;
      out->view_rms_px[k][i] = std::sqrt(vs[i].r.segment(row, 2 * mc).squaredNorm() / mc);
      row += 2 * mc;
    }
  }
  // Sigmas by name.
  const Eigen::VectorXd sd = out->covariance.diagonal().cwiseMax(0.0).cwiseSqrt();
  const std::vector<int> free = cameraFreeEntries(problem.layout().camera);
  for (int k = 0; k < obs.cameras && problem.cameraCount() > 0; ++k)
    for (std::size_t q = 0; q < free.size(); ++q) out->sigma.cam[k](free[q]) = sd(problem.offsetCamera(k) + static_cast<int>(q));
  auto pose = [&](int o, PoseSigma* ps) {
    if (o < 0) return;
    ps->rotation_rad = sd.segment<3>(o);
    ps->translation_m = sd.segment<3>(o + 3);
  };
  pose(problem.offsetStereo(), &out->sigma.T_c1_c2);
  pose(problem.offsetHandEye(), &out->sigma.hand_eye);
  pose(problem.offsetTarget(), &out->sigma.target);
  if (problem.offsetScale() >= 0) out->sigma.target_scale = sd(problem.offsetScale());
}

}  // namespace

RigLayout layoutFor(const SystemObservations& obs, const SystemOptions& o) {
  RigLayout l;
  l.camera = o.camera;
  l.cameras_free = o.robot_error != RobotErrorModel::kImages || !hasRobot(obs.mode);
  l.target_scale = o.target_scale && hasRobot(obs.mode);
  l.first_order = o.robot_error == RobotErrorModel::kFirstOrder && hasRobot(obs.mode);
  l.gain_prior_rotation_rad = o.first_order_prior_rad;
  l.gain_prior_translation_m = kGainLeverM * o.first_order_prior_rad;
  return l;
}

std::vector<std::string> systemParameterNames(const SystemObservations& obs, const CameraModel& model) {
  SystemParameters p;
  p.T_c1_t.assign(obs.views(), Pose::Identity());
  RigLayout l;
  l.camera = model;
  return RigProblem(obs, p, l).names();
}

InitialEstimate initialiseSystem(const SystemObservations& obs, const SystemOptions& options) {
  Step1 s = step1Candidates(obs);
  InitialEstimate out;
  for (int k = 0; k < obs.cameras; ++k)
    if (!nextRefined(obs, options, &s, k, {}, &out.step1[k]))
      throw CalibError(cameraName(k) + ": no plausible intrinsics (the corners are too noisy)");
  secondStep(obs, &out);
  return out;
}

SystemCalibration optimiseSystem(const SystemObservations& obs, const SystemParameters& initial,
                                 const SystemOptions& options) {
  checkObservations(obs);
  SystemCalibration out;
  out.robot_error = hasRobot(obs.mode) ? options.robot_error : RobotErrorModel::kExact;
  if (out.robot_error == RobotErrorModel::kAuto) out.robot_error = RobotErrorModel::kExact;
  SystemOptions o = options;
  o.robot_error = out.robot_error;
  const RigLayout layout = layoutFor(obs, o);
  RigProblem problem(obs, initial, layout);
  if (2 * problem.corners() < problem.parameters()) throw CalibError("too few corner observations for step 3");
  Eigen::VectorXd x = problem.initialVector();
  if (out.robot_error != RobotErrorModel::kClosedForm) {
    LeastSquaresOptions lso;
    lso.max_iterations = options.max_iterations;
    lso.solver = options.solver;
    LeastSquaresReport rep = options.solver == LeastSquaresSolver::kEigenMinpack
                                 ? solveLeastSquares(DenseRigProblem(problem), &x, lso)
                                 : solveLeastSquares(problem, &x, lso);
    out.iterations = rep.iterations;
    if (options.loss != RobustLoss::kNone) {
      for (int round = 0; round < 10; ++round) {
        problem.setWeights(robustWeights(problem, obs, x, options));
        const Eigen::VectorXd before = x;
        rep = solveLeastSquares(problem, &x, lso);
        out.iterations += rep.iterations;
        if ((x - before).norm() < 1e-10 * (1.0 + x.norm())) break;
      }
    }
    out.converged = rep.converged;
  } else {
    out.converged = true;
  }
  out.params = canonicalSigns(obs, problem.decode(x));
  // The statistics about the final rotations (w = 0 there): the parameters' own perturbation
  // R_est Exp(w), so that sigma describes the result.
  RigProblem at_final(obs, out.params, layout);
  fillStatistics(obs, at_final, at_final.initialVector(), &out);
  return out;
}

CalibrationRun calibrateSystem(const SystemObservations& obs, const SystemOptions& options) {
  // Step 3 should fit about as well as the per-camera fits, which have more freedom. If it does
  // not (at high noise a poor step 1 can send step 2 and then step 3 to another minimum), it is
  // restarted from the other step-1 candidates that refine to other intrinsics, and the lowest
  // cost wins. Robot poses with real errors fit worse than the images alone whatever the start:
  // those restarts find the same minimum and stop when the candidates run out.
  Step1 s = step1Candidates(obs);
  std::array<std::vector<CameraCalibration>, 2> refined;
  for (int k = 0; k < obs.cameras; ++k) {
    CameraCalibration c;
    if (!nextRefined(obs, options, &s, k, {}, &c))
      throw CalibError(cameraName(k) + ": no plausible intrinsics (the corners are too noisy)");
    refined[k].push_back(c);
  }
  double step1_rms = 0.0;
  for (int k = 0; k < obs.cameras; ++k) step1_rms = std::max(step1_rms, refined[k][0].rms_px);
  SystemOptions fit = options;
  if (fit.robot_error == RobotErrorModel::kAuto || fit.robot_error == RobotErrorModel::kClosedForm) fit.robot_error = RobotErrorModel::kExact;
  CalibrationRun best;
  bool have = false;
  auto attempt = [&](const CameraCalibration& c1, const CameraCalibration* c2) {
    CalibrationRun run;
    run.initial.step1[0] = c1;
    if (c2) run.initial.step1[1] = *c2;
    try {
      secondStep(obs, &run.initial);
    } catch (const CalibError&) {
      if (!have) throw;  // the first candidates' error says what is missing
      return false;
    }
    run.final = optimiseSystem(obs, run.initial.params, fit);
    if (!have || run.final.rms_px < best.final.rms_px) best = run;
    have = true;
    return best.final.rms_px < 1.2 * step1_rms;
  };
  bool done = attempt(refined[0][0], obs.cameras == 2 ? &refined[1][0] : nullptr);
  while (!done) {
    bool more = false;
    for (int k = 0; k < obs.cameras && !done; ++k) {
      CameraCalibration c;
      if (!nextRefined(obs, options, &s, k, refined[k], &c)) continue;
      more = true;
      refined[k].push_back(c);
      if (obs.cameras == 1) {
        done = attempt(c, nullptr);
        continue;
      }
      for (const CameraCalibration& other : refined[1 - k]) {
        done = k == 0 ? attempt(c, &other) : attempt(other, &c);
        if (done) break;
      }
    }
    if (!more) break;
  }
  if (hasRobot(obs.mode)) chooseRobotErrorModel(obs, options, &best);
  return best;
}

SystemObservations selectViews(const SystemObservations& obs, const std::vector<int>& views) {
  SystemObservations o = obs;
  o.T_b_g.clear();
  for (int k = 0; k < 2; ++k) o.corners[k].clear();
  for (int i : views) {
    if (hasRobot(obs.mode)) o.T_b_g.push_back(obs.T_b_g[i]);
    for (int k = 0; k < obs.cameras; ++k) o.corners[k].push_back(obs.corners[k][i]);
  }
  return o;
}

Eigen::MatrixXd systemJacobian(const SystemObservations& obs, const SystemParameters& p, const CameraModel& model) {
  RigLayout l;
  l.camera = model;
  const RigProblem problem(obs, p, l);
  Eigen::VectorXd f;
  Eigen::MatrixXd j;
  problem.evaluate(problem.initialVector(), &f, &j);
  return j;
}

Eigen::VectorXd systemParameterError(const SystemObservations& obs, const SystemParameters& e, const SystemParameters& t,
                                     const CameraModel& model) {
  RigLayout l;
  l.camera = model;
  const RigProblem problem(obs, t, l);
  Eigen::VectorXd d = Eigen::VectorXd::Zero(problem.parameters());
  const std::vector<int> free = cameraFreeEntries(model);
  for (int k = 0; k < obs.cameras; ++k) {
    const CameraEntries de = cameraEntries(e.cam[k]) - cameraEntries(t.cam[k]);
    for (std::size_t q = 0; q < free.size(); ++q) d(problem.offsetCamera(k) + static_cast<int>(q)) = de(free[q]);
  }
  const bool in_hand = obs.mode == RigMode::kEyeInHand;
  auto pose = [&](int o, const Pose& pe, const Pose& pt) {
    if (o < 0) return;
    d.segment<3>(o) = angleAxisFromRotation(pt.linear().transpose() * pe.linear());
    d.segment<3>(o + 3) = pe.translation() - pt.translation();
  };
  pose(problem.offsetStereo(), e.T_c1_c2, t.T_c1_c2);
  pose(problem.offsetHandEye(), in_hand ? e.T_c1_g : e.T_c1_b, in_hand ? t.T_c1_g : t.T_c1_b);
  pose(problem.offsetTarget(), in_hand ? e.T_b_t : e.T_t_g, in_hand ? t.T_b_t : t.T_t_g);
  for (int i = 0; problem.offsetView(0) >= 0 && !hasRobot(obs.mode) && i < obs.views(); ++i)
    pose(problem.offsetView(i), e.T_c1_t[i], t.T_c1_t[i]);
  return d;
}

}  // namespace vgfc::calib
