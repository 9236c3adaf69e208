// Write (and read) throughput of kestrel_log for 200-byte messages, the size of a typical
// telemetry sample (an IMU or pose message in CDR). Bytes/s counts message payload bytes.
//   build-*/bench/mcap_benchmark [--benchmark_filter=Write]
// Files go to $TMPDIR (default /tmp) and are removed afterwards.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <vector>

#include "common/log/mcap_reader.h"
#include "common/log/mcap_writer.h"

namespace kestrel::log {
namespace {

constexpr size_t kPayloadBytes = 200;
constexpr int64_t kStepNs = 1'000'000;  // 1 kHz of log time

std::filesystem::path bench_path(const char* name) {
  const char* t = std::getenv("TMPDIR");
  const std::filesystem::path dir = (t != nullptr && *t != '\0') ? t : "/tmp";
  return dir / ("kestrel-mcap-bench-" + std::to_string(::getpid()) + "-" + name + ".mcap");
}

// 256 payloads that look like telemetry (a header, then slowly varying doubles): compressible
// about as much as real samples, not a best case of repeated bytes.
const std::vector<std::vector<uint8_t>>& payloads() {
  static const auto p = [] {
    std::vector<std::vector<uint8_t>> out(256, std::vector<uint8_t>(kPayloadBytes));
    for (size_t i = 0; i < out.size(); ++i) {
      auto& b = out[i];
      b[0] = 0x00, b[1] = 0x01, b[2] = 0x00, b[3] = 0x00;
      const uint32_t seq = static_cast<uint32_t>(i);
      std::memcpy(&b[4], &seq, 4);
      for (size_t k = 8; k + 8 <= kPayloadBytes; k += 8) {
        const double v = std::sin(0.01 * static_cast<double>(i) + static_cast<double>(k)) * 9.81;
        std::memcpy(&b[k], &v, 8);
      }
    }
    return out;
  }();
  return p;
}

void write_messages(McapWriter& w, uint16_t ch, int64_t n, int64_t& t) {
  const auto& p = payloads();
  for (int64_t i = 0; i < n; ++i) {
    w.write(ch, static_cast<uint32_t>(t), t * kStepNs, t * kStepNs,
            p[static_cast<size_t>(t) % p.size()]);
    ++t;
  }
}

// Arg 0: compression (0 none, else zstd level). Arg 1: fsync at each chunk close (0/1).
void BM_Write200B(benchmark::State& state) {
  const auto path = bench_path("write");
  McapWriterOptions options;
  if (state.range(0) == 0) {
    options.compression = Compression::kNone;
  } else {
    options.zstd_level = static_cast<int>(state.range(0));
  }
  options.fsync_on_chunk_close = state.range(1) != 0;
  McapWriter w;
  w.open(path, "ros2", "kestrel-bench", options);
  const uint16_t s =
      w.add_schema("std_msgs/msg/UInt8MultiArray", "ros2msg", std::string_view("uint8[] data\n"));
  const uint16_t ch = w.add_channel(
      s, "/bench", "cdr", {{"offered_qos_profiles", Ros2Qos::sensor_data().to_offered_qos_yaml()}});
  int64_t t = 0;
  constexpr int64_t kBatch = 1000;
  for (auto _ : state) write_messages(w, ch, kBatch, t);
  w.close();
  state.SetItemsProcessed(state.iterations() * kBatch);
  state.SetBytesProcessed(state.iterations() * kBatch * static_cast<int64_t>(kPayloadBytes));
  state.counters["file_MB"] = static_cast<double>(std::filesystem::file_size(path)) / 1e6;
  state.counters["ratio"] = static_cast<double>(state.iterations() * kBatch * kPayloadBytes) /
                            static_cast<double>(std::filesystem::file_size(path));
  std::filesystem::remove(path);
}
BENCHMARK(BM_Write200B)
    ->Args({0, 0})
    ->Args({1, 0})
    ->Args({3, 0})
    ->Args({1, 1})
    ->ArgNames({"zstd_level", "fsync"})
    ->Unit(benchmark::kMillisecond);

// A prepared file of 200k messages, read by the validating streaming reader or the indexed reader.
const std::filesystem::path& prepared_file() {
  static const auto path = [] {
    auto p = bench_path("read");
    McapWriter w;
    w.open(p, "ros2", "kestrel-bench");
    const uint16_t s =
        w.add_schema("std_msgs/msg/UInt8MultiArray", "ros2msg", std::string_view("uint8[] data\n"));
    const uint16_t ch = w.add_channel(s, "/bench", "cdr",
                                      {{"offered_qos_profiles", Ros2Qos{}.to_offered_qos_yaml()}});
    int64_t t = 0;
    write_messages(w, ch, 200'000, t);
    w.close();
    std::atexit([] { std::filesystem::remove(bench_path("read")); });
    return p;
  }();
  return path;
}

void BM_StreamRead200B(benchmark::State& state) {
  FileSource src(prepared_file());
  int64_t n = 0;
  for (auto _ : state) {
    StreamReader r(src);
    MessageView v;
    while (r.next_message(v)) ++n;
    if (r.error() || !r.complete()) state.SkipWithError("read failed");
  }
  state.SetItemsProcessed(n);
  state.SetBytesProcessed(n * static_cast<int64_t>(kPayloadBytes));
}
BENCHMARK(BM_StreamRead200B)->Unit(benchmark::kMillisecond);

void BM_IndexedRead200B(benchmark::State& state) {
  FileSource src(prepared_file());
  int64_t n = 0;
  for (auto _ : state) {
    IndexedReader r;
    if (!r.open(src) || !r.read_messages([&](const MessageView&) { ++n; })) {
      state.SkipWithError("read failed");
    }
  }
  state.SetItemsProcessed(n);
  state.SetBytesProcessed(n * static_cast<int64_t>(kPayloadBytes));
}
BENCHMARK(BM_IndexedRead200B)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace kestrel::log
