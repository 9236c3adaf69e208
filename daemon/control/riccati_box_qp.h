// A structure-exploiting solver for the input-box-constrained linear-quadratic problem of one
// real-time-iteration step of the MPC:
//
//   min over du_0..du_{N-1} of
//     phi = sum_{k=0}^{N-1} [ 1/2 dx_k' W dx_k + q_k' dx_k + 1/2 du_k' R du_k + r_k' du_k ]
//           + 1/2 dx_N' P_N dx_N + p_N' dx_N
//   s.t.  dx_0 = 0,  dx_{k+1} = A_k dx_k + B_k du_k,  lower_k <= du_k <= upper_k,
//
// with W >= 0 and R > 0 diagonal, P_N symmetric positive semidefinite (dx: the 8 controlled
// states, du: the 3 inputs).
//
// Method: projected Newton on the condensed problem in du (Bertsekas 1982, "Projected Newton
// methods for optimization problems with simple constraints", SIAM J. Control Optim. 20(2)),
// without ever forming the condensed Hessian:
//   - gradient g = d phi / d du by a forward simulation of dx and a backward adjoint pass;
//   - eps-binding set: components at (within eps of) a bound whose gradient points outwards;
//   - Newton step on the free components by a Riccati recursion in which the binding components
//     are held fixed (their rows/columns of the 3x3 stage Hessian replaced by the identity), the
//     binding components take a diagonally scaled gradient step;
//   - Armijo search along the projection arc du(alpha) = clamp(du + alpha d).
// On a quadratic problem with the right active set the full Newton step is exact, so a typical
// call (no bound active, or the previous active set) costs one Riccati factorisation, one
// vector pass and two rollouts. The factorisation is redone only when the binding set changes.
// Storage is sized once by the horizon; solve() does not allocate.
#pragma once

#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "daemon/control/nmpc_model.h"

namespace kestrel::control {

class RiccatiBoxQp {
 public:
  using Vx = ControlledStateVector;
  using Mx = ControlledStateMatrix;
  using Bx = ControlledInputMatrix;
  using Vu = InputVector;
  using Mu = Eigen::Matrix3d;
  using Kx = Eigen::Matrix<double, kInputDim, kControlledStateDim>;

  struct Stage {
    Mx A = Mx::Identity();
    Bx B = Bx::Zero();
    Vx q = Vx::Zero();              // state gradient at the linearisation point (unused for k = 0)
    Vu r = Vu::Zero();              // input gradient
    Vu lower = Vu::Constant(-1.0);  // must satisfy lower <= 0 <= upper (du = 0 feasible)
    Vu upper = Vu::Constant(1.0);
  };

  enum class Status { kConverged, kIterationLimit, kNumericalFailure };

  struct Settings {
    int max_iterations = 20;
    // Converged when max |du - clamp(du - g)| <= tolerance * max(1, max |g(du = 0)|).
    double tolerance = 1e-9;
  };

  struct Info {
    Status status = Status::kNumericalFailure;
    int iterations = 0;      // Newton steps taken
    int factorizations = 0;  // Riccati factorisations (one per change of the binding set)
    double objective = 0.0;  // phi at the returned du (<= 0: du = 0 is feasible)
    int active_bounds = 0;   // input components at a bound in the returned du
  };

  explicit RiccatiBoxQp(int horizon_steps);

  int horizon() const { return horizon_; }

  // Problem data: set these, then solve().
  std::vector<Stage>& stages() { return stages_; }
  const std::vector<Stage>& stages() const { return stages_; }
  Vx state_weight = Vx::Zero();       // diag W
  Vu input_weight = Vu::Ones();       // diag R
  Mx terminal_weight = Mx::Zero();    // P_N
  Vx terminal_gradient = Vx::Zero();  // p_N

  Info solve(const Settings& settings);

  // The solution (valid after solve()).
  const std::vector<Vu>& du() const { return du_; }
  const std::vector<Vx>& dx() const { return dx_; }  // N + 1 entries, dx[0] = 0

 private:
  using Mask = Eigen::Matrix<bool, kInputDim, 1>;

  // dx for the inputs z; returns phi(z).
  double rollout(const std::vector<Vu>& z, std::vector<Vx>* dx) const;
  // g = d phi / d z at (z, dx).
  void gradient(const std::vector<Vu>& z, const std::vector<Vx>& dx, std::vector<Vu>* g);
  bool factorize();  // with binding_; false on a failed Cholesky
  void newton_direction(const std::vector<Vu>& g);

  int horizon_;
  std::vector<Stage> stages_;
  std::vector<Vu> du_, du_trial_, grad_, dir_;
  std::vector<Vx> dx_, dx_trial_, costate_;
  std::vector<Mask> binding_, factorized_binding_;
  std::vector<Kx> K_;
  std::vector<Eigen::LLT<Mu>> llt_;
  std::vector<Vu> hessian_diagonal_;  // unmasked diag of R + B' P B per stage
  bool have_factorization_ = false;
};

}  // namespace kestrel::control
