#include "calib/system.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "calib/hand_target.hpp"
#include "calib/least_squares.hpp"
#include "calib/parameters.hpp"
#include "math/pose.hpp"
#include "math/rotation.hpp"

namespace vgfc::calib {

std::vector<std::string> systemParameterNames(bool distortion) {
  std::vector<std::string> n;
  for (const char* k : {"1", "2"}) {
    for (const char* p : {"alpha", "beta", "gamma", "u0", "v0"}) n.push_back(std::string(p) + k);
    if (distortion) {
      n.push_back(std::string("k1_") + k);
      n.push_back(std::string("k2_") + k);
    }
  }
  for (const char* pose : {"T_c1_b", "T_c1_c2", "T_t_g"})
    for (const char* c : {".wx", ".wy", ".wz", ".tx", ".ty", ".tz"}) n.push_back(std::string(pose) + c);
  return n;
}

Vec2 predictCorner(const SystemParameters& p, const Pose& T_b_g, int k, const Vec3& M) {
  const Vec3 x1 = p.T_c1_b * (T_b_g * (p.T_t_g.inverse() * M));
  return k == 0 ? project(p.cam[0], x1) : project(p.cam[1], p.T_c1_c2.inverse() * x1);
}

namespace {

struct Block {
  int view, cam;
};

std::vector<Block> observedBlocks(const SystemObservations& obs) {
  std::vector<Block> b;
  for (int i = 0; i < static_cast<int>(obs.T_b_g.size()); ++i)
    for (int k = 0; k < 2; ++k)
      if (!obs.corners[k][i].empty()) b.push_back({i, k});
  return b;
}

double lossWeight(RobustLoss loss, double scale, double r) {
  switch (loss) {
    case RobustLoss::kNone: return 1.0;
    case RobustLoss::kHuber: return r <= scale ? 1.0 : scale / r;
    case RobustLoss::kCauchy: return 1.0 / (1.0 + (r * r) / (scale * scale));
  }
  return 1.0;
}

// x = [cam1 | cam2 | T_c1_b (w, t) | T_c1_c2 (w, t) | T_t_g (w, t)], rotations R0 Exp(w).
class SystemProblem : public LeastSquaresProblem {
 public:
  SystemProblem(const SystemObservations& obs, const SystemParameters& p0, bool distortion)
      : obs_(obs), p0_(p0), distortion_(distortion), nc_(cameraParameterCount(distortion)),
        blocks_(observedBlocks(obs)) {
    const std::size_t m = obs.model.size();
    weights_.assign(blocks_.size() * m, 1.0);
  }
  int parameters() const override { return 2 * nc_ + 18; }
  int residuals() const override { return 2 * static_cast<int>(blocks_.size() * obs_.model.size()); }
  int poseOffset(int which) const { return 2 * nc_ + 6 * which; }

  Eigen::VectorXd initialVector() const {
    Eigen::VectorXd x = Eigen::VectorXd::Zero(parameters());
    cameraToParameters(p0_.cam[0], distortion_, x.data());
    cameraToParameters(p0_.cam[1], distortion_, x.data() + nc_);
    x.segment<3>(poseOffset(0) + 3) = p0_.T_c1_b.translation();
    x.segment<3>(poseOffset(1) + 3) = p0_.T_c1_c2.translation();
    x.segment<3>(poseOffset(2) + 3) = p0_.T_t_g.translation();
    return x;
  }

  SystemParameters decode(const Eigen::VectorXd& x) const {
    SystemParameters p;
    p.cam[0] = cameraFromParameters(x.data(), distortion_);
    p.cam[1] = cameraFromParameters(x.data() + nc_, distortion_);
    auto pose = [&](int which, const Pose& base) {
      const int o = poseOffset(which);
      return makePose(base.linear() * rotationFromAngleAxis(x.segment<3>(o)), x.segment<3>(o + 3));
    };
    p.T_c1_b = pose(0, p0_.T_c1_b);
    p.T_c1_c2 = pose(1, p0_.T_c1_c2);
    p.T_t_g = pose(2, p0_.T_t_g);
    return p;
  }

