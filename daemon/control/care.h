// The stabilising solution of the continuous-time algebraic Riccati equation (CARE)
//   A' P + P A - P B R^-1 B' P + Q = 0,   A - B R^-1 B' P Hurwitz,
// by the matrix sign function of the Hamiltonian (Roberts 1971; Gardiner & Laub 1986):
//   H = [A, -G; -Q, -A'],  G = B R^-1 B',  W = sign(H) by the scaled Newton iteration
//   Z <- (c Z + (c Z)^-1) / 2,  c = |det Z|^(-1/n2)  (determinant scaling),
// then P solves the overdetermined, consistent system [W12; W22 + I] P = -[W11 + I; W21].
// Unlike an eigenvector construction it is insensitive to repeated eigenvalues (the x and y
// channels of the MAV are identical). Used once, at configuration time: dynamic-size Eigen.
#pragma once

#include <Eigen/Core>

namespace kestrel::control {

struct CareResult {
  Eigen::MatrixXd P;      // symmetric, n x n
  double residual = 0.0;  // max |A'P + PA - PGP + Q| entry
  int iterations = 0;     // sign-function Newton iterations
};

// Throws std::invalid_argument for inconsistent shapes or a non-positive-definite R and
// std::runtime_error when the iteration does not converge (no stabilising solution, e.g. the
// pair (A, B) not stabilisable or eigenvalues of H on the imaginary axis).
CareResult solve_continuous_are(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                                const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R);

}  // namespace kestrel::control
