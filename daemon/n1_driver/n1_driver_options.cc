#include "daemon/n1_driver/n1_driver_options.h"

#include <cctype>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "common/config/config.h"
#include "common/config/writer.h"

namespace kestrel::daemon {
namespace {

void require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("n1 driver options: " + what);
}

bool is_hex(const std::string& s) {
  for (char c : s) {
    if (!std::isxdigit(static_cast<unsigned char>(c))) return false;
  }
  return true;
}

using Ns = std::chrono::nanoseconds;

// A duration key in seconds (file) read into int64 ns (struct).
int64_t seconds_key(config::Reader& r, const char* key, const config::Range& range) {
  return r.required<Ns>(key, range).count();
}

}  // namespace

void N1DriverOptions::validate() const {
  require(app_key_hex.size() == 64 && is_hex(app_key_hex),
          "app_key_hex must be 64 hex digits (a 32-byte AES-256 key), got " + std::to_string(app_key_hex.size()) +
              " characters");
  require(bundle_id.size() <= 32, "bundle_id must be at most 32 bytes, got " + std::to_string(bundle_id.size()));
  require(std::isfinite(thrust_offset_pct) && std::isfinite(thrust_gain_pct_per_N) && thrust_gain_pct_per_N > 0.0,
          "thrust map needs a finite thrust_offset_pct and a thrust_gain_pct_per_N > 0");
  require(vehicle_mass_kg > 0.0 && vehicle_mass_kg < 100.0, "vehicle_mass_kg must be in (0, 100)");
  require(max_tilt_deg > 0.0 && max_tilt_deg <= 30.0, "max_tilt_deg must be in (0, 30] (the N1's limit)");
  require(max_yaw_rate_dps > 0.0 && max_yaw_rate_dps <= 100.0, "max_yaw_rate_dps must be in (0, 100]");
  require(min_thrust_pct >= 10.0 && max_thrust_pct <= 100.0 && min_thrust_pct < max_thrust_pct,
          "thrust limits must satisfy 10 <= min_thrust_pct < max_thrust_pct <= 100");
  require(max_horizontal_speed_mps > 0.0 && max_horizontal_speed_mps <= 10.0,
          "max_horizontal_speed_mps must be in (0, 10]");
  require(max_vertical_speed_mps > 0.0 && max_vertical_speed_mps <= 4.0, "max_vertical_speed_mps must be in (0, 4]");
  require(setpoint_rate_hz > 0.0 && setpoint_rate_hz <= 100.0, "setpoint_rate_hz must be in (0, 100]");
  require(expected_broadcast_rate_hz > 0.0 && expected_broadcast_rate_hz <= 400.0,
          "expected_broadcast_rate_hz must be in (0, 400]");
  for (uint8_t c : broadcast_frequency_codes) require(c <= 5, "broadcast_frequency_codes are 0..5");
  require(health_window_ns > 0, "health_window must be > 0");
  const std::pair<const char*, int64_t> timeouts[] = {{"version_timeout", version_timeout_ns},
                                                      {"activation_timeout", activation_timeout_ns},
                                                      {"frequency_timeout", frequency_timeout_ns},
                                                      {"authority_timeout", authority_timeout_ns},
                                                      {"task_timeout", task_timeout_ns}};
  for (const auto& [name, value] : timeouts) {
    // The protocol's retransmission timeout is at least 20 ms.
    require(value >= 20'000'000, std::string(name) + " must be >= 20 ms");
  }
  const std::pair<const char*, int> sends[] = {{"version_sends", version_sends},
                                               {"activation_sends", activation_sends},
                                               {"frequency_sends", frequency_sends},
                                               {"authority_sends", authority_sends},
                                               {"task_sends", task_sends},
                                               {"authority_in_progress_limit", authority_in_progress_limit}};
  for (const auto& [name, value] : sends) require(value >= 1 && value <= 100, std::string(name) + " must be in 1..100");
  const std::pair<const char*, int64_t> periods[] = {{"activation_retry_period", activation_retry_period_ns},
                                                     {"authority_retry_period", authority_retry_period_ns},
                                                     {"handshake_retry_period", handshake_retry_period_ns},
                                                     {"reacquire_delay", reacquire_delay_ns},
                                                     {"control_device_grace", control_device_grace_ns}};
  for (const auto& [name, value] : periods) require(value >= 0, std::string(name) + " must be >= 0");
  require(link_loss_timeout_ns > 0, "link_loss_timeout must be > 0");
  require(setpoint_stale_ns > 0, "setpoint_stale must be > 0");
  require(setpoint_min_interval_ns >= 0 && setpoint_min_interval_ns <= 1'000'000'000,
          "setpoint_min_interval must be in [0, 1] s");
}

