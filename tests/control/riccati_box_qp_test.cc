// The box-constrained Riccati QP against a dense condensed formulation (unconstrained: the
// exact minimiser; constrained: the KKT conditions of the condensed problem).
#include "daemon/control/riccati_box_qp.h"

#include <random>

#include <gtest/gtest.h>
#include <Eigen/Cholesky>
#include <Eigen/Dense>

namespace kestrel::control {
namespace {

constexpr int kNx = kControlledStateDim;
constexpr int kNu = kInputDim;

// The condensed objective phi(z) = 1/2 z' H z + g' z.
struct Condensed {
  Eigen::MatrixXd H;
  Eigen::VectorXd g;
};

Condensed condense(const RiccatiBoxQp& qp) {
  const int N = qp.horizon();
  const auto& st = qp.stages();
  // G maps z to (dx_1..dx_N).
  Eigen::MatrixXd G = Eigen::MatrixXd::Zero(N * kNx, N * kNu);
  for (int j = 0; j < N; ++j) {
    Eigen::MatrixXd M = st[j].B;  // d dx_{j+1} / d du_j
    for (int k = j + 1; k <= N; ++k) {
      G.block((k - 1) * kNx, j * kNu, kNx, kNu) = M;
      if (k < N) M = st[k].A * M;
    }
  }
  Eigen::MatrixXd Qbar = Eigen::MatrixXd::Zero(N * kNx, N * kNx);
  Eigen::VectorXd qbar = Eigen::VectorXd::Zero(N * kNx);
  for (int k = 1; k < N; ++k) {
    Qbar.block((k - 1) * kNx, (k - 1) * kNx, kNx, kNx) = qp.state_weight.asDiagonal();
    qbar.segment((k - 1) * kNx, kNx) = st[k].q;
  }
  Qbar.block((N - 1) * kNx, (N - 1) * kNx, kNx, kNx) = qp.terminal_weight;
  qbar.segment((N - 1) * kNx, kNx) = qp.terminal_gradient;
  Eigen::VectorXd rdiag(N * kNu), rbar(N * kNu);
  for (int k = 0; k < N; ++k) {
    rdiag.segment(k * kNu, kNu) = qp.input_weight;
    rbar.segment(k * kNu, kNu) = st[k].r;
  }
  Condensed c;
  c.H = G.transpose() * Qbar * G;
  c.H.diagonal() += rdiag;
  c.g = G.transpose() * qbar + rbar;
  return c;
}

// A random stable-ish problem with the MAV's dimensions.
void fill_random(RiccatiBoxQp* qp, std::mt19937& rng, double bound_scale) {
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_real_distribution<double> pos(0.1, 2.0), bnd(0.01, 1.0);
  for (auto& s : qp->stages()) {
    s.A = RiccatiBoxQp::Mx::Identity();
    for (int i = 0; i < kNx; ++i)
      for (int j = 0; j < kNx; ++j) s.A(i, j) += 0.1 * n(rng);
    for (int i = 0; i < kNx; ++i)
      for (int j = 0; j < kNu; ++j) s.B(i, j) = 0.3 * n(rng);
    for (int i = 0; i < kNx; ++i) s.q[i] = 3.0 * n(rng);
    for (int i = 0; i < kNu; ++i) {
      s.r[i] = 3.0 * n(rng);
      s.lower[i] = -bound_scale * bnd(rng);
      s.upper[i] = bound_scale * bnd(rng);
    }
  }
  for (int i = 0; i < kNx; ++i) qp->state_weight[i] = pos(rng);
  for (int i = 0; i < kNu; ++i) qp->input_weight[i] = pos(rng);
  RiccatiBoxQp::Mx L = RiccatiBoxQp::Mx::Zero();
  for (int i = 0; i < kNx; ++i)
    for (int j = 0; j < kNx; ++j) L(i, j) = n(rng);
  qp->terminal_weight = L * L.transpose() + RiccatiBoxQp::Mx::Identity();
  for (int i = 0; i < kNx; ++i) qp->terminal_gradient[i] = n(rng);
}

Eigen::VectorXd stacked(const std::vector<InputVector>& du) {
  Eigen::VectorXd z(static_cast<Eigen::Index>(du.size()) * kNu);
  for (std::size_t k = 0; k < du.size(); ++k)
    z.segment(static_cast<Eigen::Index>(k) * kNu, kNu) = du[k];
  return z;
}

TEST(RiccatiBoxQp, UnconstrainedMatchesDenseSolution) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 10; ++trial) {
    RiccatiBoxQp qp(20);
    fill_random(&qp, rng, 1e6);  // bounds far away
    const RiccatiBoxQp::Info info = qp.solve({});
    ASSERT_EQ(info.status, RiccatiBoxQp::Status::kConverged);
    EXPECT_EQ(info.iterations, 1);
    EXPECT_EQ(info.factorizations, 1);
    const Condensed c = condense(qp);
    const Eigen::VectorXd z_ref = -c.H.llt().solve(c.g);
    const Eigen::VectorXd z = stacked(qp.du());
    EXPECT_LT((z - z_ref).cwiseAbs().maxCoeff(), 1e-8 * (1.0 + z_ref.cwiseAbs().maxCoeff()));
    EXPECT_NEAR(info.objective, 0.5 * z.dot(c.H * z) + c.g.dot(z), 1e-8 * std::abs(info.objective));
    EXPECT_EQ(info.active_bounds, 0);
  }
}

