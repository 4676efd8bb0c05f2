// Dense non-linear least squares min |f(x)|^2 for the calibration (host, init time: allocates).
//
// Two solvers behind one call:
//  - kNormalEquations (default): Levenberg-Marquardt on the Jacobi-scaled normal equations
//    (J^T J + lambda diag(J^T J)) dx = -J^T f, Cholesky (LDLT) of the small n x n matrix,
//    Nielsen's damping update. One pass over the residuals builds f, J^T J and J^T f.
//  - kEigenMinpack: Eigen's unsupported LevenbergMarquardt (MINPACK's lmder: trust region,
//    column-pivoted QR of the m x n Jacobian). Its lmpar copies the m x n factor on every
//    inner iteration: on step 3 of (2.8) (1536 x 28) it takes 1.6x the CPU time of the default
//    (BM_CalibrateSystem*, docs/results/calibration.md), more on the wider per-camera problems.
//    It stays available as the reference the default is tested against (same minimum).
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

// (J^T J)^{-1} (covariance up to the factor sigma^2), by the eigen-decomposition of the
// Jacobi-scaled normal matrix; directions the data do not determine get zero.
Eigen::MatrixXd inverseNormalMatrix(const Eigen::MatrixXd& j);

}  // namespace vgfc::calib
