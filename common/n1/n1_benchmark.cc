// Time per frame of the N1 codec: movement-control encode/decode, full broadcast encode/decode,
// streaming decode of a mixed byte stream (frames, garbage, corrupt frames), AES round trip.
#include <benchmark/benchmark.h>

#include <random>

#include "common/n1/aes.h"
#include "common/n1/broadcast.h"
#include "common/n1/example_broadcast.h"
#include "common/n1/commands.h"
#include "common/n1/frame.h"

namespace kestrel::n1 {
namespace {


void BM_EncodeMovementControl(benchmark::State& state) {
  std::array<uint8_t, kMaxFrameLen> out;
  DataBuffer data;
  uint16_t seq = 0;
  for (auto _ : state) {
    encode(MovementControl{0x2A, 5.0f, -3.0f, 42.5f, 10.0f}, data);
    auto n = encode_frame(FrameParams{0, false, seq++}, data.bytes(), out);
    benchmark::DoNotOptimize(n);
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_EncodeMovementControl);

void BM_DecodeMovementControl(benchmark::State& state) {
  DataBuffer data;
  encode(MovementControl{0x2A, 5.0f, -3.0f, 42.5f, 10.0f}, data);
  const Bytes frame = *encode_frame(FrameParams{0, false, 0x42}, data.bytes());
  for (auto _ : state) {
    auto f = decode_frame(frame);
    auto m = decode<MovementControl>(f->data);
    benchmark::DoNotOptimize(m);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_DecodeMovementControl);

void BM_EncodeFullBroadcast(benchmark::State& state) {
  const Broadcast b = example_full_broadcast();
  std::array<uint8_t, kMaxFrameLen> out;
  DataBuffer data;
  for (auto _ : state) {
    encode(b, BroadcastLayout::kM100, data);
    auto n = encode_frame(FrameParams{}, data.bytes(), out);
    benchmark::DoNotOptimize(n);
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(state.iterations());
  state.SetBytesProcessed(state.iterations() * 142);
}
BENCHMARK(BM_EncodeFullBroadcast);

void BM_DecodeFullBroadcast(benchmark::State& state) {
  DataBuffer data;
  encode(example_full_broadcast(), BroadcastLayout::kM100, data);
  const Bytes frame = *encode_frame(FrameParams{}, data.bytes());
  for (auto _ : state) {
    auto f = decode_frame(frame);
    auto b = decode_broadcast(f->data, BroadcastLayout::kM100);
    benchmark::DoNotOptimize(b);
  }
  state.SetItemsProcessed(state.iterations());
  state.SetBytesProcessed(state.iterations() * 142);
}
BENCHMARK(BM_DecodeFullBroadcast);

// A mixed stream: broadcasts and setpoints, 10 % garbage bytes, some truncated and corrupt frames,
// fed in 64-byte chunks. Items = valid frames decoded.
void BM_StreamDecodeMixed(benchmark::State& state) {
  std::mt19937 rng(1);
  Bytes stream;
  size_t valid = 0;
  DataBuffer bc, mc;
  encode(example_full_broadcast(), BroadcastLayout::kM100, bc);
  encode(MovementControl{0x2A, 1.0f, 2.0f, 40.0f, 0.0f}, mc);
  for (uint16_t i = 0; i < 1000; ++i) {
    Bytes f = *encode_frame(FrameParams{0, false, i}, (i % 2 ? bc : mc).bytes());
    const unsigned r = rng() % 10;
    if (r == 0) {
      f.resize(f.size() / 2);  // truncated
    } else if (r == 1) {
      f[f.size() / 2] ^= 0x10;  // corrupt
    } else {
      ++valid;
    }
    stream.insert(stream.end(), f.begin(), f.end());
    for (unsigned g = rng() % 16; g > 0; --g) stream.push_back(static_cast<uint8_t>(rng()));
  }
  for (auto _ : state) {
    StreamDecoder d;
    size_t n = 0;
    for (size_t pos = 0; pos < stream.size(); pos += 64) {
      d.feed(std::span(stream).subspan(pos, std::min<size_t>(64, stream.size() - pos)),
             [&](const FrameView& f) { n += f.bytes.size() > 0; });
    }
    benchmark::DoNotOptimize(n);
  }
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(valid));
  state.SetBytesProcessed(state.iterations() * static_cast<int64_t>(stream.size()));
  state.counters["valid_frames"] = static_cast<double>(valid);
  state.counters["stream_bytes"] = static_cast<double>(stream.size());
}
BENCHMARK(BM_StreamDecodeMixed);

void BM_EncryptedMovementControlRoundTrip(benchmark::State& state) {
  AppKey key{};
  key[3] = 7;
  Aes256Ecb aes(key);
  DataBuffer data;
  encode(MovementControl{0x2A, 5.0f, -3.0f, 42.5f, 10.0f}, data);
  std::array<uint8_t, kMaxFrameLen> out;
  std::array<uint8_t, kMaxFrameLen> scratch;
  for (auto _ : state) {
    auto n = encode_frame(FrameParams{}, data.bytes(), out, &aes);
    auto f = decode_frame(std::span<const uint8_t>(out.data(), *n));
    auto plain = plain_data(*f, &aes, scratch);
    benchmark::DoNotOptimize(plain);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_EncryptedMovementControlRoundTrip);

}  // namespace
}  // namespace kestrel::n1
