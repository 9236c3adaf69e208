#include "common/n1/aes.h"

#include <openssl/evp.h>

#include <cstring>
#include <stdexcept>

namespace kestrel::n1 {

Result<AppKey> parse_app_key(std::string_view hex) {
  if (hex.size() != 64) {
    return make_error("app key: expected 64 hex digits, got " + std::to_string(hex.size()) + " characters");
  }
  auto nibble = [](char c) -> int {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
  };
  AppKey key{};
  for (size_t i = 0; i < 32; ++i) {
    const int hi = nibble(hex[2 * i]), lo = nibble(hex[2 * i + 1]);
    if (hi < 0 || lo < 0) {
      return make_error("app key: character " + std::to_string(hi < 0 ? 2 * i : 2 * i + 1) +
                        " is not a hex digit");
    }
    key[i] = static_cast<uint8_t>(hi << 4 | lo);
  }
  return key;
}

std::string app_key_to_hex(const AppKey& key) {
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string s;
  s.reserve(64);
  for (uint8_t b : key) {
    s.push_back(kDigits[b >> 4]);
    s.push_back(kDigits[b & 0xF]);
  }
  return s;
}

struct Aes256Ecb::Impl {
  EVP_CIPHER_CTX* enc = nullptr;
  EVP_CIPHER_CTX* dec = nullptr;
  ~Impl() {
    EVP_CIPHER_CTX_free(enc);
    EVP_CIPHER_CTX_free(dec);
  }
};

Aes256Ecb::Aes256Ecb(const AppKey& key) : impl_(std::make_unique<Impl>()) {
  impl_->enc = EVP_CIPHER_CTX_new();
  impl_->dec = EVP_CIPHER_CTX_new();
  if (!impl_->enc || !impl_->dec ||
      EVP_EncryptInit_ex(impl_->enc, EVP_aes_256_ecb(), nullptr, key.data(), nullptr) != 1 ||
      EVP_DecryptInit_ex(impl_->dec, EVP_aes_256_ecb(), nullptr, key.data(), nullptr) != 1) {
    throw std::runtime_error("AES-256-ECB: OpenSSL could not set up the cipher");
  }
  // Padding is done here (the header's PADDING field), not by OpenSSL.
  EVP_CIPHER_CTX_set_padding(impl_->enc, 0);
  EVP_CIPHER_CTX_set_padding(impl_->dec, 0);
}

Aes256Ecb::~Aes256Ecb() = default;
Aes256Ecb::Aes256Ecb(Aes256Ecb&&) noexcept = default;
Aes256Ecb& Aes256Ecb::operator=(Aes256Ecb&&) noexcept = default;

Result<size_t> Aes256Ecb::encrypt(std::span<const uint8_t> plain, std::span<uint8_t> out,
                                  uint8_t* padding) const {
  const uint8_t pad = padding_for(plain.size());
  const size_t total = plain.size() + pad;
  if (out.size() < total) {
    return make_error("AES encrypt: output of " + std::to_string(out.size()) + " bytes, need " +
                      std::to_string(total));
  }
  // ECB encrypts block by block, so the padded plaintext can be built in `out` and encrypted in
  // place (OpenSSL allows in == out).
  if (out.data() != plain.data()) std::memmove(out.data(), plain.data(), plain.size());
  std::memset(out.data() + plain.size(), pad, pad);
  int n = 0;
  if (EVP_EncryptUpdate(impl_->enc, out.data(), &n, out.data(), static_cast<int>(total)) != 1 ||
      static_cast<size_t>(n) != total) {
    return make_error("AES encrypt: OpenSSL failed");
  }
  if (padding) *padding = pad;
  return total;
}

Result<size_t> Aes256Ecb::decrypt(std::span<const uint8_t> cipher, uint8_t padding,
                                  std::span<uint8_t> out) const {
  if (cipher.empty() || cipher.size() % kAesBlockLen != 0) {
    return make_error("AES decrypt: " + std::to_string(cipher.size()) +
                      " bytes of ciphertext is not a positive multiple of 16");
  }
  if (padding == 0 || padding > kAesBlockLen || padding > cipher.size()) {
    return make_error("AES decrypt: PADDING " + std::to_string(padding) + " is not in 1..16");
  }
  if (out.size() < cipher.size()) {
    return make_error("AES decrypt: output of " + std::to_string(out.size()) + " bytes, need " +
                      std::to_string(cipher.size()));
  }
  int n = 0;
  if (EVP_DecryptUpdate(impl_->dec, out.data(), &n, cipher.data(), static_cast<int>(cipher.size())) != 1 ||
      static_cast<size_t>(n) != cipher.size()) {
    return make_error("AES decrypt: OpenSSL failed");
  }
  return cipher.size() - padding;
}

}  // namespace kestrel::n1
