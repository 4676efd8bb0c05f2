// The joint optimisation (2.8) of every mode (rig.hpp) as one least-squares problem:
//   min sum_ijk w_ijk |m_ijk - project(K_k, x_ck(M_j))|^2 + (gain prior)
// over the cameras (their CameraModel's entries, or held), T_c1_c2 (two cameras) and either the
// robot chain (eye-to-hand T_c1_b, T_t_g; eye-in-hand T_c1_g, T_b_t; optionally the target's
// scale and the first-order robot pose model's gains G) or each view's target pose (camera
// modes: Zhang's maximum-likelihood refinement, and OpenCV's joint stereoCalibrate).
// Rotations R0 Exp(w), translations additive (parameters.hpp). Each view's residuals depend on
// the shared parameters and its own, so J^T J is built view by view (NormalEquationsProblem).
// The gain prior: G_jk ~ N(0, tau_j^2) weighted as 1 px of corner error per tau.
// Host / init-time code (allocates).
#pragma once

#include <string>
#include <vector>

#include "calib/least_squares.hpp"
#include "calib/parameters.hpp"
#include "calib/rig.hpp"

namespace vgfc::calib {

struct RigLayout {
  CameraModel camera;          // both cameras
  bool cameras_free = true;    // false: the intrinsics stay at the start's
  bool target_scale = false;   // robot modes: estimate the target's scale
  bool first_order = false;    // robot modes: estimate the gains of RobotPoseModel
  double gain_prior_rotation_rad = 0.05 * 3.14159265358979323846 / 180.0;
  double gain_prior_translation_m = 0.5e-3;
};

// One view's residuals and Jacobian: rows 2 per corner of every camera that saw the view (camera
// 1's first), columns the parameters they depend on (`cols`, indices into x).
struct ViewJacobian {
  std::vector<int> cols;
  Eigen::MatrixXd j;          // rows x cols.size()
  Eigen::VectorXd r;          // predicted - measured (unweighted)
  Eigen::MatrixXd j_pose;     // rows x 6: d r / d (the view's robot pose error d, flange frame)
};

class RigProblem : public NormalEquationsProblem {
 public:
  // `obs` must outlive the problem; `start` is copied.
  RigProblem(const SystemObservations& obs, const SystemParameters& start, const RigLayout& layout);

  int parameters() const override { return n_; }
  int residuals() const { return 2 * corners_ + (off_gains_ >= 0 ? 36 : 0); }
  int corners() const { return corners_; }
  double cost(const Eigen::VectorXd& x) const override;
  void normalEquations(const Eigen::VectorXd& x, Eigen::MatrixXd* a, Eigen::VectorXd* g, double* cost) const override;
  // The residuals view by view (then the gain prior's 36 rows) and their dense Jacobian: for the
  // MINPACK reference solver (DenseRigProblem) and the Cramer-Rao bound of the pose plan.
  void evaluate(const Eigen::VectorXd& x, Eigen::VectorXd* f, Eigen::MatrixXd* j) const;

  Eigen::VectorXd initialVector() const;
  SystemParameters decode(const Eigen::VectorXd& x) const;
  std::vector<std::string> names() const;
  int cameraCount() const { return ncam_per_; }  // free entries per camera (0 if held)
  const RigLayout& layout() const { return layout_; }

  ViewJacobian view(const Eigen::VectorXd& x, int i, bool with_pose_jacobian = false) const;
  double priorCost(const Eigen::VectorXd& x) const;
  // The gain prior's information (its diagonal of A; zero elsewhere).
  Eigen::VectorXd priorInformation() const;

  // Per corner observation weights (robust losses), in (view, camera, corner) order of `obs`.
  void setWeights(std::vector<double> w) { weights_ = std::move(w); }
  void clearWeights() { weights_.clear(); }

  int offsetCamera(int k) const { return k * ncam_per_; }
  int offsetStereo() const { return off_stereo_; }   // -1 without a second camera
  int offsetHandEye() const { return off_x_; }        // T_c1_b / T_c1_g; -1 in camera modes
  int offsetTarget() const { return off_z_; }         // T_t_g / T_b_t
  int offsetScale() const { return off_scale_; }      // -1 unless estimated
  int offsetGains() const { return off_gains_; }      // -1 unless estimated
  int offsetView(int i) const { return off_views_ + 6 * i; }

 private:
  const SystemObservations& obs_;
  SystemParameters p0_;
  RigLayout layout_;
  std::vector<int> free_;      // the camera entries estimated
  int ncam_per_ = 0, n_ = 0, corners_ = 0;
  int off_stereo_ = -1, off_x_ = -1, off_z_ = -1, off_scale_ = -1, off_gains_ = -1, off_views_ = -1;
  std::vector<Vec6> features_;          // z_i of each view (first-order model)
  std::vector<int> weight_base_;        // first weight index of each view
  std::vector<double> weights_;
};

// A RigProblem as a dense LeastSquaresProblem.
class DenseRigProblem : public LeastSquaresProblem {
 public:
  explicit DenseRigProblem(const RigProblem& p) : p_(p) {}
  int parameters() const override { return p_.parameters(); }
  int residuals() const override { return p_.residuals(); }
  void evaluate(const Eigen::VectorXd& x, Eigen::VectorXd* f, Eigen::MatrixXd* j) const override { p_.evaluate(x, f, j); }

 private:
  const RigProblem& p_;
};

}  // namespace vgfc::calib