TEST(RiccatiBoxQp, ConstrainedSolutionSatisfiesKkt) {
  // GIVEN random problems whose unconstrained minimiser violates many bounds
  // THEN the solution is feasible and satisfies the KKT conditions of the condensed QP.
  std::mt19937 rng(8);
  int total_active = 0;
  for (int trial = 0; trial < 20; ++trial) {
    RiccatiBoxQp qp(20);
    fill_random(&qp, rng, 0.5);
    const RiccatiBoxQp::Info info = qp.solve({});
    ASSERT_EQ(info.status, RiccatiBoxQp::Status::kConverged) << "trial " << trial;
    total_active += info.active_bounds;
    const Condensed c = condense(qp);
    const Eigen::VectorXd z = stacked(qp.du());
    const Eigen::VectorXd grad = c.H * z + c.g;
    const double tol = 1e-7 * (1.0 + c.g.cwiseAbs().maxCoeff());
    for (int k = 0; k < qp.horizon(); ++k) {
      for (int i = 0; i < kNu; ++i) {
        const double zi = z[k * kNu + i], gi = grad[k * kNu + i];
        const double lo = qp.stages()[k].lower[i], hi = qp.stages()[k].upper[i];
        ASSERT_GE(zi, lo);
        ASSERT_LE(zi, hi);
        if (zi > lo && zi < hi) {
          EXPECT_NEAR(gi, 0.0, tol) << "free component " << k << "," << i;
        } else if (zi <= lo) {
          EXPECT_GE(gi, -tol) << "at lower bound " << k << "," << i;
        } else {
          EXPECT_LE(gi, tol) << "at upper bound " << k << "," << i;
        }
      }
    }
    // The dx returned are consistent with the dynamics.
    const auto& dx = qp.dx();
    EXPECT_TRUE(dx[0].isZero(0.0));
    for (int k = 0; k < qp.horizon(); ++k) {
      const auto& s = qp.stages()[k];
      EXPECT_LT((dx[k + 1] - (s.A * dx[k] + s.B * qp.du()[k])).cwiseAbs().maxCoeff(), 1e-10);
    }
  }
  EXPECT_GT(total_active, 100);  // the test exercises the active set
}

TEST(RiccatiBoxQp, IterationLimitKeepsAFeasibleImprovement) {
  std::mt19937 rng(9);
  RiccatiBoxQp qp(20);
  fill_random(&qp, rng, 0.05);
  RiccatiBoxQp::Settings settings;
  settings.max_iterations = 1;
  const RiccatiBoxQp::Info info = qp.solve(settings);
  EXPECT_EQ(info.status, RiccatiBoxQp::Status::kIterationLimit);
  EXPECT_LT(info.objective, 0.0);  // better than du = 0
  for (int k = 0; k < qp.horizon(); ++k) {
    EXPECT_TRUE((qp.du()[k].array() >= qp.stages()[k].lower.array()).all());
    EXPECT_TRUE((qp.du()[k].array() <= qp.stages()[k].upper.array()).all());
  }
}

TEST(RiccatiBoxQp, RejectsEmptyHorizon) { EXPECT_THROW(RiccatiBoxQp(0), std::invalid_argument); }

}  // namespace
}  // namespace kestrel::control
