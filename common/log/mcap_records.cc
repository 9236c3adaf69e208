#include "common/log/mcap_records.h"

#include <cstdio>
#include <cstring>
#include <limits>

#include "common/log/crc32.h"

namespace kestrel::log::mcap {
namespace {

// ---- writing ----

void put_u8(std::vector<uint8_t>& out, uint8_t v) { out.push_back(v); }
void put_u16(std::vector<uint8_t>& out, uint16_t v) {
  out.push_back(static_cast<uint8_t>(v));
  out.push_back(static_cast<uint8_t>(v >> 8));
}
void put_u32(std::vector<uint8_t>& out, uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<uint8_t>(v >> (8 * i)));
}
void put_u64(std::vector<uint8_t>& out, uint64_t v) {
  for (int i = 0; i < 8; ++i) out.push_back(static_cast<uint8_t>(v >> (8 * i)));
}
void put_u32_at(std::vector<uint8_t>& out, size_t at, uint32_t v) {
  for (int i = 0; i < 4; ++i) out[at + i] = static_cast<uint8_t>(v >> (8 * i));
}
void put_bytes(std::vector<uint8_t>& out, std::span<const uint8_t> bytes) {
  out.insert(out.end(), bytes.begin(), bytes.end());
}
uint32_t checked_u32_length(size_t n, const char* what) {
  if (n > std::numeric_limits<uint32_t>::max()) {
    throw std::length_error(std::string("MCAP: ") + what + " longer than 4 GiB cannot be stored");
  }
  return static_cast<uint32_t>(n);
}
void put_string(std::vector<uint8_t>& out, std::string_view s) {
  put_u32(out, checked_u32_length(s.size(), "string"));
  out.insert(out.end(), s.begin(), s.end());
}
void put_string_map(std::vector<uint8_t>& out, const KeyValueMap& m) {
  const size_t length_at = out.size();
  put_u32(out, 0);
  for (const auto& [k, v] : m) {
    put_string(out, k);
    put_string(out, v);
  }
  put_u32_at(out, length_at, checked_u32_length(out.size() - length_at - 4, "map"));
}
void put_u16_u64_map(std::vector<uint8_t>& out, const std::map<uint16_t, uint64_t>& m) {
  put_u32(out, checked_u32_length(m.size() * 10, "map"));
  for (const auto& [k, v] : m) {
    put_u16(out, k);
    put_u64(out, v);
  }
}

// Writes the opcode and a placeholder length; finish_record() fills the length in.
size_t begin_record(std::vector<uint8_t>& out, Opcode op) {
  put_u8(out, static_cast<uint8_t>(op));
  const size_t length_at = out.size();
  put_u64(out, 0);
  return length_at;
}
void finish_record(std::vector<uint8_t>& out, size_t length_at) {
  store_u64_le(out.data() + length_at, out.size() - length_at - 8);
}

// ---- reading ----

// Bounded reads over one record's content: every length is checked against what is left.
class Cursor {
 public:
  explicit Cursor(std::span<const uint8_t> bytes) : bytes_(bytes) {}

  size_t left() const { return bytes_.size() - pos_; }
  size_t position() const { return pos_; }

