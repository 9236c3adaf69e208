#include "common/log/mcap_writer.h"

#include <fcntl.h>
#include <unistd.h>
#include <zstd.h>

#include <algorithm>
#include <cerrno>
#include <limits>
#include <stdexcept>
#include <system_error>

namespace kestrel::log {
namespace {

// rosbag2 stores "infinite" durations (deadline, lifespan, lease) as RMW_DURATION_INFINITE.
constexpr const char* kInfiniteDurationYaml = "    sec: 2147483647\n    nsec: 4294967295\n";

uint64_t to_u64_time(int64_t t_ns, const char* what) {
  if (t_ns < 0) {
    throw std::invalid_argument(std::string("McapWriter: ") + what + " " + std::to_string(t_ns) +
                                " ns is negative; MCAP times are unsigned");
  }
  return static_cast<uint64_t>(t_ns);
}

}  // namespace

void McapWriterOptions::validate() const {
  if (chunk_duration_ns <= 0) {
    throw std::invalid_argument("McapWriterOptions.chunk_duration_ns must be > 0, got " +
                                std::to_string(chunk_duration_ns));
  }
  if (chunk_size_bytes == 0 || chunk_size_bytes > (1ull << 30)) {
    throw std::invalid_argument("McapWriterOptions.chunk_size_bytes must be in [1, 1 GiB], got " +
                                std::to_string(chunk_size_bytes));
  }
  if (compression == Compression::kZstd && (zstd_level < 1 || zstd_level > ZSTD_maxCLevel())) {
    throw std::invalid_argument("McapWriterOptions.zstd_level must be in [1, " +
                                std::to_string(ZSTD_maxCLevel()) + "], got " +
                                std::to_string(zstd_level));
  }
}

std::string Ros2Qos::to_offered_qos_yaml() const {
  std::string y;
  y += "- history: " + std::to_string(static_cast<int>(history)) + "\n";
  y += "  depth: " + std::to_string(depth) + "\n";
  y += "  reliability: " + std::to_string(static_cast<int>(reliability)) + "\n";
  y += "  durability: " + std::to_string(static_cast<int>(durability)) + "\n";
  y += "  deadline:\n";
  y += kInfiniteDurationYaml;
  y += "  lifespan:\n";
  y += kInfiniteDurationYaml;
  y += "  liveliness: 1\n";  // automatic
  y += "  liveliness_lease_duration:\n";
  y += kInfiniteDurationYaml;
  y += "  avoid_ros_namespace_conventions: false";
  return y;
}

McapWriter::~McapWriter() {
  try {
    close();
  } catch (...) {
    // A destructor must not throw; callers that care call close() themselves.
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
  }
  if (zstd_cctx_ != nullptr) ZSTD_freeCCtx(static_cast<ZSTD_CCtx*>(zstd_cctx_));
}

void McapWriter::require_open(const char* what) const {
  if (fd_ < 0) throw std::logic_error(std::string("McapWriter::") + what + ": no file is open");
}

void McapWriter::open(const std::filesystem::path& path, std::string_view profile,
                      std::string_view library, const McapWriterOptions& options) {
  if (fd_ >= 0)
    throw std::logic_error("McapWriter::open: a file is already open: " + path_.string());
  options.validate();
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw std::system_error(errno, std::generic_category(), "creating " + path.string());
  // Reset all state so that a writer can be reused for a second file.
  fd_ = fd;
  path_ = path;
  profile_ = std::string(profile);
  options_ = options;
  file_offset_ = 0;
  data_crc_.reset();
  schemas_.clear();
  channels_.clear();
  chunk_indexes_.clear();
  attachment_indexes_.clear();
  metadata_indexes_.clear();
  stats_ = {};
  chunk_records_.clear();
  chunk_message_index_.clear();
  chunk_has_messages_ = false;
  if (options_.compression == Compression::kZstd && zstd_cctx_ == nullptr) {
    zstd_cctx_ = ZSTD_createCCtx();
    if (zstd_cctx_ == nullptr) throw std::bad_alloc();
  }

  scratch_.assign(mcap::kMagic.begin(), mcap::kMagic.end());
  mcap::append_record(scratch_, mcap::Header{profile_, std::string(library)});
  write_out(scratch_);
}

void McapWriter::write_out(std::span<const uint8_t> bytes) {
  data_crc_.update(bytes);
  const uint8_t* p = bytes.data();
  size_t left = bytes.size();
  while (left > 0) {
    const ssize_t n = ::write(fd_, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw std::system_error(errno, std::generic_category(), "writing " + path_.string());
    }
    p += n;
    left -= static_cast<size_t>(n);
  }
  file_offset_ += bytes.size();
}

uint16_t McapWriter::add_schema(std::string_view name, std::string_view encoding,
                                std::span<const uint8_t> data) {
  require_open("add_schema");
  if (options_.enforce_profile && profile_ == "ros2" && encoding != "ros2msg" &&
      encoding != "ros2idl") {
    throw std::invalid_argument(
        "McapWriter::add_schema: profile ros2 needs schema encoding "
        "'ros2msg' or 'ros2idl', got '" +
        std::string(encoding) + "' for schema '" + std::string(name) + "'");
  }
  for (const auto& s : schemas_) {
    if (s.name == name && s.encoding == encoding &&
        std::equal(s.data.begin(), s.data.end(), data.begin(), data.end())) {
      return s.id;
    }
  }
  if (schemas_.size() >= std::numeric_limits<uint16_t>::max()) {
    throw std::invalid_argument("McapWriter::add_schema: more than 65535 schemas");
  }
  mcap::Schema s;
  s.id = static_cast<uint16_t>(schemas_.size() + 1);
  s.name = std::string(name);
  s.encoding = std::string(encoding);
  s.data.assign(data.begin(), data.end());
  scratch_.clear();
  mcap::append_record(scratch_, s);
  write_out(scratch_);
  schemas_.push_back(std::move(s));
  stats_.schema_count = static_cast<uint16_t>(schemas_.size());
  return schemas_.back().id;
}

uint16_t McapWriter::add_schema(std::string_view name, std::string_view encoding,
                                std::string_view text) {
  return add_schema(name, encoding,
                    std::span(reinterpret_cast<const uint8_t*>(text.data()), text.size()));
}

uint16_t McapWriter::add_channel(uint16_t schema_id, std::string_view topic,
                                 std::string_view message_encoding,
                                 const mcap::KeyValueMap& metadata) {
  require_open("add_channel");
  if (schema_id > schemas_.size()) {
    throw std::invalid_argument("McapWriter::add_channel: topic '" + std::string(topic) +
                                "' refers to schema id " + std::to_string(schema_id) +
                                ", but only " + std::to_string(schemas_.size()) +
                                " schemas were added");
  }
  if (options_.enforce_profile && profile_ == "ros2") {
    if (schema_id == 0) {
      throw std::invalid_argument(
          "McapWriter::add_channel: profile ros2 needs a schema for topic '" + std::string(topic) +
          "'");
    }
    if (message_encoding != "cdr") {
      throw std::invalid_argument(
          "McapWriter::add_channel: profile ros2 needs message encoding "
          "'cdr' for topic '" +
          std::string(topic) + "', got '" + std::string(message_encoding) + "'");
    }
    if (metadata.count("offered_qos_profiles") == 0) {
      throw std::invalid_argument(
          "McapWriter::add_channel: profile ros2 needs channel metadata "
          "'offered_qos_profiles' for topic '" +
          std::string(topic) + "' (see Ros2Qos::to_offered_qos_yaml)");
    }
  }
  if (channels_.size() >= std::numeric_limits<uint16_t>::max()) {
    throw std::invalid_argument("McapWriter::add_channel: more than 65535 channels");
  }
  mcap::Channel c;
  c.id = static_cast<uint16_t>(channels_.size() + 1);
  c.schema_id = schema_id;
  c.topic = std::string(topic);
  c.message_encoding = std::string(message_encoding);
  c.metadata = metadata;
  scratch_.clear();
  mcap::append_record(scratch_, c);
  write_out(scratch_);
  channels_.push_back(std::move(c));
  stats_.channel_count = static_cast<uint32_t>(channels_.size());
  return channels_.back().id;
}

void McapWriter::write(uint16_t channel_id, uint32_t sequence, int64_t log_time_ns,
                       int64_t publish_time_ns, std::span<const uint8_t> data) {
  require_open("write");
  if (channel_id == 0 || channel_id > channels_.size()) {
    throw std::invalid_argument("McapWriter::write: unknown channel id " +
                                std::to_string(channel_id) + " (" +
                                std::to_string(channels_.size()) + " channels added)");
  }
  const uint64_t t = to_u64_time(log_time_ns, "log time");
  const uint64_t t_pub = to_u64_time(publish_time_ns, "publish time");

  if (chunk_has_messages_) {
    const uint64_t start = std::min(chunk_start_ns_, t);
    const uint64_t end = std::max(chunk_end_ns_, t);
    if (end - start >= static_cast<uint64_t>(options_.chunk_duration_ns)) close_chunk();
  }
  const uint64_t offset_in_chunk = chunk_records_.size();
  mcap::append_message_record(chunk_records_, channel_id, sequence, t, t_pub, data);
  chunk_message_index_[channel_id].emplace_back(t, offset_in_chunk);
  if (!chunk_has_messages_) {
    chunk_start_ns_ = chunk_end_ns_ = t;
    chunk_has_messages_ = true;
  } else {
    chunk_start_ns_ = std::min(chunk_start_ns_, t);
    chunk_end_ns_ = std::max(chunk_end_ns_, t);
  }
  if (stats_.message_count == 0) {
    stats_.message_start_time_ns = stats_.message_end_time_ns = t;
  } else {
    stats_.message_start_time_ns = std::min(stats_.message_start_time_ns, t);
    stats_.message_end_time_ns = std::max(stats_.message_end_time_ns, t);
  }
  ++stats_.message_count;
  ++stats_.channel_message_counts[channel_id];

  if (chunk_records_.size() >= options_.chunk_size_bytes) close_chunk();
}

void McapWriter::close_chunk() {
  if (chunk_records_.empty()) return;
  mcap::ChunkHeader h;
  h.message_start_time_ns = chunk_has_messages_ ? chunk_start_ns_ : 0;
  h.message_end_time_ns = chunk_has_messages_ ? chunk_end_ns_ : 0;
  h.uncompressed_size = chunk_records_.size();
  h.uncompressed_crc = crc32(chunk_records_);
  std::span<const uint8_t> stored = chunk_records_;
  if (options_.compression == Compression::kZstd) {
    h.compression = "zstd";
    compressed_.resize(ZSTD_compressBound(chunk_records_.size()));
    const size_t n = ZSTD_compressCCtx(static_cast<ZSTD_CCtx*>(zstd_cctx_), compressed_.data(),
                                       compressed_.size(), chunk_records_.data(),
                                       chunk_records_.size(), options_.zstd_level);
    if (ZSTD_isError(n)) {
      throw std::runtime_error(std::string("McapWriter: zstd compression failed: ") +
                               ZSTD_getErrorName(n));
    }
    stored = std::span<const uint8_t>(compressed_.data(), n);
  }
  h.compressed_size = stored.size();

  mcap::ChunkIndex index;
  index.message_start_time_ns = h.message_start_time_ns;
  index.message_end_time_ns = h.message_end_time_ns;
  index.chunk_start_offset = file_offset_;
  index.compression = h.compression;
  index.compressed_size = h.compressed_size;
  index.uncompressed_size = h.uncompressed_size;

  scratch_.clear();
  mcap::append_chunk_record(scratch_, h, stored);
  index.chunk_length = scratch_.size();
  for (const auto& [channel_id, entries] : chunk_message_index_) {
    index.message_index_offsets[channel_id] = file_offset_ + scratch_.size();
    mcap::append_record(scratch_, mcap::MessageIndex{channel_id, entries});
  }
  index.message_index_length = scratch_.size() - index.chunk_length;
  write_out(scratch_);
  if (options_.fsync_on_chunk_close && ::fsync(fd_) != 0) {
    throw std::system_error(errno, std::generic_category(), "fsync of " + path_.string());
  }

  chunk_indexes_.push_back(std::move(index));
  stats_.chunk_count = static_cast<uint32_t>(chunk_indexes_.size());
  chunk_records_.clear();
  chunk_message_index_.clear();
  chunk_has_messages_ = false;
}

void McapWriter::flush() {
  require_open("flush");
  close_chunk();
  if (options_.fsync_on_chunk_close && ::fsync(fd_) != 0) {
    throw std::system_error(errno, std::generic_category(), "fsync of " + path_.string());
  }
}

void McapWriter::add_metadata(std::string_view name, const mcap::KeyValueMap& metadata) {
  require_open("add_metadata");
  mcap::Metadata m{std::string(name), metadata};
  scratch_.clear();
  mcap::append_record(scratch_, m);
  metadata_indexes_.push_back({file_offset_, scratch_.size(), m.name});
  write_out(scratch_);
  stats_.metadata_count = static_cast<uint32_t>(metadata_indexes_.size());
}

void McapWriter::add_attachment(std::string_view name, std::string_view media_type,
                                std::span<const uint8_t> data, int64_t log_time_ns,
                                int64_t create_time_ns) {
  require_open("add_attachment");
  mcap::Attachment a;
  a.log_time_ns = to_u64_time(log_time_ns, "attachment log time");
  a.create_time_ns = to_u64_time(create_time_ns, "attachment create time");
  a.name = std::string(name);
  a.media_type = std::string(media_type);
  a.data.assign(data.begin(), data.end());
  scratch_.clear();
  mcap::append_record(scratch_, a);
  attachment_indexes_.push_back({file_offset_, scratch_.size(), a.log_time_ns, a.create_time_ns,
                                 a.data.size(), a.name, a.media_type});
  write_out(scratch_);
  stats_.attachment_count = static_cast<uint32_t>(attachment_indexes_.size());
}

void McapWriter::close() {
  if (fd_ < 0) return;
  close_chunk();

  scratch_.clear();
  mcap::append_record(scratch_, mcap::DataEnd{data_crc_.value()});
  write_out(scratch_);

  // Summary: groups of one opcode each, then one Summary Offset per group, then the Footer.
  const uint64_t summary_start = file_offset_;
  std::vector<uint8_t>& out = scratch_;
  out.clear();
  std::vector<mcap::SummaryOffset> groups;
  auto group = [&](mcap::Opcode op, auto&& append_all) {
    const size_t begin = out.size();
    append_all();
    if (out.size() > begin) {
      groups.push_back({static_cast<uint8_t>(op), summary_start + begin, out.size() - begin});
    }
  };
  group(mcap::Opcode::kSchema, [&] {
    for (const auto& s : schemas_) mcap::append_record(out, s);
  });
  group(mcap::Opcode::kChannel, [&] {
    for (const auto& c : channels_) mcap::append_record(out, c);
  });
  group(mcap::Opcode::kStatistics, [&] { mcap::append_record(out, stats_); });
  group(mcap::Opcode::kChunkIndex, [&] {
    for (const auto& c : chunk_indexes_) mcap::append_record(out, c);
  });
  group(mcap::Opcode::kAttachmentIndex, [&] {
    for (const auto& a : attachment_indexes_) mcap::append_record(out, a);
  });
  group(mcap::Opcode::kMetadataIndex, [&] {
    for (const auto& m : metadata_indexes_) mcap::append_record(out, m);
  });
  const uint64_t summary_offset_start = summary_start + out.size();
  for (const auto& g : groups) mcap::append_record(out, g);
  mcap::append_record(out, mcap::Footer{summary_start, summary_offset_start, 0});
  // The summary CRC covers everything from summary_start to the Footer's summary_crc field.
  const uint32_t summary_crc = crc32(out.data(), out.size() - 4);
  for (int i = 0; i < 4; ++i)
    out[out.size() - 4 + i] = static_cast<uint8_t>(summary_crc >> (8 * i));
  out.insert(out.end(), mcap::kMagic.begin(), mcap::kMagic.end());
  write_out(out);

  const int fd = fd_;
  fd_ = -1;
  if (options_.fsync_on_chunk_close && ::fsync(fd) != 0) {
    const int e = errno;
    ::close(fd);
    throw std::system_error(e, std::generic_category(), "fsync of " + path_.string());
  }
  if (::close(fd) != 0) {
    throw std::system_error(errno, std::generic_category(), "closing " + path_.string());
  }
}

}  // namespace kestrel::log
