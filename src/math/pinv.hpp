// A fixed-size pseudo-inverse with a stated truncation and damping rule, for Jacobians that may
// be near-singular (DESIGN 6: never divide through a small singular value).
//
// The rule, on the singular values s_i of A (s_max the largest):
//   s_i <= truncation * s_max          -> dropped (the direction gets no motion);
//   s_i <  damping_start               -> s_i / (s_i^2 + l^2), l^2 = max_damping^2 (1 - (s_i / damping_start)^2)
//                                         (damped least squares with damping that fades in below
//                                          damping_start, so the inverse is continuous there);
//   otherwise                          -> 1 / s_i.
// Singular values are resolved down to kMinTruncation * s_max (see the Gram-matrix path below),
// so a truncation below it is raised to it. The defaults truncate only numerically zero
// directions and do not damp.
#pragma once

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>

namespace vgfc {

constexpr double kMinTruncation = 1e-7;

struct PinvPolicy {
  double truncation = kMinTruncation;  // relative to the largest singular value
  double damping_start = 0.0;   // absolute singular value below which damping fades in
  double max_damping = 0.0;     // the damping l at s = 0
};

struct PinvReport {
  double sigma_max = 0.0;
  double sigma_min = 0.0;       // the smallest singular value of A (before truncation)
  double condition = 0.0;       // sigma_max / sigma_min (infinity when sigma_min = 0)
  int rank = 0;                 // singular values kept
  bool damped = false;          // some singular value was damped
};

namespace detail {
template <int Rows, int Cols>
constexpr int storageOrder() {
  return (Rows == 1 && Cols != 1) ? Eigen::RowMajor : Eigen::ColMajor;
}
}  // namespace detail

// The transposed-shape matrix type of M, with the same compile-time maximum sizes (so a
// bounded-dynamic M gives a bounded-dynamic result and nothing allocates).
template <typename M>
using PinvOf = Eigen::Matrix<typename M::Scalar, M::ColsAtCompileTime, M::RowsAtCompileTime,
                             detail::storageOrder<M::ColsAtCompileTime, M::RowsAtCompileTime>(),
                             M::MaxColsAtCompileTime, M::MaxRowsAtCompileTime>;

namespace detail {
// Applies the rule above to singular values s (descending); returns the inverted ones.
template <typename S>
S invertSingularValues(const S& s, const PinvPolicy& policy, PinvReport* report) {
  const double s_max = s.size() > 0 ? s(0) : 0.0;
  const double s_min = s.size() > 0 ? s(s.size() - 1) : 0.0;
  S inv = s;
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
}  // namespace detail

namespace detail {
// pinv(A) from the symmetric eigen-decomposition of a Gram matrix G = V S^2 V^T, G = A^T A
// (tall A: pinv = V diag(s+_i / s_i) V^T A^T) or G = A A^T (wide A: pinv = A^T U diag(s+_i / s_i)
// U^T). An SVD of A costs four times as much and, for Eigen's bounded-dynamic types, many times
// the compile time; the Gram matrix resolves singular values down to about sqrt(eps) s_max,
// hence kMinTruncation.
template <typename G, typename Gram>
G gramCore(const Gram& g, const PinvPolicy& policy, PinvReport* report) {
  const Eigen::SelfAdjointEigenSolver<G> es(g);
  const Eigen::Index n = g.rows();
  using Vec = Eigen::Matrix<double, G::RowsAtCompileTime, 1, Eigen::ColMajor, G::MaxRowsAtCompileTime, 1>;
  Vec s(n);  // descending
  for (Eigen::Index i = 0; i < n; ++i) s(i) = std::sqrt(std::max(es.eigenvalues()(n - 1 - i), 0.0));
  PinvPolicy p = policy;
  p.truncation = std::max(p.truncation, kMinTruncation);
  const Vec inv = invertSingularValues(s, p, report);
  Vec scale(n);  // ascending, as the eigenvectors
  for (Eigen::Index i = 0; i < n; ++i) scale(n - 1 - i) = inv(i) > 0.0 ? inv(i) / s(i) : 0.0;
  G core = es.eigenvectors() * scale.asDiagonal() * es.eigenvectors().transpose();
  return core;
}
}  // namespace detail

template <typename M>
PinvOf<M> pseudoInverse(const M& a, const PinvPolicy& policy = {}, PinvReport* report = nullptr) {
  constexpr int kCols = M::ColsAtCompileTime;
  if constexpr (kCols != Eigen::Dynamic) {
    // Every Jacobian here has a fixed column count: the Gram matrix is at most kCols square.
    if (a.rows() >= kCols) {
      using Square = Eigen::Matrix<double, kCols, kCols>;
      const Square g = a.transpose() * a;
      PinvOf<M> out = detail::gramCore<Square>(g, policy, report) * a.transpose();
      return out;
    }
    using Small = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor, kCols, kCols>;
    const Small g = a * a.transpose();
    PinvOf<M> out = a.transpose() * detail::gramCore<Small>(g, policy, report);
    return out;
  } else {
    // A dynamic column count: an SVD of A itself, bounded-dynamic in both sizes (never
    // allocates for bounded types) so that Eigen allows the thin factors.
    using Plain = Eigen::Matrix<typename M::Scalar, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor,
                                M::MaxRowsAtCompileTime, M::MaxColsAtCompileTime>;
    const Eigen::JacobiSVD<Plain> svd(a, Eigen::ComputeThinU | Eigen::ComputeThinV);
    PinvPolicy p = policy;
    p.truncation = std::max(p.truncation, kMinTruncation);
    const auto inv = detail::invertSingularValues(svd.singularValues(), p, report);
    PinvOf<M> out = svd.matrixV() * inv.asDiagonal() * svd.matrixU().transpose();
    return out;
  }
}

}  // namespace vgfc
