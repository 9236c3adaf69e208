#include "missions/trajectory/min_derivative.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/Dense>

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
  Eigen::MatrixXd d;  // vertex derivatives, ((M+1)K) x dims
  Eigen::MatrixXd h;  // global Hessian
};

Solved solve(const MinDerivativeProblem& p, const NormalisedSegment& seg) {
  const int k_ends = (p.degree + 1) / 2;
  const int m = static_cast<int>(p.segment_durations_s.size());
  const int n_slots = (m + 1) * k_ends;
  const int r = p.minimised_derivative;

  Eigen::MatrixXd h = Eigen::MatrixXd::Zero(n_slots, n_slots);
  for (int i = 0; i < m; ++i) {
    const double t = p.segment_durations_s[i];
    Eigen::VectorXd s(2 * k_ends);
    for (int j = 0; j < k_ends; ++j) s(j) = s(k_ends + j) = std::pow(t, j);
    const double time_factor = std::pow(t, 1 - 2 * r);
    h.block(i * k_ends, i * k_ends, 2 * k_ends, 2 * k_ends) +=
        time_factor * (s.asDiagonal() * seg.h * s.asDiagonal());
  }

  std::vector<int> free_slots;
  std::vector<int> fixed_slots;
  for (int v = 0; v <= m; ++v) {
    for (int j = 0; j < k_ends; ++j) {
      (p.fixed(v, j) ? fixed_slots : free_slots).push_back(v * k_ends + j);
    }
  }
  const int dims = static_cast<int>(p.values.cols());
  Eigen::MatrixXd d = Eigen::MatrixXd::Zero(n_slots, dims);
  for (int f : fixed_slots) d.row(f) = p.values.row(f);

  if (!free_slots.empty()) {
    const int nf = static_cast<int>(free_slots.size());
    const int nx = static_cast<int>(fixed_slots.size());
    Eigen::VectorXd w(nf);
    for (int a = 0; a < nf; ++a) {
      const double diag = h(free_slots[a], free_slots[a]);
      w(a) = diag > 0.0 ? 1.0 / std::sqrt(diag) : 1.0;
    }
    Eigen::MatrixXd h_pp(nf, nf);
    Eigen::MatrixXd h_pf(nf, nx);
    for (int a = 0; a < nf; ++a) {
      for (int b = 0; b < nf; ++b) h_pp(a, b) = w(a) * h(free_slots[a], free_slots[b]) * w(b);
      for (int b = 0; b < nx; ++b) h_pf(a, b) = w(a) * h(free_slots[a], fixed_slots[b]);
    }
    Eigen::MatrixXd d_f(nx, dims);
    for (int b = 0; b < nx; ++b) d_f.row(b) = d.row(fixed_slots[b]);
    const Eigen::MatrixXd y = h_pp.ldlt().solve(-h_pf * d_f);
    for (int a = 0; a < nf; ++a) d.row(free_slots[a]) = w(a) * y.row(a);
  }
  return {std::move(d), std::move(h)};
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
    out.cost(dim) = solved.d.col(dim).dot(solved.h * solved.d.col(dim));
    for (int i = 0; i < m; ++i) {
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

double min_derivative_cost(const MinDerivativeProblem& p) {
  check(p);
  const NormalisedSegment seg = normalised_segment(p.degree, p.minimised_derivative);
  const Solved solved = solve(p, seg);
  double cost = 0.0;
  for (int dim = 0; dim < solved.d.cols(); ++dim) {
    cost += solved.d.col(dim).dot(solved.h * solved.d.col(dim));
  }
  return cost;
}

}  // namespace kestrel::missions
