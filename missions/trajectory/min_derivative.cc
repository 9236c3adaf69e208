#include "missions/trajectory/min_derivative.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/Dense>
#include <Eigen/Sparse>

namespace kestrel::missions {
namespace {

// The map from normalised coefficients to the end derivatives (in tau) and its inverse, and
// H^ = A^-T Q^ A^-1: the cost Hessian of one unit-duration segment in end-derivative space.
struct NormalisedSegment {
  Eigen::MatrixXd a_inverse;
  Eigen::MatrixXd h;
};

NormalisedSegment normalised_segment(int degree, int r) {
  const int n = degree + 1;
  const int k_ends = n / 2;
  Eigen::MatrixXd a(n, n);
  for (int j = 0; j < k_ends; ++j) {
    a.row(j) = derivative_basis_row(n, j, 0.0);
    a.row(k_ends + j) = derivative_basis_row(n, j, 1.0);
  }
  NormalisedSegment s;
  s.a_inverse = a.fullPivLu().inverse();
  const Eigen::MatrixXd q = derivative_cost_hessian(n, r, 1.0);
  s.h = s.a_inverse.transpose() * q * s.a_inverse;
  s.h = 0.5 * (s.h + s.h.transpose());
  return s;
}

void check(const MinDerivativeProblem& p) {
  if (p.degree < 1 || p.degree % 2 == 0) {
    throw std::invalid_argument("min-derivative problem: degree must be odd and >= 1, got " +
                                std::to_string(p.degree));
  }
  const int k_ends = (p.degree + 1) / 2;
  if (p.minimised_derivative < 1 || p.minimised_derivative > k_ends) {
    throw std::invalid_argument("min-derivative problem: minimised_derivative must be in 1.." +
                                std::to_string(k_ends) + ", got " +
                                std::to_string(p.minimised_derivative));
  }
  const int m = static_cast<int>(p.segment_durations_s.size());
  if (m < 1) throw std::invalid_argument("min-derivative problem: no segments");
  for (int i = 0; i < m; ++i) {
    const double t = p.segment_durations_s[i];
    if (!std::isfinite(t) || t <= 0.0) {
      throw std::invalid_argument("min-derivative problem: segment_durations_s[" + std::to_string(i) +
                                  "] must be finite and > 0, got " + std::to_string(t));
    }
  }
  if (p.fixed.rows() != m + 1 || p.fixed.cols() != k_ends) {
    throw std::invalid_argument("min-derivative problem: fixed must be (segments+1) x " +
                                std::to_string(k_ends));
  }
  if (p.values.rows() != (m + 1) * k_ends || p.values.cols() < 1) {
    throw std::invalid_argument("min-derivative problem: values must have (segments+1)*K rows");
  }
  for (int j = 0; j < k_ends; ++j) {
    if (!p.fixed(0, j)) {
      throw std::invalid_argument(
          "min-derivative problem: every derivative of the first vertex must be fixed");
    }
  }
  for (int v = 0; v <= m; ++v) {
    for (int j = 0; j < k_ends; ++j) {
      if (p.fixed(v, j) && !p.values.row(v * k_ends + j).allFinite()) {
        throw std::invalid_argument("min-derivative problem: fixed value of derivative " +
                                    std::to_string(j) + " at vertex " + std::to_string(v) +
                                    " is not finite");
      }
    }
  }
}

struct Solved {
  Eigen::MatrixXd d;                   // vertex derivatives, ((M+1)K) x dims
  std::vector<Eigen::MatrixXd> block;  // per segment: H_i on the slots of vertices i, i+1
};

// H_PP is block-tridiagonal (segments couple neighbouring vertices only): it is assembled sparse
// and factorised with a sparse LDLT, so long missions (thousands of segments) stay cheap.
Solved solve(const MinDerivativeProblem& p, const NormalisedSegment& seg) {
  const int k_ends = (p.degree + 1) / 2;
  const int m = static_cast<int>(p.segment_durations_s.size());
  const int n_slots = (m + 1) * k_ends;
  const int r = p.minimised_derivative;
  const int dims = static_cast<int>(p.values.cols());

  Solved out;
  out.block.reserve(m);
  for (int i = 0; i < m; ++i) {
    const double t = p.segment_durations_s[i];
    Eigen::VectorXd s(2 * k_ends);
    for (int j = 0; j < k_ends; ++j) s(j) = s(k_ends + j) = std::pow(t, j);
    out.block.push_back(std::pow(t, 1 - 2 * r) * (s.asDiagonal() * seg.h * s.asDiagonal()));
  }

  // Slot -> index among the free (>= 0) or fixed (-1 - index) slots.
  std::vector<int> index(n_slots);
  int nf = 0;
  int nx = 0;
  for (int v = 0; v <= m; ++v) {
    for (int j = 0; j < k_ends; ++j) index[v * k_ends + j] = p.fixed(v, j) ? -1 - nx++ : nf++;
  }
  out.d = Eigen::MatrixXd::Zero(n_slots, dims);
  for (int slot = 0; slot < n_slots; ++slot) {
    if (index[slot] < 0) out.d.row(slot) = p.values.row(slot);
  }
  if (nf == 0) return out;

  Eigen::VectorXd diag = Eigen::VectorXd::Zero(nf);
  for (int i = 0; i < m; ++i) {
    for (int a = 0; a < 2 * k_ends; ++a) {
      const int fa = index[i * k_ends + a];
      if (fa >= 0) diag(fa) += out.block[i](a, a);
    }
  }
  Eigen::VectorXd w(nf);
  for (int a = 0; a < nf; ++a) w(a) = diag(a) > 0.0 ? 1.0 / std::sqrt(diag(a)) : 1.0;

  std::vector<Eigen::Triplet<double>> triplets;
  triplets.reserve(static_cast<size_t>(m) * 4 * k_ends * k_ends);
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(nf, dims);
  for (int i = 0; i < m; ++i) {
    for (int a = 0; a < 2 * k_ends; ++a) {
      const int fa = index[i * k_ends + a];
      if (fa < 0) continue;
      for (int b = 0; b < 2 * k_ends; ++b) {
        const int slot_b = i * k_ends + b;
        const int fb = index[slot_b];
        const double h = out.block[i](a, b);
        if (fb >= 0) {
          triplets.emplace_back(fa, fb, w(fa) * h * w(fb));
        } else {
          rhs.row(fa) -= w(fa) * h * out.d.row(slot_b);
        }
      }
    }
  }
  Eigen::SparseMatrix<double> h_pp(nf, nf);
  h_pp.setFromTriplets(triplets.begin(), triplets.end());
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(h_pp);
  if (ldlt.info() != Eigen::Success) {
    throw std::invalid_argument("min-derivative problem: the cost Hessian is not positive definite");
  }
  const Eigen::MatrixXd y = ldlt.solve(rhs);
  for (int slot = 0; slot < n_slots; ++slot) {
    if (index[slot] >= 0) out.d.row(slot) = w(index[slot]) * y.row(index[slot]);
  }
  return out;
}

double segment_cost(const Solved& solved, int i, int k_ends) {
  double cost = 0.0;
  for (int dim = 0; dim < solved.d.cols(); ++dim) {
    const Eigen::VectorXd d = solved.d.col(dim).segment(i * k_ends, 2 * k_ends);
    cost += d.dot(solved.block[i] * d);
  }
  return cost;
}

}  // namespace

MinDerivativeSolution solve_min_derivative(const MinDerivativeProblem& p) {
  check(p);
  const NormalisedSegment seg = normalised_segment(p.degree, p.minimised_derivative);
  const Solved solved = solve(p, seg);
  const int k_ends = (p.degree + 1) / 2;
  const int m = static_cast<int>(p.segment_durations_s.size());
  const int dims = static_cast<int>(p.values.cols());

  MinDerivativeSolution out;
  out.vertex_derivatives = solved.d;
  out.cost.resize(dims);
  out.segments.assign(dims, {});
  for (int dim = 0; dim < dims; ++dim) {
    out.cost(dim) = 0.0;
    for (int i = 0; i < m; ++i) {
      const Eigen::VectorXd d = solved.d.col(dim).segment(i * k_ends, 2 * k_ends);
      out.cost(dim) += d.dot(solved.block[i] * d);
      const double t = p.segment_durations_s[i];
      Eigen::VectorXd ends = solved.d.col(dim).segment(i * k_ends, 2 * k_ends);
      for (int j = 0; j < k_ends; ++j) {
        const double tj = std::pow(t, j);
        ends(j) *= tj;
        ends(k_ends + j) *= tj;
      }
      Eigen::VectorXd c = seg.a_inverse * ends;  // normalised coefficients
      for (int k = 0; k < c.size(); ++k) c(k) /= std::pow(t, k);
      out.segments[dim].emplace_back(std::move(c));
    }
  }
  return out;
}

double min_derivative_cost(const MinDerivativeProblem& p, std::vector<double>* d_cost_d_durations) {
  check(p);
  const NormalisedSegment seg = normalised_segment(p.degree, p.minimised_derivative);
  const Solved solved = solve(p, seg);
  const int k_ends = (p.degree + 1) / 2;
  const int m = static_cast<int>(p.segment_durations_s.size());
  double cost = 0.0;
  for (int i = 0; i < m; ++i) cost += segment_cost(solved, i, k_ends);
  if (d_cost_d_durations != nullptr) {
    // Envelope theorem: at the optimum dJ/dD_P = 0, so dJ/dT_i = d_i^T (dH_i/dT_i) d_i with the
    // vertex derivatives held. H_i(a, b) = T^e(a,b) H^(a, b) with e = 1 - 2r + j_a + j_b (j: the
    // derivative order of a slot), so dH_i/dT_i (a, b) = e(a,b) / T_i * H_i(a, b).
    d_cost_d_durations->assign(m, 0.0);
    const int r = p.minimised_derivative;
    for (int i = 0; i < m; ++i) {
      const double t = p.segment_durations_s[i];
      Eigen::MatrixXd dh = solved.block[i];
      for (int a = 0; a < 2 * k_ends; ++a) {
        for (int b = 0; b < 2 * k_ends; ++b) {
          dh(a, b) *= static_cast<double>(1 - 2 * r + a % k_ends + b % k_ends) / t;
        }
      }
      for (int dim = 0; dim < solved.d.cols(); ++dim) {
        const Eigen::VectorXd d = solved.d.col(dim).segment(i * k_ends, 2 * k_ends);
        (*d_cost_d_durations)[i] += d.dot(dh * d);
      }
    }
  }
  return cost;
}

}  // namespace kestrel::missions
