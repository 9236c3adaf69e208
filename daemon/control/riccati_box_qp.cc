#include "daemon/control/riccati_box_qp.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace kestrel::control {
namespace {

constexpr double kArmijoSigma = 1e-4;
constexpr int kMaxBacktracks = 40;
constexpr double kBindingBand = 1e-6;  // eps_0 of the eps-binding set, in input units

RiccatiBoxQp::Vu clamp(const RiccatiBoxQp::Vu& z, const RiccatiBoxQp::Stage& s) {
  return z.cwiseMax(s.lower).cwiseMin(s.upper);
}

}  // namespace

RiccatiBoxQp::RiccatiBoxQp(int horizon_steps) : horizon_(horizon_steps) {
  if (horizon_steps < 1) {
    throw std::invalid_argument("RiccatiBoxQp: horizon must be >= 1 step, got " +
                                std::to_string(horizon_steps));
  }
  const auto n = static_cast<std::size_t>(horizon_steps);
  stages_.resize(n);
  du_.assign(n, Vu::Zero());
  du_trial_.assign(n, Vu::Zero());
  grad_.assign(n, Vu::Zero());
  dir_.assign(n, Vu::Zero());
  dx_.assign(n + 1, Vx::Zero());
  dx_trial_.assign(n + 1, Vx::Zero());
  costate_.assign(n + 1, Vx::Zero());
  binding_.assign(n, Mask::Constant(false));
  factorized_binding_.assign(n, Mask::Constant(false));
  K_.assign(n, Kx::Zero());
  llt_.resize(n);
  hessian_diagonal_.assign(n, Vu::Ones());
}

double RiccatiBoxQp::rollout(const std::vector<Vu>& z, std::vector<Vx>* dx_out) const {
  auto& dx = *dx_out;
  dx[0].setZero();
  double phi = 0.0;
  for (int k = 0; k < horizon_; ++k) {
    const Stage& s = stages_[k];
    const Vx& x = dx[k];
    const Vu& u = z[k];
    phi += 0.5 * x.dot(state_weight.cwiseProduct(x)) + s.q.dot(x) +
           0.5 * u.dot(input_weight.cwiseProduct(u)) + s.r.dot(u);
    dx[k + 1].noalias() = s.A * x;
    dx[k + 1].noalias() += s.B * u;
  }
  const Vx& xN = dx[horizon_];
  phi += 0.5 * xN.dot(terminal_weight * xN) + terminal_gradient.dot(xN);
  return phi;
}

void RiccatiBoxQp::gradient(const std::vector<Vu>& z, const std::vector<Vx>& dx,
                            std::vector<Vu>* g_out) {
  auto& g = *g_out;
  Vx lambda = terminal_weight * dx[horizon_] + terminal_gradient;
  for (int k = horizon_ - 1; k >= 0; --k) {
    const Stage& s = stages_[k];
    g[k] = input_weight.cwiseProduct(z[k]) + s.r;
    g[k].noalias() += s.B.transpose() * lambda;
    if (k > 0) {
      Vx next = state_weight.cwiseProduct(dx[k]) + s.q;
      next.noalias() += s.A.transpose() * lambda;
      lambda = next;
    }
  }
}

bool RiccatiBoxQp::factorize() {
  Mx P = terminal_weight;
  for (int k = horizon_ - 1; k >= 0; --k) {
    const Stage& s = stages_[k];
    Eigen::Matrix<double, kInputDim, kControlledStateDim> BtP;
    BtP.noalias() = s.B.transpose() * P;
    Mu H;
    H.noalias() = BtP * s.B;
    H.diagonal() += input_weight;
    Kx Hux;
    Hux.noalias() = BtP * s.A;
    hessian_diagonal_[k] = H.diagonal();
    for (int i = 0; i < kInputDim; ++i) {
      if (binding_[k][i]) {
        H.row(i).setZero();
        H.col(i).setZero();
        H(i, i) = 1.0;
        Hux.row(i).setZero();
      }
    }
    llt_[k].compute(H);
    if (llt_[k].info() != Eigen::Success) return false;
    K_[k] = -llt_[k].solve(Hux);
    if (k > 0) {
      Mx AtP;
      AtP.noalias() = s.A.transpose() * P;
      Mx P_next;
      P_next.noalias() = AtP * s.A;
      P_next.noalias() += Hux.transpose() * K_[k];
      P_next.diagonal() += state_weight;
      P = 0.5 * (P_next + P_next.transpose());
    }
  }
  factorized_binding_ = binding_;
  have_factorization_ = true;
  return true;
}

