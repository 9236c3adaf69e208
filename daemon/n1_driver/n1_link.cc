#include "daemon/n1_driver/n1_link.h"

#include <algorithm>
#include <stdexcept>

namespace kestrel::daemon {

void N1LinkOptions::validate() const {
  if (period_ns <= 0) throw std::invalid_argument("n1 link options: period_ns must be > 0");
  if (lockstep_rx_timeout_ns <= 0) throw std::invalid_argument("n1 link options: lockstep_rx_timeout_ns must be > 0");
}

N1Link::N1Link(SerialPort& port, N1Driver& driver, time::LockstepClock* lockstep, N1LinkOptions options)
    : port_(port), driver_(driver), lockstep_(lockstep), options_(options), buffer_(4096) {
  options_.validate();
}

void N1Link::read_all() {
  while (true) {
    const size_t n = port_.read_available(buffer_);
    if (n == 0) return;
    ++stats_.reads;
    driver_.on_bytes(std::span<const uint8_t>(buffer_.data(), n));
  }
}

bool N1Link::step(int64_t now_ns) {
  ++stats_.steps;
  read_all();
  if (lockstep_ != nullptr) {
    // The barrier: every byte the simulator wrote up to its current time must be in.
    const uint64_t expected = lockstep_->expected_rx_bytes(time::LockstepStream::kN1Serial);
    if (port_.rx_bytes_total() + rx_base_ < expected && !port_.hung_up()) {
      ++stats_.barrier_waits;
      const int64_t deadline = time::monotonic_ns() + options_.lockstep_rx_timeout_ns;
      while (port_.rx_bytes_total() + rx_base_ < expected && !port_.hung_up()) {
        const int64_t left = deadline - time::monotonic_ns();
        if (left <= 0) {
          ++stats_.barrier_rebases;
          rx_base_ = expected - port_.rx_bytes_total();
          break;
        }
        port_.wait_readable(std::min<int64_t>(left, 1'000'000));
        read_all();
      }
    }
  }
  const std::vector<uint8_t> out = driver_.tick(now_ns);
  if (!out.empty()) {
    switch (port_.write_all(out)) {
      case WriteResult::kWritten: break;
      case WriteResult::kQueued: ++stats_.writes_queued; break;
      case WriteResult::kDropped: ++stats_.writes_dropped; break;
      case WriteResult::kError: ++stats_.write_errors; break;
    }
  } else {
    port_.flush(0);  // drain what an earlier step queued
  }
  if (lockstep_ != nullptr) lockstep_->report_tx_bytes(time::LockstepStream::kN1Serial, port_.tx_bytes_total());
  return !port_.hung_up();
}

int64_t N1Link::wait_budget_ns(int64_t now_ns) const {
  const int64_t until_deadline = driver_.next_deadline_ns() - now_ns;
  return std::clamp<int64_t>(until_deadline, 0, options_.period_ns);
}

}  // namespace kestrel::daemon
