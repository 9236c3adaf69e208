// MCAP readers: a validating streaming reader, an indexed reader that uses the summary, and
// recover(), which rebuilds a complete indexed file from a truncated or crashed one.
//
// Every record is checked: framing (opcode, length against what is left in the file and against
// ReaderOptions' bounds), field lengths, record order (Header first, DataEnd, summary-only records,
// Footer, closing magic), references (a Message's channel, a Channel's schema), CRCs (chunk
// records, attachments, the data section, the summary) and decompression (never more than the
// declared, bounded, uncompressed size). Bad input gives a FormatError naming the file offset and
// the record; nothing is trusted before it is checked, so hostile input costs at most the
// configured bounds.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <variant>
#include <vector>

#include "common/log/crc32.h"
#include "common/log/mcap_records.h"
#include "common/log/mcap_writer.h"

namespace kestrel::log {

// What was wrong, and where: "offset 1234, Chunk record: uncompressed CRC 0x... != computed 0x...".
struct FormatError {
  uint64_t offset = 0;  // file offset of the record (or of the byte) at fault
  std::string record;   // "Chunk", "Message in chunk at offset 1200", "file", ...
  std::string detail;
  std::string message() const;
};

// Random-access bytes: a file or a memory buffer.
class ByteSource {
 public:
  virtual ~ByteSource() = default;
  virtual uint64_t size() const = 0;
  // Reads exactly n bytes at offset; false if they are not all there or on an I/O error.
  virtual bool read_at(uint64_t offset, uint8_t* dst, size_t n) const = 0;
};

class FileSource final : public ByteSource {
 public:
  // Throws std::system_error naming the file when it cannot be opened.
  explicit FileSource(const std::filesystem::path& path);
  ~FileSource() override;
  FileSource(const FileSource&) = delete;
  FileSource& operator=(const FileSource&) = delete;
  uint64_t size() const override { return size_; }
  bool read_at(uint64_t offset, uint8_t* dst, size_t n) const override;

 private:
  int fd_ = -1;
  uint64_t size_ = 0;
};

class MemorySource final : public ByteSource {
 public:
  explicit MemorySource(std::span<const uint8_t> bytes) : bytes_(bytes) {}
  uint64_t size() const override { return bytes_.size(); }
  bool read_at(uint64_t offset, uint8_t* dst, size_t n) const override;

 private:
  std::span<const uint8_t> bytes_;
};

struct ReaderOptions {
  uint64_t max_record_bytes = 256ull << 20;              // longer records are rejected
  uint64_t max_chunk_uncompressed_bytes = 256ull << 20;  // bound on decompression output
  uint64_t max_summary_bytes = 256ull << 20;             // indexed reader: summary section size
  bool validate_crcs = true;
  // Streaming reader: after a chunk whose framing is intact but whose content is bad (CRC,
  // decompression, inner records), note the error in skipped_errors() and read on. Used by
  // recover(); off by default so that damage is reported, not hidden.
  bool skip_damaged_chunks = false;

  void validate() const;  // throws std::invalid_argument
};

// A message with its channel and schema resolved (schema is null for schema id 0). The pointers
// stay valid until the reader moves on.
struct MessageView {
  const mcap::Channel* channel = nullptr;
  const mcap::Schema* schema = nullptr;
  const mcap::Message* message = nullptr;
};

// One record as the streaming reader yields it. Records inside a chunk come right after the
// chunk's own ChunkHeader record, with in_chunk set.
struct StreamRecord {
  using Body =
      std::variant<std::monostate,  // an unknown opcode, skipped
                   mcap::Header, mcap::Footer, mcap::Schema, mcap::Channel, mcap::Message,
                   mcap::ChunkHeader, mcap::MessageIndex, mcap::ChunkIndex, mcap::Attachment,
                   mcap::AttachmentIndex, mcap::Statistics, mcap::Metadata, mcap::MetadataIndex,
                   mcap::SummaryOffset, mcap::DataEnd>;
  uint64_t offset = 0;  // file offset of the record, or of its chunk when in_chunk
  uint8_t opcode = 0;
  bool in_chunk = false;
  uint64_t offset_in_chunk = 0;  // into the uncompressed records, when in_chunk
  Body body;
};

// Reads a file front to back without its summary, validating as it goes.
//   StreamReader r(source);
//   MessageView m;
//   while (r.next_message(m)) use(m.channel->topic, m.message->log_time_ns, m.message->data);
//   if (r.error()) report(r.error()->message());
class StreamReader {
 public:
  explicit StreamReader(const ByteSource& source, ReaderOptions options = {});

  // The next record; false at the end of the file or on the first error (see error()).
  bool next(StreamRecord& out);
  // The next Message; false at the end or on error.
  bool next_message(MessageView& out);

  const std::optional<FormatError>& error() const { return error_; }
  // True once the Footer and the closing magic were read and nothing follows them.
  bool complete() const { return state_ == State::kDone; }
  // File offset just past the last top-level record that was read and validated in full.
  uint64_t valid_bytes() const { return valid_bytes_; }
  const std::vector<FormatError>& skipped_errors() const { return skipped_; }

  const std::optional<mcap::Header>& header() const { return header_; }
  const std::map<uint16_t, mcap::Schema>& schemas() const { return schemas_; }
  const std::map<uint16_t, mcap::Channel>& channels() const { return channels_; }

 private:
  enum class State { kMagic, kHeader, kData, kSummary, kDone, kFailed };
  bool fail(uint64_t offset, std::string record, std::string detail);
  bool read_top_level(StreamRecord& out);
  // Decodes and checks a chunk; on success queues its records. Returns an error detail otherwise.
  std::optional<std::string> expand_chunk(uint64_t chunk_offset, std::span<const uint8_t> content,
                                          StreamRecord& chunk_record);

