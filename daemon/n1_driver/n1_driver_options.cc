#include "daemon/n1_driver/n1_driver_options.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <functional>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>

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

// One YAML key bound to a field: reads and writes it.
struct Field {
  std::function<void(const YAML::Node&)> read;
  std::function<void(YAML::Emitter&)> write;
};

template <typename T>
Field scalar_field(T& ref) {
  return Field{[&ref](const YAML::Node& n) { ref = n.as<T>(); }, [&ref](YAML::Emitter& e) { e << ref; }};
}

// uint8_t would read as a character: go through int.
Field codes_field(std::array<uint8_t, 16>& ref) {
  return Field{[&ref](const YAML::Node& n) {
                 if (!n.IsSequence() || n.size() != ref.size()) {
                   throw YAML::TypedBadConversion<std::array<uint8_t, 16>>(n.Mark());
                 }
                 for (size_t i = 0; i < ref.size(); ++i) {
                   const int v = n[i].as<int>();
                   if (v < 0 || v > 5) throw std::out_of_range("codes are 0..5, got " + std::to_string(v));
                   ref[i] = static_cast<uint8_t>(v);
                 }
               },
               [&ref](YAML::Emitter& e) {
                 e << YAML::Flow << YAML::BeginSeq;
                 for (uint8_t v : ref) e << static_cast<int>(v);
                 e << YAML::EndSeq;
               }};
}

// The key table, in file order.
std::vector<std::pair<std::string, Field>> fields(N1DriverOptions& o) {
  return {
      {"app_id", scalar_field(o.app_id)},
      {"app_key_hex", scalar_field(o.app_key_hex)},
      {"api_level", scalar_field(o.api_level)},
      {"activation_firmware_version", scalar_field(o.activation_firmware_version)},
      {"bundle_id", scalar_field(o.bundle_id)},
      {"encryption", scalar_field(o.encryption)},
      {"thrust_offset_pct", scalar_field(o.thrust_offset_pct)},
      {"thrust_gain_pct_per_N", scalar_field(o.thrust_gain_pct_per_N)},
      {"vehicle_mass_kg", scalar_field(o.vehicle_mass_kg)},
      {"max_tilt_deg", scalar_field(o.max_tilt_deg)},
      {"max_yaw_rate_dps", scalar_field(o.max_yaw_rate_dps)},
      {"min_thrust_pct", scalar_field(o.min_thrust_pct)},
      {"max_thrust_pct", scalar_field(o.max_thrust_pct)},
      {"max_horizontal_speed_mps", scalar_field(o.max_horizontal_speed_mps)},
      {"max_vertical_speed_mps", scalar_field(o.max_vertical_speed_mps)},
      {"setpoint_rate_hz", scalar_field(o.setpoint_rate_hz)},
      {"broadcast_frequency_codes", codes_field(o.broadcast_frequency_codes)},
      {"expected_broadcast_rate_hz", scalar_field(o.expected_broadcast_rate_hz)},
      {"health_window_ns", scalar_field(o.health_window_ns)},
      {"version_timeout_ns", scalar_field(o.version_timeout_ns)},
      {"version_sends", scalar_field(o.version_sends)},
      {"activation_timeout_ns", scalar_field(o.activation_timeout_ns)},
      {"activation_sends", scalar_field(o.activation_sends)},
      {"activation_retry_period_ns", scalar_field(o.activation_retry_period_ns)},
      {"frequency_timeout_ns", scalar_field(o.frequency_timeout_ns)},
      {"frequency_sends", scalar_field(o.frequency_sends)},
      {"authority_timeout_ns", scalar_field(o.authority_timeout_ns)},
      {"authority_sends", scalar_field(o.authority_sends)},
      {"authority_in_progress_limit", scalar_field(o.authority_in_progress_limit)},
      {"authority_retry_period_ns", scalar_field(o.authority_retry_period_ns)},
      {"task_timeout_ns", scalar_field(o.task_timeout_ns)},
      {"task_sends", scalar_field(o.task_sends)},
      {"handshake_retry_period_ns", scalar_field(o.handshake_retry_period_ns)},
      {"link_loss_timeout_ns", scalar_field(o.link_loss_timeout_ns)},
      {"reacquire_delay_ns", scalar_field(o.reacquire_delay_ns)},
      {"control_device_grace_ns", scalar_field(o.control_device_grace_ns)},
      {"obtain_control_on_start", scalar_field(o.obtain_control_on_start)},
      {"reacquire_on_mode_f", scalar_field(o.reacquire_on_mode_f)},
      {"setpoint_stale_ns", scalar_field(o.setpoint_stale_ns)},
  };
}

std::string where(const std::string& source, const YAML::Mark& mark) {
  if (mark.is_null()) return source;
  return source + ":" + std::to_string(mark.line + 1);
}

}  // namespace

