#include "daemon/control/care.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <Eigen/QR>

namespace kestrel::control {

CareResult solve_continuous_are(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                                const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R) {
  const Eigen::Index n = A.rows();
  const Eigen::Index m = B.cols();
  if (A.cols() != n || B.rows() != n || Q.rows() != n || Q.cols() != n || R.rows() != m ||
      R.cols() != m || n == 0 || m == 0) {
    std::ostringstream msg;
    msg << "solve_continuous_are: inconsistent shapes A " << A.rows() << "x" << A.cols() << ", B "
        << B.rows() << "x" << B.cols() << ", Q " << Q.rows() << "x" << Q.cols() << ", R "
        << R.rows() << "x" << R.cols();
    throw std::invalid_argument(msg.str());
  }
  const Eigen::LLT<Eigen::MatrixXd> R_llt(R);
  if (R_llt.info() != Eigen::Success) {
    throw std::invalid_argument("solve_continuous_are: R is not positive definite");
  }
  const Eigen::MatrixXd G = B * R_llt.solve(B.transpose());

  const Eigen::Index n2 = 2 * n;
  Eigen::MatrixXd Z(n2, n2);
  Z << A, -G, -Q, -A.transpose();

  constexpr int kMaxIterations = 100;
  constexpr double kTolerance = 1e-13;  // relative change of Z (1-norm)
  CareResult result;
  bool converged = false;
  for (int it = 1; it <= kMaxIterations; ++it) {
    const Eigen::PartialPivLU<Eigen::MatrixXd> lu(Z);
    const double det = lu.determinant();
    if (!std::isfinite(det) || det == 0.0) {
      throw std::runtime_error(
          "solve_continuous_are: singular Hamiltonian iterate (eigenvalues on the imaginary "
          "axis: no stabilising solution)");
    }
    const double c = std::pow(std::abs(det), -1.0 / static_cast<double>(n2));
    const Eigen::MatrixXd Z_next = 0.5 * (c * Z + lu.inverse() / c);
    const double change = (Z_next - Z).cwiseAbs().colwise().sum().maxCoeff();
    const double scale = Z_next.cwiseAbs().colwise().sum().maxCoeff();
    Z = Z_next;
    result.iterations = it;
    if (change <= kTolerance * scale) {
      converged = true;
      break;
    }
  }
  if (!converged) {
    throw std::runtime_error("solve_continuous_are: sign iteration did not converge in " +
                             std::to_string(kMaxIterations) + " iterations");
  }
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(n, n);
  Eigen::MatrixXd lhs(n2, n);
  Eigen::MatrixXd rhs(n2, n);
  lhs << Z.topRightCorner(n, n), Z.bottomRightCorner(n, n) + I;
  rhs << -(Z.topLeftCorner(n, n) + I), -Z.bottomLeftCorner(n, n);
  Eigen::MatrixXd P = lhs.colPivHouseholderQr().solve(rhs);
  P = 0.5 * (P + P.transpose()).eval();
  const Eigen::MatrixXd res = A.transpose() * P + P * A - P * G * P + Q;
  result.residual = res.cwiseAbs().maxCoeff();
  if (!P.allFinite()) throw std::runtime_error("solve_continuous_are: non-finite solution");
  result.P = std::move(P);
  return result;
}

}  // namespace kestrel::control
