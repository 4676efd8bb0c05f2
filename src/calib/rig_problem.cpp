#include "calib/rig_problem.hpp"

#include <cmath>

#include "math/pose.hpp"
#include "math/rotation.hpp"

namespace vgfc::calib {

namespace {

// x = R0 Exp(w) p + t at the parameters (w, t): the rotation and d x / d w.
struct ForwardPose {
  Mat3 r;
  Vec3 t;
  Mat3 jr;
};

ForwardPose forwardPose(const Pose& p0, const Eigen::VectorXd& x, int o) {
  const Vec3 w = x.segment<3>(o);
  return {p0.linear() * rotationFromAngleAxis(w), x.segment<3>(o + 3), rightJacobianSO3(w)};
}

const char* const kPoseComponents[6] = {".wx", ".wy", ".wz", ".tx", ".ty", ".tz"};

}  // namespace

RigProblem::RigProblem(const SystemObservations& obs, const SystemParameters& start, const RigLayout& layout)
    : obs_(obs), p0_(start), layout_(layout), free_(cameraFreeEntries(layout.camera)) {
  ncam_per_ = layout.cameras_free ? static_cast<int>(free_.size()) : 0;
  int o = obs.cameras * ncam_per_;
  const bool robot = hasRobot(obs.mode);
  if (robot) {
    off_x_ = o;
    o += 6;
  }
  if (obs.cameras == 2) {
    off_stereo_ = o;
    o += 6;
  }
  if (robot) {
    off_z_ = o;
    o += 6;
    if (layout.target_scale) off_scale_ = o++;
    if (layout.first_order) {
      off_gains_ = o;
      o += 36;
      if (!p0_.robot.first_order) {
        const Mat6 g = p0_.robot.gains;
        p0_.robot = robotPoseFrame(obs.T_b_g);
        p0_.robot.gains = g;
        p0_.robot.first_order = true;
      }
    }
  } else {
    off_views_ = o;
    o += 6 * obs.views();
  }
  n_ = o;
  if (robot)
    for (const Pose& p : obs.T_b_g) features_.push_back(p0_.robot.features(p));
  int w = 0;
  for (int i = 0; i < obs.views(); ++i) {
    weight_base_.push_back(w);
    for (int k = 0; k < obs.cameras; ++k)
      if (obs.seen(k, i)) w += static_cast<int>(obs.model.size());
  }
  corners_ = w;
}

Eigen::VectorXd RigProblem::initialVector() const {
  Eigen::VectorXd x = Eigen::VectorXd::Zero(n_);
  for (int k = 0; k < obs_.cameras && ncam_per_ > 0; ++k) cameraToParameters(p0_.cam[k], layout_.camera, x.data() + offsetCamera(k));
  if (off_stereo_ >= 0) x.segment<3>(off_stereo_ + 3) = p0_.T_c1_c2.translation();
  const bool in_hand = obs_.mode == RigMode::kEyeInHand;
  if (off_x_ >= 0) x.segment<3>(off_x_ + 3) = (in_hand ? p0_.T_c1_g : p0_.T_c1_b).translation();
  if (off_z_ >= 0) x.segment<3>(off_z_ + 3) = (in_hand ? p0_.T_b_t : p0_.T_t_g).translation();
  if (off_scale_ >= 0) x(off_scale_) = p0_.target_scale;
  if (off_gains_ >= 0)
    for (int r = 0; r < 6; ++r)
      for (int c = 0; c < 6; ++c) x(off_gains_ + 6 * r + c) = p0_.robot.gains(r, c);
  for (int i = 0; off_views_ >= 0 && i < obs_.views(); ++i) x.segment<3>(offsetView(i) + 3) = p0_.T_c1_t[i].translation();
  return x;
}

SystemParameters RigProblem::decode(const Eigen::VectorXd& x) const {
  SystemParameters p = p0_;
  for (int k = 0; k < obs_.cameras && ncam_per_ > 0; ++k)
    p.cam[k] = cameraFromParameters(x.data() + offsetCamera(k), layout_.camera, p0_.cam[k]);
  auto pose = [&](const Pose& base, int o) {
    const ForwardPose f = forwardPose(base, x, o);
    return makePose(f.r, f.t);
  };
  if (off_stereo_ >= 0) p.T_c1_c2 = pose(p0_.T_c1_c2, off_stereo_);
  const bool in_hand = obs_.mode == RigMode::kEyeInHand;
  if (off_x_ >= 0) (in_hand ? p.T_c1_g : p.T_c1_b) = pose(in_hand ? p0_.T_c1_g : p0_.T_c1_b, off_x_);
  if (off_z_ >= 0) (in_hand ? p.T_b_t : p.T_t_g) = pose(in_hand ? p0_.T_b_t : p0_.T_t_g, off_z_);
  if (off_scale_ >= 0) p.target_scale = x(off_scale_);
  if (off_gains_ >= 0)
    for (int r = 0; r < 6; ++r)
      for (int c = 0; c < 6; ++c) p.robot.gains(r, c) = x(off_gains_ + 6 * r + c);
  for (int i = 0; off_views_ >= 0 && i < obs_.views(); ++i) p.T_c1_t[i] = pose(p0_.T_c1_t[i], offsetView(i));
  return p;
}

std::vector<std::string> RigProblem::names() const {
  std::vector<std::string> n(n_);
  for (int k = 0; k < obs_.cameras && ncam_per_ > 0; ++k)
    for (int q = 0; q < ncam_per_; ++q) n[offsetCamera(k) + q] = std::string(kCameraEntryNames[free_[q]]) + (k == 0 ? "1" : "2");
  auto pose = [&](const char* name, int o) {
    for (int c = 0; c < 6; ++c) n[o + c] = std::string(name) + kPoseComponents[c];
  };
  const bool in_hand = obs_.mode == RigMode::kEyeInHand;
  if (off_x_ >= 0) pose(in_hand ? "T_c1_g" : "T_c1_b", off_x_);
  if (off_stereo_ >= 0) pose("T_c1_c2", off_stereo_);
  if (off_z_ >= 0) pose(in_hand ? "T_b_t" : "T_t_g", off_z_);
  if (off_scale_ >= 0) n[off_scale_] = "target_scale";
  for (int q = 0; off_gains_ >= 0 && q < 36; ++q) n[off_gains_ + q] = "G" + std::to_string(q / 6) + std::to_string(q % 6);
  for (int i = 0; off_views_ >= 0 && i < obs_.views(); ++i) pose(("view" + std::to_string(i)).c_str(), offsetView(i));
  return n;
}

ViewJacobian RigProblem::view(const Eigen::VectorXd& x, int i, bool with_pose_jacobian) const {
  ViewJacobian v;
  const int m = static_cast<int>(obs_.model.size());
  // Columns: camera 1, camera 2, T_c1_c2, then the chain (X, Z, scale, gains) or the view pose.
  struct Segment {
    int global, local, size;
  };
  std::vector<Segment> seg;
  int local = 0;
  auto add = [&](int global, int size) {
    if (global < 0 || size == 0) return -1;
    seg.push_back({global, local, size});
    local += size;
    return local - size;
  };
  const bool seen2 = obs_.cameras == 2 && obs_.seen(1, i);
  const int l_cam1 = obs_.seen(0, i) ? add(offsetCamera(0), ncam_per_) : -1;
  const int l_cam2 = seen2 ? add(offsetCamera(1), ncam_per_) : -1;
  const int l_stereo = seen2 ? add(off_stereo_, 6) : -1;
  const int l_x = add(off_x_, 6), l_z = add(off_z_, 6), l_scale = add(off_scale_, 1), l_gains = add(off_gains_, 36);
  const int l_view = off_views_ >= 0 ? add(offsetView(i), 6) : -1;
  for (const Segment& s : seg)
    for (int c = 0; c < s.size; ++c) v.cols.push_back(s.global + c);
  int rows = 0;
  for (int k = 0; k < obs_.cameras; ++k) rows += obs_.seen(k, i) ? 2 * m : 0;
  v.j.setZero(rows, local);
  v.r.resize(rows);
  if (with_pose_jacobian) v.j_pose.setZero(rows, 6);

  const SystemParameters p = decode(x);
  const bool robot = hasRobot(obs_.mode), in_hand = obs_.mode == RigMode::kEyeInHand;
  // The chain x1 = X F_i(Z(s M)), F_i the corrected robot pose (eye-to-hand) or its inverse.
  ForwardPose fx{}, fz{}, fv{}, fs{};
  Mat3 r_f = Mat3::Identity(), r_d = Mat3::Identity(), jr_d = Mat3::Identity();
  Vec3 t_f = Vec3::Zero();
  Pose T_b_g = Pose::Identity();
  Vec6 d = Vec6::Zero();
  if (robot) {
    fx = forwardPose(in_hand ? p0_.T_c1_g : p0_.T_c1_b, x, off_x_);
    fz = forwardPose(in_hand ? p0_.T_b_t : p0_.T_t_g, x, off_z_);
    T_b_g = obs_.T_b_g[i];
    if (off_gains_ >= 0 || p.robot.first_order) d = p.robot.gains * (off_gains_ >= 0 ? features_[i] : p.robot.features(T_b_g));
    r_d = rotationFromAngleAxis(d.head<3>());
    jr_d = rightJacobianSO3(d.head<3>());
    const Pose corrected = T_b_g * poseIncrement(d);
    const Pose f = in_hand ? Pose(corrected.inverse()) : corrected;
    r_f = f.linear();
    t_f = f.translation();
  } else {
    fv = forwardPose(p0_.T_c1_t[i], x, offsetView(i));
  }
  if (off_stereo_ >= 0) fs = forwardPose(p0_.T_c1_c2, x, off_stereo_);
  const double scale = p.target_scale;
  const Vec3 zero = Vec3::Zero();
  (void)zero;

  int row = 0;
  for (int k = 0; k < obs_.cameras; ++k) {
    if (!obs_.seen(k, i)) continue;
    const Camera& cam = p.cam[k];
    const ViewCorners& uv = obs_.corners[k][i];
    const int l_cam = k == 0 ? l_cam1 : l_cam2;
    for (int jm = 0; jm < m; ++jm, row += 2) {
      const Vec3 sm = scale * obs_.model[jm];
      Vec3 z = Vec3::Zero(), y = Vec3::Zero(), x1;
      if (robot) {
        z = in_hand ? Vec3(fz.r * sm + fz.t) : Vec3(fz.r.transpose() * (sm - fz.t));  // T_b_t M or T_t_g^{-1} M
        y = r_f * z + t_f;
        x1 = fx.r * y + fx.t;
      } else {
        x1 = fv.r * sm + fv.t;
      }
      const Vec3 xk = k == 0 ? x1 : Vec3(fs.r.transpose() * (x1 - fs.t));
      v.r.segment<2>(row) = project(cam, xk) - uv[jm];
      const Mat23 pj = projectionJacobian(cam, xk);
      const Mat23 pd = k == 0 ? pj : Mat23(pj * fs.r.transpose());  // d uv / d x1
      if (l_cam >= 0) {
        const Eigen::Matrix<double, 2, kCameraEntries> ij = intrinsicJacobian(cam, xk);
        for (int q = 0; q < ncam_per_; ++q) v.j.block<2, 1>(row, l_cam + q) = ij.col(free_[q]);
      }
      if (k == 1) {
        v.j.block<2, 3>(row, l_stereo) = pj * skew(xk) * fs.jr;
        v.j.block<2, 3>(row, l_stereo + 3) = -pj * fs.r.transpose();
      }
      if (!robot) {
        v.j.block<2, 3>(row, l_view) = -pd * fv.r * skew(sm) * fv.jr;
        v.j.block<2, 3>(row, l_view + 3) = pd;
        continue;
      }
      v.j.block<2, 3>(row, l_x) = -pd * fx.r * skew(y) * fx.jr;
      v.j.block<2, 3>(row, l_x + 3) = pd;
      const Mat23 py = pd * fx.r;            // d uv / d y
      const Mat23 pz = py * r_f;             // d uv / d z
      if (in_hand) {  // z = R_Z s M + t_Z
        v.j.block<2, 3>(row, l_z) = -pz * fz.r * skew(sm) * fz.jr;
        v.j.block<2, 3>(row, l_z + 3) = pz;
        if (l_scale >= 0) v.j.block<2, 1>(row, l_scale) = pz * (fz.r * obs_.model[jm]);
      } else {        // z = R_Z^T (s M - t_Z)
        v.j.block<2, 3>(row, l_z) = pz * skew(z) * fz.jr;
        v.j.block<2, 3>(row, l_z + 3) = -pz * fz.r.transpose();
        if (l_scale >= 0) v.j.block<2, 1>(row, l_scale) = pz * (fz.r.transpose() * obs_.model[jm]);
      }
      if (l_gains < 0 && !with_pose_jacobian) continue;
      // d y / d d (the pose error in the flange frame).
      Eigen::Matrix<double, 3, 6> dy;
      if (in_hand) {  // y = R_d^T (T_g_b z - d_t)
        dy.leftCols<3>() = skew(y) * jr_d;
        dy.rightCols<3>() = -r_d.transpose();
      } else {        // y = R_bg (R_d z + d_t) + t_bg
        dy.leftCols<3>() = -T_b_g.linear() * r_d * skew(z) * jr_d;
        dy.rightCols<3>() = T_b_g.linear();
      }
      const Mat26 pdd = py * dy;
      if (with_pose_jacobian) v.j_pose.block<2, 6>(row, 0) = pdd;
      if (l_gains >= 0)
        for (int a = 0; a < 6; ++a)
          for (int b = 0; b < 6; ++b) v.j.block<2, 1>(row, l_gains + 6 * a + b) = pdd.col(a) * features_[i](b);
    }
  }
  return v;
}

double RigProblem::priorCost(const Eigen::VectorXd& x) const {
  if (off_gains_ < 0) return 0.0;
  double c = 0.0;
  for (int a = 0; a < 6; ++a) {
    const double tau = a < 3 ? layout_.gain_prior_rotation_rad : layout_.gain_prior_translation_m;
    for (int b = 0; b < 6; ++b) c += std::pow(x(off_gains_ + 6 * a + b) / tau, 2);
  }
  return c;
}

Eigen::VectorXd RigProblem::priorInformation() const {
  Eigen::VectorXd p = Eigen::VectorXd::Zero(n_);
  for (int q = 0; off_gains_ >= 0 && q < 36; ++q)
    p(off_gains_ + q) = 1.0 / std::pow(q < 18 ? layout_.gain_prior_rotation_rad : layout_.gain_prior_translation_m, 2);
  return p;
}

double RigProblem::cost(const Eigen::VectorXd& x) const {
  // The residuals alone (no Jacobian): the chain as in view(), through predictCorner.
  const SystemParameters p = decode(x);
  double c = 0.0;
  const int m = static_cast<int>(obs_.model.size());
  for (int i = 0; i < obs_.views(); ++i) {
    int w = weight_base_[i];
    const Pose T_c1_t = p.targetInCamera1(obs_, i);
    for (int k = 0; k < obs_.cameras; ++k) {
      if (!obs_.seen(k, i)) continue;
      const Pose T_ck_t = p.cameraFromCamera1(k) * T_c1_t;
      for (int jm = 0; jm < m; ++jm, ++w) {
        const double e2 = (project(p.cam[k], T_ck_t * (p.target_scale * obs_.model[jm])) - obs_.corners[k][i][jm]).squaredNorm();
        c += weights_.empty() ? e2 : weights_[w] * e2;
      }
    }
  }
  return c + priorCost(x);
}

void RigProblem::normalEquations(const Eigen::VectorXd& x, Eigen::MatrixXd* a, Eigen::VectorXd* g, double* cost) const {
  a->setZero(n_, n_);
  g->setZero(n_);
  double c = 0.0;
  for (int i = 0; i < obs_.views(); ++i) {
    ViewJacobian v = view(x, i);
    if (v.r.size() == 0) continue;
    if (!weights_.empty()) {
      for (int q = 0; q < v.r.size() / 2; ++q) {
        const double sw = std::sqrt(weights_[weight_base_[i] + q]);
        v.r.segment<2>(2 * q) *= sw;
        v.j.middleRows<2>(2 * q) *= sw;
      }
    }
    const Eigen::MatrixXd jtj = v.j.transpose() * v.j;
    const Eigen::VectorXd jtr = v.j.transpose() * v.r;
    const int nc = static_cast<int>(v.cols.size());
    for (int p = 0; p < nc; ++p) {
      (*g)(v.cols[p]) += jtr(p);
      for (int q = 0; q < nc; ++q) (*a)(v.cols[p], v.cols[q]) += jtj(p, q);
    }
    c += v.r.squaredNorm();
  }
  if (off_gains_ >= 0)
    for (int r = 0; r < 6; ++r) {
      const double tau = r < 3 ? layout_.gain_prior_rotation_rad : layout_.gain_prior_translation_m;
      for (int q = 0; q < 6; ++q) {
        const int o = off_gains_ + 6 * r + q;
        (*a)(o, o) += 1.0 / (tau * tau);
        (*g)(o) += x(o) / (tau * tau);
      }
    }
  *cost = c + priorCost(x);
}

void RigProblem::evaluate(const Eigen::VectorXd& x, Eigen::VectorXd* f, Eigen::MatrixXd* j) const {
  f->resize(residuals());
  if (j) j->setZero(residuals(), n_);
  int row = 0;
  for (int i = 0; i < obs_.views(); ++i) {
    ViewJacobian v = view(x, i);
    for (int q = 0; q < v.r.size() / 2; ++q) {
      const double sw = weights_.empty() ? 1.0 : std::sqrt(weights_[weight_base_[i] + q]);
      f->segment<2>(row + 2 * q) = sw * v.r.segment<2>(2 * q);
      if (j)
        for (std::size_t c = 0; c < v.cols.size(); ++c) j->block<2, 1>(row + 2 * q, v.cols[c]) = sw * v.j.block<2, 1>(2 * q, c);
    }
    row += static_cast<int>(v.r.size());
  }
  if (off_gains_ >= 0)
    for (int q = 0; q < 36; ++q, ++row) {
      const double tau = q < 18 ? layout_.gain_prior_rotation_rad : layout_.gain_prior_translation_m;
      (*f)(row) = x(off_gains_ + q) / tau;
      if (j) (*j)(row, off_gains_ + q) = 1.0 / tau;
    }
}

}  // namespace vgfc::calib
