// A raw serial port for the N1 link: a real tty (/dev/ttyUSB0) or a pseudo-terminal slave
// (the simulator's /dev/pts/N), opened raw 8N1, non-blocking, close-on-exec and exclusive.
//
// The control loop must never block on this port:
//  - read_available() returns what the kernel has buffered, possibly nothing, at once;
//  - write_all() writes what the kernel takes, waits for the tty at most `write_poll_timeout_ns`
//    when it is full, then keeps the rest in a bounded queue that the next call (or flush())
//    drains. A message that does not fit in the queue is dropped whole and counted, so that the
//    stream never carries a partial frame from this side.
// Byte totals count bytes handed to the kernel (tx) and taken from it (rx): the lockstep channel
// (common/time/lockstep.h) exchanges exactly these totals.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <span>
#include <string>
#include <vector>

namespace kestrel::daemon {

struct SerialOptions {
  std::string path;                  // device path, e.g. "/dev/ttyUSB0" or "/dev/pts/3"
  int baud = 921600;                 // [bit/s]; standard rates via B*, others via termios2/BOTHER
  bool exclusive = true;             // TIOCEXCL: further opens fail (except for root)
  // Discard bytes the kernel buffered before the open (stale data of a previous session). Off
  // for the lockstep simulator, whose byte accounting counts every byte it wrote.
  bool flush_on_open = true;
  size_t tx_queue_limit_bytes = 8192;  // bytes kept for later when the tty is full
  int64_t write_poll_timeout_ns = 1'000'000;  // longest wait for the tty in one write_all() [ns]

  /// Throws std::invalid_argument naming the bad field.
  void validate() const;
};

struct SerialStats {
  uint64_t rx_bytes = 0;           // total bytes read from the device
  uint64_t tx_bytes = 0;           // total bytes written to the device (accepted by the kernel)
  uint64_t tx_dropped_bytes = 0;   // bytes of messages dropped because the queue was full
  uint64_t tx_dropped_messages = 0;
  uint64_t tx_would_block = 0;     // times the tty was full (EAGAIN or a partial write)
  uint64_t read_errors = 0;        // read() errors other than EAGAIN/EINTR
  uint64_t write_errors = 0;       // write() errors other than EAGAIN/EINTR
  size_t tx_queued_bytes = 0;      // bytes waiting in the queue now
  size_t tx_queue_peak_bytes = 0;  // largest queue seen
};

/// Outcome of write_all().
enum class WriteResult {
  kWritten,  // every byte is in the kernel
  kQueued,   // part or all of the message waits in the queue (sent by later calls or flush())
  kDropped,  // the message did not fit in the queue; nothing of it was sent
  kError,    // the device failed (hung up, I/O error); see last_error()
};

class SerialPort {
 public:
  /// Opens and configures the device. Throws std::runtime_error naming the path and the failing
  /// step (open, not a tty, exclusive lock, termios, baud rate).
  static SerialPort open(const SerialOptions& options);
  static SerialPort open(const std::string& path, int baud = 921600);

  SerialPort(SerialPort&& other) noexcept;
  SerialPort& operator=(SerialPort&& other) noexcept;
  SerialPort(const SerialPort&) = delete;
  SerialPort& operator=(const SerialPort&) = delete;
  ~SerialPort();

  /// Reads whatever is available into `buffer`, never blocking; returns the byte count (0 when
  /// nothing is there or the device failed; check hung_up()).
  size_t read_available(std::span<uint8_t> buffer);

  /// Sends `bytes` as one message without blocking the caller for longer than
  /// write_poll_timeout_ns (see the header comment).
  WriteResult write_all(std::span<const uint8_t> bytes);

  /// Drains the queue for at most `timeout_ns`; true when the queue is empty.
  bool flush(int64_t timeout_ns);

  /// Waits up to `timeout_ns` (0 = just check, < 0 = forever) until bytes can be read or the
  /// device hung up; true when read_available() would return data or an error.
  bool wait_readable(int64_t timeout_ns) const;

  int fd() const { return fd_; }
  const std::string& path() const { return path_; }
  const SerialStats& stats() const { return stats_; }
  uint64_t rx_bytes_total() const { return stats_.rx_bytes; }
  uint64_t tx_bytes_total() const { return stats_.tx_bytes; }
  /// True once the other side went away (EOF, EIO, POLLHUP on read). Reopen to recover.
  bool hung_up() const { return hung_up_; }
  /// The last error as text naming the path, or empty.
  const std::string& last_error() const { return last_error_; }

 private:
  SerialPort(int fd, SerialOptions options);
  void close_fd();
  // Writes from `data` without blocking; returns bytes written, -1 on a hard error.
  long write_some(const uint8_t* data, size_t size);
  // Writes queued bytes without blocking; false on a hard error.
  bool drain_queue();
  bool wait_writable(int64_t timeout_ns) const;
  void fail(const std::string& what, int err);

  int fd_ = -1;
  std::string path_;
  SerialOptions options_;
  SerialStats stats_;
  std::deque<uint8_t> tx_queue_;
  bool hung_up_ = false;
  std::string last_error_;
};

namespace detail {
/// Sets an arbitrary baud rate on `fd` with termios2/BOTHER (Linux). Returns 0 or an errno.
int set_custom_baud(int fd, int baud);
}  // namespace detail

}  // namespace kestrel::daemon
