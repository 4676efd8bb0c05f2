// A fixed-size pseudo-inverse with a stated truncation and damping rule, for Jacobians that may
// be near-singular (docs/architecture.md, Numerics: never divide through a small singular value).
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

#include <Eigen/Core>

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
// A Gram matrix (A^T A or A A^T) of a Jacobian with at most kMaxPinvCols columns: bounded, so
// one compiled eigen-solver (pinv.cpp) serves every shape and nothing allocates.
constexpr int kMaxPinvCols = 6;
using Gram = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor, kMaxPinvCols, kMaxPinvCols>;

// pinv(A) from the symmetric eigen-decomposition of its Gram matrix G = V S^2 V^T: returns the
// core V diag(s+_i / s_i) V^T, so that pinv = core A^T for G = A^T A (tall A) and
// pinv = A^T core for G = A A^T (wide A), s+_i the rule above applied to s_i. An SVD of A costs
// four times as much at run time and, for Eigen's bounded-dynamic types, minutes of compile
// time per instance; the Gram matrix resolves singular values down to about sqrt(eps) s_max,
// hence kMinTruncation.
Gram gramCore(const Gram& g, const PinvPolicy& policy, PinvReport* report);
// The same for a fixed N x N Gram matrix (N = 2, 3, 4, 6: instantiated in pinv.cpp), the shape
// of a tall Jacobian's A^T A: a fixed-size eigen-solver, three to four times faster per call
// than the bounded-dynamic one, and the same numbers to rounding (tests/unit/test_math).
template <int N>
Eigen::Matrix<double, N, N> gramCoreFixed(const Eigen::Matrix<double, N, N>& g, const PinvPolicy& policy,
                                          PinvReport* report);
}  // namespace detail

// pinv(A) for A with a fixed number of columns (at most 6: the servo's Jacobians) and fixed or
// bounded-dynamic rows. Products are coefficient-wise (lazyProduct): these matrices are small,
// and Eigen's blocked kernels cost compile time for nothing here.
template <typename M>
PinvOf<M> pseudoInverse(const M& a, const PinvPolicy& policy = {}, PinvReport* report = nullptr) {
  constexpr int kCols = M::ColsAtCompileTime;
  static_assert(kCols != Eigen::Dynamic && kCols <= detail::kMaxPinvCols,
                "pseudoInverse: a fixed column count of at most 6");
  constexpr bool kMayBeWide = M::RowsAtCompileTime == Eigen::Dynamic || M::RowsAtCompileTime < kCols;
  if constexpr (kMayBeWide) {
    if (a.rows() < kCols) {
      const detail::Gram g = a.lazyProduct(a.transpose());
      PinvOf<M> out = a.transpose().lazyProduct(detail::gramCore(g, policy, report));
      return out;
    }
  }
  const Eigen::Matrix<double, kCols, kCols> g = a.transpose().lazyProduct(a);
  const Eigen::Matrix<double, kCols, kCols> core = detail::gramCoreFixed<kCols>(g, policy, report);
  PinvOf<M> out = core.lazyProduct(a.transpose());
  return out;
}

}  // namespace vgfc
