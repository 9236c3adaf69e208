#include "common/log/mcap_reader.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zstd.h>

#include <algorithm>
#include <cerrno>
#include <cinttypes>
#include <cstdio>
#include <cstring>
#include <limits>
#include <queue>
#include <system_error>

namespace kestrel::log {
namespace {

using mcap::Opcode;

std::string hex32(uint32_t v) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "0x%08" PRIX32, v);
  return buf;
}

std::string u64s(uint64_t v) { return std::to_string(v); }

// One zstd decompression context per thread, reused across chunks.
ZSTD_DCtx* thread_dctx() {
  thread_local std::unique_ptr<ZSTD_DCtx, size_t (*)(ZSTD_DCtx*)> ctx(ZSTD_createDCtx(),
                                                                      &ZSTD_freeDCtx);
  return ctx.get();
}

// Walks the zstd frames of `stored` and compares the content sizes their headers state (when all
// do) with `declared`. Returns a reason on mismatch or on a malformed stream.
std::optional<std::string> check_zstd_frames(std::span<const uint8_t> stored, uint64_t declared) {
  uint64_t total = 0;
  bool all_known = true;
  size_t p = 0;
  while (p < stored.size()) {
    const uint8_t* frame = stored.data() + p;
    const size_t left = stored.size() - p;
    const unsigned long long content = ZSTD_getFrameContentSize(frame, left);
    if (content == ZSTD_CONTENTSIZE_ERROR) {
      return "the records are not a valid zstd stream (bad frame header at byte " + u64s(p) + ")";
    }
    if (content == ZSTD_CONTENTSIZE_UNKNOWN) {
      all_known = false;
    } else {
      total += content;
      if (total > declared) {
        return "zstd frames hold more than the uncompressed_size " + u64s(declared) + " bytes";
      }
    }
    const size_t frame_bytes = ZSTD_findFrameCompressedSize(frame, left);
    if (ZSTD_isError(frame_bytes) || frame_bytes == 0) {
      return "the records are not a valid zstd stream (truncated frame at byte " + u64s(p) + ")";
    }
    p += frame_bytes;
  }
  if (all_known && total != declared) {
    return "zstd frames hold " + u64s(total) + " bytes but uncompressed_size says " +
           u64s(declared);
  }
  return std::nullopt;
}

// Decompresses and checks a chunk's records into `out` (or points `records` at `stored` when it is
// not compressed). Returns a reason on failure. Output never exceeds the declared, bounded size.
std::optional<std::string> unpack_chunk(const mcap::ChunkHeader& h, std::span<const uint8_t> stored,
                                        const ReaderOptions& options, std::vector<uint8_t>& out,
                                        std::span<const uint8_t>& records) {
  if (h.uncompressed_size > options.max_chunk_uncompressed_bytes) {
    return "uncompressed_size " + u64s(h.uncompressed_size) + " exceeds the limit " +
           u64s(options.max_chunk_uncompressed_bytes) +
           " (ReaderOptions.max_chunk_uncompressed_bytes)";
  }
  if (h.compression.empty()) {
    if (stored.size() != h.uncompressed_size) {
      return "uncompressed chunk holds " + u64s(stored.size()) +
             " bytes but uncompressed_size says " + u64s(h.uncompressed_size);
    }
    records = stored;
  } else if (h.compression == "zstd") {
    // The frame headers state their content sizes: check them before allocating anything.
    if (auto err = check_zstd_frames(stored, h.uncompressed_size)) return err;
    out.resize(static_cast<size_t>(h.uncompressed_size));
    if (h.uncompressed_size == 0 && stored.empty()) {
      records = {};
    } else {
      ZSTD_DCtx* dctx = thread_dctx();
      if (dctx == nullptr) return std::string("cannot create a zstd decompression context");
      const size_t n =
          ZSTD_decompressDCtx(dctx, out.data(), out.size(), stored.data(), stored.size());
      if (ZSTD_isError(n)) {
        return std::string("zstd decompression failed (") + ZSTD_getErrorName(n) +
               ") with uncompressed_size " + u64s(h.uncompressed_size);
      }
      if (n != h.uncompressed_size) {
        return "zstd data decompressed to " + u64s(n) + " bytes but uncompressed_size says " +
               u64s(h.uncompressed_size);
      }
      records = std::span<const uint8_t>(out.data(), n);
    }
  } else {
    return "compression '" + h.compression +
           "' is not supported (this reader handles '' and 'zstd')";
  }
  if (options.validate_crcs && h.uncompressed_crc != 0) {
    const uint32_t computed = crc32(records);
    if (computed != h.uncompressed_crc) {
      return "uncompressed CRC " + hex32(computed) + " does not match the stored " +
             hex32(h.uncompressed_crc);
    }
  }
  return std::nullopt;
}

// Walks the records of a chunk, calling visit(offset, opcode, content) for each one. Returns a
// reason on a framing error.
template <typename Visit>
std::optional<std::string> walk_records(std::span<const uint8_t> records, Visit&& visit) {
  size_t p = 0;
  while (p < records.size()) {
    const size_t left = records.size() - p;
    if (left < mcap::kRecordPrefixBytes) {
      return "inner record at chunk offset " + u64s(p) + ": only " + u64s(left) +
             " bytes left, a record prefix needs 9";
    }
    const uint8_t op = records[p];
    const uint64_t len = mcap::load_u64_le(records.data() + p + 1);
    if (len > left - mcap::kRecordPrefixBytes) {
      return "inner " + mcap::opcode_name(op) + " record at chunk offset " + u64s(p) + ": length " +
             u64s(len) + " exceeds the " + u64s(left - mcap::kRecordPrefixBytes) +
             " bytes left in the chunk";
    }
    auto content = records.subspan(p + mcap::kRecordPrefixBytes, static_cast<size_t>(len));
    if (auto err = visit(static_cast<uint64_t>(p), op, content)) return err;
    p += mcap::kRecordPrefixBytes + static_cast<size_t>(len);
  }
  return std::nullopt;
}