  void need(size_t n, const char* field) const {
    if (n > left()) {
      char buf[160];
      std::snprintf(buf, sizeof buf,
                    "field '%s' needs %zu bytes but only %zu are left in the record", field, n,
                    left());
      throw DecodeError(buf);
    }
  }
  uint8_t u8(const char* field) {
    need(1, field);
    return bytes_[pos_++];
  }
  uint16_t u16(const char* field) {
    need(2, field);
    const uint16_t v = static_cast<uint16_t>(bytes_[pos_] | (bytes_[pos_ + 1] << 8));
    pos_ += 2;
    return v;
  }
  uint32_t u32(const char* field) {
    need(4, field);
    uint32_t v = 0;
    for (int i = 3; i >= 0; --i) v = (v << 8) | bytes_[pos_ + i];
    pos_ += 4;
    return v;
  }
  uint64_t u64(const char* field) {
    need(8, field);
    const uint64_t v = load_u64_le(bytes_.data() + pos_);
    pos_ += 8;
    return v;
  }
  std::span<const uint8_t> take(uint64_t n, const char* field) {
    if (n > left()) {
      char buf[200];
      std::snprintf(buf, sizeof buf,
                    "length %llu of field '%s' exceeds the %zu bytes left in the record",
                    static_cast<unsigned long long>(n), field, left());
      throw DecodeError(buf);
    }
    auto s = bytes_.subspan(pos_, static_cast<size_t>(n));
    pos_ += static_cast<size_t>(n);
    return s;
  }
  std::string string(const char* field) {
    const uint32_t n = u32(field);
    auto s = take(n, field);
    return std::string(reinterpret_cast<const char*>(s.data()), s.size());
  }
  std::vector<uint8_t> bytes_u32(const char* field) {
    const uint32_t n = u32(field);
    auto s = take(n, field);
    return {s.begin(), s.end()};
  }
  KeyValueMap string_map(const char* field) {
    Cursor inner(take(u32(field), field));
    KeyValueMap m;
    while (inner.left() > 0) {
      std::string k = inner.string(field);
      std::string v = inner.string(field);
      m.insert_or_assign(std::move(k), std::move(v));
    }
    return m;
  }
  std::map<uint16_t, uint64_t> u16_u64_map(const char* field) {
    const uint32_t n = u32(field);
    if (n % 10 != 0) {
      throw DecodeError(std::string("field '") + field + "' has byte length " + std::to_string(n) +
                        ", not a multiple of 10 (u16 key + u64 value)");
    }
    Cursor inner(take(n, field));
    std::map<uint16_t, uint64_t> m;
    while (inner.left() > 0) {
      const uint16_t k = inner.u16(field);
      m[k] = inner.u64(field);
    }
    return m;
  }
  std::span<const uint8_t> rest() { return take(left(), "data"); }

 private:
  std::span<const uint8_t> bytes_;
  size_t pos_ = 0;
};

}  // namespace

std::string opcode_name(uint8_t opcode) {
  switch (static_cast<Opcode>(opcode)) {
    case Opcode::kHeader:
      return "Header";
    case Opcode::kFooter:
      return "Footer";
    case Opcode::kSchema:
      return "Schema";
    case Opcode::kChannel:
      return "Channel";
    case Opcode::kMessage:
      return "Message";
    case Opcode::kChunk:
      return "Chunk";
    case Opcode::kMessageIndex:
      return "MessageIndex";
    case Opcode::kChunkIndex:
      return "ChunkIndex";
    case Opcode::kAttachment:
      return "Attachment";
    case Opcode::kAttachmentIndex:
      return "AttachmentIndex";
    case Opcode::kStatistics:
      return "Statistics";
    case Opcode::kMetadata:
      return "Metadata";
    case Opcode::kMetadataIndex:
      return "MetadataIndex";
    case Opcode::kSummaryOffset:
      return "SummaryOffset";
    case Opcode::kDataEnd:
      return "DataEnd";
  }
  char buf[40];
  std::snprintf(buf, sizeof buf, "opcode 0x%02X (unknown)", opcode);
  return buf;
}

void append_record(std::vector<uint8_t>& out, const Header& r) {
  const size_t at = begin_record(out, Opcode::kHeader);
  put_string(out, r.profile);
  put_string(out, r.library);
  finish_record(out, at);
}

void append_record(std::vector<uint8_t>& out, const Footer& r) {
  const size_t at = begin_record(out, Opcode::kFooter);
  put_u64(out, r.summary_start);
  put_u64(out, r.summary_offset_start);
  put_u32(out, r.summary_crc);
  finish_record(out, at);
}

