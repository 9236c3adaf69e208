// Wind: a mean, an optional fan jet (spatially varying), and gusts.
//
// Gusts are an Ornstein-Uhlenbeck process per world axis (the first-order shaping filter of the
// Dryden model, without its altitude-dependent scales):
//   dg = -g / tau dt + sigma sqrt(2 / tau) dW,
// discretised exactly: g[k+1] = a g[k] + sigma sqrt(1 - a^2) n[k], a = exp(-dt / tau), n ~ N(0, 1),
// so the stationary standard deviation is sigma for any step. The fan jet is FanField's formula
// (scenario.h). The wind seen at a point p is  w(p) = mean + fan(p) + g.
#pragma once

#include <random>

#include <Eigen/Core>

#include "sim/vehicle/scenario.h"

namespace kestrel::sim {

class WindModel {
 public:
  WindModel(const WindParams& params, uint64_t seed);

  /// Changes the parameters at run time; the gust state is rescaled to the new deviations.
  void set_params(const WindParams& params);
  const WindParams& params() const { return params_; }

  /// Advances the gusts by dt_s (called once per physics step).
  void step(double dt_s);
  /// The wind velocity at a point [m/s, w frame] at the current time.
  Eigen::Vector3d at(const Eigen::Vector3d& p_w_m) const;
  /// The fan jet alone at a point (zero when the fan is off).
  Eigen::Vector3d fan_at(const Eigen::Vector3d& p_w_m) const;

 private:
  WindParams params_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  Eigen::Vector3d gust_unit_ = Eigen::Vector3d::Zero();  // unit-variance OU state per axis
};

}  // namespace kestrel::sim
