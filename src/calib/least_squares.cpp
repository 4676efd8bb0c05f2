#include "calib/least_squares.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>
#include <unsupported/Eigen/LevenbergMarquardt>

namespace vgfc::calib {

namespace {

struct MinpackFunctor : Eigen::DenseFunctor<double> {
  explicit MinpackFunctor(const LeastSquaresProblem& p)
      : Eigen::DenseFunctor<double>(p.parameters(), p.residuals()), problem(p) {}
  int operator()(const Eigen::VectorXd& x, Eigen::VectorXd& f) const {
    problem.evaluate(x, &f, nullptr);
    return f.allFinite() ? 0 : -1;
  }
  int df(const Eigen::VectorXd& x, Eigen::MatrixXd& j) const {
    Eigen::VectorXd f(values());
    problem.evaluate(x, &f, &j);
    return j.allFinite() ? 0 : -1;
  }
  const LeastSquaresProblem& problem;
};

LeastSquaresReport solveMinpack(const LeastSquaresProblem& problem, Eigen::VectorXd* x, const LeastSquaresOptions& o) {
  MinpackFunctor functor(problem);
  Eigen::LevenbergMarquardt<MinpackFunctor> lm(functor);
  lm.setMaxfev(o.max_iterations * 4);
  lm.setFtol(o.cost_tolerance);
  lm.setXtol(o.step_tolerance);
  const auto status = lm.minimize(*x);
  LeastSquaresReport rep;
  rep.iterations = static_cast<int>(lm.iterations());
  rep.evaluations = static_cast<int>(lm.nfev());
  using S = Eigen::LevenbergMarquardtSpace::Status;
  rep.converged = status >= S::RelativeReductionTooSmall && status != S::TooManyFunctionEvaluation &&
                  status != S::UserAsked;
  return rep;
}

// A dense problem as normal equations: one pass over J.
class DenseNormalEquations : public NormalEquationsProblem {
 public:
  explicit DenseNormalEquations(const LeastSquaresProblem& p) : p_(p), f_(p.residuals()) {}
  int parameters() const override { return p_.parameters(); }
  double cost(const Eigen::VectorXd& x) const override {
    p_.evaluate(x, &f_, nullptr);
    return f_.squaredNorm();
  }
  void normalEquations(const Eigen::VectorXd& x, Eigen::MatrixXd* a, Eigen::VectorXd* g, double* cost) const override {
    p_.evaluate(x, &f_, &j_);
    a->noalias() = j_.transpose() * j_;
    g->noalias() = j_.transpose() * f_;
    *cost = f_.squaredNorm();
  }

 private:
  const LeastSquaresProblem& p_;
  mutable Eigen::VectorXd f_;
  mutable Eigen::MatrixXd j_;
};

}  // namespace

LeastSquaresReport solveLeastSquares(const NormalEquationsProblem& problem, Eigen::VectorXd* x,
                                     const LeastSquaresOptions& o) {
  const int n = problem.parameters();
  Eigen::MatrixXd a(n, n);
  Eigen::VectorXd g(n);
  LeastSquaresReport rep;
  double cost = 0.0;
  problem.normalEquations(*x, &a, &g, &cost);
  rep.evaluations = 1;
  rep.cost = cost;
  if (!std::isfinite(cost)) return rep;
  double lambda = 1e-4, nu = 2.0;
  for (rep.iterations = 0; rep.iterations < o.max_iterations;) {
    // Jacobi scaling: s_i = 1/sqrt(A_ii), so the damped system is well conditioned.
    const Eigen::VectorXd s = a.diagonal().cwiseMax(1e-300).cwiseSqrt().cwiseInverse();
    Eigen::MatrixXd as = s.asDiagonal() * a * s.asDiagonal();
    as.diagonal().array() += lambda;
    const Eigen::VectorXd dx = s.asDiagonal() * as.ldlt().solve(-(s.asDiagonal() * g));
    const Eigen::VectorXd x_trial = *x + dx;
    const double cost_trial = problem.cost(x_trial);
    ++rep.evaluations;
    // Predicted reduction of the linear model: -(2 g^T dx + dx^T A dx).
    const double predicted = -(2.0 * g.dot(dx) + dx.dot(a * dx));
    if (std::isfinite(cost_trial) && cost_trial < cost) {
      const double rho = (cost - cost_trial) / std::max(predicted, 1e-300);
      const double reduction = (cost - cost_trial) / std::max(cost, 1e-300);
      *x = x_trial;
      cost = cost_trial;
      ++rep.iterations;
      lambda *= std::max(1.0 / 3.0, 1.0 - std::pow(2.0 * rho - 1.0, 3));
      nu = 2.0;
      if (reduction < o.cost_tolerance || dx.norm() < o.step_tolerance * (x->norm() + o.step_tolerance)) {
        rep.converged = true;
        break;
      }
      problem.normalEquations(*x, &a, &g, &cost);
      ++rep.evaluations;
    } else {
      if (dx.norm() < o.step_tolerance * (x->norm() + o.step_tolerance) || lambda > 1e16) {
        rep.converged = true;  // no step lowers the cost: a minimum to working precision
        break;
      }
      lambda *= nu;
      nu *= 2.0;
    }
  }
  rep.cost = cost;
  return rep;
}

LeastSquaresReport solveLeastSquares(const LeastSquaresProblem& problem, Eigen::VectorXd* x,
                                     const LeastSquaresOptions& options) {
  if (options.solver == LeastSquaresSolver::kEigenMinpack) {
    LeastSquaresReport rep = solveMinpack(problem, x, options);
    Eigen::VectorXd f(problem.residuals());
    problem.evaluate(*x, &f, nullptr);
    rep.cost = f.squaredNorm();
    return rep;
  }
  return solveLeastSquares(DenseNormalEquations(problem), x, options);
}

Eigen::MatrixXd invertNormalMatrix(const Eigen::MatrixXd& a) {
  const Eigen::VectorXd s = a.diagonal().cwiseMax(1e-300).cwiseSqrt().cwiseInverse();
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(s.asDiagonal() * a * s.asDiagonal());
  const Eigen::VectorXd& ev = es.eigenvalues();
  Eigen::VectorXd inv = Eigen::VectorXd::Zero(ev.size());
  for (int i = 0; i < ev.size(); ++i)
    if (ev(i) > 1e-14 * ev(ev.size() - 1)) inv(i) = 1.0 / ev(i);
  return s.asDiagonal() * es.eigenvectors() * inv.asDiagonal() * es.eigenvectors().transpose() * s.asDiagonal();
}

Eigen::MatrixXd inverseNormalMatrix(const Eigen::MatrixXd& j) { return invertNormalMatrix(j.transpose() * j); }

}  // namespace vgfc::calib
