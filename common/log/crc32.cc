#include "common/log/crc32.h"

#include <array>
#include <cstring>

namespace kestrel::log {
namespace {

constexpr uint32_t kReflectedPolynomial = 0xEDB88320u;
constexpr size_t kSlices = 8;  // slicing-by-8: eight bytes per step, one table per byte position

using Tables = std::array<std::array<uint32_t, 256>, kSlices>;

constexpr Tables make_tables() {
  Tables t{};
  for (uint32_t i = 0; i < 256; ++i) {
    uint32_t c = i;
    for (int bit = 0; bit < 8; ++bit) c = (c & 1u) ? (c >> 1) ^ kReflectedPolynomial : (c >> 1);
    t[0][i] = c;
  }
  // t[k][i] is the CRC of byte i followed by k zero bytes.
  for (size_t k = 1; k < kSlices; ++k) {
    for (uint32_t i = 0; i < 256; ++i) t[k][i] = (t[k - 1][i] >> 8) ^ t[0][t[k - 1][i] & 0xFFu];
  }
  return t;
}

constexpr Tables kTables = make_tables();

uint32_t load_le32(const uint8_t* p) {
  return uint32_t{p[0]} | (uint32_t{p[1]} << 8) | (uint32_t{p[2]} << 16) | (uint32_t{p[3]} << 24);
}

}  // namespace

void Crc32::update(const void* data, size_t size_bytes) {
  const auto* p = static_cast<const uint8_t*>(data);
  uint32_t c = state_;
  while (size_bytes >= kSlices) {
    const uint32_t lo = load_le32(p) ^ c;
    const uint32_t hi = load_le32(p + 4);
    c = kTables[7][lo & 0xFFu] ^ kTables[6][(lo >> 8) & 0xFFu] ^ kTables[5][(lo >> 16) & 0xFFu] ^
        kTables[4][lo >> 24] ^ kTables[3][hi & 0xFFu] ^ kTables[2][(hi >> 8) & 0xFFu] ^
        kTables[1][(hi >> 16) & 0xFFu] ^ kTables[0][hi >> 24];
    p += kSlices;
    size_bytes -= kSlices;
  }
  while (size_bytes-- > 0) c = (c >> 8) ^ kTables[0][(c ^ *p++) & 0xFFu];
  state_ = c;
}

uint32_t crc32(const void* data, size_t size_bytes) {
  Crc32 crc;
  crc.update(data, size_bytes);
  return crc.value();
}

}  // namespace kestrel::log