  void setWeights(const Eigen::VectorXd& x, RobustLoss loss, double scale) {
    Eigen::VectorXd f(residuals());
    std::fill(weights_.begin(), weights_.end(), 1.0);
    evaluate(x, &f, nullptr);
    for (std::size_t c = 0; c < weights_.size(); ++c)
      weights_[c] = lossWeight(loss, scale, f.segment<2>(2 * c).norm());
  }
  void clearWeights() { std::fill(weights_.begin(), weights_.end(), 1.0); }

  void evaluate(const Eigen::VectorXd& x, Eigen::VectorXd* f, Eigen::MatrixXd* jac) const override {
    const SystemParameters p = decode(x);
    const Mat3 r_c1b = p.T_c1_b.linear(), r_c1c2 = p.T_c1_c2.linear(), r_tg = p.T_t_g.linear();
    const Mat3 jr_c1b = rightJacobianSO3(x.segment<3>(poseOffset(0)));
    const Mat3 jr_c1c2 = rightJacobianSO3(x.segment<3>(poseOffset(1)));
    const Mat3 jr_tg = rightJacobianSO3(x.segment<3>(poseOffset(2)));
    const Pose T_g_t = p.T_t_g.inverse();
    const Pose T_c2_c1 = p.T_c1_c2.inverse();
    if (jac) jac->setZero(residuals(), parameters());
    const std::size_t m = obs_.model.size();
    int row = 0;
    std::size_t c = 0;
    for (const Block& b : blocks_) {
      const Pose& T_b_g = obs_.T_b_g[b.view];
      const ViewCorners& uv = obs_.corners[b.cam][b.view];
      const Camera& cam = p.cam[b.cam];
      for (std::size_t j = 0; j < m; ++j, row += 2, ++c) {
        const Vec3 y = T_g_t * obs_.model[j];  // (2.8), right to left
        const Vec3 z = T_b_g * y;
        const Vec3 x1 = p.T_c1_b * z;
        const Vec3 xk = b.cam == 0 ? x1 : Vec3(T_c2_c1 * x1);
        const double sw = std::sqrt(weights_[c]);
        f->segment<2>(row) = sw * (project(cam, xk) - uv[j]);
        if (!jac) continue;
        const Mat23 pj = sw * projectionJacobian(cam, xk);
        const Mat23 pd = b.cam == 0 ? pj : Mat23(pj * r_c1c2.transpose());  // d uv / d x1
        jac->block(row, b.cam * nc_, 2, nc_) = sw * intrinsicJacobian(cam, xk).leftCols(nc_);
        jac->block<2, 3>(row, poseOffset(0)) = -pd * r_c1b * skew(z) * jr_c1b;
        jac->block<2, 3>(row, poseOffset(0) + 3) = pd;
        if (b.cam == 1) {
          jac->block<2, 3>(row, poseOffset(1)) = pj * skew(xk) * jr_c1c2;
          jac->block<2, 3>(row, poseOffset(1) + 3) = -pj * r_c1c2.transpose();
        }
        const Mat23 py = pd * r_c1b * T_b_g.linear();  // d uv / d y
        jac->block<2, 3>(row, poseOffset(2)) = py * skew(y) * jr_tg;
        jac->block<2, 3>(row, poseOffset(2) + 3) = -py * r_tg.transpose();
      }
    }
  }