void append_record(std::vector<uint8_t>& out, const Schema& r) {
  const size_t at = begin_record(out, Opcode::kSchema);
  put_u16(out, r.id);
  put_string(out, r.name);
  put_string(out, r.encoding);
  put_u32(out, checked_u32_length(r.data.size(), "schema data"));
  put_bytes(out, r.data);
  finish_record(out, at);
}

void append_record(std::vector<uint8_t>& out, const Channel& r) {
  const size_t at = begin_record(out, Opcode::kChannel);
  put_u16(out, r.id);
  put_u16(out, r.schema_id);
  put_string(out, r.topic);
  put_string(out, r.message_encoding);
  put_string_map(out, r.metadata);
  finish_record(out, at);
}

void append_message_record(std::vector<uint8_t>& out, uint16_t channel_id, uint32_t sequence,
                           uint64_t log_time_ns, uint64_t publish_time_ns,
                           std::span<const uint8_t> data) {
  put_u8(out, static_cast<uint8_t>(Opcode::kMessage));
  put_u64(out, 2 + 4 + 8 + 8 + data.size());
  put_u16(out, channel_id);
  put_u32(out, sequence);
  put_u64(out, log_time_ns);
  put_u64(out, publish_time_ns);
  put_bytes(out, data);
}

void append_record(std::vector<uint8_t>& out, const Message& r) {
  append_message_record(out, r.channel_id, r.sequence, r.log_time_ns, r.publish_time_ns, r.data);
}

void append_chunk_record(std::vector<uint8_t>& out, const ChunkHeader& h,
                         std::span<const uint8_t> records) {
  const size_t at = begin_record(out, Opcode::kChunk);
  put_u64(out, h.message_start_time_ns);
  put_u64(out, h.message_end_time_ns);
  put_u64(out, h.uncompressed_size);
  put_u32(out, h.uncompressed_crc);
  put_string(out, h.compression);
  put_u64(out, records.size());
  put_bytes(out, records);
  finish_record(out, at);
}

void append_record(std::vector<uint8_t>& out, const MessageIndex& r) {
  const size_t at = begin_record(out, Opcode::kMessageIndex);
  put_u16(out, r.channel_id);
  put_u32(out, checked_u32_length(r.records.size() * 16, "message index"));
  for (const auto& [t, off] : r.records) {
    put_u64(out, t);
    put_u64(out, off);
  }
  finish_record(out, at);
}

void append_record(std::vector<uint8_t>& out, const ChunkIndex& r) {
  const size_t at = begin_record(out, Opcode::kChunkIndex);
  put_u64(out, r.message_start_time_ns);
  put_u64(out, r.message_end_time_ns);
  put_u64(out, r.chunk_start_offset);
  put_u64(out, r.chunk_length);
  put_u16_u64_map(out, r.message_index_offsets);
  put_u64(out, r.message_index_length);
  put_string(out, r.compression);
  put_u64(out, r.compressed_size);
  put_u64(out, r.uncompressed_size);
  finish_record(out, at);
}

void append_record(std::vector<uint8_t>& out, const Attachment& r, bool compute_crc) {
  const size_t at = begin_record(out, Opcode::kAttachment);
  const size_t fields_start = out.size();
  put_u64(out, r.log_time_ns);
  put_u64(out, r.create_time_ns);
  put_string(out, r.name);
  put_string(out, r.media_type);
  put_u64(out, r.data.size());
  put_bytes(out, r.data);
  const uint32_t crc =
      compute_crc ? crc32(out.data() + fields_start, out.size() - fields_start) : r.crc;
  put_u32(out, crc);
  finish_record(out, at);
}

void append_record(std::vector<uint8_t>& out, const AttachmentIndex& r) {
  const size_t at = begin_record(out, Opcode::kAttachmentIndex);
  put_u64(out, r.offset);
  put_u64(out, r.length);
  put_u64(out, r.log_time_ns);
  put_u64(out, r.create_time_ns);
  put_u64(out, r.data_size);
  put_string(out, r.name);
  put_string(out, r.media_type);
  finish_record(out, at);
}

