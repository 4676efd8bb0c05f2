#include "calib/model_selection.hpp"

#include <cmath>
#include <limits>

#include "calib/rig_problem.hpp"

namespace vgfc::calib {

namespace {

struct Candidate {
  RobotErrorModel model = RobotErrorModel::kExact;
  double prior_rad = 0.0;
  SystemCalibration fit;               // on all poses
  std::vector<SystemParameters> fold;  // fitted without fold f
  std::vector<double> fold_sq, fold_n;
  bool ok = true;
};

SystemOptions optionsFor(const SystemOptions& base, const Candidate& c) {
  SystemOptions o = base;
  o.robot_error = c.model;
  if (c.model == RobotErrorModel::kFirstOrder) o.first_order_prior_rad = c.prior_rad;
  return o;
}

// The candidate's fit on the poses of `sub`.
SystemParameters fitOn(const SystemObservations& sub, const SystemOptions& base, const Candidate& c) {
  const SystemOptions o = optionsFor(base, c);
  if (c.model == RobotErrorModel::kClosedForm || c.model == RobotErrorModel::kImages) {
    const InitialEstimate init = initialiseSystem(sub, o);
    if (c.model == RobotErrorModel::kClosedForm) return init.params;
    return optimiseSystem(sub, init.params, o).params;
  }
  return optimiseSystem(sub, c.fit.params, o).params;
}

// Squared prediction error of the views `test` of obs and their corner count.
void predictViews(const SystemObservations& obs, const SystemParameters& p, const std::vector<int>& test, double* sq,
                  double* n) {
  *sq = 0.0;
  *n = 0.0;
  for (int i : test)
    for (int k = 0; k < obs.cameras; ++k) {
      if (!obs.seen(k, i)) continue;
      for (std::size_t j = 0; j < obs.model.size(); ++j) {
        *sq += (predictCorner(p, obs.mode, obs.T_b_g[i], k, obs.model[j]) - obs.corners[k][i][j]).squaredNorm();
        *n += 1.0;
      }
    }
}

double holdoutRms(const Candidate& c) {
  double sq = 0.0, n = 0.0;
  for (std::size_t f = 0; f < c.fold_sq.size(); ++f) sq += c.fold_sq[f], n += c.fold_n[f];
  return n > 0 ? std::sqrt(sq / n) : std::numeric_limits<double>::infinity();
}

// The one-standard-error rule on the paired fold errors (mean squared error per corner).
int choose(const std::vector<Candidate>& cands) {
  int best = -1;
  for (std::size_t c = 0; c < cands.size(); ++c)
    if (cands[c].ok && (best < 0 || holdoutRms(cands[c]) < holdoutRms(cands[best]))) best = static_cast<int>(c);
  if (best < 0) return -1;
  const std::size_t k = cands[best].fold_sq.size();
  for (int c = 0; c < best; ++c) {
    if (!cands[c].ok) continue;
    std::vector<double> d(k);
    double mean = 0.0;
    for (std::size_t f = 0; f < k; ++f) {
      d[f] = cands[c].fold_sq[f] / cands[c].fold_n[f] - cands[best].fold_sq[f] / cands[best].fold_n[f];
      mean += d[f] / k;
    }
    double var = 0.0;
    for (double x : d) var += (x - mean) * (x - mean) / (k - 1);
    if (mean <= std::sqrt(var / k)) return c;
  }
  return best;
}

// The grouped jackknife's standard deviations of the parameters (systemParameterError's
// order, in the chart of the fit on all poses) and of the target scale.
void jackknife(const SystemObservations& obs, const SystemOptions& o, const Candidate& c, SystemSigma* sigma) {
  const int k = static_cast<int>(c.fold.size());
  std::vector<Eigen::VectorXd> d;
  Eigen::VectorXd mean;
  double scale_mean = 0.0;
  for (const SystemParameters& p : c.fold) {
    d.push_back(systemParameterError(obs, p, c.fit.params, o.camera));
    mean = mean.size() ? Eigen::VectorXd(mean + d.back() / k) : Eigen::VectorXd(d.back() / k);
    scale_mean += p.target_scale / k;
  }
  Eigen::VectorXd var = Eigen::VectorXd::Zero(mean.size());
  double scale_var = 0.0;
  for (std::size_t f = 0; f < d.size(); ++f) {
    var += (d[f] - mean).cwiseAbs2() * (k - 1.0) / k;
    scale_var += std::pow(c.fold[f].target_scale - scale_mean, 2) * (k - 1.0) / k;
  }
  const Eigen::VectorXd sd = var.cwiseSqrt();
  RigLayout l;
  l.camera = o.camera;
  const RigProblem chart(obs, c.fit.params, l);
  const std::vector<int> free = cameraFreeEntries(o.camera);
  for (int cam = 0; cam < obs.cameras; ++cam)
    for (std::size_t q = 0; q < free.size(); ++q)
      sigma->cam[cam](free[q]) = std::max(sigma->cam[cam](free[q]), sd(chart.offsetCamera(cam) + static_cast<int>(q)));
  auto pose = [&](int off, PoseSigma* ps) {
    if (off < 0) return;
    ps->rotation_rad = ps->rotation_rad.cwiseMax(sd.segment<3>(off));
    ps->translation_m = ps->translation_m.cwiseMax(sd.segment<3>(off + 3));
  };
  pose(chart.offsetStereo(), &sigma->T_c1_c2);
  pose(chart.offsetHandEye(), &sigma->hand_eye);
  pose(chart.offsetTarget(), &sigma->target);
  if (o.target_scale) sigma->target_scale = std::max(sigma->target_scale, std::sqrt(scale_var));
}

// The sigmas of `sigma` in systemParameterError's order (robot modes: no per-view poses).
Eigen::VectorXd sigmaVector(const SystemObservations& obs, const SystemParameters& p, const SystemSigma& sigma,
                            const CameraModel& model) {
  RigLayout l;
  l.camera = model;
  const RigProblem chart(obs, p, l);
  Eigen::VectorXd s = Eigen::VectorXd::Zero(chart.parameters());
  const std::vector<int> free = cameraFreeEntries(model);
  for (int cam = 0; cam < obs.cameras; ++cam)
    for (std::size_t q = 0; q < free.size(); ++q) s(chart.offsetCamera(cam) + static_cast<int>(q)) = sigma.cam[cam](free[q]);
  auto pose = [&](int off, const PoseSigma& ps) {
    if (off < 0) return;
    s.segment<3>(off) = ps.rotation_rad;
    s.segment<3>(off + 3) = ps.translation_m;
  };
  pose(chart.offsetStereo(), sigma.T_c1_c2);
  pose(chart.offsetHandEye(), sigma.hand_eye);
  pose(chart.offsetTarget(), sigma.target);
  return s;
}

}  // namespace

int HalvesCheck::worst() const {
  int w = 0;
  for (int j = 1; j < z.size(); ++j)
    if (z(j) > z(w)) w = j;
  return w;
}

HalvesCheck checkHalves(const SystemObservations& obs, const SystemOptions& options) {
  if (!hasRobot(obs.mode)) throw CalibError("the half-vs-half check needs robot poses");
  if (obs.views() < 8) throw CalibError("the half-vs-half check needs at least 8 poses, got " + std::to_string(obs.views()));
  HalvesCheck out;
  std::array<std::vector<int>, 2> idx;
  for (int i = 0; i < obs.views(); ++i) idx[i % 2].push_back(i);
  double sq = 0.0, n = 0.0;
  for (int h = 0; h < 2; ++h) {
    out.half[h] = calibrateSystem(selectViews(obs, idx[h]), options).final;
    double s, c;
    predictViews(obs, out.half[h].params, idx[1 - h], &s, &c);
    sq += s, n += c;
  }
  out.holdout_rms_px = std::sqrt(sq / n);
  out.names = systemParameterNames(obs, options.camera);
  const Eigen::VectorXd d = systemParameterError(obs, out.half[1].params, out.half[0].params, options.camera);
  const Eigen::VectorXd s0 = sigmaVector(obs, out.half[0].params, out.half[0].sigma, options.camera);
  const Eigen::VectorXd s1 = sigmaVector(obs, out.half[1].params, out.half[1].sigma, options.camera);
  out.z = Eigen::VectorXd::Zero(d.size());
  for (int j = 0; j < d.size(); ++j) {
    const double s = std::hypot(s0(j), s1(j));
    if (s > 0) out.z(j) = std::abs(d(j)) / s;
  }
  return out;
}

void chooseRobotErrorModel(const SystemObservations& obs, const SystemOptions& options, CalibrationRun* run) {
  std::vector<Candidate> cands;
  auto add = [&](RobotErrorModel m, double prior) {
    Candidate c;
    c.model = m;
    c.prior_rad = prior;
    cands.push_back(c);
  };
  if (options.robot_error == RobotErrorModel::kAuto) {
    add(RobotErrorModel::kClosedForm, 0.0);
    add(RobotErrorModel::kImages, 0.0);
    add(RobotErrorModel::kExact, 0.0);
    for (double p : kFirstOrderPriorsRad) add(RobotErrorModel::kFirstOrder, p);
  } else {
    add(options.robot_error, options.first_order_prior_rad);
  }
  // Fits on all poses.
  for (Candidate& c : cands) {
    if (c.model == RobotErrorModel::kExact) {
      c.fit = run->final;
      continue;
    }
    const SystemParameters& start = c.model == RobotErrorModel::kFirstOrder ? run->final.params : run->initial.params;
    try {
      c.fit = optimiseSystem(obs, start, optionsFor(options, c));
    } catch (const CalibError&) {
      c.ok = false;
    }
  }
  const int n = obs.views();
  const int k = std::min(options.folds, n);
  const bool folds = k >= 2 && n >= 4 && n - (n + k - 1) / k >= 3;
  if (folds) {
    for (Candidate& c : cands) {
      for (int f = 0; f < k && c.ok; ++f) {
        std::vector<int> train, test;
        for (int i = 0; i < n; ++i) (i % k == f ? test : train).push_back(i);
        try {
          const SystemParameters p = fitOn(selectViews(obs, train), options, c);
          double sq, cnt;
          predictViews(obs, p, test, &sq, &cnt);
          c.fold.push_back(p);
          c.fold_sq.push_back(sq);
          c.fold_n.push_back(cnt);
        } catch (const CalibError&) {
          c.ok = false;  // a fold without enough poses or rotation for this candidate
        }
      }
    }
  }
  int chosen = folds ? choose(cands) : -1;
  if (chosen < 0) {  // no folds (or none usable): the requested model, exact for auto
    for (std::size_t c = 0; c < cands.size(); ++c)
      if (cands[c].ok && (cands[c].model == options.robot_error ||
                          (options.robot_error == RobotErrorModel::kAuto && cands[c].model == RobotErrorModel::kExact)))
        chosen = static_cast<int>(c);
    if (chosen < 0) throw CalibError(std::string("the robot error model ") + toString(options.robot_error) + " cannot be fitted");
  }
  Candidate& c = cands[chosen];
  SystemCalibration out = c.fit;
  out.robot_error = c.model;
  out.folds = folds && c.ok ? k : 0;
  out.holdout_rms_px = folds && c.ok ? holdoutRms(c) : -1.0;
  if (c.model == RobotErrorModel::kClosedForm) out.sigma = SystemSigma{};  // no model covariance: the folds' alone
  if (out.folds > 0) jackknife(obs, options, c, &out.sigma);
  for (std::size_t q = 0; q < cands.size(); ++q)
    if (cands[q].ok && folds)
      out.candidates.push_back({cands[q].model, cands[q].prior_rad, holdoutRms(cands[q]), static_cast<int>(q) == chosen});
  run->final = out;
}

}  // namespace vgfc::calib
