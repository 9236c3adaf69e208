// MCAP records (format version 0) as plain structs, with their exact byte layouts.
//
// Every record on disk is `opcode u8 | content length u64 | content`, little-endian. Strings are
// `u32 length | UTF-8`, maps and arrays `u32 byte length | entries`. Timestamps are u64 nanoseconds
// (Kestrel writes CLOCK_REALTIME ns since the Unix epoch). Reference: the MCAP specification
// (mcap.dev/spec) and its registry (profile "ros2": schema encoding "ros2msg", message encoding
// "cdr", channel metadata "offered_qos_profiles").
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace kestrel::log::mcap {

// 0x89 'M' 'C' 'A' 'P' '0' '\r' '\n': at the start and the end of every file.
inline constexpr std::array<uint8_t, 8> kMagic = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};
inline constexpr size_t kRecordPrefixBytes = 9;  // opcode u8 + content length u64

enum class Opcode : uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kAttachment = 0x09,
  kAttachmentIndex = 0x0A,
  kStatistics = 0x0B,
  kMetadata = 0x0C,
  kMetadataIndex = 0x0D,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

// "Schema", "Chunk", ... ; "opcode 0x42 (unknown)" for others.
std::string opcode_name(uint8_t opcode);

using KeyValueMap = std::map<std::string, std::string>;

struct Header {
  std::string profile;
  std::string library;
};

struct Footer {
  uint64_t summary_start = 0;         // file offset of the first summary record, 0 if none
  uint64_t summary_offset_start = 0;  // file offset of the first Summary Offset record, 0 if none
  uint32_t summary_crc = 0;  // CRC from summary_start through summary_offset_start, 0 = none
};

struct Schema {
  uint16_t id = 0;       // never 0
  std::string name;      // "geometry_msgs/msg/PoseStamped"
  std::string encoding;  // "ros2msg"
  std::vector<uint8_t> data;
  bool operator==(const Schema&) const = default;
};

struct Channel {
  uint16_t id = 0;
  uint16_t schema_id = 0;  // 0: no schema
  std::string topic;
  std::string message_encoding;  // "cdr"
  KeyValueMap metadata;
  bool operator==(const Channel&) const = default;
};

struct Message {
  uint16_t channel_id = 0;
  uint32_t sequence = 0;
  uint64_t log_time_ns = 0;
  uint64_t publish_time_ns = 0;
  std::vector<uint8_t> data;
};

// The fixed fields of a Chunk record; `records` is kept apart (it is large and compressed).
struct ChunkHeader {
  uint64_t message_start_time_ns = 0;
  uint64_t message_end_time_ns = 0;
  uint64_t uncompressed_size = 0;  // bytes of the records once decompressed
  uint32_t uncompressed_crc = 0;   // 0: not checked
  std::string compression;         // "", "zstd" (we read "" and "zstd"; "lz4" is rejected clearly)
  uint64_t compressed_size = 0;    // byte length of the records field as stored
};

struct MessageIndex {
  uint16_t channel_id = 0;
  // (log_time_ns, offset of the Message record in the uncompressed chunk records)
  std::vector<std::pair<uint64_t, uint64_t>> records;
};

struct ChunkIndex {
  uint64_t message_start_time_ns = 0;
  uint64_t message_end_time_ns = 0;
  uint64_t chunk_start_offset = 0;                     // file offset of the Chunk record
  uint64_t chunk_length = 0;                           // whole record, opcode and length included
  std::map<uint16_t, uint64_t> message_index_offsets;  // channel id -> file offset
  uint64_t message_index_length = 0;
  std::string compression;
  uint64_t compressed_size = 0;
  uint64_t uncompressed_size = 0;
};

struct Attachment {
  uint64_t log_time_ns = 0;
  uint64_t create_time_ns = 0;
  std::string name;
  std::string media_type;
  std::vector<uint8_t> data;
  uint32_t crc = 0;  // of all preceding fields; 0 = not checked
};

struct AttachmentIndex {
  uint64_t offset = 0;
  uint64_t length = 0;
  uint64_t log_time_ns = 0;
  uint64_t create_time_ns = 0;
  uint64_t data_size = 0;
  std::string name;
  std::string media_type;
};

