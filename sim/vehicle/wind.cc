#include "sim/vehicle/wind.h"

#include <cmath>

namespace kestrel::sim {

WindModel::WindModel(const WindParams& params, uint64_t seed) : params_(params), rng_(seed) {
  params_.validate();
  // Start in the stationary distribution so that statistics hold from t = 0.
  for (int i = 0; i < 3; ++i) gust_unit_[i] = normal_(rng_);
}

void WindModel::set_params(const WindParams& params) {
  params.validate();
  params_ = params;
}

void WindModel::step(double dt_s) {
  const double a = std::exp(-dt_s / params_.gust_time_constant_s);
  const double b = std::sqrt(1.0 - a * a);
  for (int i = 0; i < 3; ++i) gust_unit_[i] = a * gust_unit_[i] + b * normal_(rng_);
}

Eigen::Vector3d WindModel::fan_at(const Eigen::Vector3d& p_w_m) const {
  if (!params_.fan_enabled) return Eigen::Vector3d::Zero();
  const FanField& f = params_.fan;
  const Eigen::Vector3d d = f.direction_w.normalized();
  const Eigen::Vector3d rel = p_w_m - f.position_w_m;
  const double x_m = d.dot(rel);  // along the jet axis
  if (x_m <= 0.0) return Eigen::Vector3d::Zero();
  const double r_m = (rel - x_m * d).norm();
  const double half_width_m = f.outlet_radius_m + f.spread_rate * x_m;
  const double ref_half_width_m = f.outlet_radius_m + f.spread_rate * f.reference_distance_m;
  const double centre_mps = f.speed_at_reference_mps * ref_half_width_m / half_width_m;
  const double q = r_m / half_width_m;
  return d * (centre_mps * std::exp(-q * q));
}

Eigen::Vector3d WindModel::at(const Eigen::Vector3d& p_w_m) const {
  return params_.mean_w_mps + fan_at(p_w_m) + gust_unit_.cwiseProduct(params_.gust_std_mps);
}

}  // namespace kestrel::sim
