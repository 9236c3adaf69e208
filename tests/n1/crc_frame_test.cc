// CRCs, frame encoding and one-shot decoding, AES.
#include <gtest/gtest.h>

#include <random>

#include "common/n1/aes.h"
#include "common/n1/commands.h"
#include "common/n1/crc.h"
#include "common/n1/frame.h"

namespace kestrel::n1 {
namespace {

Bytes hex(const std::string& s) {
  Bytes out;
  for (size_t i = 0; i < s.size();) {
    if (s[i] == ' ') { ++i; continue; }
    out.push_back(static_cast<uint8_t>(std::stoi(s.substr(i, 2), nullptr, 16)));
    i += 2;
  }
  return out;
}

const Bytes kExample =
    hex("aa 23 00 00 00 00 00 00 42 00 47 1f 01 03 2a 00 00 a0 40 00 00 40 c0 00 00 2a 42 00 00 20 41 1b 7f 76 00");

TEST(N1Crc, ExampleFrameChecksums) {
  EXPECT_EQ(crc16(std::span(kExample).first(10)), 0x1f47);
  EXPECT_EQ(crc32(std::span(kExample).first(kExample.size() - 4)), 0x00767f1bu);
}

TEST(N1Crc, SelfCheckPropertyOverRandomRegions) {
  std::mt19937 rng(1234);
  for (int trial = 0; trial < 200; ++trial) {
    Bytes b(1 + rng() % 300);
    for (auto& x : b) x = static_cast<uint8_t>(rng());
    const uint16_t c16 = crc16(b);
    const uint32_t c32 = crc32(b);
    Bytes b16 = b, b32 = b;
    b16.push_back(uint8_t(c16));
    b16.push_back(uint8_t(c16 >> 8));
    for (int i = 0; i < 4; ++i) b32.push_back(uint8_t(c32 >> (8 * i)));
    EXPECT_EQ(crc16(b16), 0);
    EXPECT_EQ(crc32(b32), 0u);
  }
}

TEST(N1Crc, IncrementalEqualsOneShot) {
  const Bytes b = kExample;
  const auto s = std::span(b);
  EXPECT_EQ(crc32(s.subspan(7), crc32(s.first(7))), crc32(s));
  EXPECT_EQ(crc16(s.subspan(3, 7), crc16(s.first(3))), crc16(s.first(10)));
}

TEST(N1Frame, ExampleFrameByteForByte) {
  // Roll 5 deg, pitch -3 deg, thrust 42.5 %, yaw rate 10 deg/s, SEQ 0x42, session 0.
  const MovementControl m{kFlagAngleThrustYawRateBody, 5.0f, -3.0f, 42.5f, 10.0f};
  DataBuffer data;
  ASSERT_TRUE(encode(m, data));
  auto frame = encode_frame(FrameParams{0, false, 0x42}, data.bytes());
  ASSERT_TRUE(frame) << frame.message();
  EXPECT_EQ(*frame, kExample);
  EXPECT_EQ(frame->size(), 35u);
}

TEST(N1Frame, DecodeExample) {
  auto f = decode_frame(kExample);
  ASSERT_TRUE(f) << f.message();
  EXPECT_EQ(f->header.len, 35);
  EXPECT_EQ(f->header.session, 0);
  EXPECT_FALSE(f->header.ack);
  EXPECT_EQ(f->header.seq, 0x42);
  EXPECT_EQ(f->header.enc, Encryption::kNone);
  auto m = decode<MovementControl>(f->data);
  ASSERT_TRUE(m) << m.message();
  EXPECT_EQ(m->flag, 0x2A);
  EXPECT_EQ(m->x, 5.0f);
  EXPECT_EQ(m->y, -3.0f);
  EXPECT_EQ(m->z, 42.5f);
  EXPECT_EQ(m->yaw, 10.0f);
}

TEST(N1Frame, HeaderFieldsRoundTrip) {
  for (uint8_t session : {0, 1, 2, 17, 31}) {
    for (bool ack : {false, true}) {
      const Bytes data{0x01, 0x02, 0x03};
      auto bytes = encode_frame(FrameParams{session, ack, 0xBEEF}, data);
      ASSERT_TRUE(bytes);
      auto f = decode_frame(*bytes);
      ASSERT_TRUE(f) << f.message();
      EXPECT_EQ(f->header.session, session);
      EXPECT_EQ(f->header.ack, ack);
      EXPECT_EQ(f->header.seq, 0xBEEF);
      EXPECT_EQ(Bytes(f->data.begin(), f->data.end()), data);
    }
  }
}

TEST(N1Frame, HeaderOnlyFrame) {
  auto bytes = encode_frame(FrameParams{5, true, 7}, {});
  ASSERT_TRUE(bytes);
  EXPECT_EQ(bytes->size(), 12u);
  auto f = decode_frame(*bytes);
  ASSERT_TRUE(f) << f.message();
  EXPECT_TRUE(f->data.empty());
}

TEST(N1Frame, ErrorsNameTheProblem) {
  Bytes b = kExample;
  b[20] ^= 0x01;
  auto f = decode_frame(b);
  ASSERT_FALSE(f);
  EXPECT_NE(f.message().find("CRC32"), std::string::npos);
  b = kExample;
  b[8] ^= 0x01;
  f = decode_frame(b);
  ASSERT_FALSE(f);
  EXPECT_NE(f.message().find("CRC16"), std::string::npos);
  f = decode_frame(std::span(kExample).first(20));
  ASSERT_FALSE(f);
  EXPECT_NE(f.message().find("LEN"), std::string::npos);
  EXPECT_FALSE(encode_frame(FrameParams{32, false, 0}, Bytes{1, 2}));
  EXPECT_FALSE(encode_frame(FrameParams{0, false, 0}, Bytes(1008, 0)));
  EXPECT_TRUE(encode_frame(FrameParams{0, false, 0}, Bytes(1007, 0)));
}

TEST(N1Aes, ParseKey) {
  const std::string hex64 = "00112233445566778899aabbccddeeff00112233445566778899AABBCCDDEEFF";
  auto key = parse_app_key(hex64);
  ASSERT_TRUE(key) << key.message();
  EXPECT_EQ((*key)[1], 0x11);
  EXPECT_EQ((*key)[31], 0xFF);
  EXPECT_EQ(app_key_to_hex(*key), "00112233445566778899aabbccddeeff00112233445566778899aabbccddeeff");
  EXPECT_FALSE(parse_app_key("abc"));
  auto bad = parse_app_key(std::string(63, '0') + "g");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.message().find("character 63"), std::string::npos);
}

TEST(N1Aes, KnownAnswerFips197) {
  // FIPS-197 appendix C.3: AES-256 of 00112233..eeff with key 000102..1f.
  AppKey key;
  for (int i = 0; i < 32; ++i) key[i] = static_cast<uint8_t>(i);
  Aes256Ecb aes(key);
  const Bytes plain = hex("00112233445566778899aabbccddeeff");
  Bytes out(32);
  uint8_t padding = 0;
  auto n = aes.encrypt(plain, out, &padding);
  ASSERT_TRUE(n);
  EXPECT_EQ(*n, 32u);  // a full block of plaintext gains a whole padding block
  EXPECT_EQ(padding, 16);
  EXPECT_EQ(Bytes(out.begin(), out.begin() + 16), hex("8ea2b7ca516745bfeafc49904b496089"));
}

TEST(N1Aes, FrameRoundTripEveryLength) {
  AppKey key;
  for (int i = 0; i < 32; ++i) key[i] = static_cast<uint8_t>(0xA0 + i);
  Aes256Ecb aes(key);
  std::mt19937 rng(7);
  for (size_t len = 1; len <= 100; ++len) {
    Bytes data(len);
    for (auto& x : data) x = static_cast<uint8_t>(rng());
    auto bytes = encode_frame(FrameParams{3, false, static_cast<uint16_t>(len)}, data, &aes);
    ASSERT_TRUE(bytes) << bytes.message();
    auto f = decode_frame(*bytes);  // both CRCs are over the ciphertext
    ASSERT_TRUE(f) << f.message();
    EXPECT_EQ(f->header.enc, Encryption::kAes256);
    EXPECT_EQ(f->header.padding, 16 - len % 16);
    EXPECT_EQ(f->data.size() % 16, 0u);
    EXPECT_NE(Bytes(f->data.begin(), f->data.begin() + static_cast<long>(len)), data);
    std::array<uint8_t, kMaxDataLen + 16> scratch;
    auto plain = plain_data(*f, &aes, scratch);
    ASSERT_TRUE(plain) << plain.message();
    EXPECT_EQ(Bytes(plain->begin(), plain->end()), data);
    EXPECT_FALSE(plain_data(*f, nullptr, scratch));
  }
  // Largest plaintext that still fits once padded: 1007 - 16 rounded to the block below.
  EXPECT_TRUE(encode_frame(FrameParams{}, Bytes(1007 - 16, 1), &aes));
  EXPECT_FALSE(encode_frame(FrameParams{}, Bytes(1007, 1), &aes));
}

}  // namespace
}  // namespace kestrel::n1
