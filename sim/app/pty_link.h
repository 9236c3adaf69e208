// The simulated N1's serial port: a pseudo-terminal whose slave side looks like the vehicle's
// UART (raw, 921600 8N1) to the daemon, with a symlink at a stable path.
#pragma once

#include <cstdint>
#include <span>
#include <string>

namespace kestrel::sim {

class PtyLink {
 public:
  /// Opens a pty pair, configures the slave raw 921600 8N1 and points `link_path` at the slave
  /// (replacing an old symlink there; refusing to replace anything else). Throws
  /// std::runtime_error naming the step that failed.
  explicit PtyLink(const std::string& link_path);
  ~PtyLink();  // closes both sides, removes the symlink
  PtyLink(const PtyLink&) = delete;
  PtyLink& operator=(const PtyLink&) = delete;

  const std::string& slave_path() const { return slave_path_; }
  const std::string& link_path() const { return link_path_; }
  int master_fd() const { return master_fd_; }

  /// Writes without blocking; returns the bytes written (the rest is dropped, as on a UART that
  /// nobody reads).
  size_t write_some(std::span<const uint8_t> bytes);
  /// Writes everything, waiting up to `timeout_ms` for room; returns the bytes written.
  size_t write_all(std::span<const uint8_t> bytes, int timeout_ms);
  /// Reads what is there without blocking (appends to `out`); returns the bytes read.
  size_t read_available(std::string& out);
  /// Waits up to `timeout_ms` for input; true when there is some.
  bool wait_readable(int timeout_ms) const;

 private:
  std::string link_path_;
  std::string slave_path_;
  int master_fd_ = -1;
  int slave_fd_ = -1;  // kept open so that the master never sees a hang-up between daemon runs
};

}  // namespace kestrel::sim
