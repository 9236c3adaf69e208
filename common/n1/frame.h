// The N1 OPEN-protocol frame (../shared/docs/n1-protocol.md, "Frame"): encoding, one-shot decoding
// and a streaming decoder that resynchronises after garbage. No I/O.
//
//  byte 0     SOF 0xAA
//  bytes 1-2  bits 0-9 LEN (total frame length), bits 10-15 VER (0)
//  byte 3     bits 0-4 SESSION, bit 5 ACK
//  byte 4     bits 0-4 PADDING, bits 5-7 ENC
//  bytes 5-7  reserved 0
//  bytes 8-9  SEQ
//  bytes 10-11 CRC16 over bytes 0-9
//  DATA, then CRC32 over everything before it. A header-only frame (LEN 12) has neither.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "common/n1/bytes.h"
#include "common/n1/result.h"

namespace kestrel::n1 {

class Aes256Ecb;

inline constexpr uint8_t kSof = 0xAA;
inline constexpr size_t kHeaderLen = 12;
inline constexpr size_t kCrc32Len = 4;
/// LEN is 10 bits: the largest frame [bytes].
inline constexpr size_t kMaxFrameLen = 1023;
static_assert(kMaxDataLen == kMaxFrameLen - kHeaderLen - kCrc32Len);
/// The ETH fork (mav_dji_ros_interface) has a 256-byte receive buffer: frames of LEN >= 256 are
/// dropped there. Use as DecoderOptions::max_frame_len to behave like it.
inline constexpr size_t kEthForkMaxFrameLen = 255;
inline constexpr uint8_t kMaxSession = 31;
/// Sessions 2..31 are the reliable ones (ACK, retransmission).
inline constexpr uint8_t kFirstReliableSession = 2;

enum class Encryption : uint8_t { kNone = 0, kAes256 = 1 };

/// The decoded fields of a frame header.
struct FrameHeader {
  uint16_t len = kHeaderLen;  // LEN: total frame length [bytes]
  uint8_t version = 0;        // VER: 0
  uint8_t session = 0;        // SESSION 0..31
  bool ack = false;           // ACK: this frame is an acknowledgement
  uint8_t padding = 0;        // PADDING: AES padding bytes inside DATA
  Encryption enc = Encryption::kNone;
  uint16_t seq = 0;           // SEQ
  /// Length of DATA as on the wire (ciphertext when encrypted) [bytes].
  size_t data_len() const { return len > kHeaderLen ? len - kHeaderLen - kCrc32Len : 0; }
  friend bool operator==(const FrameHeader&, const FrameHeader&) = default;
};

/// Writes the 12 header bytes (CRC16 included) for `h` into `out`.
void write_header(const FrameHeader& h, std::span<uint8_t, kHeaderLen> out);
/// Parses and checks 12 header bytes: SOF, CRC16, VER = 0, LEN in {12} or 16..1023.
Result<FrameHeader> parse_header(std::span<const uint8_t> bytes);

/// A frame inside someone else's buffer (valid as long as that buffer is).
struct FrameView {
  FrameHeader header;
  std::span<const uint8_t> data;   // DATA as on the wire (ciphertext when header.enc = kAes256)
  std::span<const uint8_t> bytes;  // the whole frame
};

/// An owning frame.
struct Frame {
  FrameHeader header;
  Bytes data;   // DATA as on the wire
  Bytes bytes;  // the whole frame
  static Frame from_view(const FrameView& v) {
    return Frame{v.header, Bytes(v.data.begin(), v.data.end()), Bytes(v.bytes.begin(), v.bytes.end())};
  }
  FrameView view() const { return FrameView{header, data, bytes}; }
};

/// What the sender chooses for a frame; LEN, PADDING and ENC follow from DATA and the cipher.
struct FrameParams {
  uint8_t session = 0;  // 0..31
  bool ack = false;
  uint16_t seq = 0;
};

/// Frame length [bytes] for `plain_len` bytes of DATA, plain or encrypted.
size_t frame_len_for(size_t plain_len, bool encrypted);

/// Encodes one frame into `out` (at least frame_len_for(...) bytes). With a cipher, DATA is
/// encrypted (ENC = 1, PADDING set) and both CRCs cover the ciphertext. Empty DATA gives a
/// header-only frame (LEN 12, no CRC32, never encrypted). Returns the frame length.
Result<size_t> encode_frame(const FrameParams& params, std::span<const uint8_t> plain_data,
                            std::span<uint8_t> out, const Aes256Ecb* cipher = nullptr);
/// Same, into a new vector.
Result<Bytes> encode_frame(const FrameParams& params, std::span<const uint8_t> plain_data,
                           const Aes256Ecb* cipher = nullptr);

/// Decodes exactly one frame (bytes.size() must equal LEN); checks both CRCs.
Result<FrameView> decode_frame(std::span<const uint8_t> bytes);

/// The plaintext DATA of a frame: `frame.data` itself when not encrypted, otherwise decrypted into
/// `scratch` (at least frame.data.size() bytes) with `cipher` (error when null).
Result<std::span<const uint8_t>> plain_data(const FrameView& frame, const Aes256Ecb* cipher,
                                            std::span<uint8_t> scratch);

struct DecoderOptions {
  /// Largest LEN accepted [bytes]; longer frames are counted as oversize and skipped.
  /// kMaxFrameLen (1023) by default; kEthForkMaxFrameLen (255) to behave like the ETH fork.
  size_t max_frame_len = kMaxFrameLen;
  Status validate() const;
};

struct DecoderStats {
  uint64_t bytes_in = 0;         // every byte fed
  uint64_t frames = 0;           // valid frames delivered
  uint64_t crc16_errors = 0;     // SOF followed by a header whose CRC16 fails
  uint64_t crc32_errors = 0;     // good header, bad CRC32 (corrupt or truncated frame)
  uint64_t invalid_headers = 0;  // good CRC16 but impossible LEN or VER != 0
  uint64_t oversize_frames = 0;  // good header with LEN > max_frame_len
  uint64_t discarded_bytes = 0;  // bytes that were not part of a delivered frame
  friend bool operator==(const DecoderStats&, const DecoderStats&) = default;
};

/// Streaming decoder: feed byte chunks of any size; yields every complete valid frame in order.
///
/// It searches SOF, validates the header's CRC16 before trusting LEN, then waits for LEN bytes and
/// checks CRC32. On any failure it drops only the SOF byte and searches the next SOF inside what it
/// has buffered, so a valid frame that began inside a corrupt or truncated one is still found.
/// Memory is one frame buffer of max_frame_len bytes; it never blocks and never allocates in feed().
class StreamDecoder {
 public:
  /// Throws std::invalid_argument when options.validate() fails.
  explicit StreamDecoder(DecoderOptions options = {});