  const ByteSource& source_;
  ReaderOptions options_;
  State state_ = State::kMagic;
  uint64_t pos_ = 0;
  uint64_t valid_bytes_ = 0;
  std::optional<FormatError> error_;
  std::vector<FormatError> skipped_;
  std::optional<mcap::Header> header_;
  std::map<uint16_t, mcap::Schema> schemas_;
  std::map<uint16_t, mcap::Channel> channels_;
  std::vector<uint8_t> content_;
  std::vector<StreamRecord> pending_;  // records of the chunk being yielded
  size_t pending_next_ = 0;
  StreamRecord current_;
  // For checking Message Index records against the chunk just before them.
  bool last_chunk_valid_ = false;
  bool after_chunk_ = false;
  struct IndexedMessage {
    uint64_t offset_in_chunk;
    uint16_t channel_id;
    uint64_t log_time_ns;
  };
  std::vector<IndexedMessage> last_chunk_messages_;  // in offset order
  uint64_t last_chunk_offset_ = 0;
  Crc32 file_crc_;     // of every byte before the current record (data section CRC)
  Crc32 summary_crc_;  // of every byte since the summary began
  uint64_t summary_start_ = 0;
};

// Reads a closed file through its summary: schemas, channels, statistics and indexes come from the
// summary; messages are read chunk by chunk through the Chunk Index and Message Index records.
class IndexedReader {
 public:
  // Reads and checks the leading magic, Header, Footer, closing magic and the summary. False (see
  // error()) when the file has no summary or it is damaged: read it with StreamReader or recover().
  bool open(const ByteSource& source, ReaderOptions options = {});

  const mcap::Header& header() const { return header_; }
  const mcap::Footer& footer() const { return footer_; }
  const std::optional<mcap::Statistics>& statistics() const { return statistics_; }
  const std::map<uint16_t, mcap::Schema>& schemas() const { return schemas_; }
  const std::map<uint16_t, mcap::Channel>& channels() const { return channels_; }
  const std::vector<mcap::ChunkIndex>& chunk_indexes() const { return chunk_indexes_; }
  const std::vector<mcap::AttachmentIndex>& attachment_indexes() const {
    return attachment_indexes_;
  }
  const std::vector<mcap::MetadataIndex>& metadata_indexes() const { return metadata_indexes_; }

  struct Query {
    std::vector<std::string> topics;    // empty: all
    uint64_t start_time_ns = 0;         // inclusive
    uint64_t end_time_ns = UINT64_MAX;  // inclusive
  };
  // Calls on_message for every message that matches, in log-time order (ties in file order).
  // False (see error()) when a chunk or its index is damaged; messages before it were delivered.
  bool read_messages(const std::function<void(const MessageView&)>& on_message, const Query& query);
  bool read_messages(const std::function<void(const MessageView&)>& on_message) {
    return read_messages(on_message, Query{});
  }
  std::optional<mcap::Metadata> read_metadata(const mcap::MetadataIndex& index);
  std::optional<mcap::Attachment> read_attachment(const mcap::AttachmentIndex& index);

  const std::optional<FormatError>& error() const { return error_; }

 private:
  bool fail(uint64_t offset, std::string record, std::string detail);
  // Reads one whole record at `offset` (of `length` bytes, opcode and prefix included, if known).
  bool read_record_at(uint64_t offset, uint64_t expected_length, mcap::Opcode expected,
                      std::vector<uint8_t>& content);
  struct Loaded {
    uint64_t log_time_ns;
    size_t chunk_ordinal;
    uint64_t offset_in_chunk;
    mcap::Message message;
  };
  bool load_chunk(const mcap::ChunkIndex& index, size_t ordinal,
                  const std::map<uint16_t, bool>& wanted, const Query& query,
                  std::vector<Loaded>& out);

  const ByteSource* source_ = nullptr;
  ReaderOptions options_;
  mcap::Header header_;
  mcap::Footer footer_;
  std::optional<mcap::Statistics> statistics_;
  std::map<uint16_t, mcap::Schema> schemas_;
  std::map<uint16_t, mcap::Channel> channels_;
  std::vector<mcap::ChunkIndex> chunk_indexes_;
  std::vector<mcap::AttachmentIndex> attachment_indexes_;
  std::vector<mcap::MetadataIndex> metadata_indexes_;
  std::optional<FormatError> error_;
};

struct RecoverReport {
  uint64_t input_bytes = 0;
  uint64_t valid_bytes = 0;     // how far the input was read and validated
  bool input_complete = false;  // the input had its Footer and closing magic
  uint64_t messages = 0;        // written to the output
  uint64_t chunks = 0;          // complete, valid chunks read from the input
  uint64_t damaged_chunks = 0;  // chunks skipped for bad content (see skipped)
  uint64_t schemas = 0;
  uint64_t channels = 0;
  uint64_t attachments = 0;
  uint64_t metadata = 0;
  std::optional<FormatError> stop_error;  // why reading stopped early (a truncated tail, damage)
  std::vector<FormatError> skipped;
  std::string summary() const;  // one line for a person
};

// Reads `in` with the streaming reader (a truncated/crashed file: no summary, a partial last chunk)
// and writes to `out` a complete indexed file holding everything that was readable: schemas,
// channels, every message of every complete chunk, metadata and attachments. Channel and schema
// ids are renumbered 1, 2, ... in order of appearance. Throws std::system_error on I/O errors.
RecoverReport recover(const std::filesystem::path& in, const std::filesystem::path& out,
                      const McapWriterOptions& writer_options = {});
RecoverReport recover(const ByteSource& in, const std::filesystem::path& out,
                      const McapWriterOptions& writer_options = {});

}  // namespace kestrel::log
