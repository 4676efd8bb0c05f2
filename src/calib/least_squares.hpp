// Dense non-linear least squares min |f(x)|^2 for the calibration (host, init time: allocates).
//
// Two ways to state a problem:
//  - LeastSquaresProblem: f and its dense Jacobian J (residuals x parameters);
//  - NormalEquationsProblem: the problem builds J^T J and J^T f itself, block by block, which
//    is how the calibration's problems with one pose per view are solved (their J is mostly
//    zeros: each view's residuals depend on the shared parameters and that view's own).
// Two solvers:
//  - kNormalEquations (default): Levenberg-Marquardt on the Jacobi-scaled normal equations
//    (A + lambda diag(A)) dx = -g, A = J^T J, g = J^T f, Cholesky (LDLT) of the n x n matrix,
//    Nielsen's damping update.
//  - kEigenMinpack (dense problems only): Eigen's unsupported LevenbergMarquardt (MINPACK's
//    lmder: trust region, column-pivoted QR of the m x n Jacobian), 1.6x the CPU time of the
//    default on step 3 of (2.8) (BM_CalibrateSystem*, docs/results/calibration.md); the
//    reference the default is tested against (same minimum).
#pragma once

#include <Eigen/Core>

namespace vgfc::calib {

class LeastSquaresProblem {
 public:
  virtual ~LeastSquaresProblem() = default;
  virtual int parameters() const = 0;
  virtual int residuals() const = 0;
  // f(x) and, if j is given, its analytic Jacobian df/dx (residuals x parameters).
  virtual void evaluate(const Eigen::VectorXd& x, Eigen::VectorXd* f, Eigen::MatrixXd* j) const = 0;
};

class NormalEquationsProblem {
 public:
  virtual ~NormalEquationsProblem() = default;
  virtual int parameters() const = 0;
  // |f(x)|^2.
  virtual double cost(const Eigen::VectorXd& x) const = 0;
  // A = J^T J, g = J^T f and |f|^2 at x.
  virtual void normalEquations(const Eigen::VectorXd& x, Eigen::MatrixXd* a, Eigen::VectorXd* g, double* cost) const = 0;
};

enum class LeastSquaresSolver { kNormalEquations, kEigenMinpack };

struct LeastSquaresOptions {
  LeastSquaresSolver solver = LeastSquaresSolver::kNormalEquations;
  int max_iterations = 100;
  double cost_tolerance = 1e-14;  // stop when the relative cost reduction is below this
  double step_tolerance = 1e-12;  // or the step below this relative to |x|
};

struct LeastSquaresReport {
  int iterations = 0;
  int evaluations = 0;
  bool converged = false;
  double cost = 0.0;  // |f|^2 at the solution
};

LeastSquaresReport solveLeastSquares(const LeastSquaresProblem& problem, Eigen::VectorXd* x,
                                     const LeastSquaresOptions& options = {});
LeastSquaresReport solveLeastSquares(const NormalEquationsProblem& problem, Eigen::VectorXd* x,
                                     const LeastSquaresOptions& options = {});

// A^{-1} for a normal matrix A = J^T J (covariance up to the factor sigma^2), by the
// eigen-decomposition of the Jacobi-scaled matrix; directions the data do not determine get 0.
Eigen::MatrixXd invertNormalMatrix(const Eigen::MatrixXd& a);
// The same from J.
Eigen::MatrixXd inverseNormalMatrix(const Eigen::MatrixXd& j);

}  // namespace vgfc::calib
