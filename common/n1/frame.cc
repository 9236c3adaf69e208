#include "common/n1/frame.h"

#include <algorithm>
#include <cstring>
#include <stdexcept>
#include <string>

#include "common/n1/aes.h"
#include "common/n1/crc.h"

namespace kestrel::n1 {
namespace {

void put_u16(uint8_t* p, uint16_t v) {
  p[0] = static_cast<uint8_t>(v);
  p[1] = static_cast<uint8_t>(v >> 8);
}
void put_u32(uint8_t* p, uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<uint8_t>(v >> (8 * i));
}
uint16_t get_u16(const uint8_t* p) { return static_cast<uint16_t>(p[0] | (p[1] << 8)); }

bool valid_len(size_t len) { return len == kHeaderLen || (len >= kHeaderLen + kCrc32Len && len <= kMaxFrameLen); }

// Header fields without the CRC checks, from bytes 0-9.
FrameHeader raw_header(const uint8_t* b) {
  FrameHeader h;
  const uint16_t len_ver = get_u16(b + 1);
  h.len = len_ver & 0x03FF;
  h.version = static_cast<uint8_t>(len_ver >> 10);
  h.session = b[3] & 0x1F;
  h.ack = (b[3] >> 5) & 1;
  h.padding = b[4] & 0x1F;
  h.enc = static_cast<Encryption>(b[4] >> 5);
  h.seq = get_u16(b + 8);
  return h;
}

}  // namespace

void write_header(const FrameHeader& h, std::span<uint8_t, kHeaderLen> out) {
  uint8_t* b = out.data();
  b[0] = kSof;
  put_u16(b + 1, static_cast<uint16_t>((h.len & 0x03FF) | ((h.version & 0x3F) << 10)));
  b[3] = static_cast<uint8_t>((h.session & 0x1F) | (h.ack ? 0x20 : 0));
  b[4] = static_cast<uint8_t>((h.padding & 0x1F) | ((static_cast<uint8_t>(h.enc) & 0x07) << 5));
  b[5] = b[6] = b[7] = 0;
  put_u16(b + 8, h.seq);
  put_u16(b + 10, crc16(std::span<const uint8_t>(b, 10)));
}

Result<FrameHeader> parse_header(std::span<const uint8_t> bytes) {
  if (bytes.size() < kHeaderLen) {
    return make_error("frame header: " + std::to_string(bytes.size()) + " bytes, need 12");
  }
  if (bytes[0] != kSof) return make_error("frame header: byte 0 is not SOF 0xAA");
  const uint16_t stored = get_u16(bytes.data() + 10);
  const uint16_t computed = crc16(bytes.first(10));
  if (stored != computed) return make_error("frame header: CRC16 mismatch (bytes 10-11)");
  const FrameHeader h = raw_header(bytes.data());
  if (h.version != 0) return make_error("frame header: VER " + std::to_string(h.version) + ", expected 0");
  if (!valid_len(h.len)) {
    return make_error("frame header: LEN " + std::to_string(h.len) + " is not 12 or 16..1023");
  }
  if (h.enc != Encryption::kNone && h.enc != Encryption::kAes256) {
    return make_error("frame header: unknown ENC " + std::to_string(static_cast<int>(h.enc)));
  }
  return h;
}

size_t frame_len_for(size_t plain_len, bool encrypted) {
  if (plain_len == 0) return kHeaderLen;
  const size_t data_len = encrypted ? plain_len + Aes256Ecb::padding_for(plain_len) : plain_len;
  return kHeaderLen + data_len + kCrc32Len;
}

Result<size_t> encode_frame(const FrameParams& params, std::span<const uint8_t> plain,
                            std::span<uint8_t> out, const Aes256Ecb* cipher) {
  if (params.session > kMaxSession) {
    return make_error("encode frame: session " + std::to_string(params.session) + " is not 0..31");
  }
  const bool encrypt = cipher != nullptr && !plain.empty();
  const size_t len = frame_len_for(plain.size(), encrypt);
  if (len > kMaxFrameLen) {
    return make_error("encode frame: " + std::to_string(plain.size()) +
                      " bytes of DATA make a frame of " + std::to_string(len) + " bytes, max 1023");
  }
  if (out.size() < len) {
    return make_error("encode frame: output buffer of " + std::to_string(out.size()) +
                      " bytes, frame needs " + std::to_string(len));
  }
  FrameHeader h;
  h.len = static_cast<uint16_t>(len);
  h.session = params.session;
  h.ack = params.ack;
  h.seq = params.seq;
  if (encrypt) {
    uint8_t padding = 0;
    auto n = cipher->encrypt(plain, out.subspan(kHeaderLen, len - kHeaderLen - kCrc32Len), &padding);
    if (!n) return n.error();
    h.enc = Encryption::kAes256;
    h.padding = padding;
  } else if (!plain.empty()) {
    std::memmove(out.data() + kHeaderLen, plain.data(), plain.size());
  }
  write_header(h, out.first<kHeaderLen>());
  if (len > kHeaderLen) put_u32(out.data() + len - kCrc32Len, crc32(out.first(len - kCrc32Len)));
  return len;
}

Result<Bytes> encode_frame(const FrameParams& params, std::span<const uint8_t> plain,
                           const Aes256Ecb* cipher) {
  Bytes out(frame_len_for(plain.size(), cipher != nullptr && !plain.empty()));
  auto n = encode_frame(params, plain, out, cipher);
  if (!n) return n.error();
  out.resize(*n);
  return out;
}

Result<FrameView> decode_frame(std::span<const uint8_t> bytes) {
  auto h = parse_header(bytes);
  if (!h) return h.error();
  if (bytes.size() != h->len) {
    return make_error("decode frame: " + std::to_string(bytes.size()) + " bytes given, LEN says " +
                      std::to_string(h->len));
  }
  if (h->len > kHeaderLen && crc32(bytes) != 0) {
    // Self-check: the CRC32 over the frame including its stored CRC32 is 0.
    return make_error("decode frame: CRC32 mismatch (last 4 bytes)");
  }
  return FrameView{*h, bytes.subspan(kHeaderLen, h->data_len()), bytes};
}

Result<std::span<const uint8_t>> plain_data(const FrameView& frame, const Aes256Ecb* cipher,
                                            std::span<uint8_t> scratch) {
  if (frame.header.enc == Encryption::kNone) return frame.data;
  if (!cipher) return make_error("frame is encrypted (ENC 1) and no key is set");
  auto n = cipher->decrypt(frame.data, frame.header.padding, scratch);
  if (!n) return n.error();
  return std::span<const uint8_t>(scratch.data(), *n);
}

Status DecoderOptions::validate() const {
  if (max_frame_len < kHeaderLen + kCrc32Len + 2 || max_frame_len > kMaxFrameLen) {
    return make_error("decoder: max_frame_len " + std::to_string(max_frame_len) +
                      " is not in 18..1023");
  }
  return Ok{};
}

StreamDecoder::StreamDecoder(DecoderOptions options) : options_(options) {
  if (auto s = options_.validate(); !s) throw std::invalid_argument(s.message());
}

std::vector<Frame> StreamDecoder::feed(std::span<const uint8_t> bytes) {
  std::vector<Frame> frames;
  feed(bytes, [&](const FrameView& f) { frames.push_back(Frame::from_view(f)); });
  return frames;
}

void StreamDecoder::reset() {
  stats_.discarded_bytes += size_ - deliver_pending_;
  size_ = 0;
  deliver_pending_ = 0;
  header_.reset();
}

void StreamDecoder::resync() {
  header_.reset();
  const uint8_t* begin = buf_.data();
  const uint8_t* next_sof = std::find(begin + 1, begin + size_, kSof);
  const size_t drop = static_cast<size_t>(next_sof - begin);
  stats_.discarded_bytes += drop;
  std::memmove(buf_.data(), buf_.data() + drop, size_ - drop);
  size_ -= drop;
}

std::optional<FrameView> StreamDecoder::try_frame() {
  // Precondition: buf_[0] == SOF. Loops over candidates inside the buffer until one needs more
  // bytes or one is complete.
  while (size_ > 0) {
    if (!header_) {
      if (size_ < kHeaderLen) return std::nullopt;
      if (crc16(std::span<const uint8_t>(buf_.data(), kHeaderLen)) != 0) {
        ++stats_.crc16_errors;
        resync();
        continue;
      }
      const FrameHeader h = raw_header(buf_.data());
      if (h.version != 0 || !valid_len(h.len) || static_cast<uint8_t>(h.enc) > 1) {
        ++stats_.invalid_headers;
        resync();
        continue;
      }
      if (h.len > options_.max_frame_len) {
        ++stats_.oversize_frames;
        resync();
        continue;
      }
      header_ = h;
    }
    if (size_ < header_->len) return std::nullopt;
    const size_t len = header_->len;
    if (len > kHeaderLen && crc32(std::span<const uint8_t>(buf_.data(), len)) != 0) {
      ++stats_.crc32_errors;
      resync();
      continue;
    }
    ++stats_.frames;
    deliver_pending_ = len;
    const std::span<const uint8_t> bytes(buf_.data(), len);
    return FrameView{*header_, bytes.subspan(kHeaderLen, header_->data_len()), bytes};
  }
  return std::nullopt;
}

std::optional<FrameView> StreamDecoder::next(std::span<const uint8_t>& in) {
  if (deliver_pending_ > 0) {
    std::memmove(buf_.data(), buf_.data() + deliver_pending_, size_ - deliver_pending_);
    size_ -= deliver_pending_;
    deliver_pending_ = 0;
    header_.reset();
    // What followed the delivered frame may not start with SOF.
    if (size_ > 0 && buf_[0] != kSof) {
      const uint8_t* next_sof = std::find(buf_.data(), buf_.data() + size_, kSof);
      const size_t drop = static_cast<size_t>(next_sof - buf_.data());
      stats_.discarded_bytes += drop;
      std::memmove(buf_.data(), buf_.data() + drop, size_ - drop);
      size_ -= drop;
    }
    if (auto f = try_frame()) return f;
  }
  while (true) {
    if (size_ == 0) {
      // Skip garbage straight from the input without copying it.
      const uint8_t* sof = std::find(in.data(), in.data() + in.size(), kSof);
      const size_t skip = static_cast<size_t>(sof - in.data());
      stats_.bytes_in += skip;
      stats_.discarded_bytes += skip;
      in = in.subspan(skip);
      if (in.empty()) return std::nullopt;
    }
    // Take only what the current candidate needs, so at most one frame is ever buffered.
    const size_t want = header_ ? header_->len : kHeaderLen;
    if (size_ < want) {
      const size_t take = std::min(want - size_, in.size());
      if (take == 0) return std::nullopt;
      std::memcpy(buf_.data() + size_, in.data(), take);
      size_ += take;
      stats_.bytes_in += take;
      in = in.subspan(take);
    }
    if (auto f = try_frame()) return f;
    if (in.empty() && (size_ == 0 || size_ < (header_ ? header_->len : kHeaderLen))) return std::nullopt;
  }
}

}  // namespace kestrel::n1