void RiccatiBoxQp::newton_direction(const std::vector<Vu>& g) {
  // Backward: s_k = gradient-form linear terms of the QP in the step, masked.
  // Reuse costate_ for s and dir_ for the feed-forward parts kff_k.
  Vx s = terminal_weight * dx_[horizon_] + terminal_gradient;
  for (int k = horizon_ - 1; k >= 0; --k) {
    const Stage& st = stages_[k];
    Vu h = input_weight.cwiseProduct(du_[k]) + st.r;
    h.noalias() += st.B.transpose() * s;
    for (int i = 0; i < kInputDim; ++i) {
      if (binding_[k][i]) h[i] = 0.0;
    }
    dir_[k] = -llt_[k].solve(h);
    if (k > 0) {
      Vx next = state_weight.cwiseProduct(dx_[k]) + st.q;
      next.noalias() += st.A.transpose() * s;
      next.noalias() += K_[k].transpose() * h;
      s = next;
    }
  }
  // Forward: d_k = K_k ddx_k + kff_k, binding components a scaled gradient step.
  Vx ddx = Vx::Zero();
  for (int k = 0; k < horizon_; ++k) {
    const Stage& st = stages_[k];
    if (k > 0) dir_[k].noalias() += K_[k] * ddx;
    Vx next;
    next.noalias() = st.A * ddx;
    next.noalias() += st.B * dir_[k];
    ddx = next;
    for (int i = 0; i < kInputDim; ++i) {
      if (binding_[k][i]) dir_[k][i] = -g[k][i] / hessian_diagonal_[k][i];
    }
  }
}

RiccatiBoxQp::Info RiccatiBoxQp::solve(const Settings& settings) {
  Info info;
  for (int k = 0; k < horizon_; ++k) du_[k] = clamp(Vu::Zero(), stages_[k]);
  double phi = rollout(du_, &dx_);
  gradient(du_, dx_, &grad_);
  double g_scale = 1.0;
  for (const Vu& g : grad_) g_scale = std::max(g_scale, g.cwiseAbs().maxCoeff());
  const double tolerance = settings.tolerance * g_scale;
  have_factorization_ = false;

  info.status = Status::kIterationLimit;
  for (int iter = 0;; ++iter) {
    // Projected-gradient optimality measure and the eps-binding set.
    double pg = 0.0;
    for (int k = 0; k < horizon_; ++k) {
      pg = std::max(pg, (du_[k] - clamp(du_[k] - grad_[k], stages_[k])).cwiseAbs().maxCoeff());
    }
    if (!std::isfinite(pg) || !std::isfinite(phi)) {
      info.status = Status::kNumericalFailure;
      break;
    }
    if (pg <= tolerance) {
      info.status = Status::kConverged;
      break;
    }
    if (iter >= settings.max_iterations) break;
    const double eps = std::min(kBindingBand, pg);
    bool same_set = have_factorization_;
    for (int k = 0; k < horizon_; ++k) {
      const Stage& s = stages_[k];
      for (int i = 0; i < kInputDim; ++i) {
        const double z = du_[k][i];
        const double g = grad_[k][i];
        binding_[k][i] = (z <= s.lower[i] + eps && g > 0.0) || (z >= s.upper[i] - eps && g < 0.0);
      }
      same_set = same_set && binding_[k] == factorized_binding_[k];
    }
    if (!same_set) {
      ++info.factorizations;
      if (!factorize()) {
        info.status = Status::kNumericalFailure;
        break;
      }
    }
    newton_direction(grad_);
    ++info.iterations;

    // Armijo search along the projection arc.
    double alpha = 1.0;
    bool accepted = false;
    double phi_trial = phi;
    for (int b = 0; b < kMaxBacktracks; ++b, alpha *= 0.5) {
      double decrease = 0.0;
      for (int k = 0; k < horizon_; ++k) {
        du_trial_[k] = clamp(du_[k] + alpha * dir_[k], stages_[k]);
        decrease += grad_[k].dot(du_trial_[k] - du_[k]);
      }
      phi_trial = rollout(du_trial_, &dx_trial_);
      if (phi_trial <= phi + kArmijoSigma * decrease) {
        accepted = true;
        break;
      }
    }
    if (!accepted) break;  // stalled: keep the last accepted iterate (kIterationLimit)
    std::swap(du_, du_trial_);
    std::swap(dx_, dx_trial_);
    phi = phi_trial;
    gradient(du_, dx_, &grad_);
  }
  info.objective = phi;
  for (int k = 0; k < horizon_; ++k) {
    for (int i = 0; i < kInputDim; ++i) {
      if (du_[k][i] <= stages_[k].lower[i] || du_[k][i] >= stages_[k].upper[i]) {
        ++info.active_bounds;
      }
    }
  }
  return info;
}

}  // namespace kestrel::control
