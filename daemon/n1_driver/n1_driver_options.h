// Options of the N1 driver: identity (activation), thrust map, the autopilot's limits, timeouts
// and rates. Loaded from YAML (config/n1_driver.yaml ships the flown system's values), validated,
// printable (the effective configuration goes into every log).
#pragma once

#include <array>
#include <cstdint>
#include <string>

namespace kestrel::config {
class Reader;
class Writer;
}  // namespace kestrel::config

namespace kestrel::daemon {

struct N1DriverOptions {
  // --- Identity (00/01 activate). The flown vehicle's values are in
  // ../shared/data/calib/zr300_raven/dji_interface_params.yaml.
  uint32_t app_id = 1040678;
  // 32-byte AES-256 application key as 64 hex digits (used only when encryption is on).
  std::string app_key_hex = "a41335b074411eb3408029cd0955324df2d3b84e5c0d80ed8344ae5c34e05cb2";
  uint32_t api_level = 2;
  uint32_t activation_firmware_version = 0x03010A00;  // the M100's value in the activate request
  std::string bundle_id;                              // up to 32 bytes, NUL-padded on the wire
  bool encryption = false;                            // AES-256 on DATA after activation

  // --- Thrust map (vehicle-and-sensor-facts.md): thrust_pct = offset + gain * thrust_N.
  double thrust_offset_pct = 8.945;
  double thrust_gain_pct_per_N = 0.7389;
  // Mass for mass-normalised thrust inputs [kg]: thrust_N = mass * a_mps2 (the NMPC's mass).
  double vehicle_mass_kg = 2.895;

  // --- The autopilot's limits (n1-protocol.md, "Limits and preconditions").
  double max_tilt_deg = 30.0;            // |roll|, |pitch|
  double max_yaw_rate_dps = 100.0;       // |yaw rate| [deg/s]
  double min_thrust_pct = 10.0;
  double max_thrust_pct = 100.0;
  double max_horizontal_speed_mps = 10.0;  // |(vx, vy)| in velocity mode
  double max_vertical_speed_mps = 4.0;     // |vz| in velocity mode

  // --- Rates.
  double setpoint_rate_hz = 50.0;      // movement-control stream (100 Hz failed on the real link)
  // send_setpoint_now() (a setpoint that holds new information, e.g. a fresh camera pose) goes
  // out at once and re-phases the stream, but never sooner than this after the previous frame
  // (the link's burst limit) [ns].
  int64_t setpoint_min_interval_ns = 10'000'000;
  // Broadcast frequency code per item (00/10): 0 off, 1 = 1 Hz, 2 = 10 Hz, 3 = 50 Hz, 4 = 100 Hz,
  // 5 unchanged. The M100 uses items 0-11; the rest stay 0.
  std::array<uint8_t, 16> broadcast_frequency_codes = {3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 0, 0, 0, 0};
  double expected_broadcast_rate_hz = 50.0;  // for gap counting from the 400 Hz tick
  int64_t health_window_ns = 1'000'000'000;  // window of the rate estimates

  // --- Timeouts and retries of the handshake (reliable sessions).
  int64_t version_timeout_ns = 200'000'000;
  int version_sends = 3;
  int64_t activation_timeout_ns = 500'000'000;
  int activation_sends = 3;
  int64_t activation_retry_period_ns = 2'000'000'000;   // after a refusal (e.g. code 3)
  int64_t frequency_timeout_ns = 200'000'000;
  int frequency_sends = 3;
  int64_t authority_timeout_ns = 500'000'000;           // obtain/release: 500 ms x 2 (ETH code)
  int authority_sends = 2;
  int authority_in_progress_limit = 5;                  // "in progress" replies before giving up
  int64_t authority_retry_period_ns = 2'000'000'000;    // refused / failed: ask again this often
  int64_t task_timeout_ns = 500'000'000;
  int task_sends = 2;
  int64_t handshake_retry_period_ns = 1'000'000'000;    // version/activation/frequency unanswered
  // The broadcast stops for longer than this: the link is lost [ns].
  int64_t link_loss_timeout_ns = 500'000'000;
  // After a link loss, wait this long before asking for the version again [ns].
  int64_t reacquire_delay_ns = 500'000'000;
  // After control is obtained, the broadcast's control device may lag; only after this grace
  // period does "device is not the onboard computer" count as a loss [ns].
  int64_t control_device_grace_ns = 1'000'000'000;

  // --- Behaviour.
  bool obtain_control_on_start = true;   // ask for control as soon as telemetry streams
  bool reacquire_on_mode_f = true;       // re-request when the remote returns to F (ETH code)
  // A setpoint older than this is stale: the stream stops and the N1 holds [ns].
  int64_t setpoint_stale_ns = 100'000'000;

  /// Throws std::invalid_argument naming the field and the bad value.
  void validate() const;

  /// Reads every key from `r` (all required; times in the file are in SECONDS, keys ending in
  /// _s) and validates. Throws config::Error (a std::runtime_error) naming file:line:column and
  /// the key path. Does not call r.finish(): the caller does, once, for the whole document, so
  /// that these options can also sit in a bigger file (e.g. under `n1_driver:`).
  static N1DriverOptions load(config::Reader r);
  /// Writes every key (the same that load() reads).
  void save(config::Writer w) const;
  /// The options as YAML text (save() into a fresh writer).
  std::string to_yaml() const;
};

/// Loads a file that holds only these options (config/n1_driver.yaml): load() + finish(), so an
/// unknown key is an error too. Throws config::Error naming the file, the line and the key.
N1DriverOptions load_n1_driver_options(const std::string& path);
/// The same from YAML text; `source` names it in errors.
N1DriverOptions parse_n1_driver_options(const std::string& yaml_text, const std::string& source);

}  // namespace kestrel::daemon