 private:
  const SystemObservations& obs_;
  SystemParameters p0_;
  bool distortion_;
  int nc_;
  std::vector<Block> blocks_;
  std::vector<double> weights_;  // per corner observation (robust loss)
};

// The model has an exact symmetry: K D and D R_c_b with D = diag(-1, -1, 1) (negative focal
// lengths, the camera turned by a half turn about its optical axis) project every point alike,
// and the optimiser can cross into it at high noise. Returns the member with alpha > 0.
SystemParameters canonicalSigns(SystemParameters p) {
  const Mat3 d = Vec3(-1, -1, 1).asDiagonal();
  Pose T_c_b[2] = {p.T_c1_b, Pose(p.T_c1_c2.inverse() * p.T_c1_b)};
  for (int k = 0; k < 2; ++k)
    if (p.cam[k].K(0, 0) < 0) {
      p.cam[k].K = p.cam[k].K * d;
      T_c_b[k] = makePose(d * T_c_b[k].linear(), d * T_c_b[k].translation());
    }
  p.T_c1_b = T_c_b[0];
  p.T_c1_c2 = T_c_b[0] * T_c_b[1].inverse();
  return p;
}

void checkObservations(const SystemObservations& obs) {
  const std::size_t n = obs.T_b_g.size();
  if (obs.model.size() < 4) throw CalibError("the target has fewer than 4 corners");
  for (int k = 0; k < 2; ++k) {
    if (obs.corners[k].size() != n)
      throw CalibError("camera " + std::to_string(k + 1) + " has corner lists for " +
                       std::to_string(obs.corners[k].size()) + " views, the robot " + std::to_string(n) + " poses");
    for (std::size_t i = 0; i < n; ++i)
      if (!obs.corners[k][i].empty() && obs.corners[k][i].size() != obs.model.size())
        throw CalibError("camera " + std::to_string(k + 1) + ", view " + std::to_string(i) + ": " +
                         std::to_string(obs.corners[k][i].size()) + " corners, the target has " +
                         std::to_string(obs.model.size()));
  }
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
  ro.distortion = options.distortion;
  ro.max_iterations = options.max_iterations;
  const ClosedForm form = c->closed_form;
  *c = refineCamera(obs.model, views, *c, ro);
  c->closed_form = form;
  const double min_focal_px = obs.width > 0 ? 0.25 * std::max(obs.width, obs.height) : 1.0;
  const Mat3& K = c->camera.K;
  return K.allFinite() && K(0, 0) > min_focal_px && K(1, 1) > min_focal_px && K(0, 0) < 2.0 * K(1, 1) &&
         K(1, 1) < 2.0 * K(0, 0) && std::abs(K(0, 1)) < 0.5 * K(0, 0);
}

}  // namespace

namespace {

std::vector<int> seenViews(const SystemObservations& obs, int k) {
  std::vector<int> seen;
  for (std::size_t i = 0; i < obs.T_b_g.size(); ++i)
    if (!obs.corners[k][i].empty()) seen.push_back(static_cast<int>(i));
  return seen;
}

// Step 2 from the step-1 results of both cameras.
void handTargetStep(const SystemObservations& obs, InitialEstimate* out) {
  std::array<std::vector<int>, 2> seen{seenViews(obs, 0), seenViews(obs, 1)};
  for (int k = 0; k < 2; ++k) {
    std::vector<Pose> robot;
    for (int i : seen[k]) robot.push_back(obs.T_b_g[i]);
    try {
      out->T_t_g_per_camera[k] = handTargetCalibration(out->step1[k].T_c_t, robot).T_t_g;
    } catch (const CalibError& e) {
      throw CalibError("camera " + std::to_string(k + 1) + ": " + e.what());
    }
    out->params.cam[k] = out->step1[k].camera;
  }
  out->params.T_t_g = meanPose({out->T_t_g_per_camera[0], out->T_t_g_per_camera[1]});
  std::array<Pose, 2> T_c_b;
  for (int k = 0; k < 2; ++k) {
    std::vector<Pose> cb;
    for (std::size_t v = 0; v < seen[k].size(); ++v)
      cb.push_back(out->step1[k].T_c_t[v] * out->params.T_t_g * obs.T_b_g[seen[k][v]].inverse());
    T_c_b[k] = meanPose(cb);
  }
  out->params.T_c1_b = T_c_b[0];
  out->params.T_c1_c2 = T_c_b[0] * T_c_b[1].inverse();
}

// Step 1's candidates for both cameras, unrefined, and the views each camera saw.
struct Step1 {
  std::array<std::vector<CameraCalibration>, 2> candidates;
  std::array<std::vector<ViewCorners>, 2> views;
  std::array<std::size_t, 2> next{0, 0};  // the next candidate to refine
};

Step1 step1Candidates(const SystemObservations& obs) {
  checkObservations(obs);
  Step1 s;
  for (int k = 0; k < 2; ++k) {
    for (int i : seenViews(obs, k)) s.views[k].push_back(obs.corners[k][i]);
    if (s.views[k].size() < 3)
      throw CalibError("camera " + std::to_string(k + 1) + " sees the target in " + std::to_string(s.views[k].size()) +
                       " poses, need at least 3");
    try {
      s.candidates[k] = closedFormCandidates(obs, s.views[k]);
    } catch (const CalibError& e) {
      throw CalibError("camera " + std::to_string(k + 1) + ": " + e.what());
    }
  }
  return s;
}

// The next plausible refined candidate of camera k, or false when none is left. The unrefined
// focal search stands in when nothing else is plausible.
bool nextRefined(const SystemObservations& obs, const SystemOptions& options, Step1* s, int k, CameraCalibration* out) {
  auto& cands = s->candidates[k];
  while (s->next[k] < cands.size()) {
    CameraCalibration c = cands[s->next[k]++];
    if (refineCandidate(obs, s->views[k], options, &c)) {
      *out = c;
      return true;
    }
    if (s->next[k] == cands.size() && c.closed_form == ClosedForm::kFocalSearch) {
      *out = cands.back();
      return true;
    }
  }
  return false;
}

}  // namespace

InitialEstimate initialiseSystem(const SystemObservations& obs, const SystemOptions& options) {
  Step1 s = step1Candidates(obs);
  InitialEstimate out;
  for (int k = 0; k < 2; ++k)
    if (!nextRefined(obs, options, &s, k, &out.step1[k]))
      throw CalibError("camera " + std::to_string(k + 1) + ": no plausible intrinsics (the corners are too noisy)");
  handTargetStep(obs, &out);
  return out;
}

SystemCalibration optimiseSystem(const SystemObservations& obs, const SystemParameters& initial,
                                 const SystemOptions& options) {
  checkObservations(obs);
  SystemProblem problem(obs, initial, options.distortion);
  if (problem.residuals() < problem.parameters()) throw CalibError("too few corner observations for step 3");
  Eigen::VectorXd x = problem.initialVector();
  LeastSquaresOptions lso;
  lso.max_iterations = options.max_iterations;
  lso.solver = options.solver;
  LeastSquaresReport rep = solveLeastSquares(problem, &x, lso);
  SystemCalibration out;
  out.iterations = rep.iterations;
  if (options.loss != RobustLoss::kNone) {
    // Iteratively reweighted least squares: the weights rho'(r^2) of the current residuals.
    for (int round = 0; round < 10; ++round) {
      problem.setWeights(x, options.loss, options.loss_scale_px);
      const Eigen::VectorXd before = x;
      rep = solveLeastSquares(problem, &x, lso);
      out.iterations += rep.iterations;
      if ((x - before).norm() < 1e-10 * (1.0 + x.norm())) break;
    }
  }
  out.params = canonicalSigns(problem.decode(x));
  out.converged = rep.converged;
  Eigen::VectorXd f(problem.residuals());
  Eigen::MatrixXd j;
  problem.evaluate(x, &f, &j);  // weighted
  const int dof = problem.residuals() - problem.parameters();
  const double s2 = f.squaredNorm() / std::max(dof, 1);
  // Re-express the covariance about the final rotations (w = 0 there): the parameters' own
  // perturbation R_est Exp(w), so that sigma describes the result.
  SystemProblem at_final(obs, out.params, options.distortion);
  at_final.evaluate(at_final.initialVector(), &f, &j);
  if (options.loss != RobustLoss::kNone) {
    // Same weights at the final point.
    at_final.setWeights(at_final.initialVector(), options.loss, options.loss_scale_px);
    at_final.evaluate(at_final.initialVector(), &f, &j);
  }
  out.covariance = s2 * inverseNormalMatrix(j);
  Eigen::VectorXd unweighted(problem.residuals());
  at_final.clearWeights();
  at_final.evaluate(at_final.initialVector(), &unweighted, nullptr);
  out.corners = problem.residuals() / 2;
  out.rms_px = std::sqrt(unweighted.squaredNorm() / out.corners);
  const Eigen::VectorXd sd = out.covariance.diagonal().cwiseSqrt();
  const int nc = cameraParameterCount(options.distortion);
  for (int k = 0; k < 2; ++k)
    for (int q = 0; q < nc; ++q) out.sigma.cam[k][q] = sd(k * nc + q);
  const int o = 2 * nc;
  out.sigma.T_c1_b_rot_rad = sd.segment<3>(o);
  out.sigma.T_c1_b_trans_m = sd.segment<3>(o + 3);
  out.sigma.T_c1_c2_rot_rad = sd.segment<3>(o + 6);
  out.sigma.T_c1_c2_trans_m = sd.segment<3>(o + 9);
  out.sigma.T_t_g_rot_rad = sd.segment<3>(o + 12);
  out.sigma.T_t_g_trans_m = sd.segment<3>(o + 15);
  return out;
}

CalibrationRun calibrateSystem(const SystemObservations& obs, const SystemOptions& options) {
  // Step 3 should fit about as well as the per-camera fits, which have more freedom. If it does
  // not (at high noise a poor step 1 can send step 2 and then step 3 to another minimum), it is
  // restarted from the other step-1 candidates, and the lowest cost wins.
  Step1 s = step1Candidates(obs);
  std::array<std::vector<CameraCalibration>, 2> refined;
  for (int k = 0; k < 2; ++k) {
    CameraCalibration c;
    if (!nextRefined(obs, options, &s, k, &c))
      throw CalibError("camera " + std::to_string(k + 1) + ": no plausible intrinsics (the corners are too noisy)");
    refined[k].push_back(c);
  }
  const double step1_rms = std::max(refined[0][0].rms_px, refined[1][0].rms_px);
  CalibrationRun best;
  bool have = false;
  auto attempt = [&](const CameraCalibration& c1, const CameraCalibration& c2) {
    CalibrationRun run;
    run.initial.step1 = {c1, c2};
    try {
      handTargetStep(obs, &run.initial);
    } catch (const CalibError&) {
      if (!have) throw;  // the first candidates' error says what is missing
      return false;
    }
    run.final = optimiseSystem(obs, run.initial.params, options);
    if (!have || run.final.rms_px < best.final.rms_px) best = run;
    have = true;
    return best.final.rms_px < 1.2 * step1_rms;
  };
  if (attempt(refined[0][0], refined[1][0])) return best;
  for (;;) {
    bool more = false;
    for (int k = 0; k < 2; ++k) {
      CameraCalibration c;
      if (!nextRefined(obs, options, &s, k, &c)) continue;
      more = true;
      refined[k].push_back(c);
      for (const CameraCalibration& other : refined[1 - k])
        if (k == 0 ? attempt(c, other) : attempt(other, c)) return best;
    }
    if (!more) return best;
  }
}

Eigen::MatrixXd systemJacobian(const SystemObservations& obs, const SystemParameters& p, bool distortion) {
  const SystemProblem problem(obs, p, distortion);
  Eigen::VectorXd f(problem.residuals());
  Eigen::MatrixXd j;
  problem.evaluate(problem.initialVector(), &f, &j);
  return j;
}

Eigen::VectorXd systemParameterError(const SystemParameters& e, const SystemParameters& t, bool distortion) {
  const int nc = cameraParameterCount(distortion);
  Eigen::VectorXd d(2 * nc + 18);
  for (int k = 0; k < 2; ++k) {
    double pe[7], pt[7];
    cameraToParameters(e.cam[k], distortion, pe);
    cameraToParameters(t.cam[k], distortion, pt);
    for (int q = 0; q < nc; ++q) d(k * nc + q) = pe[q] - pt[q];
  }
  const Pose* pes[3] = {&e.T_c1_b, &e.T_c1_c2, &e.T_t_g};
  const Pose* pts[3] = {&t.T_c1_b, &t.T_c1_c2, &t.T_t_g};
  for (int q = 0; q < 3; ++q) {
    d.segment<3>(2 * nc + 6 * q) = angleAxisFromRotation(pts[q]->linear().transpose() * pes[q]->linear());
    d.segment<3>(2 * nc + 6 * q + 3) = pes[q]->translation() - pts[q]->translation();
  }
  return d;
}

}  // namespace vgfc::calib