void append_record(std::vector<uint8_t>& out, const Statistics& r) {
  const size_t at = begin_record(out, Opcode::kStatistics);
  put_u64(out, r.message_count);
  put_u16(out, r.schema_count);
  put_u32(out, r.channel_count);
  put_u32(out, r.attachment_count);
  put_u32(out, r.metadata_count);
  put_u32(out, r.chunk_count);
  put_u64(out, r.message_start_time_ns);
  put_u64(out, r.message_end_time_ns);
  put_u16_u64_map(out, r.channel_message_counts);
  finish_record(out, at);
}

void append_record(std::vector<uint8_t>& out, const Metadata& r) {
  const size_t at = begin_record(out, Opcode::kMetadata);
  put_string(out, r.name);
  put_string_map(out, r.metadata);
  finish_record(out, at);
}

void append_record(std::vector<uint8_t>& out, const MetadataIndex& r) {
  const size_t at = begin_record(out, Opcode::kMetadataIndex);
  put_u64(out, r.offset);
  put_u64(out, r.length);
  put_string(out, r.name);
  finish_record(out, at);
}

void append_record(std::vector<uint8_t>& out, const SummaryOffset& r) {
  const size_t at = begin_record(out, Opcode::kSummaryOffset);
  put_u8(out, r.group_opcode);
  put_u64(out, r.group_start);
  put_u64(out, r.group_length);
  finish_record(out, at);
}

void append_record(std::vector<uint8_t>& out, const DataEnd& r) {
  const size_t at = begin_record(out, Opcode::kDataEnd);
  put_u32(out, r.data_section_crc);
  finish_record(out, at);
}

Header decode_header(std::span<const uint8_t> content) {
  Cursor c(content);
  Header r;
  r.profile = c.string("profile");
  r.library = c.string("library");
  return r;
}

Footer decode_footer(std::span<const uint8_t> content) {
  Cursor c(content);
  Footer r;
  r.summary_start = c.u64("summary_start");
  r.summary_offset_start = c.u64("summary_offset_start");
  r.summary_crc = c.u32("summary_crc");
  return r;
}

Schema decode_schema(std::span<const uint8_t> content) {
  Cursor c(content);
  Schema r;
  r.id = c.u16("id");
  r.name = c.string("name");
  r.encoding = c.string("encoding");
  r.data = c.bytes_u32("data");
  return r;
}

Channel decode_channel(std::span<const uint8_t> content) {
  Cursor c(content);
  Channel r;
  r.id = c.u16("id");
  r.schema_id = c.u16("schema_id");
  r.topic = c.string("topic");
  r.message_encoding = c.string("message_encoding");
  r.metadata = c.string_map("metadata");
  return r;
}

Message decode_message(std::span<const uint8_t> content) {
  Cursor c(content);
  Message r;
  r.channel_id = c.u16("channel_id");
  r.sequence = c.u32("sequence");
  r.log_time_ns = c.u64("log_time");
  r.publish_time_ns = c.u64("publish_time");
  auto data = c.rest();
  r.data.assign(data.begin(), data.end());
  return r;
}

ChunkHeader decode_chunk(std::span<const uint8_t> content, std::span<const uint8_t>& records) {
  Cursor c(content);
  ChunkHeader r;
  r.message_start_time_ns = c.u64("message_start_time");
  r.message_end_time_ns = c.u64("message_end_time");
  r.uncompressed_size = c.u64("uncompressed_size");
  r.uncompressed_crc = c.u32("uncompressed_crc");
  r.compression = c.string("compression");
  r.compressed_size = c.u64("records length");
  records = c.take(r.compressed_size, "records");
  return r;
}

