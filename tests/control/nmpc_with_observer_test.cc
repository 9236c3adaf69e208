// The two libraries together: the NMPC (first-order attitude model) fed with the observer's
// F_ext, flying a plant with the second-order attitude response of the observer's model (the
// model mismatch of the real vehicle) and an unknown constant external force, with seeded
// measurement noise. The observer must remove the offset the force causes.
#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "daemon/control/disturbance_observer.h"
#include "daemon/control/nmpc.h"

namespace kestrel::control {
namespace {

using OI = ObserverIndex;

struct Outcome {
  Eigen::Vector3d mean_position_error_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d mean_force_estimate_mps2 = Eigen::Vector3d::Zero();
  bool bounds_ok = true;
};

Outcome fly(const Eigen::Vector3d& force_w_mps2, bool use_observer, uint32_t seed) {
  const NmpcOptions mpc_options;
  const DisturbanceObserverOptions obs_options;
  NonlinearMpc mpc(mpc_options);
  DisturbanceObserver obs(obs_options);
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, 1.0);

  ObserverState plant = ObserverState::Zero();
  plant[OI::kPosition + 2] = 1.0;
  plant.segment<3>(OI::kForce) = force_w_mps2;
  const Eigen::Vector3d target(0.0, 0.0, 1.0);
  ReferencePoint r;
  r.p_w_m = target;
  const std::vector<ReferencePoint> reference(static_cast<std::size_t>(mpc.horizon() + 1), r);

  const double period = mpc_options.control_period_s;
  constexpr int kSubsteps = 10;
  constexpr double kDuration_s = 12.0;
  constexpr double kAverageFrom_s = 8.0;
  Outcome out;
  int averaged = 0;
  ObserverInput last_input;
  last_input.thrust_mps2 = mpc_options.gravity_mps2;
  for (int i = 0; i * period < kDuration_s; ++i) {
    ObserverMeasurement z;
    for (int k = 0; k < 3; ++k) {
      z.p_w_m[k] = plant[OI::kPosition + k] + 0.01 * n(rng);
      z.v_w_mps[k] = plant[OI::kVelocity + k] + 0.01 * n(rng);
      z.rpy_rad[k] = plant[OI::kAttitude + k] + 0.003 * n(rng);
    }
    EXPECT_EQ(obs.step(last_input, z, period), ObserverStatus::kOk);
    StateVector x;
    x << z.p_w_m, z.v_w_mps, z.rpy_rad;
    const Eigen::Vector3d f_est =
        use_observer ? obs.external_accel_w_mps2() : Eigen::Vector3d::Zero();
    const NmpcResult res = mpc.solve(x, reference, f_est);
    EXPECT_NE(res.status, NmpcStatus::kInvalidInput);
    const NmpcCommand& c = res.command;
    out.bounds_ok = out.bounds_ok && std::abs(c.roll_cmd_rad) <= mpc_options.roll_max_rad &&
                    std::abs(c.pitch_cmd_rad) <= mpc_options.pitch_max_rad &&
                    c.thrust_mps2 >= mpc_options.thrust_min_mps2 &&
                    c.thrust_mps2 <= mpc_options.thrust_max_mps2;
    last_input = {c.roll_cmd_rad, c.pitch_cmd_rad, c.thrust_mps2, c.yaw_rate_cmd_radps};
    const ObserverInputVector u = last_input.vector();
    const double h = period / kSubsteps;
    for (int s = 0; s < kSubsteps; ++s) {
      const ObserverState k1 = obs.dynamics(plant, u);
      const ObserverState k2 = obs.dynamics(plant + 0.5 * h * k1, u);
      const ObserverState k3 = obs.dynamics(plant + 0.5 * h * k2, u);
      const ObserverState k4 = obs.dynamics(plant + h * k3, u);
      plant += (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    }
    if (i * period >= kAverageFrom_s) {
      out.mean_position_error_m += plant.segment<3>(OI::kPosition) - target;
      out.mean_force_estimate_mps2 += obs.external_accel_w_mps2();
      ++averaged;
    }
  }
  out.mean_position_error_m /= averaged;
  out.mean_force_estimate_mps2 /= averaged;
  return out;
}

TEST(NmpcWithObserver, RemovesTheOffsetOfAnUnknownForce) {
  // GIVEN an unknown constant force of (1.2, -0.8, 0.5) m/s^2 (a strong wind on the M100)
  const Eigen::Vector3d force(1.2, -0.8, 0.5);
  // WHEN the NMPC flies without the observer THEN the force pushes it off the set point
  const Outcome without = fly(force, false, 3);
  EXPECT_GT(without.mean_position_error_m.head<2>().norm(), 0.05);
  // WHEN the observer's estimate is fed to the NMPC THEN the mean offset vanishes and the
  // estimate is within 10 % of the true force on every axis.
  const Outcome with = fly(force, true, 3);
  EXPECT_TRUE(with.bounds_ok);
  EXPECT_LT(with.mean_position_error_m.norm(), 0.02) << with.mean_position_error_m.transpose();
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(with.mean_force_estimate_mps2[k], force[k], 0.1 * std::abs(force[k]))
        << "axis " << k;
  }
}

}  // namespace
}  // namespace kestrel::control
