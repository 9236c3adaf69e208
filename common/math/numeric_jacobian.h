// The project's ONE helper for numeric-differentiation checks of hand-derived Jacobians
// (../shared/STYLE.md #13; in the spirit of basalt-headers' test_jacobian and Ceres'
// GradientChecker). Header-only, no test framework inside: libraries may include it too.
//
// Central differences, column i of J:
//   J e_i = [ f(x (+) h e_i) (-) f(x)  -  f(x (+) -h e_i) (-) f(x) ] / (2 h),
// truncation error O(h^2 f'''), rounding error O(eps |f| / h); h = 1e-6 gives ~1e-9 for
// well-scaled functions. For vector spaces (+) and (-) are + and -; for rotations they are the
// right-perturbation maps of so3.h (q (+) d = q Exp(d), a (-) b = Log(b^-1 a)), the same
// convention as the analytic Jacobians in so3.h/se3.h.
//
// Use, R^n -> R^m:
//   const auto J_num = math::numeric_jacobian([&](const Vec3& v) { return f(v); }, x);
// Use, with a manifold argument or result (tangent dimension of the argument as template arg):
//   const auto J_num = math::numeric_jacobian_manifold<3>(
//       [&](const Quat& q) { return rotate(q, p); }, q, math::so3_plus, math::euclidean_minus);
// Then compare (in a test):
//   const auto check = math::check_jacobian(J_analytic, J_num, 1e-6);
//   EXPECT_TRUE(check.ok) << check.message;
#pragma once

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>
#include <type_traits>

#include <Eigen/Core>

#include "common/math/se3.h"
#include "common/math/so3.h"

namespace kestrel::math {

inline constexpr double kNumericJacobianStep = 1e-6;

// Ready-made (+)/(-) for the argument and result types of the project.
inline constexpr auto euclidean_plus = [](const auto& x, const auto& d) { return (x + d).eval(); };
inline constexpr auto euclidean_minus = [](const auto& y, const auto& y0) {
  return (y - y0).eval();
};
inline constexpr auto so3_plus = [](const Quat& q, const Vec3& d) { return boxplus(q, d); };
inline constexpr auto so3_minus = [](const Quat& a, const Quat& b) { return boxminus(a, b); };
inline constexpr auto se3_plus = [](const Transform& T, const Vec6& d) { return boxplus(T, d); };
inline constexpr auto se3_minus = [](const Transform& A, const Transform& B) {
  return boxminus(A, B);
};

namespace detail {
// A scalar result is treated as a 1-vector.
template <class Y>
auto as_vector(const Y& y) {
  if constexpr (std::is_arithmetic_v<Y>) {
    return Eigen::Matrix<double, 1, 1>(static_cast<double>(y));
  } else {
    return y.eval();
  }
}
}  // namespace detail

// d f(x (+) delta) (-) f(x) / d delta for an argument with an N-dimensional tangent space.
//   f: X -> Y;  plus(X, Eigen::Matrix<double, N, 1>) -> X;  minus(Y, Y) -> Eigen vector (or a
//   scalar). Returns an M x N matrix (M fixed when minus returns a fixed-size vector).
template <int N, class F, class X, class Plus, class Minus>
auto numeric_jacobian_manifold(const F& f, const X& x, const Plus& plus, const Minus& minus,
                               double step = kNumericJacobianStep) {
  using Tangent = Eigen::Matrix<double, N, 1>;
  const auto y0 = f(x);
  using Dy = decltype(detail::as_vector(minus(y0, y0)));
  constexpr int M = Dy::RowsAtCompileTime;
  const Eigen::Index m = detail::as_vector(minus(y0, y0)).rows();
  Eigen::Matrix<double, M, N> J(m, N);
  for (int i = 0; i < N; ++i) {
    Tangent d = Tangent::Zero();
    d[i] = step;
    const Dy up = detail::as_vector(minus(f(plus(x, d)), y0));
    const Dy down = detail::as_vector(minus(f(plus(x, (-d).eval())), y0));
    J.col(i) = (up - down) / (2.0 * step);
  }
  return J;
}

// d f / d x for f: R^n -> R^m, x a (fixed- or dynamic-size) Eigen vector, f returning an Eigen
// vector or a scalar.
template <class F, class X>
auto numeric_jacobian(const F& f, const X& x_in, double step = kNumericJacobianStep) {
  const auto x = x_in.eval();
  using Xv = std::decay_t<decltype(x)>;
  const auto y0 = detail::as_vector(f(x));
  using Yv = std::decay_t<decltype(y0)>;
  Eigen::Matrix<double, Yv::RowsAtCompileTime, Xv::RowsAtCompileTime> J(y0.rows(), x.rows());
  for (Eigen::Index i = 0; i < x.rows(); ++i) {
    Xv up = x;
    Xv down = x;
    up[i] += step;
    down[i] -= step;
    J.col(i) = (detail::as_vector(f(up)) - detail::as_vector(f(down))) / (2.0 * step);
  }
  return J;
}

// The result of comparing an analytic Jacobian with a numeric one.
struct JacobianCheck {
  bool ok = false;
  double max_error = 0.0;  // max over entries of |a - n| / max(1, |n|)
  Eigen::Index row = 0;    // where max_error occurs
  Eigen::Index col = 0;
  std::string message;  // empty when ok; else the worst entry and both matrices
};

// Entry-wise mixed absolute/relative comparison: |a - n| <= tol * max(1, |n|).
template <class A, class B>
JacobianCheck check_jacobian(const Eigen::MatrixBase<A>& analytic,
                             const Eigen::MatrixBase<B>& numeric, double tol = 1e-6) {
  JacobianCheck c;
  std::ostringstream out;
  if (analytic.rows() != numeric.rows() || analytic.cols() != numeric.cols()) {
    out << "shape mismatch: analytic " << analytic.rows() << "x" << analytic.cols() << ", numeric "
        << numeric.rows() << "x" << numeric.cols();
    c.message = out.str();
    return c;
  }
  bool finite = true;
  for (Eigen::Index j = 0; j < analytic.cols(); ++j) {
    for (Eigen::Index i = 0; i < analytic.rows(); ++i) {
      const double a = analytic(i, j);
      const double n = numeric(i, j);
      if (!std::isfinite(a) || !std::isfinite(n)) finite = false;
      const double e = std::abs(a - n) / std::max(1.0, std::abs(n));
      if (e > c.max_error || !std::isfinite(e)) {
        c.max_error = std::isfinite(e) ? e : INFINITY;
        c.row = i;
        c.col = j;
      }
    }
  }
  c.ok = finite && c.max_error <= tol;
  if (!c.ok) {
    const Eigen::IOFormat fmt(Eigen::FullPrecision, 0, ", ", "\n", "  [", "]");
    out << "Jacobian mismatch: max error " << c.max_error << " > tol " << tol << " at (" << c.row
        << ", " << c.col << "): analytic " << analytic(c.row, c.col) << ", numeric "
        << numeric(c.row, c.col) << (finite ? "" : " (non-finite entries)") << "\nanalytic:\n"
        << analytic.format(fmt) << "\nnumeric:\n"
        << numeric.format(fmt);
    c.message = out.str();
  }
  return c;
}

}  // namespace kestrel::math