bool is_known_opcode(uint8_t op) { return op >= 0x01 && op <= 0x0F; }

}  // namespace

std::string FormatError::message() const {
  return "MCAP error at offset " + u64s(offset) + " (" + record + "): " + detail;
}

void ReaderOptions::validate() const {
  if (max_record_bytes < 64)
    throw std::invalid_argument("ReaderOptions.max_record_bytes must be >= 64");
  if (max_chunk_uncompressed_bytes == 0 || max_summary_bytes == 0) {
    throw std::invalid_argument("ReaderOptions: size limits must be > 0");
  }
}

// ---------------------------------------------------------------------------------------------
// Sources

FileSource::FileSource(const std::filesystem::path& path) {
  fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd_ < 0) throw std::system_error(errno, std::generic_category(), "opening " + path.string());
  struct stat st {};
  if (::fstat(fd_, &st) != 0) {
    const int e = errno;
    ::close(fd_);
    throw std::system_error(e, std::generic_category(), "stat of " + path.string());
  }
  size_ = static_cast<uint64_t>(st.st_size);
}

FileSource::~FileSource() {
  if (fd_ >= 0) ::close(fd_);
}

bool FileSource::read_at(uint64_t offset, uint8_t* dst, size_t n) const {
  if (offset > size_ || n > size_ - offset) return false;
  while (n > 0) {
    const ssize_t got = ::pread(fd_, dst, n, static_cast<off_t>(offset));
    if (got < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    if (got == 0) return false;
    dst += got;
    offset += static_cast<uint64_t>(got);
    n -= static_cast<size_t>(got);
  }
  return true;
}

bool MemorySource::read_at(uint64_t offset, uint8_t* dst, size_t n) const {
  if (offset > bytes_.size() || n > bytes_.size() - offset) return false;
  if (n > 0) std::memcpy(dst, bytes_.data() + offset, n);
  return true;
}

// ---------------------------------------------------------------------------------------------
// StreamReader

StreamReader::StreamReader(const ByteSource& source, ReaderOptions options)
    : source_(source), options_(options) {
  options_.validate();
}

bool StreamReader::fail(uint64_t offset, std::string record, std::string detail) {
  error_ = FormatError{offset, std::move(record), std::move(detail)};
  state_ = State::kFailed;
  pending_.clear();
  pending_next_ = 0;
  return false;
}

bool StreamReader::next(StreamRecord& out) {
  if (pending_next_ < pending_.size()) {
    out = std::move(pending_[pending_next_++]);
    return true;
  }
  pending_.clear();
  pending_next_ = 0;
  if (state_ == State::kDone || state_ == State::kFailed) return false;
  return read_top_level(out);
}

bool StreamReader::next_message(MessageView& out) {
  while (next(current_)) {
    if (const auto* m = std::get_if<mcap::Message>(&current_.body)) {
      out.message = m;
      out.channel = &channels_.at(m->channel_id);  // checked when the record was read
      auto s = schemas_.find(out.channel->schema_id);
      out.schema = s == schemas_.end() ? nullptr : &s->second;
      return true;
    }
  }
  return false;
}

std::optional<std::string> StreamReader::expand_chunk(uint64_t chunk_offset,
                                                      std::span<const uint8_t> content,
                                                      StreamRecord& chunk_record) {
  std::vector<uint16_t> new_schemas;
  std::vector<uint16_t> new_channels;
  auto roll_back = [&] {
    for (uint16_t id : new_schemas) schemas_.erase(id);
    for (uint16_t id : new_channels) channels_.erase(id);
    pending_.clear();
  };
  try {
    std::span<const uint8_t> stored;
    mcap::ChunkHeader h = mcap::decode_chunk(content, stored);
    std::vector<uint8_t> buffer;
    std::span<const uint8_t> records;
    if (auto err = unpack_chunk(h, stored, options_, buffer, records)) return err;

    last_chunk_messages_.clear();
    uint64_t min_t = UINT64_MAX;
    uint64_t max_t = 0;
    auto err = walk_records(
        records,
        [&](uint64_t off, uint8_t op, std::span<const uint8_t> body) -> std::optional<std::string> {
          StreamRecord r;
          r.offset = chunk_offset;
          r.opcode = op;
          r.in_chunk = true;
          r.offset_in_chunk = off;
          const std::string where =
              "inner " + mcap::opcode_name(op) + " at chunk offset " + u64s(off);
          try {
            switch (static_cast<Opcode>(op)) {
              case Opcode::kSchema: {
                mcap::Schema s = mcap::decode_schema(body);
                if (s.id != 0) {
                  auto it = schemas_.find(s.id);
                  if (it == schemas_.end()) {
                    schemas_[s.id] = s;
                    new_schemas.push_back(s.id);
                  } else if (!(it->second == s)) {
                    return where + ": schema id " + u64s(s.id) + " redefined differently";
                  }
                }
                r.body = std::move(s);
                break;
              }
              case Opcode::kChannel: {
                mcap::Channel c = mcap::decode_channel(body);
                if (c.schema_id != 0 && schemas_.count(c.schema_id) == 0) {
                  return where + ": channel " + u64s(c.id) + " ('" + c.topic +
                         "') refers to schema " + u64s(c.schema_id) +
                         ", which was not defined before it";
                }
                auto it = channels_.find(c.id);
                if (it == channels_.end()) {
                  channels_[c.id] = c;
                  new_channels.push_back(c.id);
                } else if (!(it->second == c)) {
                  return where + ": channel id " + u64s(c.id) + " redefined differently";
                }
                r.body = std::move(c);
                break;
              }
              case Opcode::kMessage: {
                mcap::Message m = mcap::decode_message(body);
                if (channels_.count(m.channel_id) == 0) {
                  return where + ": message on channel " + u64s(m.channel_id) +
                         ", which was not defined before it";
                }
                min_t = std::min(min_t, m.log_time_ns);
                max_t = std::max(max_t, m.log_time_ns);
                last_chunk_messages_.push_back({off, m.channel_id, m.log_time_ns});
                r.body = std::move(m);
                break;
              }
              default:
                if (is_known_opcode(op)) {
                  return where + ": a " + mcap::opcode_name(op) +
                         " record is not allowed inside a chunk";
                }
                break;  // an unknown (extension) record: skipped
            }
          } catch (const mcap::DecodeError& e) {
            return where + ": " + e.what();
          }
          pending_.push_back(std::move(r));
          return std::nullopt;
        });
    if (err) {
      roll_back();
      return err;
    }
    if (!last_chunk_messages_.empty() &&
        (min_t != h.message_start_time_ns || max_t != h.message_end_time_ns)) {
      roll_back();
      return "chunk says its messages span log times [" + u64s(h.message_start_time_ns) + ", " +
             u64s(h.message_end_time_ns) + "] ns but they span [" + u64s(min_t) + ", " +
             u64s(max_t) + "]";
    }
    chunk_record.body = std::move(h);
    return std::nullopt;
  } catch (const mcap::DecodeError& e) {
    roll_back();
    return std::string(e.what());
  }
}

bool StreamReader::read_top_level(StreamRecord& out) {
  const uint64_t size = source_.size();
  if (state_ == State::kMagic) {
    std::array<uint8_t, 8> magic{};
    if (size < magic.size()) {
      return fail(0, "magic", "file is " + u64s(size) + " bytes, shorter than the 8-byte magic");
    }
    if (!source_.read_at(0, magic.data(), magic.size())) return fail(0, "magic", "read error");
    if (magic != mcap::kMagic)
      return fail(0, "magic", "the file does not start with the MCAP magic");
    file_crc_.update(magic);
    pos_ = valid_bytes_ = magic.size();
    state_ = State::kHeader;
  }

  const uint64_t at = pos_;
  const uint64_t left = size - pos_;
  if (left == 0) {
    return fail(at, "file",
                "the file ends without a Footer (truncated or not closed; "
                "recover() rebuilds such a file)");
  }
  if (left < mcap::kRecordPrefixBytes) {
    return fail(at, "record prefix",
                "only " + u64s(left) + " bytes left, a record prefix needs 9 (truncated file)");
  }
  uint8_t prefix[mcap::kRecordPrefixBytes];
  if (!source_.read_at(at, prefix, sizeof prefix)) return fail(at, "record prefix", "read error");
  const uint8_t op = prefix[0];
  const uint64_t len = mcap::load_u64_le(prefix + 1);
  const std::string name = mcap::opcode_name(op) + " record";
  if (op == 0) return fail(at, name, "opcode 0x00 is not a valid record opcode");
  if (len > options_.max_record_bytes) {
    return fail(at, name,
                "length " + u64s(len) + " exceeds the limit " + u64s(options_.max_record_bytes) +
                    " (ReaderOptions.max_record_bytes)");
  }
  if (len > left - mcap::kRecordPrefixBytes) {
    return fail(at, name,
                "length " + u64s(len) + " exceeds the " + u64s(left - mcap::kRecordPrefixBytes) +
                    " bytes left in the file (truncated file?)");
  }
  content_.resize(static_cast<size_t>(len));
  if (!source_.read_at(at + mcap::kRecordPrefixBytes, content_.data(), content_.size())) {
    return fail(at, name, "read error");
  }
  const uint64_t end = at + mcap::kRecordPrefixBytes + len;
  const std::span<const uint8_t> content(content_);

  out = StreamRecord{};
  out.offset = at;
  out.opcode = op;
  const bool was_after_chunk = after_chunk_;
  after_chunk_ = false;

  auto not_allowed = [&](const char* section) {
    return fail(
        at, name,
        std::string("a ") + mcap::opcode_name(op) + " record is not allowed in the " + section);
  };

  try {
    if (state_ == State::kHeader) {
      if (static_cast<Opcode>(op) != Opcode::kHeader) {
        return fail(at, name, "the first record must be a Header, found " + mcap::opcode_name(op));
      }
      header_ = mcap::decode_header(content);
      out.body = *header_;
      state_ = State::kData;
    } else {
      const bool summary = state_ == State::kSummary;
      switch (static_cast<Opcode>(op)) {
        case Opcode::kHeader:
          return fail(at, name, "a second Header record");
        case Opcode::kSchema: {
          mcap::Schema s = mcap::decode_schema(content);
          if (s.id != 0) {
            auto it = schemas_.find(s.id);
            if (it == schemas_.end()) {
              schemas_[s.id] = s;
            } else if (!(it->second == s)) {
              return fail(at, name, "schema id " + u64s(s.id) + " redefined differently");
            }
          }
          out.body = std::move(s);
          break;
        }
        case Opcode::kChannel: {
          mcap::Channel c = mcap::decode_channel(content);
          if (c.schema_id != 0 && schemas_.count(c.schema_id) == 0) {
            return fail(at, name,
                        "channel " + u64s(c.id) + " ('" + c.topic + "') refers to schema " +
                            u64s(c.schema_id) + ", which was not defined before it");
          }
          auto it = channels_.find(c.id);
          if (it == channels_.end()) {
            channels_[c.id] = c;
          } else if (!(it->second == c)) {
            return fail(at, name, "channel id " + u64s(c.id) + " redefined differently");
          }
          out.body = std::move(c);
          break;
        }
        case Opcode::kMessage: {
          if (summary) return not_allowed("summary section");
          mcap::Message m = mcap::decode_message(content);
          if (channels_.count(m.channel_id) == 0) {
            return fail(
                at, name,
                "message on channel " + u64s(m.channel_id) + ", which was not defined before it");
          }
          out.body = std::move(m);
          break;
        }
        case Opcode::kChunk: {
          if (summary) return not_allowed("summary section");
          if (auto err = expand_chunk(at, content, out)) {
            if (!options_.skip_damaged_chunks) return fail(at, name, *err);
            skipped_.push_back(FormatError{at, name, *err});
            last_chunk_valid_ = false;
            out.body = std::monostate{};
          } else {
            last_chunk_valid_ = true;
          }
          last_chunk_offset_ = at;
          after_chunk_ = true;
          break;
        }
        case Opcode::kMessageIndex: {
          if (summary) return not_allowed("summary section");
          if (!was_after_chunk) {
            return fail(at, name,
                        "a MessageIndex record must directly follow a Chunk and its "
                        "other MessageIndex records");
          }
          mcap::MessageIndex mi = mcap::decode_message_index(content);
          if (last_chunk_valid_) {
            for (const auto& [t, off] : mi.records) {
              auto it = std::lower_bound(
                  last_chunk_messages_.begin(), last_chunk_messages_.end(), off,
                  [](const IndexedMessage& m, uint64_t o) { return m.offset_in_chunk < o; });
              if (it == last_chunk_messages_.end() || it->offset_in_chunk != off ||
                  it->channel_id != mi.channel_id || it->log_time_ns != t) {
                return fail(at, name,
                            "entry (log time " + u64s(t) + ", chunk offset " + u64s(off) +
                                ") for channel " + u64s(mi.channel_id) +
                                " does not point at such a message in the chunk at "
                                "offset " +
                                u64s(last_chunk_offset_));
              }
            }
          }
          out.body = std::move(mi);
          after_chunk_ = true;
          break;
        }
        case Opcode::kAttachment: {
          if (summary) return not_allowed("summary section");
          uint32_t computed = 0;
          mcap::Attachment a = mcap::decode_attachment(content, &computed);
          if (options_.validate_crcs && a.crc != 0 && a.crc != computed) {
            return fail(at, name,
                        "attachment '" + a.name + "': CRC " + hex32(computed) +
                            " does not match the stored " + hex32(a.crc));
          }
          out.body = std::move(a);
          break;
        }
        case Opcode::kMetadata:
          if (summary) return not_allowed("summary section");
          out.body = mcap::decode_metadata(content);
          break;
        case Opcode::kDataEnd: {
          if (summary) return fail(at, name, "a second DataEnd record");
          mcap::DataEnd d = mcap::decode_data_end(content);
          if (options_.validate_crcs && d.data_section_crc != 0 &&
              d.data_section_crc != file_crc_.value()) {
            return fail(at, name,
                        "data section CRC " + hex32(file_crc_.value()) +
                            " does not match the stored " + hex32(d.data_section_crc));
          }
          out.body = d;
          state_ = State::kSummary;
          summary_start_ = end;
          break;
        }
        case Opcode::kChunkIndex:
          if (!summary) return not_allowed("data section");
          out.body = mcap::decode_chunk_index(content);
          break;
        case Opcode::kAttachmentIndex:
          if (!summary) return not_allowed("data section");
          out.body = mcap::decode_attachment_index(content);
          break;
        case Opcode::kStatistics:
          if (!summary) return not_allowed("data section");
          out.body = mcap::decode_statistics(content);
          break;
        case Opcode::kMetadataIndex:
          if (!summary) return not_allowed("data section");
          out.body = mcap::decode_metadata_index(content);
          break;
        case Opcode::kSummaryOffset:
          if (!summary) return not_allowed("data section");
          out.body = mcap::decode_summary_offset(content);
          break;
        case Opcode::kFooter: {
          mcap::Footer f = mcap::decode_footer(content);
          if (f.summary_start != 0) {
            if (!summary || f.summary_start != summary_start_) {
              return fail(at, name,
                          "summary_start " + u64s(f.summary_start) +
                              " is not where the summary section begins (" +
                              (summary ? u64s(summary_start_) : std::string("no DataEnd")) + ")");
            }
            if (f.summary_offset_start != 0 &&
                (f.summary_offset_start < f.summary_start || f.summary_offset_start > at)) {
              return fail(at, name,
                          "summary_offset_start " + u64s(f.summary_offset_start) +
                              " lies outside the summary section");
            }
            if (options_.validate_crcs && f.summary_crc != 0) {
              Crc32 crc = summary_crc_;
              crc.update(prefix, sizeof prefix);
              crc.update(content.data(), std::min<size_t>(16, content.size()));
              if (crc.value() != f.summary_crc) {
                return fail(at, name,
                            "summary CRC " + hex32(crc.value()) + " does not match the stored " +
                                hex32(f.summary_crc));
              }
            }
          }
          // The closing magic, and nothing after it.
          if (size - end < mcap::kMagic.size()) {
            return fail(end, "closing magic",
                        "the file ends " + u64s(size - end) + " bytes into the closing magic");
          }
          std::array<uint8_t, 8> magic{};
          if (!source_.read_at(end, magic.data(), magic.size())) {
            return fail(end, "closing magic", "read error");
          }
          if (magic != mcap::kMagic) return fail(end, "closing magic", "not the MCAP magic");
          if (size - end > mcap::kMagic.size()) {
            return fail(end + 8, "file", u64s(size - end - 8) + " bytes after the closing magic");
          }
          out.body = f;
          state_ = State::kDone;
          valid_bytes_ = size;
          pos_ = size;
          return true;
        }
        default:
          break;  // unknown (extension) opcode: skipped, as the specification asks
      }
    }
  } catch (const mcap::DecodeError& e) {
    return fail(at, name, e.what());
  }

  file_crc_.update(prefix, sizeof prefix);
  file_crc_.update(content);
  if (state_ == State::kSummary && static_cast<Opcode>(op) != Opcode::kDataEnd) {
    summary_crc_.update(prefix, sizeof prefix);
    summary_crc_.update(content);
  }
  pos_ = valid_bytes_ = end;
  return true;
}

// ---------------------------------------------------------------------------------------------
// IndexedReader

bool IndexedReader::fail(uint64_t offset, std::string record, std::string detail) {
  error_ = FormatError{offset, std::move(record), std::move(detail)};
  return false;
}

bool IndexedReader::read_record_at(uint64_t offset, uint64_t expected_length, Opcode expected,
                                   std::vector<uint8_t>& content) {
  const std::string name = mcap::opcode_name(static_cast<uint8_t>(expected)) + " record";
  const uint64_t size = source_->size();
  if (offset > size || size - offset < mcap::kRecordPrefixBytes) {
    return fail(offset, name, "the index points outside the file (" + u64s(size) + " bytes)");
  }
  uint8_t prefix[mcap::kRecordPrefixBytes];
  if (!source_->read_at(offset, prefix, sizeof prefix)) return fail(offset, name, "read error");
  if (prefix[0] != static_cast<uint8_t>(expected)) {
    return fail(offset, name,
                "the index points at a " + mcap::opcode_name(prefix[0]) + " record, not a " +
                    mcap::opcode_name(static_cast<uint8_t>(expected)));
  }
  const uint64_t len = mcap::load_u64_le(prefix + 1);
  if (len > options_.max_record_bytes) {
    return fail(offset, name,
                "length " + u64s(len) + " exceeds the limit " + u64s(options_.max_record_bytes));
  }
  if (len > size - offset - mcap::kRecordPrefixBytes) {
    return fail(offset, name, "length " + u64s(len) + " runs past the end of the file");
  }
  if (expected_length != 0 && expected_length != len + mcap::kRecordPrefixBytes) {
    return fail(offset, name,
                "the index says the record is " + u64s(expected_length) + " bytes, it is " +
                    u64s(len + mcap::kRecordPrefixBytes));
  }
  content.resize(static_cast<size_t>(len));
  if (!source_->read_at(offset + mcap::kRecordPrefixBytes, content.data(), content.size())) {
    return fail(offset, name, "read error");
  }
  return true;
}

bool IndexedReader::open(const ByteSource& source, ReaderOptions options) {
  options.validate();
  *this = IndexedReader{};
  source_ = &source;
  options_ = options;
  const uint64_t size = source.size();
  constexpr uint64_t kFooterRecordBytes = mcap::kRecordPrefixBytes + 20;
  if (size < 2 * mcap::kMagic.size() + mcap::kRecordPrefixBytes + kFooterRecordBytes) {
    return fail(0, "file", "file is " + u64s(size) + " bytes, too short for an MCAP file");
  }
  std::array<uint8_t, 8> magic{};
  if (!source.read_at(0, magic.data(), 8) || magic != mcap::kMagic) {
    return fail(0, "magic", "the file does not start with the MCAP magic");
  }
  if (!source.read_at(size - 8, magic.data(), 8) || magic != mcap::kMagic) {
    return fail(size - 8, "closing magic",
                "the file does not end with the MCAP magic (not closed? read it with StreamReader "
                "or rebuild it with recover())");
  }
  std::vector<uint8_t> content;
  if (!read_record_at(8, 0, Opcode::kHeader, content)) return false;
  try {
    header_ = mcap::decode_header(content);
  } catch (const mcap::DecodeError& e) {
    return fail(8, "Header record", e.what());
  }
  const uint64_t footer_offset = size - 8 - kFooterRecordBytes;
  std::array<uint8_t, kFooterRecordBytes> footer_bytes{};
  if (!source.read_at(footer_offset, footer_bytes.data(), footer_bytes.size()) ||
      footer_bytes[0] != static_cast<uint8_t>(Opcode::kFooter) ||
      mcap::load_u64_le(footer_bytes.data() + 1) != 20) {
    return fail(footer_offset, "Footer record",
                "no 20-byte Footer record before the closing magic");
  }
  footer_ = mcap::decode_footer(std::span<const uint8_t>(footer_bytes).subspan(9));
  if (footer_.summary_start == 0) {
    return fail(footer_offset, "Footer record",
                "the file has no summary section; read it with StreamReader or recover()");
  }
  if (footer_.summary_start < 8 + mcap::kRecordPrefixBytes ||
      footer_.summary_start > footer_offset) {
    return fail(footer_offset, "Footer record",
                "summary_start " + u64s(footer_.summary_start) + " lies outside the file body");
  }
  if (footer_.summary_offset_start != 0 && (footer_.summary_offset_start < footer_.summary_start ||
                                            footer_.summary_offset_start > footer_offset)) {
    return fail(footer_offset, "Footer record",
                "summary_offset_start " + u64s(footer_.summary_offset_start) +
                    " lies outside the summary section");
  }
  const uint64_t summary_length = footer_offset - footer_.summary_start;
  if (summary_length > options_.max_summary_bytes) {
    return fail(footer_.summary_start, "summary section",
                "summary of " + u64s(summary_length) + " bytes exceeds the limit " +
                    u64s(options_.max_summary_bytes));
  }
  std::vector<uint8_t> summary(static_cast<size_t>(summary_length));
  if (!source.read_at(footer_.summary_start, summary.data(), summary.size())) {
    return fail(footer_.summary_start, "summary section", "read error");
  }
  if (options_.validate_crcs && footer_.summary_crc != 0) {
    Crc32 crc;
    crc.update(summary);
    crc.update(footer_bytes.data(), mcap::kRecordPrefixBytes + 16);
    if (crc.value() != footer_.summary_crc) {
      return fail(footer_offset, "Footer record",
                  "summary CRC " + hex32(crc.value()) + " does not match the stored " +
                      hex32(footer_.summary_crc));
    }
  }

  uint64_t bad_offset = footer_.summary_start;
  std::string bad_record = "summary section";
  auto err = walk_records(
      summary,
      [&](uint64_t off, uint8_t op, std::span<const uint8_t> body) -> std::optional<std::string> {
        bad_offset = footer_.summary_start + off;
        bad_record = mcap::opcode_name(op) + " record";
        try {
          switch (static_cast<Opcode>(op)) {
            case Opcode::kSchema: {
              mcap::Schema s = mcap::decode_schema(body);
              if (s.id == 0) break;
              auto [it, added] = schemas_.emplace(s.id, s);
              if (!added && !(it->second == s))
                return "schema id " + u64s(s.id) + " defined twice differently";
              break;
            }
            case Opcode::kChannel: {
              mcap::Channel c = mcap::decode_channel(body);
              auto [it, added] = channels_.emplace(c.id, c);
              if (!added && !(it->second == c))
                return "channel id " + u64s(c.id) + " defined twice differently";
              break;
            }
            case Opcode::kChunkIndex:
              chunk_indexes_.push_back(mcap::decode_chunk_index(body));
              break;
            case Opcode::kAttachmentIndex:
              attachment_indexes_.push_back(mcap::decode_attachment_index(body));
              break;
            case Opcode::kMetadataIndex:
              metadata_indexes_.push_back(mcap::decode_metadata_index(body));
              break;
            case Opcode::kStatistics:
              if (statistics_) return std::string("a second Statistics record");
              statistics_ = mcap::decode_statistics(body);
              break;
            case Opcode::kSummaryOffset:
              (void)mcap::decode_summary_offset(body);
              break;
            default:
              if (is_known_opcode(op)) {
                return "a " + mcap::opcode_name(op) +
                       " record is not allowed in the summary section";
              }
              break;
          }
        } catch (const mcap::DecodeError& e) {
          return std::string(e.what());
        }
        return std::nullopt;
      });
  if (err) return fail(bad_offset, bad_record, *err);

  for (const auto& [id, c] : channels_) {
    if (c.schema_id != 0 && schemas_.count(c.schema_id) == 0) {
      return fail(footer_.summary_start, "Channel record",
                  "channel " + u64s(id) + " ('" + c.topic + "') refers to schema " +
                      u64s(c.schema_id) + ", which is not in the summary");
    }
  }
  for (const auto& ci : chunk_indexes_) {
    if (ci.chunk_start_offset < 8 || ci.chunk_length > footer_.summary_start ||
        ci.chunk_start_offset > footer_.summary_start - ci.chunk_length) {
      return fail(ci.chunk_start_offset, "ChunkIndex record",
                  "the chunk [" + u64s(ci.chunk_start_offset) + ", +" + u64s(ci.chunk_length) +
                      ") lies outside the data section");
    }
    for (const auto& [channel_id, off] : ci.message_index_offsets) {
      if (channels_.count(channel_id) == 0) {
        return fail(
            ci.chunk_start_offset, "ChunkIndex record",
            "message index for channel " + u64s(channel_id) + ", which is not in the summary");
      }
      const uint64_t lo = ci.chunk_start_offset + ci.chunk_length;
      if (off < lo || off - lo >= ci.message_index_length) {
        return fail(ci.chunk_start_offset, "ChunkIndex record",
                    "message index offset " + u64s(off) + " for channel " + u64s(channel_id) +
                        " lies outside the message index records after the chunk");
      }
    }
  }
  return true;
}

bool IndexedReader::load_chunk(const mcap::ChunkIndex& index, size_t ordinal,
                               const std::map<uint16_t, bool>& wanted, const Query& query,
                               std::vector<Loaded>& out) {
  std::vector<uint8_t> content;
  if (!read_record_at(index.chunk_start_offset, index.chunk_length, Opcode::kChunk, content)) {
    return false;
  }
  const uint64_t at = index.chunk_start_offset;
  std::span<const uint8_t> stored;
  mcap::ChunkHeader h;
  try {
    h = mcap::decode_chunk(content, stored);
  } catch (const mcap::DecodeError& e) {
    return fail(at, "Chunk record", e.what());
  }
  if (h.compressed_size != index.compressed_size ||
      h.uncompressed_size != index.uncompressed_size || h.compression != index.compression) {
    return fail(at, "Chunk record", "sizes or compression differ from its ChunkIndex record");
  }
  std::vector<uint8_t> buffer;
  std::span<const uint8_t> records;
  if (auto e = unpack_chunk(h, stored, options_, buffer, records))
    return fail(at, "Chunk record", *e);

  auto in_range = [&](uint64_t t) { return t >= query.start_time_ns && t <= query.end_time_ns; };
  auto is_wanted = [&](uint16_t channel_id) {
    auto it = wanted.find(channel_id);
    return it != wanted.end() && it->second;
  };

  if (!index.message_index_offsets.empty()) {
    for (const auto& [channel_id, mi_offset] : index.message_index_offsets) {
      if (!is_wanted(channel_id)) continue;
      std::vector<uint8_t> mi_content;
      if (!read_record_at(mi_offset, 0, Opcode::kMessageIndex, mi_content)) return false;
      mcap::MessageIndex mi;
      try {
        mi = mcap::decode_message_index(mi_content);
      } catch (const mcap::DecodeError& e) {
        return fail(mi_offset, "MessageIndex record", e.what());
      }
      if (mi.channel_id != channel_id) {
        return fail(
            mi_offset, "MessageIndex record",
            "is for channel " + u64s(mi.channel_id) + ", the ChunkIndex says " + u64s(channel_id));
      }
      for (const auto& [t, off] : mi.records) {
        if (!in_range(t)) continue;
        const std::string where = "MessageIndex record";
        if (off > records.size() || records.size() - off < mcap::kRecordPrefixBytes ||
            records[off] != static_cast<uint8_t>(Opcode::kMessage)) {
          return fail(mi_offset, where,
                      "entry at chunk offset " + u64s(off) +
                          " does not point at a Message record in the chunk at " + u64s(at));
        }
        const uint64_t len = mcap::load_u64_le(records.data() + off + 1);
        if (len > records.size() - off - mcap::kRecordPrefixBytes) {
          return fail(at, "Chunk record",
                      "Message at chunk offset " + u64s(off) + " runs past the end of the chunk");
        }
        mcap::Message m;
        try {
          m = mcap::decode_message(
              records.subspan(off + mcap::kRecordPrefixBytes, static_cast<size_t>(len)));
        } catch (const mcap::DecodeError& e) {
          return fail(at, "Chunk record", "Message at chunk offset " + u64s(off) + ": " + e.what());
        }
        if (m.channel_id != channel_id || m.log_time_ns != t) {
          return fail(mi_offset, where,
                      "entry (" + u64s(t) + ", " + u64s(off) +
                          ") disagrees with the message it points at (channel " +
                          u64s(m.channel_id) + ", log time " + u64s(m.log_time_ns) + ")");
        }
        out.push_back({t, ordinal, off, std::move(m)});
      }
    }
    return true;
  }

  auto err = walk_records(
      records,
      [&](uint64_t off, uint8_t op, std::span<const uint8_t> body) -> std::optional<std::string> {
        if (op != static_cast<uint8_t>(Opcode::kMessage)) return std::nullopt;
        try {
          mcap::Message m = mcap::decode_message(body);
          if (channels_.count(m.channel_id) == 0) {
            return "Message at chunk offset " + u64s(off) + " on channel " + u64s(m.channel_id) +
                   ", which is not in the summary";
          }
          if (is_wanted(m.channel_id) && in_range(m.log_time_ns)) {
            const uint64_t t = m.log_time_ns;
            out.push_back({t, ordinal, off, std::move(m)});
          }
        } catch (const mcap::DecodeError& e) {
          return "Message at chunk offset " + u64s(off) + ": " + e.what();
        }
        return std::nullopt;
      });
  if (err) return fail(at, "Chunk record", *err);
  return true;
}

bool IndexedReader::read_messages(const std::function<void(const MessageView&)>& on_message,
                                  const Query& query) {
  if (source_ == nullptr) return fail(0, "file", "IndexedReader::open was not called or failed");
  std::map<uint16_t, bool> wanted;
  for (const auto& [id, c] : channels_) {
    wanted[id] = query.topics.empty() ||
                 std::find(query.topics.begin(), query.topics.end(), c.topic) != query.topics.end();
  }
  std::vector<const mcap::ChunkIndex*> chunks;
  for (const auto& ci : chunk_indexes_) {
    if (ci.message_end_time_ns < query.start_time_ns ||
        ci.message_start_time_ns > query.end_time_ns) {
      continue;
    }
    if (!ci.message_index_offsets.empty()) {
      bool any = false;
      for (const auto& [channel_id, off] : ci.message_index_offsets)
        any = any || wanted[channel_id];
      if (!any) continue;
    }
    chunks.push_back(&ci);
  }
  std::stable_sort(chunks.begin(), chunks.end(), [](const auto* a, const auto* b) {
    return std::tie(a->message_start_time_ns, a->chunk_start_offset) <
           std::tie(b->message_start_time_ns, b->chunk_start_offset);
  });

  // Merge: a chunk is loaded once its start time is not after the earliest pending message, so
  // messages come out in log-time order even when chunks overlap in time.
  auto later = [](const Loaded& a, const Loaded& b) {
    return std::tie(a.log_time_ns, a.chunk_ordinal, a.offset_in_chunk) >
           std::tie(b.log_time_ns, b.chunk_ordinal, b.offset_in_chunk);
  };
  std::priority_queue<Loaded, std::vector<Loaded>, decltype(later)> heap(later);
  size_t next_chunk = 0;
  std::vector<Loaded> loaded;
  for (;;) {
    while (next_chunk < chunks.size() &&
           (heap.empty() || chunks[next_chunk]->message_start_time_ns <= heap.top().log_time_ns)) {
      loaded.clear();
      if (!load_chunk(*chunks[next_chunk], next_chunk, wanted, query, loaded)) return false;
      for (auto& l : loaded) heap.push(std::move(l));
      ++next_chunk;
    }
    if (heap.empty()) break;
    Loaded top = std::move(const_cast<Loaded&>(heap.top()));
    heap.pop();
    MessageView view;
    view.message = &top.message;
    view.channel = &channels_.at(top.message.channel_id);
    auto s = schemas_.find(view.channel->schema_id);
    view.schema = s == schemas_.end() ? nullptr : &s->second;
    on_message(view);
  }
  return true;
}

std::optional<mcap::Metadata> IndexedReader::read_metadata(const mcap::MetadataIndex& index) {
  std::vector<uint8_t> content;
  if (source_ == nullptr ||
      !read_record_at(index.offset, index.length, Opcode::kMetadata, content)) {
    return std::nullopt;
  }
  try {
    return mcap::decode_metadata(content);
  } catch (const mcap::DecodeError& e) {
    fail(index.offset, "Metadata record", e.what());
    return std::nullopt;
  }
}

std::optional<mcap::Attachment> IndexedReader::read_attachment(const mcap::AttachmentIndex& index) {
  std::vector<uint8_t> content;
  if (source_ == nullptr ||
      !read_record_at(index.offset, index.length, Opcode::kAttachment, content)) {
    return std::nullopt;
  }
  try {
    uint32_t computed = 0;
    mcap::Attachment a = mcap::decode_attachment(content, &computed);
    if (options_.validate_crcs && a.crc != 0 && a.crc != computed) {
      fail(index.offset, "Attachment record",
           "CRC " + hex32(computed) + " does not match the stored " + hex32(a.crc));
      return std::nullopt;
    }
    return a;
  } catch (const mcap::DecodeError& e) {
    fail(index.offset, "Attachment record", e.what());
    return std::nullopt;
  }
}

// ---------------------------------------------------------------------------------------------
// recover()

std::string RecoverReport::summary() const {
  std::string s = "read " + u64s(valid_bytes) + " of " + u64s(input_bytes) + " bytes (" +
                  (input_complete ? "complete file" : "incomplete file") + "); recovered " +
                  u64s(messages) + " messages from " + u64s(chunks) + " chunks, " + u64s(channels) +
                  " channels, " + u64s(schemas) + " schemas, " + u64s(metadata) + " metadata, " +
                  u64s(attachments) + " attachments";
  if (damaged_chunks > 0) s += "; skipped " + u64s(damaged_chunks) + " damaged chunks";
  if (stop_error) s += "; stopped at: " + stop_error->message();
  return s;
}

RecoverReport recover(const std::filesystem::path& in, const std::filesystem::path& out,
                      const McapWriterOptions& writer_options) {
  FileSource source(in);
  return recover(source, out, writer_options);
}

RecoverReport recover(const ByteSource& source, const std::filesystem::path& out,
                      const McapWriterOptions& writer_options) {
  ReaderOptions reader_options;
  reader_options.skip_damaged_chunks = true;
  StreamReader reader(source, reader_options);

  McapWriterOptions options = writer_options;
  options.enforce_profile = false;  // keep whatever the input had
  McapWriter writer;
  RecoverReport report;
  report.input_bytes = source.size();
  std::map<uint16_t, uint16_t> schema_ids;   // input id -> output id
  std::map<uint16_t, uint16_t> channel_ids;  // input id -> output id
  constexpr uint64_t kMaxTime = static_cast<uint64_t>(std::numeric_limits<int64_t>::max());

  auto ensure_open = [&](const std::string& profile, const std::string& library) {
    if (!writer.is_open()) writer.open(out, profile, library, options);
  };

  StreamRecord rec;
  while (reader.next(rec)) {
    if (const auto* h = std::get_if<mcap::Header>(&rec.body)) {
      ensure_open(h->profile, h->library.empty() ? "kestrel::log::recover" : h->library);
      continue;
    }
    ensure_open("", "kestrel::log::recover");
    if (const auto* s = std::get_if<mcap::Schema>(&rec.body)) {
      if (s->id != 0 && schema_ids.count(s->id) == 0) {
        schema_ids[s->id] = writer.add_schema(s->name, s->encoding, s->data);
      }
    } else if (const auto* c = std::get_if<mcap::Channel>(&rec.body)) {
      if (channel_ids.count(c->id) == 0) {
        const uint16_t schema = c->schema_id == 0 ? 0 : schema_ids.at(c->schema_id);
        channel_ids[c->id] = writer.add_channel(schema, c->topic, c->message_encoding, c->metadata);
      }
    } else if (const auto* m = std::get_if<mcap::Message>(&rec.body)) {
      if (m->log_time_ns > kMaxTime || m->publish_time_ns > kMaxTime) {
        report.skipped.push_back({rec.offset, "Message", "log or publish time beyond 2^63 ns"});
        continue;
      }
      writer.write(channel_ids.at(m->channel_id), m->sequence, static_cast<int64_t>(m->log_time_ns),
                   static_cast<int64_t>(m->publish_time_ns), m->data);
      ++report.messages;
    } else if (std::holds_alternative<mcap::ChunkHeader>(rec.body)) {
      ++report.chunks;
    } else if (const auto* a = std::get_if<mcap::Attachment>(&rec.body)) {
      if (a->log_time_ns > kMaxTime || a->create_time_ns > kMaxTime) {
        report.skipped.push_back({rec.offset, "Attachment", "log or create time beyond 2^63 ns"});
        continue;
      }
      writer.add_attachment(a->name, a->media_type, a->data, static_cast<int64_t>(a->log_time_ns),
                            static_cast<int64_t>(a->create_time_ns));
      ++report.attachments;
    } else if (const auto* md = std::get_if<mcap::Metadata>(&rec.body)) {
      writer.add_metadata(md->name, md->metadata);
      ++report.metadata;
    }
  }
  ensure_open("", "kestrel::log::recover");
  writer.close();

  report.valid_bytes = reader.valid_bytes();
  report.input_complete = reader.complete();
  report.stop_error = reader.error();
  for (const auto& e : reader.skipped_errors()) report.skipped.push_back(e);
  report.damaged_chunks = reader.skipped_errors().size();
  report.schemas = schema_ids.size();
  report.channels = channel_ids.size();
  return report;
}

}  // namespace kestrel::log
