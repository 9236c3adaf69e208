#include "common/time/lockstep.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <string>
#include <thread>
#include <vector>

namespace kestrel::time {
namespace {

std::string channel_path(const char* name) {
  return "/tmp/kestrel-test-" + std::string(name) + "-" + std::to_string(getpid()) + ".lockstep";
}

// GIVEN a simulator that steps 2.5 ms and a consumer that wakes every 20 ms
// WHEN they run in lockstep
// THEN the simulator never passes a time the consumer has not finished, and the consumer sees the
//      simulator's byte totals of exactly its wake-up time.
TEST(Lockstep, SimulatorWaitsForConsumerAtItsDeadlines) {
  const std::string path = channel_path("deadlines");
  constexpr int64_t kStepNs = 2'500'000;
  constexpr int64_t kPeriodNs = 20'000'000;
  constexpr int kSteps = 400;  // 1 s
  LockstepServer server(path, 0);
  std::vector<int64_t> consumer_wakes;
  std::vector<uint64_t> consumer_expected;
  std::thread consumer([&] {
    LockstepClock clock(path);
    int64_t next = kPeriodNs;
    uint64_t tx = 0;
    while (clock.sleep_until_ns(next)) {
      consumer_wakes.push_back(clock.now_ns());
      consumer_expected.push_back(clock.expected_rx_bytes(LockstepStream::kN1Serial));
      tx += 35;
      clock.report_tx_bytes(LockstepStream::kN1Serial, tx);
      next += kPeriodNs;
    }
  });
  ASSERT_TRUE(server.wait_for_attach(5 * kNsPerS));
  uint64_t tx[LockstepBlock::kStreams] = {};
  uint64_t consumer_bytes_seen = 0;
  for (int k = 0; k <= kSteps; ++k) {
    const int64_t t = k * kStepNs;
    tx[0] = static_cast<uint64_t>(k) * 10;  // pretend 10 bytes per step
    server.publish(t, tx);
    ASSERT_EQ(server.wait_for_consumer(t, 5 * kNsPerS), LockstepServer::WaitResult::kDone);
    const uint64_t reported = server.consumer_tx_bytes(LockstepStream::kN1Serial);
    EXPECT_GE(reported, consumer_bytes_seen);
    consumer_bytes_seen = reported;
  }
  server.stop();
  consumer.join();
  ASSERT_EQ(consumer_wakes.size(), static_cast<size_t>(kSteps * kStepNs / kPeriodNs));
  for (size_t i = 0; i < consumer_wakes.size(); ++i) {
    const int64_t expected_t = static_cast<int64_t>(i + 1) * kPeriodNs;
    EXPECT_EQ(consumer_wakes[i], expected_t);
    EXPECT_EQ(consumer_expected[i], static_cast<uint64_t>(expected_t / kStepNs) * 10);
  }
  EXPECT_EQ(consumer_bytes_seen, 35u * consumer_wakes.size());
}

TEST(Lockstep, SimulatorStopsWaitingForADeadConsumer) {
  const std::string path = channel_path("dead");
  LockstepServer server(path, 0);
  EXPECT_EQ(server.wait_for_consumer(0, kNsPerS), LockstepServer::WaitResult::kNoConsumer);
  const pid_t child = fork();
  if (child == 0) {
    LockstepClock clock(path);
    _exit(0);  // attach, then die without detaching cleanly
  }
  int status = 0;
  waitpid(child, &status, 0);
  EXPECT_EQ(server.wait_for_consumer(kNsPerS, kNsPerS), LockstepServer::WaitResult::kNoConsumer);
}

TEST(Lockstep, ConsumerSleepEndsWhenSimulatorStops) {
  const std::string path = channel_path("stop");
  LockstepServer server(path, 0);
  LockstepClock clock(path);
  std::thread stopper([&] { server.stop(); });
  EXPECT_FALSE(clock.sleep_until_ns(kNsPerS));
  stopper.join();
}

TEST(Lockstep, MissingChannelIsAClearError) {
  try {
    LockstepClock clock("/tmp/kestrel-no-such.lockstep", 50 * kNsPerMs);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/tmp/kestrel-no-such.lockstep"), std::string::npos);
  }
}

}  // namespace
}  // namespace kestrel::time
