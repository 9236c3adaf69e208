// The streaming decoder against garbage, truncated frames and bit flips between valid frames.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "common/n1/broadcast.h"
#include "common/n1/commands.h"
#include "common/n1/frame.h"

namespace kestrel::n1 {
namespace {

bool has_inner_sof(const Bytes& f) { return std::find(f.begin() + 1, f.end(), kSof) != f.end(); }

// A random valid frame (movement control or a broadcast subset) whose only 0xAA is its SOF, so that
// error counts are exactly predictable.
Bytes clean_frame(std::mt19937& rng, uint16_t seq) {
  std::uniform_real_distribution<float> u(-50.0f, 50.0f);
  while (true) {
    DataBuffer data;
    if (rng() % 2 == 0) {
      encode(MovementControl{kFlagAngleThrustYawRateBody, u(rng), u(rng), u(rng), u(rng)}, data);
    } else {
      Broadcast b;
      b.attitude = QuaternionItem{u(rng), u(rng), u(rng), u(rng)};
      b.velocity = VelocityItem{u(rng), u(rng), u(rng), 1};
      b.flight_status = 3;
      b.keep_only(static_cast<uint16_t>(rng() & kBroadcastAllItems));
      encode(b, BroadcastLayout::kM100, data);
    }
    auto f = encode_frame(FrameParams{static_cast<uint8_t>(rng() % 32), false, seq}, data.bytes());
    if (f && !has_inner_sof(*f)) return *f;
    ++seq;
  }
}

Bytes garbage(std::mt19937& rng, size_t n, bool allow_sof) {
  Bytes g(n);
  for (auto& b : g) {
    do {
      b = static_cast<uint8_t>(rng() % 10 == 0 ? kSof : rng());
    } while (!allow_sof && b == kSof);
  }
  return g;
}

struct Fed {
  std::vector<Frame> frames;
  DecoderStats stats;
  size_t buffered = 0;
};

Fed feed_in_chunks(const Bytes& stream, std::mt19937& rng, size_t max_chunk, DecoderOptions options = {}) {
  StreamDecoder d(options);
  Fed out;
  size_t pos = 0;
  while (pos < stream.size()) {
    const size_t n = std::min(stream.size() - pos, 1 + rng() % max_chunk);
    d.feed(std::span(stream).subspan(pos, n), [&](const FrameView& f) { out.frames.push_back(Frame::from_view(f)); });
    pos += n;
  }
  out.stats = d.stats();
  out.buffered = d.buffered();
  return out;
}

TEST(N1StreamDecoder, BackToBackFramesAnyChunking) {
  std::mt19937 rng(42);
  std::vector<Bytes> frames;
  Bytes stream;
  for (uint16_t i = 0; i < 200; ++i) {
    frames.push_back(clean_frame(rng, i));
    stream.insert(stream.end(), frames.back().begin(), frames.back().end());
  }
  for (size_t max_chunk : {size_t{1}, size_t{7}, size_t{64}, size_t{5000}}) {
    auto fed = feed_in_chunks(stream, rng, max_chunk);
    ASSERT_EQ(fed.frames.size(), frames.size()) << max_chunk;
    for (size_t i = 0; i < frames.size(); ++i) EXPECT_EQ(fed.frames[i].bytes, frames[i]);
    EXPECT_EQ(fed.stats.discarded_bytes, 0u);
    EXPECT_EQ(fed.stats.crc16_errors + fed.stats.crc32_errors, 0u);
    EXPECT_EQ(fed.stats.bytes_in, stream.size());
  }
}

TEST(N1StreamDecoder, GarbageTruncationAndBitFlipsCountedExactly) {
  std::mt19937 rng(2024);
  Bytes stream;
  std::vector<Bytes> valid;
  uint64_t expect_crc16 = 0, expect_crc32 = 0;
  uint16_t seq = 0;
  for (int round = 0; round < 600; ++round) {
    const int kind = static_cast<int>(rng() % 4);
    if (kind == 0) {  // garbage without SOF bytes
      const Bytes g = garbage(rng, 1 + rng() % 80, false);
      stream.insert(stream.end(), g.begin(), g.end());
    } else if (kind == 1) {  // truncated frame
      Bytes f = clean_frame(rng, seq++);
      const size_t cut = 1 + rng() % (f.size() - 1);
      f.resize(cut);
      (cut >= kHeaderLen ? expect_crc32 : expect_crc16) += 1;
      stream.insert(stream.end(), f.begin(), f.end());
    } else if (kind == 2) {  // one flipped bit, not in SOF, not creating a new 0xAA
      Bytes f = clean_frame(rng, seq++);
      size_t pos;
      uint8_t flipped;
      do {
        pos = 1 + rng() % (f.size() - 1);
        flipped = static_cast<uint8_t>(f[pos] ^ (1u << (rng() % 8)));
      } while (flipped == kSof);
      f[pos] = flipped;
      (pos < kHeaderLen ? expect_crc16 : expect_crc32) += 1;
      stream.insert(stream.end(), f.begin(), f.end());
    }
    // A valid frame after every event.
    valid.push_back(clean_frame(rng, seq++));
    stream.insert(stream.end(), valid.back().begin(), valid.back().end());
  }
  const Bytes tail(kMaxFrameLen + 1, 0x00);  // flushes a truncated candidate still waiting
  stream.insert(stream.end(), tail.begin(), tail.end());

  for (size_t max_chunk : {size_t{1}, size_t{13}, size_t{300}, size_t{100000}}) {
    auto fed = feed_in_chunks(stream, rng, max_chunk);
    ASSERT_EQ(fed.frames.size(), valid.size()) << "chunks up to " << max_chunk;
    size_t valid_bytes = 0;
    for (size_t i = 0; i < valid.size(); ++i) {
      EXPECT_EQ(fed.frames[i].bytes, valid[i]) << i;
      valid_bytes += valid[i].size();
    }
    EXPECT_EQ(fed.stats.frames, valid.size());
    EXPECT_EQ(fed.stats.crc16_errors, expect_crc16);
    EXPECT_EQ(fed.stats.crc32_errors, expect_crc32);
    EXPECT_EQ(fed.stats.invalid_headers, 0u);
    EXPECT_EQ(fed.stats.bytes_in, stream.size());
    EXPECT_EQ(fed.stats.discarded_bytes + valid_bytes + fed.buffered, stream.size());
    EXPECT_EQ(fed.buffered, 0u);
  }
  EXPECT_GT(expect_crc16, 50u);
  EXPECT_GT(expect_crc32, 50u);
}

TEST(N1StreamDecoder, RandomGarbageWithSofsNeverLosesAValidFrame) {
  std::mt19937 rng(99);
  Bytes stream;
  std::vector<Bytes> valid;
  for (uint16_t i = 0; i < 500; ++i) {
    const Bytes g = garbage(rng, rng() % 200, true);  // 10 % of garbage bytes are 0xAA
    stream.insert(stream.end(), g.begin(), g.end());
    DataBuffer data;
    encode(MovementControl{0x2A, float(i), -float(i), 42.0f, 0.0f}, data);
    valid.push_back(*encode_frame(FrameParams{0, false, i}, data.bytes()));  // may contain 0xAA
    stream.insert(stream.end(), valid.back().begin(), valid.back().end());
  }
  const Bytes tail(kMaxFrameLen + 1, 0x00);
  stream.insert(stream.end(), tail.begin(), tail.end());
  auto fed = feed_in_chunks(stream, rng, 97);
  ASSERT_EQ(fed.frames.size(), valid.size());
  for (size_t i = 0; i < valid.size(); ++i) EXPECT_EQ(fed.frames[i].bytes, valid[i]);
  EXPECT_GT(fed.stats.crc16_errors, 1000u);  // every garbage 0xAA is a failed candidate
}

TEST(N1StreamDecoder, OversizeFramesSkippedWithEthForkLimit) {
  std::mt19937 rng(5);
  Bytes big_data(300);
  big_data[0] = 0x05;
  big_data[1] = 0x05;
  for (size_t i = 2; i < big_data.size(); ++i) big_data[i] = static_cast<uint8_t>(i % 100);
  const Bytes big = *encode_frame(FrameParams{}, big_data);
  ASSERT_FALSE(has_inner_sof(big));
  const Bytes a = clean_frame(rng, 1), b = clean_frame(rng, 2);
  Bytes stream = a;
  stream.insert(stream.end(), big.begin(), big.end());
  stream.insert(stream.end(), b.begin(), b.end());

  auto eth = feed_in_chunks(stream, rng, 50, DecoderOptions{kEthForkMaxFrameLen});
  ASSERT_EQ(eth.frames.size(), 2u);
  EXPECT_EQ(eth.frames[0].bytes, a);
  EXPECT_EQ(eth.frames[1].bytes, b);
  EXPECT_EQ(eth.stats.oversize_frames, 1u);
  EXPECT_EQ(eth.stats.discarded_bytes, big.size());

  auto full = feed_in_chunks(stream, rng, 50);
  EXPECT_EQ(full.frames.size(), 3u);
  EXPECT_EQ(full.stats.oversize_frames, 0u);
  EXPECT_FALSE(DecoderOptions{5}.validate());
  EXPECT_FALSE(DecoderOptions{2000}.validate());
  EXPECT_THROW(StreamDecoder(DecoderOptions{2000}), std::invalid_argument);
}

TEST(N1StreamDecoder, InvalidHeaderWithGoodCrcIsCounted) {
  // VER = 1 with a correct CRC16: counted as invalid, not trusted.
  FrameHeader h;
  h.len = 40;
  h.version = 1;
  std::array<uint8_t, kHeaderLen> hdr;
  write_header(h, hdr);
  std::mt19937 rng(3);
  const Bytes ok = clean_frame(rng, 3);
  Bytes stream(hdr.begin(), hdr.end());
  stream.insert(stream.end(), ok.begin(), ok.end());
  StreamDecoder d;
  auto frames = d.feed(stream);
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(d.stats().invalid_headers, 1u);
  EXPECT_FALSE(parse_header(hdr));
}

TEST(N1StreamDecoder, BoundedMemoryOnEndlessGarbage) {
  std::mt19937 rng(11);
  StreamDecoder d;
  for (int i = 0; i < 200; ++i) {
    const Bytes g = garbage(rng, 4096, true);
    EXPECT_TRUE(d.feed(g).empty());
    EXPECT_LE(d.buffered(), kMaxFrameLen);
  }
  EXPECT_EQ(d.stats().discarded_bytes + d.buffered(), 200u * 4096u);
}

}  // namespace
}  // namespace kestrel::n1
