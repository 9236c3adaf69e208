// Unconstrained minimum-derivative polynomial splines in closed form (one solve, several dimensions).
//
// Richter, Bry, Roy 2013, Sec. 3: each segment i of duration T_i is a polynomial of odd degree N
// whose K = (N+1)/2 end derivatives d_i = [p(0), p'(0), ..., p^(K-1)(0), p(T_i), ..., p^(K-1)(T_i)]
// determine its coefficients through the invertible map c_i = A_i^-1 d_i. Adjacent segments share
// their vertex's derivative values, so the spline is C^(K-1) by construction; the unknowns are the
// vertex derivative values D (K per vertex), split into fixed (D_F, given: positions, rest states,
// optional velocities...) and free (D_P). With the cost J = sum_i c_i^T Q_i c_i of the squared r-th
// derivative (polynomial.h), J = D^T H D with H = sum_i (A_i^-T Q_i A_i^-1 placed on the slots of
// vertices i and i+1), and the optimum is the closed form
//     D_P* = -H_PP^-1 H_PF D_F                       (Richter et al. eq. (8)-(9)).
// This is the derivative-mapping formulation with the selection matrix C realised by indexing.
//
// Conditioning: A_i and Q_i are built once in normalised time tau = t/T (A^ and Q^) and scaled:
// d/dt = (1/T) d/dtau gives A_i^-1 = A^-1 S_i with S_i = diag(T^j) and Q_i = T^(1-2r) Q^; H_PP
// is solved with symmetric Jacobi scaling and a sparse LDLT factorisation (it is block-
// tridiagonal). H_PP is positive definite when
// every derivative 0..K-1 of the first vertex is fixed (a zero-cost perturbation would be a
// polynomial of degree < r that vanishes with all its derivatives at the start, i.e. zero).
#pragma once

#include <vector>

#include <Eigen/Core>

#include "missions/trajectory/polynomial.h"

namespace kestrel::missions {

struct MinDerivativeProblem {
  int degree = 9;                // N, odd
  int minimised_derivative = 4;  // r, 1 <= r <= K = (N+1)/2 (4: snap, 3: jerk)
  std::vector<double> segment_durations_s;  // M > 0 entries, each > 0
  // fixed(v, j): derivative j at vertex v is given. (M+1) x K; the same for every dimension.
  Eigen::Array<bool, Eigen::Dynamic, Eigen::Dynamic> fixed;
  // values(v*K + j, dim): the given value of derivative j at vertex v (ignored where not fixed).
  Eigen::MatrixXd values;
};

struct MinDerivativeSolution {
  // segments[dim][i]: the polynomial of segment i in dimension dim (physical local time).
  std::vector<std::vector<Polynomial>> segments;
  Eigen::VectorXd cost;                // per dimension, J = int (d^r p / dt^r)^2 dt over all segments
  Eigen::MatrixXd vertex_derivatives;  // ((M+1)*K) x dims: D after the solve
};

// Throws std::invalid_argument with a message naming the bad field when the problem is malformed.
MinDerivativeSolution solve_min_derivative(const MinDerivativeProblem& problem);

// The total cost only (sum over dimensions), for time refinement; same checks as above. With
// d_cost_d_durations, also dJ/dT_i for every segment (analytic, by the envelope theorem: see the
// implementation; checked against central differences in tests/missions).
double min_derivative_cost(const MinDerivativeProblem& problem,
                           std::vector<double>* d_cost_d_durations = nullptr);

}  // namespace kestrel::missions
