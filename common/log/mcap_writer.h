// McapWriter: writes a chunked, indexed MCAP file (ROS 2 profile by default) that Foxglove,
// PlotJuggler, `ros2 bag` and the `mcap` tools open.
//
// Layout written:
//   Magic Header
//   (Schema | Channel | Metadata | Attachment, written and flushed as soon as they are added)
//   (Chunk{Message...} MessageIndex...)*       one Chunk per ~1 s of log time or ~1 MiB
//   DataEnd{CRC of all bytes before it}
//   Summary: Schema* Channel* Statistics ChunkIndex* AttachmentIndex* MetadataIndex*
//   SummaryOffset* Footer{summary CRC} Magic
//
// Crash safety: every byte is handed to the kernel with write(2) when its record is complete (no
// user-space buffering outside the open chunk), so a crash or kill -9 loses at most the open chunk;
// with `fsync_on_chunk_close` the file is also fsync'ed at each chunk close (power loss). A file
// cut short this way is read by StreamReader and rebuilt, indexed, by recover().
//
// Errors: misuse (unknown channel id, negative time, a ros2-profile channel without
// offered_qos_profiles) throws std::invalid_argument; I/O failures throw std::system_error naming
// the file. Not thread-safe: one writer per thread, or lock around it.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "common/log/crc32.h"
#include "common/log/mcap_records.h"

namespace kestrel::log {

enum class Compression { kNone, kZstd };

struct McapWriterOptions {
  // A chunk is closed when the log time it spans would exceed this, ...
  int64_t chunk_duration_ns = 1'000'000'000;
  // ... or when its uncompressed records reach this size.
  uint64_t chunk_size_bytes = 1u << 20;
  Compression compression = Compression::kZstd;
  // 1 (fastest) .. 19. Level 1 is the default: on 200-byte telemetry it compressed as well as level
  // 3 (ratio 2.76 vs 2.74) at 1.7x the speed (mcap_benchmark).
  int zstd_level = 1;
  bool fsync_on_chunk_close = false;
  // Checks of the ROS 2 profile (schema encoding ros2msg/ros2idl, message encoding cdr, channel
  // metadata offered_qos_profiles) when the profile is "ros2".
  bool enforce_profile = true;

  // Throws std::invalid_argument naming the bad field.
  void validate() const;
};

// The QoS of a ROS 2 publisher as rosbag2 stores it in "offered_qos_profiles" (a YAML list).
struct Ros2Qos {
  enum class Reliability { kReliable = 1, kBestEffort = 2 };
  enum class Durability { kTransientLocal = 1, kVolatile = 2 };
  enum class History { kKeepLast = 1, kKeepAll = 2 };
  Reliability reliability = Reliability::kReliable;
  Durability durability = Durability::kVolatile;
  History history = History::kKeepLast;
  uint32_t depth = 10;

  static Ros2Qos default_profile() { return {}; }  // reliable, keep-last 10, volatile
  static Ros2Qos sensor_data() {                   // best effort, keep-last 5, volatile
    return {Reliability::kBestEffort, Durability::kVolatile, History::kKeepLast, 5};
  }
  // The YAML text rosbag2 writes for one profile, as a one-element list.
  std::string to_offered_qos_yaml() const;
};

class McapWriter {
 public:
  McapWriter() = default;
  ~McapWriter();  // close()s, swallowing errors; call close() yourself to see them
  McapWriter(const McapWriter&) = delete;
  McapWriter& operator=(const McapWriter&) = delete;

  // Creates (truncates) `path` and writes the magic and the Header.
  void open(const std::filesystem::path& path, std::string_view profile, std::string_view library,
            const McapWriterOptions& options = {});
  bool is_open() const { return fd_ >= 0; }

  // Returns the new schema id (1, 2, ...). `data` is the schema text (.msg with its dependencies
  // for ros2msg). Identical schemas (name, encoding, data) get the same id.
  uint16_t add_schema(std::string_view name, std::string_view encoding,
                      std::span<const uint8_t> data);
  uint16_t add_schema(std::string_view name, std::string_view encoding, std::string_view text);

  // Returns the new channel id (1, 2, ...). `schema_id` 0 means no schema.
  uint16_t add_channel(uint16_t schema_id, std::string_view topic,
                       std::string_view message_encoding, const mcap::KeyValueMap& metadata);

  // Appends one message. Times are ns in the log's clock (>= 0); sequence is the publisher's
  // counter.
  void write(uint16_t channel_id, uint32_t sequence, int64_t log_time_ns, int64_t publish_time_ns,
             std::span<const uint8_t> data);

  // A Metadata record (e.g. "kestrel.config" with the effective configuration, or calibration).
  void add_metadata(std::string_view name, const mcap::KeyValueMap& metadata);
  // An Attachment record (e.g. a calibration YAML file), with its CRC.
  void add_attachment(std::string_view name, std::string_view media_type,
                      std::span<const uint8_t> data, int64_t log_time_ns = 0,
                      int64_t create_time_ns = 0);

  // Closes the open chunk (if any) and hands it to the kernel (and fsyncs if configured).
  void flush();

  // Writes the last chunk, DataEnd, the summary, the Footer and the magic; closes the file.
  void close();

  const mcap::Statistics& statistics() const { return stats_; }
  uint64_t bytes_written() const { return file_offset_; }

 private:
  void write_out(std::span<const uint8_t> bytes);  // to the file, updating offset and data CRC
  void close_chunk();
  void require_open(const char* what) const;

  int fd_ = -1;
  std::filesystem::path path_;
  std::string profile_;
  McapWriterOptions options_;
  uint64_t file_offset_ = 0;
  Crc32 data_crc_;  // of every byte written so far (the data section until DataEnd)

  std::vector<mcap::Schema> schemas_;
  std::vector<mcap::Channel> channels_;  // channels_[id - 1]
  std::vector<mcap::ChunkIndex> chunk_indexes_;
  std::vector<mcap::AttachmentIndex> attachment_indexes_;
  std::vector<mcap::MetadataIndex> metadata_indexes_;
  mcap::Statistics stats_;

  // The open chunk: uncompressed records, per-channel (log time, offset) index, time span.
  std::vector<uint8_t> chunk_records_;
  std::map<uint16_t, std::vector<std::pair<uint64_t, uint64_t>>> chunk_message_index_;
  uint64_t chunk_start_ns_ = 0;
  uint64_t chunk_end_ns_ = 0;
  bool chunk_has_messages_ = false;

  std::vector<uint8_t> scratch_;     // record encoding buffer
  std::vector<uint8_t> compressed_;  // zstd output
  void* zstd_cctx_ = nullptr;        // ZSTD_CCtx*, reused across chunks
};

}  // namespace kestrel::log
