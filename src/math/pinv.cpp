#include "math/pinv.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

namespace vgfc::detail {
namespace {

using Values = Eigen::Matrix<double, Eigen::Dynamic, 1, Eigen::ColMajor, kMaxPinvCols, 1>;

// Applies the rule of pinv.hpp to singular values s (descending); returns the inverted ones.
Values invertSingularValues(const Values& s, const PinvPolicy& policy, PinvReport* report) {
  const double s_max = s.size() > 0 ? s(0) : 0.0;
  const double s_min = s.size() > 0 ? s(s.size() - 1) : 0.0;
  Values inv = s;
  int rank = 0;
  bool damped = false;
  for (Eigen::Index i = 0; i < s.size(); ++i) {
    const double si = s(i);
    if (!(si > policy.truncation * s_max) || si <= 0.0) {
      inv(i) = 0.0;
      continue;
    }
    ++rank;
    if (si < policy.damping_start && policy.max_damping > 0.0) {
      const double q = si / policy.damping_start;
      const double l2 = policy.max_damping * policy.max_damping * (1.0 - q * q);
      inv(i) = si / (si * si + l2);
      damped = true;
    } else {
      inv(i) = 1.0 / si;
    }
  }
  if (report != nullptr) {
    report->sigma_max = s_max;
    report->sigma_min = s_min;
    report->condition = s_min > 0.0 ? s_max / s_min : HUGE_VAL;
    report->rank = rank;
    report->damped = damped;
  }
  return inv;
}

}  // namespace

template <int N>
Eigen::Matrix<double, N, N> gramCoreFixed(const Eigen::Matrix<double, N, N>& g, const PinvPolicy& policy,
                                          PinvReport* report) {
  using Square = Eigen::Matrix<double, N, N>;
  // The singular values first (the eigenvalues alone: about half the work of the vectors).
  Eigen::SelfAdjointEigenSolver<Square> es(g, Eigen::EigenvaluesOnly);
  Values s(N);  // descending: the eigenvalues come ascending
  for (int i = 0; i < N; ++i) s(i) = std::sqrt(std::max(es.eigenvalues()(N - 1 - i), 0.0));
  PinvPolicy p = policy;
  p.truncation = std::max(p.truncation, kMinTruncation);
  PinvReport rep;
  const Values inv = invertSingularValues(s, p, &rep);
  if (report != nullptr) *report = rep;
  // Every singular value kept and none damped: the core V S^-2 V^T is G^-1, by Cholesky. Only
  // while G is well conditioned (s_max / s_min <= kCloseFormCondition, G's condition the square),
  // where both ways agree to rounding; otherwise, and for the rule's other cases, the vectors.
  constexpr double kCloseFormCondition = 1e4;
  if (rep.rank == N && !rep.damped && rep.condition <= kCloseFormCondition) {
    const Eigen::LLT<Square> llt(g);
    if (llt.info() == Eigen::Success) {
      Square core = llt.solve(Square::Identity());
      return core;
    }
  }
  es.compute(g);
  Eigen::Matrix<double, N, 1> scale;  // ascending, as the eigenvectors
  for (int i = 0; i < N; ++i) scale(N - 1 - i) = inv(i) > 0.0 ? inv(i) / s(i) : 0.0;
  Square core = (es.eigenvectors() * scale.asDiagonal()).lazyProduct(es.eigenvectors().transpose());
  return core;
}

template Eigen::Matrix<double, 1, 1> gramCoreFixed<1>(const Eigen::Matrix<double, 1, 1>&, const PinvPolicy&, PinvReport*);
template Eigen::Matrix<double, 2, 2> gramCoreFixed<2>(const Eigen::Matrix<double, 2, 2>&, const PinvPolicy&, PinvReport*);
template Eigen::Matrix<double, 3, 3> gramCoreFixed<3>(const Eigen::Matrix<double, 3, 3>&, const PinvPolicy&, PinvReport*);
template Eigen::Matrix<double, 4, 4> gramCoreFixed<4>(const Eigen::Matrix<double, 4, 4>&, const PinvPolicy&, PinvReport*);
template Eigen::Matrix<double, 5, 5> gramCoreFixed<5>(const Eigen::Matrix<double, 5, 5>&, const PinvPolicy&, PinvReport*);
template Eigen::Matrix<double, 6, 6> gramCoreFixed<6>(const Eigen::Matrix<double, 6, 6>&, const PinvPolicy&, PinvReport*);

Gram gramCore(const Gram& g, const PinvPolicy& policy, PinvReport* report) {
  const Eigen::SelfAdjointEigenSolver<Gram> es(g);
  const Eigen::Index n = g.rows();
  Values s(n);  // descending: the eigenvalues come ascending
  for (Eigen::Index i = 0; i < n; ++i) s(i) = std::sqrt(std::max(es.eigenvalues()(n - 1 - i), 0.0));
  PinvPolicy p = policy;
  p.truncation = std::max(p.truncation, kMinTruncation);
  const Values inv = invertSingularValues(s, p, report);
  Values scale(n);  // ascending, as the eigenvectors
  for (Eigen::Index i = 0; i < n; ++i) scale(n - 1 - i) = inv(i) > 0.0 ? inv(i) / s(i) : 0.0;
  Gram core = (es.eigenvectors() * scale.asDiagonal()).lazyProduct(es.eigenvectors().transpose());
  return core;
}

}  // namespace vgfc::detail
