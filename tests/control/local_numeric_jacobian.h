// A tiny central-difference Jacobian for the control tests.
// NOTE: common/math/numeric_jacobian.h (the project's shared helper, STYLE.md #13) was not yet
// committed when these tests were written; switch to math::numeric_jacobian / check_jacobian
// once kestrel_math is in the tree.
#pragma once

#include <algorithm>
#include <cmath>

#include <Eigen/Core>

namespace kestrel::control::testing {

// J = d f / d x by central differences, f: R^n -> R^m (fixed-size Eigen vectors).
template <int M, int N, class F>
Eigen::Matrix<double, M, N> numeric_jacobian(const F& f, const Eigen::Matrix<double, N, 1>& x,
                                             double step = 1e-6) {
  Eigen::Matrix<double, M, N> J;
  for (int i = 0; i < N; ++i) {
    Eigen::Matrix<double, N, 1> up = x, down = x;
    up[i] += step;
    down[i] -= step;
    J.col(i) = (f(up) - f(down)) / (2.0 * step);
  }
  return J;
}

// max over entries of |a - n| / max(1, |n|).
template <class A, class B>
double jacobian_error(const Eigen::MatrixBase<A>& analytic, const Eigen::MatrixBase<B>& numeric) {
  double e = 0.0;
  for (Eigen::Index j = 0; j < analytic.cols(); ++j) {
    for (Eigen::Index i = 0; i < analytic.rows(); ++i) {
      e = std::max(e, std::abs(analytic(i, j) - numeric(i, j)) /
                          std::max(1.0, std::abs(numeric(i, j))));
    }
  }
  return e;
}

}  // namespace kestrel::control::testing
