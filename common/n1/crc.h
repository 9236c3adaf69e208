// The two checksums of the N1 OPEN protocol frame (../shared/docs/n1-protocol.md, "Frame").
//
// CRC16: CRC-16/ARC table (reflected polynomial 0xA001), initial value 0x3AA3, no final XOR,
//        over header bytes 0-9.
// CRC32: the standard reflected table (polynomial 0xEDB88320), initial value 0x00003AA3, no final
//        XOR, over every byte before the trailing CRC32.
// Both are reflected CRCs without final XOR, so running one over its region followed by the stored
// little-endian CRC gives 0 (the self-check property the decoder may use).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

namespace kestrel::n1 {

inline constexpr uint16_t kCrc16Init = 0x3AA3;
inline constexpr uint32_t kCrc32Init = 0x00003AA3;

/// CRC16 of `bytes`, continuing from `state` (default: the protocol's initial value).
uint16_t crc16(std::span<const uint8_t> bytes, uint16_t state = kCrc16Init);
/// CRC32 of `bytes`, continuing from `state` (default: the protocol's initial value).
uint32_t crc32(std::span<const uint8_t> bytes, uint32_t state = kCrc32Init);

}  // namespace kestrel::n1