MessageIndex decode_message_index(std::span<const uint8_t> content) {
  Cursor c(content);
  MessageIndex r;
  r.channel_id = c.u16("channel_id");
  const uint32_t n = c.u32("records");
  if (n % 16 != 0) {
    throw DecodeError("field 'records' has byte length " + std::to_string(n) +
                      ", not a multiple of 16 (log_time u64 + offset u64)");
  }
  Cursor inner(c.take(n, "records"));
  r.records.reserve(n / 16);
  while (inner.left() > 0) {
    const uint64_t t = inner.u64("log_time");
    r.records.emplace_back(t, inner.u64("offset"));
  }
  return r;
}

ChunkIndex decode_chunk_index(std::span<const uint8_t> content) {
  Cursor c(content);
  ChunkIndex r;
  r.message_start_time_ns = c.u64("message_start_time");
  r.message_end_time_ns = c.u64("message_end_time");
  r.chunk_start_offset = c.u64("chunk_start_offset");
  r.chunk_length = c.u64("chunk_length");
  r.message_index_offsets = c.u16_u64_map("message_index_offsets");
  r.message_index_length = c.u64("message_index_length");
  r.compression = c.string("compression");
  r.compressed_size = c.u64("compressed_size");
  r.uncompressed_size = c.u64("uncompressed_size");
  return r;
}

Attachment decode_attachment(std::span<const uint8_t> content, uint32_t* crc_computed) {
  Cursor c(content);
  Attachment r;
  r.log_time_ns = c.u64("log_time");
  r.create_time_ns = c.u64("create_time");
  r.name = c.string("name");
  r.media_type = c.string("media_type");
  auto data = c.take(c.u64("data length"), "data");
  r.data.assign(data.begin(), data.end());
  if (crc_computed != nullptr) *crc_computed = crc32(content.data(), c.position());
  r.crc = c.u32("crc");
  return r;
}

AttachmentIndex decode_attachment_index(std::span<const uint8_t> content) {
  Cursor c(content);
  AttachmentIndex r;
  r.offset = c.u64("offset");
  r.length = c.u64("length");
  r.log_time_ns = c.u64("log_time");
  r.create_time_ns = c.u64("create_time");
  r.data_size = c.u64("data_size");
  r.name = c.string("name");
  r.media_type = c.string("media_type");
  return r;
}

Statistics decode_statistics(std::span<const uint8_t> content) {
  Cursor c(content);
  Statistics r;
  r.message_count = c.u64("message_count");
  r.schema_count = c.u16("schema_count");
  r.channel_count = c.u32("channel_count");
  r.attachment_count = c.u32("attachment_count");
  r.metadata_count = c.u32("metadata_count");
  r.chunk_count = c.u32("chunk_count");
  r.message_start_time_ns = c.u64("message_start_time");
  r.message_end_time_ns = c.u64("message_end_time");
  r.channel_message_counts = c.u16_u64_map("channel_message_counts");
  return r;
}

Metadata decode_metadata(std::span<const uint8_t> content) {
  Cursor c(content);
  Metadata r;
  r.name = c.string("name");
  r.metadata = c.string_map("metadata");
  return r;
}

MetadataIndex decode_metadata_index(std::span<const uint8_t> content) {
  Cursor c(content);
  MetadataIndex r;
  r.offset = c.u64("offset");
  r.length = c.u64("length");
  r.name = c.string("name");
  return r;
}

SummaryOffset decode_summary_offset(std::span<const uint8_t> content) {
  Cursor c(content);
  SummaryOffset r;
  r.group_opcode = c.u8("group_opcode");
  r.group_start = c.u64("group_start");
  r.group_length = c.u64("group_length");
  return r;
}

DataEnd decode_data_end(std::span<const uint8_t> content) {
  Cursor c(content);
  DataEnd r;
  r.data_section_crc = c.u32("data_section_crc");
  return r;
}

}  // namespace kestrel::log::mcap