N1DriverOptions N1DriverOptions::load(config::Reader r) {
  using config::Range;
  N1DriverOptions o;
  const Range positive = Range::greater_than(0.0);
  const Range timeout(0.02, 60.0);  // the protocol's minimum retransmission timeout is 20 ms
  const Range period(0.0, 600.0);
  const Range sends(1, 100);

  o.app_id = r.required<uint32_t>("app_id");
  o.app_key_hex = r.required<std::string>("app_key_hex");
  if (o.app_key_hex.size() != 64 || !is_hex(o.app_key_hex)) {
    throw r.error("app_key_hex", "must be 64 hex digits (the 32-byte AES-256 application key)");
  }
  o.api_level = r.required<uint32_t>("api_level");
  o.activation_firmware_version = r.required<uint32_t>("activation_firmware_version");
  o.bundle_id = r.required<std::string>("bundle_id");
  if (o.bundle_id.size() > 32) throw r.error("bundle_id", "must be at most 32 bytes");
  o.encryption = r.required<bool>("encryption");

  o.thrust_offset_pct = r.required<double>("thrust_offset_pct", Range(-100.0, 100.0));
  o.thrust_gain_pct_per_N = r.required<double>("thrust_gain_pct_per_N", Range(0.0, 100.0, true));
  o.vehicle_mass_kg = r.required<double>("vehicle_mass_kg", Range(0.0, 100.0, true, true));

  o.max_tilt_deg = r.required<double>("max_tilt_deg", Range(0.0, 30.0, true));
  o.max_yaw_rate_dps = r.required<double>("max_yaw_rate_dps", Range(0.0, 100.0, true));
  o.min_thrust_pct = r.required<double>("min_thrust_pct", Range(10.0, 100.0));
  o.max_thrust_pct = r.required<double>("max_thrust_pct", Range(10.0, 100.0));
  if (o.max_thrust_pct <= o.min_thrust_pct) throw r.error("max_thrust_pct", "must be larger than min_thrust_pct");
  o.max_horizontal_speed_mps = r.required<double>("max_horizontal_speed_mps", Range(0.0, 10.0, true));
  o.max_vertical_speed_mps = r.required<double>("max_vertical_speed_mps", Range(0.0, 4.0, true));

  o.setpoint_rate_hz = r.required<double>("setpoint_rate_hz", Range(0.0, 100.0, true));
  if (r.has("setpoint_min_interval_s")) {
    o.setpoint_min_interval_ns = seconds_key(r, "setpoint_min_interval_s", Range(0.0, 1.0));
  }
  const auto codes = r.required<std::vector<int>>("broadcast_frequency_codes", Range(0, 5));
  if (codes.size() != o.broadcast_frequency_codes.size()) {
    throw r.error("broadcast_frequency_codes", "needs 16 codes (one per item), got " + std::to_string(codes.size()));
  }
  for (size_t i = 0; i < codes.size(); ++i) o.broadcast_frequency_codes[i] = static_cast<uint8_t>(codes[i]);
  o.expected_broadcast_rate_hz = r.required<double>("expected_broadcast_rate_hz", Range(0.0, 400.0, true));
  o.health_window_ns = seconds_key(r, "health_window_s", positive);

  o.version_timeout_ns = seconds_key(r, "version_timeout_s", timeout);
  o.version_sends = r.required<int>("version_sends", sends);
  o.activation_timeout_ns = seconds_key(r, "activation_timeout_s", timeout);
  o.activation_sends = r.required<int>("activation_sends", sends);
  o.activation_retry_period_ns = seconds_key(r, "activation_retry_period_s", period);
  o.frequency_timeout_ns = seconds_key(r, "frequency_timeout_s", timeout);
  o.frequency_sends = r.required<int>("frequency_sends", sends);
  o.authority_timeout_ns = seconds_key(r, "authority_timeout_s", timeout);
  o.authority_sends = r.required<int>("authority_sends", sends);
  o.authority_in_progress_limit = r.required<int>("authority_in_progress_limit", sends);
  o.authority_retry_period_ns = seconds_key(r, "authority_retry_period_s", period);
  o.task_timeout_ns = seconds_key(r, "task_timeout_s", timeout);
  o.task_sends = r.required<int>("task_sends", sends);
  o.handshake_retry_period_ns = seconds_key(r, "handshake_retry_period_s", period);
  o.link_loss_timeout_ns = seconds_key(r, "link_loss_timeout_s", Range(0.0, 60.0, true));
  o.reacquire_delay_ns = seconds_key(r, "reacquire_delay_s", period);
  o.control_device_grace_ns = seconds_key(r, "control_device_grace_s", period);

  o.obtain_control_on_start = r.required<bool>("obtain_control_on_start");
  o.reacquire_on_mode_f = r.required<bool>("reacquire_on_mode_f");
  o.setpoint_stale_ns = seconds_key(r, "setpoint_stale_s", Range(0.0, 10.0, true));
  o.validate();  // the Ranges above cover every check; this keeps the two in step
  return o;
}

