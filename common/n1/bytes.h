// Little-endian byte writing and reading for N1 payloads, with fixed capacity (no allocation).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <vector>

namespace kestrel::n1 {

using Bytes = std::vector<uint8_t>;

/// Largest DATA of one frame [bytes]: 1023 - 12 (header) - 4 (CRC32).
inline constexpr size_t kMaxDataLen = 1007;

/// A DATA buffer of fixed capacity kMaxDataLen, filled little-endian. Writes past the capacity are
/// dropped and flagged by overflow() (encoders check it and report an error).
class DataBuffer {
 public:
  std::span<const uint8_t> bytes() const { return {buf_.data(), size_}; }
  const uint8_t* data() const { return buf_.data(); }
  size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  bool overflow() const { return overflow_; }
  void clear() { size_ = 0; overflow_ = false; }
  Bytes to_vector() const { return Bytes(buf_.begin(), buf_.begin() + static_cast<std::ptrdiff_t>(size_)); }

  void raw(const void* src, size_t n) {
    if (n > buf_.size() - size_) { overflow_ = true; return; }
    std::memcpy(buf_.data() + size_, src, n);
    size_ += n;
  }
  void raw(std::span<const uint8_t> s) { raw(s.data(), s.size()); }
  void zeros(size_t n) {
    if (n > buf_.size() - size_) { overflow_ = true; return; }
    std::memset(buf_.data() + size_, 0, n);
    size_ += n;
  }
  void u8(uint8_t v) { raw(&v, 1); }
  void u16(uint16_t v) { uint8_t b[2] = {uint8_t(v), uint8_t(v >> 8)}; raw(b, 2); }
  void u32(uint32_t v) {
    uint8_t b[4] = {uint8_t(v), uint8_t(v >> 8), uint8_t(v >> 16), uint8_t(v >> 24)};
    raw(b, 4);
  }
  void u64(uint64_t v) { u32(uint32_t(v)); u32(uint32_t(v >> 32)); }
  void i16(int16_t v) { u16(static_cast<uint16_t>(v)); }
  void f32(float v) { uint32_t u; std::memcpy(&u, &v, 4); u32(u); }
  void f64(double v) { uint64_t u; std::memcpy(&u, &v, 8); u64(u); }

 private:
  std::array<uint8_t, kMaxDataLen> buf_{};
  size_t size_ = 0;
  bool overflow_ = false;
};

/// Reads little-endian values from a span; every read returns false (and reads nothing) when
/// fewer bytes remain than it needs.
class ByteReader {
 public:
  explicit ByteReader(std::span<const uint8_t> bytes) : bytes_(bytes) {}
  size_t offset() const { return pos_; }
  size_t remaining() const { return bytes_.size() - pos_; }
  std::span<const uint8_t> rest() const { return bytes_.subspan(pos_); }

  bool raw(void* dst, size_t n) {
    if (n > remaining()) return false;
    std::memcpy(dst, bytes_.data() + pos_, n);
    pos_ += n;
    return true;
  }
  bool skip(size_t n) {
    if (n > remaining()) return false;
    pos_ += n;
    return true;
  }
  bool u8(uint8_t& v) { return raw(&v, 1); }
  bool u16(uint16_t& v) {
    uint8_t b[2];
    if (!raw(b, 2)) return false;
    v = static_cast<uint16_t>(b[0] | (b[1] << 8));
    return true;
  }
  bool u32(uint32_t& v) {
    uint8_t b[4];
    if (!raw(b, 4)) return false;
    v = uint32_t(b[0]) | (uint32_t(b[1]) << 8) | (uint32_t(b[2]) << 16) | (uint32_t(b[3]) << 24);
    return true;
  }
  bool u64(uint64_t& v) {
    uint32_t lo = 0, hi = 0;
    if (remaining() < 8) return false;
    u32(lo);
    u32(hi);
    v = uint64_t(lo) | (uint64_t(hi) << 32);
    return true;
  }
  bool i16(int16_t& v) { uint16_t u = 0; if (!u16(u)) return false; v = static_cast<int16_t>(u); return true; }
  bool f32(float& v) { uint32_t u = 0; if (!u32(u)) return false; std::memcpy(&v, &u, 4); return true; }
  bool f64(double& v) { uint64_t u = 0; if (!u64(u)) return false; std::memcpy(&v, &u, 8); return true; }

 private:
  std::span<const uint8_t> bytes_;
  size_t pos_ = 0;
};

}  // namespace kestrel::n1
