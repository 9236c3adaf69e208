// One-dimensional polynomials on a segment's local time, and the two matrices the minimum-derivative
// solver is built from (derivative basis rows and the integrated squared-derivative cost).
//
// A polynomial of degree n is p(t) = sum_{k=0..n} c_k t^k with t in seconds from the start of its
// segment (t in [0, T]). Coefficients are stored in that physical time; the solver works in the
// normalised time tau = t / T for conditioning and converts on the way out (c_k = c^_k / T^k).
#pragma once

#include <Eigen/Core>

namespace kestrel::missions {

// k! / (k - j)!: the factor d^j/dt^j t^k = falling_factorial(k, j) t^(k-j); 0 when j > k.
double falling_factorial(int k, int j);

// Row vector r with r * c = d^j p / dt^j (t) for coefficient vectors c of size n_coefficients.
Eigen::RowVectorXd derivative_basis_row(int n_coefficients, int derivative, double t);

// Hessian Q of the cost J = int_0^T (d^r p / dt^r)^2 dt = c^T Q c (physical coefficients):
// Q_ab = f_a f_b T^(a+b-2r+1) / (a+b-2r+1) for a, b >= r, with f_a = a!/(a-r)!; 0 otherwise.
// Richter, Bry, Roy, "Polynomial trajectory planning for aggressive quadrotor flight in dense
// indoor environments", ISRR 2013, eq. (2)-(3).
Eigen::MatrixXd derivative_cost_hessian(int n_coefficients, int derivative, double duration_s);

class Polynomial {
 public:
  Polynomial() = default;
  explicit Polynomial(Eigen::VectorXd coefficients) : coefficients_(std::move(coefficients)) {}

  // d^derivative p / dt^derivative at t (seconds from the segment start); Horner's scheme.
  double evaluate(double t_s, int derivative = 0) const;
  // int_0^T (d^r p / dt^r)^2 dt.
  double derivative_cost(int derivative, double duration_s) const;

  int degree() const { return static_cast<int>(coefficients_.size()) - 1; }
  const Eigen::VectorXd& coefficients() const { return coefficients_; }

  // A constant polynomial of the given degree (all higher coefficients zero).
  static Polynomial constant(double value, int degree);

 private:
  Eigen::VectorXd coefficients_;
};

}  // namespace kestrel::missions