void N1DriverOptions::save(config::Writer w) const {
  w.set("app_id", app_id);
  w.set("app_key_hex", app_key_hex);
  w.set("api_level", api_level);
  w.set("activation_firmware_version", activation_firmware_version);
  w.set("bundle_id", bundle_id);
  w.set("encryption", encryption);
  w.set("thrust_offset_pct", thrust_offset_pct);
  w.set("thrust_gain_pct_per_N", thrust_gain_pct_per_N);
  w.set("vehicle_mass_kg", vehicle_mass_kg);
  w.set("max_tilt_deg", max_tilt_deg);
  w.set("max_yaw_rate_dps", max_yaw_rate_dps);
  w.set("min_thrust_pct", min_thrust_pct);
  w.set("max_thrust_pct", max_thrust_pct);
  w.set("max_horizontal_speed_mps", max_horizontal_speed_mps);
  w.set("max_vertical_speed_mps", max_vertical_speed_mps);
  w.set("setpoint_rate_hz", setpoint_rate_hz);
  w.set("broadcast_frequency_codes",
        std::vector<int>(broadcast_frequency_codes.begin(), broadcast_frequency_codes.end()));
  w.set("expected_broadcast_rate_hz", expected_broadcast_rate_hz);
  w.set("health_window_s", Ns(health_window_ns));
  w.set("version_timeout_s", Ns(version_timeout_ns));
  w.set("version_sends", version_sends);
  w.set("activation_timeout_s", Ns(activation_timeout_ns));
  w.set("activation_sends", activation_sends);
  w.set("activation_retry_period_s", Ns(activation_retry_period_ns));
  w.set("frequency_timeout_s", Ns(frequency_timeout_ns));
  w.set("frequency_sends", frequency_sends);
  w.set("authority_timeout_s", Ns(authority_timeout_ns));
  w.set("authority_sends", authority_sends);
  w.set("authority_in_progress_limit", authority_in_progress_limit);
  w.set("authority_retry_period_s", Ns(authority_retry_period_ns));
  w.set("task_timeout_s", Ns(task_timeout_ns));
  w.set("task_sends", task_sends);
  w.set("handshake_retry_period_s", Ns(handshake_retry_period_ns));
  w.set("link_loss_timeout_s", Ns(link_loss_timeout_ns));
  w.set("reacquire_delay_s", Ns(reacquire_delay_ns));
  w.set("control_device_grace_s", Ns(control_device_grace_ns));
  w.set("obtain_control_on_start", obtain_control_on_start);
  w.set("reacquire_on_mode_f", reacquire_on_mode_f);
  w.set("setpoint_stale_s", Ns(setpoint_stale_ns));
  w.set("setpoint_min_interval_s", Ns(setpoint_min_interval_ns));
}

std::string N1DriverOptions::to_yaml() const {
  config::Writer w;
  save(w);
  return w.str();
}

namespace {
N1DriverOptions load_document(const config::Node& root) {
  config::Reader r = root.reader();
  N1DriverOptions o = N1DriverOptions::load(r);
  r.finish();
  return o;
}
}  // namespace

N1DriverOptions load_n1_driver_options(const std::string& path) { return load_document(config::load_file(path)); }

N1DriverOptions parse_n1_driver_options(const std::string& yaml_text, const std::string& source) {
  return load_document(config::load_string(yaml_text, source));
}

}  // namespace kestrel::daemon