  /// Feeds bytes; calls on_frame(const FrameView&) for each valid frame. The view points into the
  /// decoder's buffer and is valid only during the call.
  template <typename OnFrame>
  void feed(std::span<const uint8_t> bytes, OnFrame&& on_frame) {
    while (auto frame = next(bytes)) on_frame(*frame);
  }
  /// Convenience: feeds bytes and returns owning copies of the frames found.
  std::vector<Frame> feed(std::span<const uint8_t> bytes);

  /// Lower-level step: consumes bytes from the front of `in` until one frame is complete (returned)
  /// or `in` is exhausted (nullopt). The view is valid until the next call.
  std::optional<FrameView> next(std::span<const uint8_t>& in);

  const DecoderStats& stats() const { return stats_; }
  const DecoderOptions& options() const { return options_; }
  /// Bytes held waiting for the rest of a frame.
  size_t buffered() const { return size_; }
  /// Drops buffered bytes (counted as discarded) and keeps the statistics.
  void reset();

 private:
  // Drops buf_[0] and everything up to the next SOF in the buffer.
  void resync();
  // Checks the buffered candidate; returns a frame when complete and valid.
  std::optional<FrameView> try_frame();

  DecoderOptions options_;
  DecoderStats stats_;
  std::array<uint8_t, kMaxFrameLen> buf_{};
  size_t size_ = 0;
  size_t deliver_pending_ = 0;  // bytes of the frame last returned, dropped on the next call
  std::optional<FrameHeader> header_;  // validated header of the buffered candidate
};

}  // namespace kestrel::n1
