// Optional AES-256-ECB encryption of a frame's DATA with the 32-byte application key
// (../shared/docs/n1-protocol.md, "Encryption"). OpenSSL EVP underneath.
//
// PADDING = 16 - (len % 16) (so 1..16 bytes; a multiple of 16 gains a whole block), the padding
// bytes carry the value PADDING (PKCS#7 style). Decryption does not check the padding's content
// (what DJI's side puts there is not documented): it strips PADDING bytes as the header says.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>

#include "common/n1/result.h"

namespace kestrel::n1 {

inline constexpr size_t kAesBlockLen = 16;
using AppKey = std::array<uint8_t, 32>;

/// Parses the application key as DJI prints it: 64 hex digits (case-insensitive).
Result<AppKey> parse_app_key(std::string_view hex64);
/// The key as 64 lower-case hex digits.
std::string app_key_to_hex(const AppKey& key);

/// AES-256-ECB with one key. Keeps its OpenSSL contexts: not thread-safe, use one per thread.
class Aes256Ecb {
 public:
  explicit Aes256Ecb(const AppKey& key);
  ~Aes256Ecb();
  Aes256Ecb(Aes256Ecb&&) noexcept;
  Aes256Ecb& operator=(Aes256Ecb&&) noexcept;
  Aes256Ecb(const Aes256Ecb&) = delete;
  Aes256Ecb& operator=(const Aes256Ecb&) = delete;

  /// Padding bytes added to `plain_len` plaintext bytes: 16 - plain_len % 16.
  static uint8_t padding_for(size_t plain_len) {
    return static_cast<uint8_t>(kAesBlockLen - plain_len % kAesBlockLen);
  }
  /// Encrypts `plain` into `out` (needs plain.size() + padding_for(plain.size()) bytes).
  /// Returns the ciphertext length; sets *padding.
  Result<size_t> encrypt(std::span<const uint8_t> plain, std::span<uint8_t> out,
                         uint8_t* padding) const;
  /// Decrypts `cipher` (a multiple of 16 bytes) into `out` (cipher.size() bytes) and returns the
  /// plaintext length cipher.size() - padding.
  Result<size_t> decrypt(std::span<const uint8_t> cipher, uint8_t padding,
                         std::span<uint8_t> out) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace kestrel::n1
