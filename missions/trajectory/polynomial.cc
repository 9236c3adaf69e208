#include "missions/trajectory/polynomial.h"

#include <cmath>

namespace kestrel::missions {

double falling_factorial(int k, int j) {
  if (j > k) return 0.0;
  double f = 1.0;
  for (int i = 0; i < j; ++i) f *= static_cast<double>(k - i);
  return f;
}

Eigen::RowVectorXd derivative_basis_row(int n_coefficients, int derivative, double t) {
  Eigen::RowVectorXd row = Eigen::RowVectorXd::Zero(n_coefficients);
  for (int k = derivative; k < n_coefficients; ++k) {
    row(k) = falling_factorial(k, derivative) * std::pow(t, k - derivative);
  }
  return row;
}

Eigen::MatrixXd derivative_cost_hessian(int n_coefficients, int derivative, double duration_s) {
  Eigen::MatrixXd q = Eigen::MatrixXd::Zero(n_coefficients, n_coefficients);
  for (int a = derivative; a < n_coefficients; ++a) {
    for (int b = derivative; b < n_coefficients; ++b) {
      const int power = a + b - 2 * derivative + 1;
      q(a, b) = falling_factorial(a, derivative) * falling_factorial(b, derivative) *
                std::pow(duration_s, power) / power;
    }
  }
  return q;
}

double Polynomial::evaluate(double t_s, int derivative) const {
  const int n = static_cast<int>(coefficients_.size());
  double value = 0.0;
  for (int k = n - 1; k >= derivative; --k) {
    value = value * t_s + falling_factorial(k, derivative) * coefficients_(k);
  }
  return value;
}

double Polynomial::derivative_cost(int derivative, double duration_s) const {
  const int n = static_cast<int>(coefficients_.size());
  return coefficients_.dot(derivative_cost_hessian(n, derivative, duration_s) * coefficients_);
}

Polynomial Polynomial::constant(double value, int degree) {
  Eigen::VectorXd c = Eigen::VectorXd::Zero(degree + 1);
  c(0) = value;
  return Polynomial(std::move(c));
}

}  // namespace kestrel::missions
