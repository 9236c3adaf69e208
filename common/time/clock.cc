#include "common/time/clock.h"

#include <cerrno>
#include <ctime>

namespace kestrel::time {
namespace {

int64_t read_clock_ns(clockid_t id) {
  timespec ts{};
  clock_gettime(id, &ts);
  return static_cast<int64_t>(ts.tv_sec) * kNsPerS + ts.tv_nsec;
}

}  // namespace

int64_t WallClock::now_ns() const { return read_clock_ns(CLOCK_REALTIME); }

bool WallClock::sleep_until_ns(int64_t t_ns) {
  timespec deadline{};
  deadline.tv_sec = static_cast<time_t>(t_ns / kNsPerS);
  deadline.tv_nsec = static_cast<long>(t_ns % kNsPerS);
  while (clock_nanosleep(CLOCK_REALTIME, TIMER_ABSTIME, &deadline, nullptr) == EINTR) {
  }
  return true;
}

bool ManualClock::sleep_until_ns(int64_t t_ns) { return now_ns() >= t_ns; }

int64_t monotonic_ns() { return read_clock_ns(CLOCK_MONOTONIC); }

}  // namespace kestrel::time