void N1DriverOptions::validate() const {
  require(app_key_hex.size() == 64 && is_hex(app_key_hex),
          "app_key_hex must be 64 hex digits (a 32-byte AES-256 key), got " + std::to_string(app_key_hex.size()) +
              " characters");
  require(bundle_id.size() <= 32, "bundle_id must be at most 32 bytes, got " + std::to_string(bundle_id.size()));
  require(std::isfinite(thrust_offset_pct) && std::isfinite(thrust_gain_pct_per_N) && thrust_gain_pct_per_N > 0.0,
          "thrust map needs a finite offset and a gain > 0");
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
  require(health_window_ns > 0, "health_window_ns must be > 0");
  const std::pair<const char*, int64_t> timeouts[] = {
      {"version_timeout_ns", version_timeout_ns},
      {"activation_timeout_ns", activation_timeout_ns},
      {"frequency_timeout_ns", frequency_timeout_ns},
      {"authority_timeout_ns", authority_timeout_ns},
      {"task_timeout_ns", task_timeout_ns}};
  for (const auto& [name, value] : timeouts) {
    // The protocol's retransmission timeout is at least 20 ms.
    require(value >= 20'000'000, std::string(name) + " must be >= 20 ms (20000000 ns)");
  }
  const std::pair<const char*, int> sends[] = {{"version_sends", version_sends},
                                               {"activation_sends", activation_sends},
                                               {"frequency_sends", frequency_sends},
                                               {"authority_sends", authority_sends},
                                               {"task_sends", task_sends},
                                               {"authority_in_progress_limit", authority_in_progress_limit}};
  for (const auto& [name, value] : sends) require(value >= 1 && value <= 100, std::string(name) + " must be in 1..100");
  const std::pair<const char*, int64_t> periods[] = {
      {"activation_retry_period_ns", activation_retry_period_ns},
      {"authority_retry_period_ns", authority_retry_period_ns},
      {"handshake_retry_period_ns", handshake_retry_period_ns},
      {"link_loss_timeout_ns", link_loss_timeout_ns},
      {"reacquire_delay_ns", reacquire_delay_ns},
      {"control_device_grace_ns", control_device_grace_ns},
      {"setpoint_stale_ns", setpoint_stale_ns}};
  for (const auto& [name, value] : periods) require(value >= 0, std::string(name) + " must be >= 0");
  require(link_loss_timeout_ns > 0, "link_loss_timeout_ns must be > 0");
  require(setpoint_stale_ns > 0, "setpoint_stale_ns must be > 0");
}

std::string N1DriverOptions::to_yaml() const {
  N1DriverOptions copy = *this;
  YAML::Emitter e;
  e << YAML::BeginMap;
  for (auto& [key, field] : fields(copy)) {
    e << YAML::Key << key << YAML::Value;
    field.write(e);
  }
  e << YAML::EndMap;
  return std::string(e.c_str()) + "\n";
}

N1DriverOptions parse_n1_driver_options(const std::string& yaml_text, const std::string& source) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(where(source, e.mark) + ": YAML syntax error: " + e.msg);
  }
  if (!root.IsMap()) throw std::runtime_error(source + ": expected a map of n1 driver options at the top level");
  N1DriverOptions options;
  auto table = fields(options);
  std::set<std::string> seen;
  for (const auto& kv : root) {
    const std::string key = kv.first.as<std::string>();
    auto it = std::find_if(table.begin(), table.end(), [&](const auto& f) { return f.first == key; });
    if (it == table.end()) {
      throw std::runtime_error(where(source, kv.first.Mark()) + ": unknown key '" + key + "'");
    }
    try {
      it->second.read(kv.second);
    } catch (const YAML::Exception&) {
      throw std::runtime_error(where(source, kv.second.Mark()) + ": key '" + key + "' has the wrong type");
    } catch (const std::out_of_range& e) {
      throw std::runtime_error(where(source, kv.second.Mark()) + ": key '" + key + "': " + e.what());
    }
    seen.insert(key);
  }
  for (const auto& [key, field] : table) {
    if (!seen.count(key)) throw std::runtime_error(source + ": missing key '" + key + "'");
  }
  try {
    options.validate();
  } catch (const std::invalid_argument& e) {
    // Name the line of the first key the message mentions.
    std::string msg = e.what();
    for (const auto& kv : root) {
      const std::string key = kv.first.as<std::string>();
      if (msg.find(key) != std::string::npos) {
        throw std::runtime_error(where(source, kv.first.Mark()) + ": key '" + key + "': " + msg);
      }
    }
    throw std::runtime_error(source + ": " + msg);
  }
  return options;
}

N1DriverOptions load_n1_driver_options(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open n1 driver options");
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_n1_driver_options(ss.str(), path);
}

}  // namespace kestrel::daemon
