// CRC-32 as MCAP specifies it (the zlib / ISO-HDLC CRC: reflected polynomial 0xEDB88320, initial
// value and final XOR 0xFFFFFFFF). crc32("123456789") == 0xCBF43926.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

namespace kestrel::log {

// Incremental CRC-32: feed bytes with update() in any number of pieces, read value() at any time.
class Crc32 {
 public:
  void update(const void* data, size_t size_bytes);
  void update(std::span<const uint8_t> bytes) { update(bytes.data(), bytes.size()); }
  uint32_t value() const { return state_ ^ 0xFFFFFFFFu; }
  void reset() { state_ = 0xFFFFFFFFu; }

 private:
  uint32_t state_ = 0xFFFFFFFFu;
};

// One-shot CRC-32 of a buffer.
uint32_t crc32(const void* data, size_t size_bytes);
inline uint32_t crc32(std::span<const uint8_t> bytes) { return crc32(bytes.data(), bytes.size()); }

}  // namespace kestrel::log