struct Statistics {
  uint64_t message_count = 0;
  uint16_t schema_count = 0;
  uint32_t channel_count = 0;
  uint32_t attachment_count = 0;
  uint32_t metadata_count = 0;
  uint32_t chunk_count = 0;
  uint64_t message_start_time_ns = 0;
  uint64_t message_end_time_ns = 0;
  std::map<uint16_t, uint64_t> channel_message_counts;
};

struct Metadata {
  std::string name;
  KeyValueMap metadata;
};

struct MetadataIndex {
  uint64_t offset = 0;
  uint64_t length = 0;
  std::string name;
};

struct SummaryOffset {
  uint8_t group_opcode = 0;
  uint64_t group_start = 0;
  uint64_t group_length = 0;
};

struct DataEnd {
  uint32_t data_section_crc = 0;  // CRC of every byte from the file start to this record, 0 = none
};

// ---- Encoding: append one whole record (opcode, length, content) to `out`. ----
void append_record(std::vector<uint8_t>& out, const Header& r);
void append_record(std::vector<uint8_t>& out, const Footer& r);
void append_record(std::vector<uint8_t>& out, const Schema& r);
void append_record(std::vector<uint8_t>& out, const Channel& r);
void append_record(std::vector<uint8_t>& out, const Message& r);
// Appends the Message record without copying the payload into a Message struct first.
void append_message_record(std::vector<uint8_t>& out, uint16_t channel_id, uint32_t sequence,
                           uint64_t log_time_ns, uint64_t publish_time_ns,
                           std::span<const uint8_t> data);
// Appends a Chunk record; `records` is the stored (possibly compressed) records field.
void append_chunk_record(std::vector<uint8_t>& out, const ChunkHeader& header,
                         std::span<const uint8_t> records);
void append_record(std::vector<uint8_t>& out, const MessageIndex& r);
void append_record(std::vector<uint8_t>& out, const ChunkIndex& r);
// Fills in `crc` (the CRC of the preceding fields) when `compute_crc` is set.
void append_record(std::vector<uint8_t>& out, const Attachment& r, bool compute_crc = true);
void append_record(std::vector<uint8_t>& out, const AttachmentIndex& r);
void append_record(std::vector<uint8_t>& out, const Statistics& r);
void append_record(std::vector<uint8_t>& out, const Metadata& r);
void append_record(std::vector<uint8_t>& out, const MetadataIndex& r);
void append_record(std::vector<uint8_t>& out, const SummaryOffset& r);
void append_record(std::vector<uint8_t>& out, const DataEnd& r);

// ---- Decoding of record contents (the bytes after the 9-byte prefix). ----
// Each throws DecodeError with a field-level reason ("string length 4000000000 exceeds the 12 bytes
// left in the record") when the content is malformed; readers add the file offset and record name.
// Fields past the known ones are ignored, as the specification asks.
class DecodeError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

Header decode_header(std::span<const uint8_t> content);
Footer decode_footer(std::span<const uint8_t> content);
Schema decode_schema(std::span<const uint8_t> content);
Channel decode_channel(std::span<const uint8_t> content);
Message decode_message(std::span<const uint8_t> content);
// Returns the chunk's fixed fields and sets `records` to the stored records field (a view into
// `content`).
ChunkHeader decode_chunk(std::span<const uint8_t> content, std::span<const uint8_t>& records);
MessageIndex decode_message_index(std::span<const uint8_t> content);
ChunkIndex decode_chunk_index(std::span<const uint8_t> content);
// `crc_computed` receives the CRC of the bytes that the stored crc covers.
Attachment decode_attachment(std::span<const uint8_t> content, uint32_t* crc_computed = nullptr);
AttachmentIndex decode_attachment_index(std::span<const uint8_t> content);
Statistics decode_statistics(std::span<const uint8_t> content);
Metadata decode_metadata(std::span<const uint8_t> content);
MetadataIndex decode_metadata_index(std::span<const uint8_t> content);
SummaryOffset decode_summary_offset(std::span<const uint8_t> content);
DataEnd decode_data_end(std::span<const uint8_t> content);

// Little-endian helpers shared by the reader and the writer.
inline uint64_t load_u64_le(const uint8_t* p) {
  uint64_t v = 0;
  for (int i = 7; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}
inline void store_u64_le(uint8_t* p, uint64_t v) {
  for (int i = 0; i < 8; ++i) p[i] = static_cast<uint8_t>(v >> (8 * i));
}

}  // namespace kestrel::log::mcap
