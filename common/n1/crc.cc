#include "common/n1/crc.h"

#include <array>

namespace kestrel::n1 {
namespace {

// Byte-wise tables of the reflected polynomials, built at compile time.
template <typename T, T kPoly>
constexpr std::array<T, 256> make_table() {
  std::array<T, 256> table{};
  for (unsigned i = 0; i < 256; ++i) {
    T c = static_cast<T>(i);
    for (int bit = 0; bit < 8; ++bit) c = (c & 1) ? static_cast<T>((c >> 1) ^ kPoly) : static_cast<T>(c >> 1);
    table[i] = c;
  }
  return table;
}

constexpr auto kCrc16Table = make_table<uint16_t, 0xA001>();
constexpr auto kCrc32Table = make_table<uint32_t, 0xEDB88320u>();
static_assert(kCrc16Table[1] == 0xC0C1);      // CRC-16/ARC table
static_assert(kCrc32Table[1] == 0x77073096u);  // zlib table

}  // namespace

uint16_t crc16(std::span<const uint8_t> bytes, uint16_t state) {
  for (uint8_t b : bytes) state = static_cast<uint16_t>((state >> 8) ^ kCrc16Table[(state ^ b) & 0xFF]);
  return state;
}

uint32_t crc32(std::span<const uint8_t> bytes, uint32_t state) {
  for (uint8_t b : bytes) state = (state >> 8) ^ kCrc32Table[(state ^ b) & 0xFF];
  return state;
}

}  // namespace kestrel::n1
