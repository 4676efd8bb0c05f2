// A fixed-size pseudo-inverse with a stated truncation and damping rule, for Jacobians that may
// be near-singular (DESIGN 6: never divide through a small singular value).
//
// The rule, on the singular values s_i of A (s_max the largest):
//   s_i <= truncation * s_max          -> dropped (the direction gets no motion);
//   s_i <  damping_start               -> s_i / (s_i^2 + l^2), l^2 = max_damping^2 (1 - (s_i / damping_start)^2)
//                                         (damped least squares with damping that fades in below
//                                          damping_start, so the inverse is continuous there);
//   otherwise                          -> 1 / s_i.
// The defaults truncate only numerically zero directions and do not damp.
#pragma once

#include <Eigen/SVD>
#include <cmath>

namespace vgfc {

struct PinvPolicy {
  double truncation = 1e-9;     // relative to the largest singular value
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

template <typename M>
PinvOf<M> pseudoInverse(const M& a, const PinvPolicy& policy = {}, PinvReport* report = nullptr) {
  using Plain = Eigen::Matrix<typename M::Scalar, M::RowsAtCompileTime, M::ColsAtCompileTime,
                              detail::storageOrder<M::RowsAtCompileTime, M::ColsAtCompileTime>(),
                              M::MaxRowsAtCompileTime, M::MaxColsAtCompileTime>;
  // Full U and V: Eigen offers thin factors only for a dynamic column count.
  Eigen::JacobiSVD<Plain> svd(a, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const auto& s = svd.singularValues();
  const double s_max = s.size() > 0 ? s(0) : 0.0;
  const double s_min = s.size() > 0 ? s(s.size() - 1) : 0.0;
  auto inv = s;  // same bounded type as s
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
  const Eigen::Index k = s.size();
  PinvOf<M> out = svd.matrixV().leftCols(k) * inv.asDiagonal() * svd.matrixU().leftCols(k).transpose();
  return out;
}

}  // namespace vgfc
