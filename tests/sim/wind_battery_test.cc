// Wind presets' statistics over long seeded runs, the fan's field, and the battery's drain.
#include <gtest/gtest.h>

#include <cmath>

#include "sim/vehicle/battery.h"
#include "sim/vehicle/vehicle.h"
#include "sim/vehicle/wind.h"
#include "tests/sim/test_helpers.h"

namespace kestrel::sim {
namespace {

using namespace kestrel::sim::testing;

struct WindStats {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero(), std = Eigen::Vector3d::Zero();
  double mean_speed = 0.0, fraction_in_band = 0.0;
};

WindStats sample(const std::string& preset, double duration_s, double band_lo, double band_hi) {
  WindModel wind(wind_preset(preset), 7);
  const Eigen::Vector3d hover_point(0.0, 0.0, 1.2);
  const int64_t n = std::llround(duration_s / SimVehicle::kStepS);
  Eigen::Vector3d sum = Eigen::Vector3d::Zero(), sum2 = Eigen::Vector3d::Zero();
  double speed_sum = 0.0, in_band = 0.0;
  for (int64_t i = 0; i < n; ++i) {
    wind.step(SimVehicle::kStepS);
    const Eigen::Vector3d w = wind.at(hover_point);
    sum += w;
    sum2 += w.cwiseProduct(w);
    speed_sum += w.norm();
    if (w.norm() >= band_lo && w.norm() <= band_hi) in_band += 1.0;
  }
  WindStats s;
  const double dn = static_cast<double>(n);
  s.mean = sum / dn;
  s.std = (sum2 / dn - s.mean.cwiseProduct(s.mean)).cwiseSqrt();
  s.mean_speed = speed_sum / dn;
  s.fraction_in_band = in_band / dn;
  return s;
}

TEST(Wind, IndoorCalmIsAFewCentimetresPerSecond) {
  const WindStats s = sample("calm", 3000.0, 0.0, 0.2);
  EXPECT_LT(s.mean.norm(), 0.02);
  EXPECT_NEAR(s.std.x(), 0.05, 0.01);
  EXPECT_NEAR(s.std.z(), 0.02, 0.005);
  EXPECT_GT(s.fraction_in_band, 0.99);
}

TEST(Wind, IndoorFanGivesElevenToElevenAndAHalfAtTheHoverPoint) {
  const WindStats s = sample("fan", 1000.0, 11.0, 11.5);
  EXPECT_NEAR(s.mean.x(), 11.25, 0.05);
  EXPECT_NEAR(s.mean.y(), 0.0, 0.05);
  EXPECT_NEAR(s.std.x(), 0.15, 0.01);
  EXPECT_GT(s.fraction_in_band, 0.85);
  EXPECT_GT(s.mean_speed, 11.0);
  EXPECT_LT(s.mean_speed, 11.5);
}

TEST(Wind, FanFieldVariesInSpace) {
  WindModel wind(wind_preset("fan"), 1);
  const double at_hover = wind.fan_at({0.0, 0.0, 1.2}).x();
  EXPECT_NEAR(at_hover, 11.25, 1e-9);
  EXPECT_NEAR(wind.fan_at({0.0, 0.5, 1.2}).x(), 11.25 * std::exp(-std::pow(0.5 / 0.75, 2)), 1e-9);
  EXPECT_LT(wind.fan_at({0.0, 0.0, 0.0}).norm(), 1.0);  // the take-off point is below the jet
  EXPECT_LT(wind.fan_at({2.5, 0.0, 1.2}).x(), at_hover);  // slower further downstream
  EXPECT_EQ(wind.fan_at({-3.0, 0.0, 1.2}).norm(), 0.0);   // nothing behind the fan
}

TEST(Wind, OutdoorIsGustyBetween3p6And7p4) {
  const WindStats s = sample("outdoor", 4000.0, 3.6, 7.4);
  EXPECT_NEAR(s.mean.x(), 5.5, 0.15);
  EXPECT_NEAR(s.std.x(), 1.0, 0.07);
  EXPECT_NEAR(s.std.y(), 1.0, 0.07);
  EXPECT_NEAR(s.mean_speed, 5.6, 0.2);
  EXPECT_GT(s.fraction_in_band, 0.9);
}

TEST(Wind, SameSeedSameGusts) {
  WindModel a(wind_preset("outdoor"), 5), b(wind_preset("outdoor"), 5), c(wind_preset("outdoor"), 6);
  for (int i = 0; i < 1000; ++i) {
    a.step(0.0025);
    b.step(0.0025);
    c.step(0.0025);
  }
  EXPECT_EQ(a.at(Eigen::Vector3d::Zero()), b.at(Eigen::Vector3d::Zero()));
  EXPECT_NE(a.at(Eigen::Vector3d::Zero()), c.at(Eigen::Vector3d::Zero()));
}

TEST(Wind, VehicleDriftsDownwindInTheFanJet) {
  // GIVEN hovering by the N1's velocity loop at the hover point, in the fan's jet
  Scenario s = quiet_scenario(true);
  s.wind = wind_preset("fan");
  SimVehicle v(s);
  v.set_onboard_in_control(true);
  run(v, 20.0);
  // THEN the loop holds zero velocity by leaning into the wind (nose down = positive FLU pitch
  // accelerates north; the wind blows north, so the vehicle pitches up, i.e. negative)
  EXPECT_LT(v.truth().v_w_b_mps.norm(), 0.3);
  EXPECT_LT(v.truth().pitch_rad, -5.0 * kDeg);
}

TEST(Battery, HoverEmptiesThePackInAboutTwelveMinutes) {
  const Scenario s = quiet_scenario(true);
  SimVehicle v(s);
  v.set_onboard_in_control(true);
  // WHEN it hovers (N1 velocity loop) until the pack is empty
  double empty_s = 0.0;
  bool checked_mid = false;
  while (v.truth().battery_pct > 0.0 && empty_s < 30.0 * 60.0) {
    run(v, 1.0);
    empty_s += 1.0;
    if (!checked_mid && empty_s >= 60.0) {
      checked_mid = true;
      EXPECT_GT(v.truth().battery_V, 23.0);
      EXPECT_LT(v.truth().battery_V, 25.2);
      EXPECT_NEAR(v.truth().battery_A * v.truth().battery_V, 497.0, 5.0);
      EXPECT_EQ(v.telemetry().battery_pct, static_cast<uint8_t>(std::lround(v.truth().battery_pct)));
    }
  }
  // THEN that takes about 12 minutes (facts file: ~12 min without computation)
  EXPECT_GT(empty_s / 60.0, 11.5);
  EXPECT_LT(empty_s / 60.0, 12.8);
}

TEST(Battery, PowerFollowsMomentumTheory) {
  BatteryParams p;
  Battery b(p);
  const double t = 35.51;
  EXPECT_NEAR(b.power_W(t), std::pow(t, 1.5) / std::sqrt(2.0 * 1.225 * 0.342) / 0.48 + 15.0, 1e-9);
  EXPECT_NEAR(b.power_W(0.0), 15.0, 1e-12);
  EXPECT_NEAR(b.percent(), 100.0, 1e-12);
  // Motors off: avionics only, 15 W at ~25 V = 0.6 A: 10 min use 0.1 Ah = 2.2 %.
  for (int i = 0; i < 600; ++i) b.step(0.0, 1.0);
  EXPECT_NEAR(b.percent(), 100.0 - 100.0 * (15.0 / 25.2 * 600.0 / 3600.0) / 4.5, 0.05);
  // Full thrust sags the voltage.
  b.step(72.0, 0.0);
  EXPECT_LT(b.voltage_V(), 25.0 - 1.0);
}

}  // namespace
}  // namespace kestrel::sim
