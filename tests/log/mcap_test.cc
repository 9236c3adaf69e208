// Round trips, chunking rules, CRC checks, profile checks and error reports of kestrel_log.
#include <gtest/gtest.h>
#include <zstd.h>

#include <algorithm>
#include <map>
#include <random>

#include "common/log/crc32.h"
#include "common/log/mcap_reader.h"
#include "common/log/mcap_writer.h"
#include "tests/log/mcap_test_util.h"

namespace kestrel::log {
namespace {

using test::ExpectedMessage;

TEST(Crc32, MatchesTheStandardCheckValueAndIsIncremental) {
  const std::string check = "123456789";
  EXPECT_EQ(crc32(check.data(), check.size()), 0xCBF43926u);
  EXPECT_EQ(crc32(nullptr, 0), 0u);

  std::mt19937 rng(1);
  std::vector<uint8_t> data(1000);
  for (auto& b : data) b = static_cast<uint8_t>(rng());
  // Reference: bitwise CRC.
  uint32_t ref = 0xFFFFFFFFu;
  for (uint8_t b : data) {
    ref ^= b;
    for (int i = 0; i < 8; ++i) ref = (ref & 1u) ? (ref >> 1) ^ 0xEDB88320u : ref >> 1;
  }
  ref ^= 0xFFFFFFFFu;
  EXPECT_EQ(crc32(data), ref);
  for (int trial = 0; trial < 20; ++trial) {
    const size_t a = rng() % data.size();
    const size_t b = a + rng() % (data.size() - a);
    Crc32 c;
    c.update(data.data(), a);
    c.update(data.data() + a, b - a);
    c.update(data.data() + b, data.size() - b);
    EXPECT_EQ(c.value(), ref);
  }
}

TEST(McapRecords, LayoutOfAMessageRecordIsExact) {
  std::vector<uint8_t> out;
  const std::vector<uint8_t> payload = {0xAA, 0xBB};
  mcap::append_message_record(out, 0x0102, 0x03040506, 0x1122334455667788ull, 9, payload);
  const std::vector<uint8_t> expected = {
      0x05,                                            // opcode
      24,   0,    0,    0,    0,    0,    0,    0,     // content length 2+4+8+8+2
      0x02, 0x01,                                      // channel id
      0x06, 0x05, 0x04, 0x03,                          // sequence
      0x88, 0x77, 0x66, 0x55, 0x44, 0x33, 0x22, 0x11,  // log time
      9,    0,    0,    0,    0,    0,    0,    0,     // publish time
      0xAA, 0xBB};
  EXPECT_EQ(out, expected);
}

TEST(McapWriter, FileStartsAndEndsWithMagicAndHeader) {
  test::TempDir dir;
  const auto path = dir / "empty.mcap";
  McapWriter w;
  w.open(path, "ros2", "kestrel-test");
  w.close();
  const auto bytes = test::read_file(path);
  ASSERT_GE(bytes.size(), 16u);
  EXPECT_TRUE(std::equal(mcap::kMagic.begin(), mcap::kMagic.end(), bytes.begin()));
  EXPECT_TRUE(std::equal(mcap::kMagic.begin(), mcap::kMagic.end(), bytes.end() - 8));
  EXPECT_EQ(bytes[8], 0x01);  // Header right after the magic

  FileSource src(path);
  IndexedReader r;
  ASSERT_TRUE(r.open(src)) << r.error()->message();
  EXPECT_EQ(r.header().profile, "ros2");
  EXPECT_EQ(r.header().library, "kestrel-test");
  ASSERT_TRUE(r.statistics().has_value());
  EXPECT_EQ(r.statistics()->message_count, 0u);
  EXPECT_TRUE(r.chunk_indexes().empty());

  std::optional<FormatError> err;
  bool complete = false;
  EXPECT_TRUE(test::stream_messages(src, &err, &complete).empty());
  EXPECT_FALSE(err.has_value()) << err->message();
  EXPECT_TRUE(complete);
}

class RoundTrip : public ::testing::TestWithParam<Compression> {};

TEST_P(RoundTrip, SeveralChannelsReadBackIdenticallyByBothReaders) {
  test::TempDir dir;
  const auto path = dir / "flight.mcap";
  McapWriterOptions options;
  options.compression = GetParam();
  options.chunk_duration_ns = 400'000'000;  // several chunks in 3.5 s
  const auto expected = test::write_sample_log(path, options);
  ASSERT_GT(expected.size(), 800u);

  FileSource src(path);
  // Streaming: every record validated, everything back in file order.
  std::optional<FormatError> err;
  bool complete = false;
  const auto streamed = test::stream_messages(src, &err, &complete);
  EXPECT_FALSE(err.has_value()) << err->message();
  EXPECT_TRUE(complete);
  EXPECT_TRUE(test::same_messages(streamed, expected));

  // Indexed: summary, statistics, and the messages through the chunk and message indexes.
  IndexedReader r;
  ASSERT_TRUE(r.open(src)) << r.error()->message();
  ASSERT_TRUE(r.statistics().has_value());
  const auto& stats = *r.statistics();
  EXPECT_EQ(stats.message_count, expected.size());
  EXPECT_EQ(stats.schema_count, 2u);
  EXPECT_EQ(stats.channel_count, 3u);
  EXPECT_EQ(stats.metadata_count, 1u);
  EXPECT_EQ(stats.attachment_count, 1u);
  EXPECT_EQ(stats.chunk_count, r.chunk_indexes().size());
  EXPECT_GE(stats.chunk_count, 9u);  // 3.5 s / 0.4 s
  EXPECT_EQ(stats.message_start_time_ns, expected.front().log_time_ns);
  EXPECT_EQ(stats.message_end_time_ns, expected.back().log_time_ns);
  std::map<std::string, uint64_t> per_topic;
  for (const auto& m : expected) ++per_topic[m.topic];
  for (const auto& [id, count] : stats.channel_message_counts) {
    EXPECT_EQ(count, per_topic[r.channels().at(id).topic]) << r.channels().at(id).topic;
  }
  for (const auto& ci : r.chunk_indexes()) {
    EXPECT_LT(ci.message_end_time_ns - ci.message_start_time_ns, 400'000'000u);
    EXPECT_EQ(ci.compression, GetParam() == Compression::kZstd ? "zstd" : "");
    if (GetParam() == Compression::kZstd) {
      EXPECT_LT(ci.compressed_size, ci.uncompressed_size);
    }
  }
  EXPECT_EQ(r.channels().at(1).metadata.count("offered_qos_profiles"), 1u);
  EXPECT_EQ(r.schemas().at(1).name, "geometry_msgs/msg/PoseStamped");
  EXPECT_EQ(r.schemas().at(1).encoding, "ros2msg");

  std::vector<ExpectedMessage> indexed;
  ASSERT_TRUE(r.read_messages([&](const MessageView& v) {
    ASSERT_NE(v.schema, nullptr);
    indexed.push_back({v.channel->topic, v.message->sequence, v.message->log_time_ns,
                       v.message->publish_time_ns, v.message->data});
  })) << r.error()->message();
  EXPECT_TRUE(test::same_messages(indexed, expected));

  // Topic filter and time window, through the message indexes.
  IndexedReader::Query q;
  q.topics = {"/kestrel/pose"};
  q.start_time_ns = expected.front().log_time_ns + 1'000'000'000;
  q.end_time_ns = expected.front().log_time_ns + 2'000'000'000;
  std::vector<ExpectedMessage> want;
  for (const auto& m : expected) {
    if (m.topic == "/kestrel/pose" && m.log_time_ns >= q.start_time_ns &&
        m.log_time_ns <= q.end_time_ns) {
      want.push_back(m);
    }
  }
  std::vector<ExpectedMessage> got;
  ASSERT_TRUE(r.read_messages(
      [&](const MessageView& v) {
        got.push_back({v.channel->topic, v.message->sequence, v.message->log_time_ns,
                       v.message->publish_time_ns, v.message->data});
      },
      q));
  EXPECT_EQ(want.size(), 51u);  // 50 Hz over a closed 1 s window
  EXPECT_TRUE(test::same_messages(got, want));

  // Metadata and attachment through their indexes.
  ASSERT_EQ(r.metadata_indexes().size(), 1u);
  EXPECT_EQ(r.metadata_indexes()[0].name, "kestrel.config");
  const auto md = r.read_metadata(r.metadata_indexes()[0]);
  ASSERT_TRUE(md.has_value());
  EXPECT_EQ(md->metadata.at("vehicle"), "m100");
  ASSERT_EQ(r.attachment_indexes().size(), 1u);
  const auto att = r.read_attachment(r.attachment_indexes()[0]);
  ASSERT_TRUE(att.has_value());
  EXPECT_EQ(att->name, "calibration.yaml");
  EXPECT_EQ(att->media_type, "application/yaml");
  EXPECT_EQ(std::string(att->data.begin(), att->data.end()), "T_b_c: [1, 0, 0, 0.05]\n");
  EXPECT_NE(att->crc, 0u);
}

INSTANTIATE_TEST_SUITE_P(Compressions, RoundTrip,
                         ::testing::Values(Compression::kZstd, Compression::kNone));

TEST(McapWriter, ClosesChunksBySize) {
  test::TempDir dir;
  const auto path = dir / "size.mcap";
  McapWriterOptions options;
  options.chunk_size_bytes = 4096;
  options.chunk_duration_ns = 1'000'000'000'000;  // never by time
  McapWriter w;
  w.open(path, "", "kestrel-test", options);
  const uint16_t ch = w.add_channel(0, "/raw", "", {});
  const std::vector<uint8_t> payload(200, 0x5A);
  for (uint32_t i = 0; i < 1000; ++i) w.write(ch, i, i * 1000, i * 1000, payload);
  w.close();

  FileSource src(path);
  IndexedReader r;
  ASSERT_TRUE(r.open(src)) << r.error()->message();
  const uint64_t record_bytes = 9 + 22 + 200;
  const uint64_t per_chunk = (4096 + record_bytes - 1) / record_bytes;  // closes once >= 4096
  EXPECT_EQ(r.chunk_indexes().size(), (1000 + per_chunk - 1) / per_chunk);
  for (size_t i = 0; i + 1 < r.chunk_indexes().size(); ++i) {
    EXPECT_EQ(r.chunk_indexes()[i].uncompressed_size, per_chunk * record_bytes);
  }
  uint64_t n = 0;
  ASSERT_TRUE(r.read_messages([&](const MessageView& v) {
    EXPECT_EQ(v.message->sequence, n);
    EXPECT_EQ(v.schema, nullptr);
    ++n;
  }));
  EXPECT_EQ(n, 1000u);
}

TEST(McapWriter, ClosesChunksByLogTimeSpan) {
  test::TempDir dir;
  const auto path = dir / "time.mcap";
  McapWriterOptions options;
  options.chunk_duration_ns = 100;
  McapWriter w;
  w.open(path, "", "kestrel-test", options);
  const uint16_t ch = w.add_channel(0, "/raw", "", {});
  for (uint32_t i = 0; i < 1000; ++i) w.write(ch, i, 10 * i, 10 * i, test::as_bytes("x"));
  w.close();
  FileSource src(path);
  IndexedReader r;
  ASSERT_TRUE(r.open(src));
  ASSERT_EQ(r.chunk_indexes().size(), 100u);  // 10 messages (span 90 ns) per chunk
  for (const auto& ci : r.chunk_indexes()) {
    EXPECT_EQ(ci.message_end_time_ns - ci.message_start_time_ns, 90u);
    EXPECT_EQ(ci.message_index_offsets.size(), 1u);
  }
}

TEST(McapWriter, FlushClosesTheOpenChunkSoItIsReadableBeforeClose) {
  test::TempDir dir;
  const auto path = dir / "flush.mcap";
  McapWriter w;
  w.open(path, "", "kestrel-test");
  const uint16_t ch = w.add_channel(0, "/raw", "", {});
  for (uint32_t i = 0; i < 10; ++i) w.write(ch, i, i, i, test::as_bytes("abc"));
  w.flush();
  // The file is not closed, yet the streaming reader sees all ten messages before the end.
  FileSource src(path);
  std::optional<FormatError> err;
  bool complete = true;
  const auto got = test::stream_messages(src, &err, &complete);
  EXPECT_EQ(got.size(), 10u);
  EXPECT_FALSE(complete);
  ASSERT_TRUE(err.has_value());
  EXPECT_NE(err->detail.find("without a Footer"), std::string::npos) << err->message();
  w.close();
}

TEST(McapWriter, Ros2ProfileIsEnforcedWithClearErrors) {
  test::TempDir dir;
  McapWriter w;
  w.open(dir / "p.mcap", "ros2", "kestrel-test");
  EXPECT_THROW(w.add_schema("pkg/msg/X", "jsonschema", std::string_view("{}")),
               std::invalid_argument);
  const uint16_t s = w.add_schema("std_msgs/msg/Empty", "ros2msg", std::string_view(""));
  EXPECT_EQ(w.add_schema("std_msgs/msg/Empty", "ros2msg", std::string_view("")), s);  // dedup
  try {
    w.add_channel(s, "/a", "cdr", {});
    FAIL() << "no offered_qos_profiles accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("offered_qos_profiles"), std::string::npos);
  }
  EXPECT_THROW(w.add_channel(s, "/a", "json", test::ros2_channel_metadata({})),
               std::invalid_argument);
  EXPECT_THROW(w.add_channel(0, "/a", "cdr", test::ros2_channel_metadata({})),
               std::invalid_argument);
  EXPECT_THROW(w.add_channel(9, "/a", "cdr", test::ros2_channel_metadata({})),
               std::invalid_argument);
  const uint16_t ch = w.add_channel(s, "/a", "cdr", test::ros2_channel_metadata({}));
  const std::vector<uint8_t> empty_msg = {0, 1, 0, 0, 0};  // an empty message carries one uint8
  EXPECT_THROW(w.write(ch + 1, 0, 0, 0, empty_msg), std::invalid_argument);
  EXPECT_THROW(w.write(ch, 0, -1, 0, empty_msg), std::invalid_argument);
  w.write(ch, 0, 5, 5, empty_msg);
  w.close();
  EXPECT_THROW(w.write(ch, 0, 6, 6, empty_msg), std::logic_error);
}

TEST(McapWriterOptions, ValidateNamesTheBadField) {
  McapWriterOptions o;
  o.chunk_duration_ns = 0;
  try {
    o.validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("chunk_duration_ns"), std::string::npos);
  }
  o = {};
  o.zstd_level = 0;
  EXPECT_THROW(o.validate(), std::invalid_argument);
  o = {};
  o.chunk_size_bytes = 0;
  EXPECT_THROW(o.validate(), std::invalid_argument);
  EXPECT_NO_THROW(McapWriterOptions{}.validate());
}

TEST(Ros2Qos, OfferedQosYamlHasRosbag2Fields) {
  const std::string y = Ros2Qos::sensor_data().to_offered_qos_yaml();
  EXPECT_EQ(y.rfind("- history: 1\n  depth: 5\n  reliability: 2\n  durability: 2\n", 0), 0u) << y;
  EXPECT_NE(y.find("avoid_ros_namespace_conventions: false"), std::string::npos);
}

// ---- CRC and validation errors name the offset and the record ----

struct Layout {
  std::vector<uint8_t> bytes;
  std::vector<mcap::ChunkIndex> chunks;
  std::vector<mcap::AttachmentIndex> attachments;
  std::vector<mcap::MetadataIndex> metadata;
  uint64_t summary_start = 0;
};

Layout sample(Compression c) {
  test::TempDir dir;
  const auto path = dir / "s.mcap";
  McapWriterOptions options;
  options.compression = c;
  options.chunk_duration_ns = 500'000'000;
  test::write_sample_log(path, options, 2'000'000'000);
  Layout l;
  l.bytes = test::read_file(path);
  MemorySource src(l.bytes);
  IndexedReader r;
  EXPECT_TRUE(r.open(src));
  l.chunks = r.chunk_indexes();
  l.attachments = r.attachment_indexes();
  l.metadata = r.metadata_indexes();
  l.summary_start = r.footer().summary_start;
  return l;
}

std::optional<FormatError> stream_error(const std::vector<uint8_t>& bytes) {
  MemorySource src(bytes);
  std::optional<FormatError> err;
  test::stream_messages(src, &err);
  return err;
}

TEST(McapCrc, CorruptCompressedChunkIsReportedAtTheChunk) {
  Layout l = sample(Compression::kZstd);
  const auto& ci = l.chunks.at(1);
  l.bytes[ci.chunk_start_offset + ci.chunk_length - 10] ^= 0x40;
  const auto err = stream_error(l.bytes);
  ASSERT_TRUE(err.has_value());
  EXPECT_EQ(err->offset, ci.chunk_start_offset);
  EXPECT_EQ(err->record, "Chunk record");
  EXPECT_NE(err->message().find("offset " + std::to_string(ci.chunk_start_offset)),
            std::string::npos);

  MemorySource src(l.bytes);
  IndexedReader r;
  ASSERT_TRUE(r.open(src));  // the summary is intact
  EXPECT_FALSE(r.read_messages([](const MessageView&) {}));
  ASSERT_TRUE(r.error().has_value());
  EXPECT_EQ(r.error()->offset, ci.chunk_start_offset);
}

TEST(McapCrc, UncompressedChunkCrcMismatchIsDetected) {
  Layout l = sample(Compression::kNone);
  const auto& ci = l.chunks.at(0);
  l.bytes[ci.chunk_start_offset + ci.chunk_length - 1] ^= 0x01;  // last payload byte
  const auto err = stream_error(l.bytes);
  ASSERT_TRUE(err.has_value());
  EXPECT_NE(err->detail.find("uncompressed CRC"), std::string::npos) << err->message();
  EXPECT_EQ(err->offset, ci.chunk_start_offset);
}

TEST(McapCrc, MetadataDamageIsCaughtByTheDataSectionCrc) {
  Layout l = sample(Compression::kZstd);
  const auto& mi = l.metadata.at(0);
  l.bytes[mi.offset + mi.length - 1] ^= 0x20;  // a letter of the last value: still a valid record
  const auto err = stream_error(l.bytes);
  ASSERT_TRUE(err.has_value());
  EXPECT_EQ(err->record, "DataEnd record");
  EXPECT_NE(err->detail.find("data section CRC"), std::string::npos) << err->message();
}

TEST(McapCrc, AttachmentCrcMismatchIsDetectedByBothReaders) {
  Layout l = sample(Compression::kZstd);
  const auto& ai = l.attachments.at(0);
  l.bytes[ai.offset + ai.length - 6] ^= 0x01;  // last data byte (before the 4-byte crc)
  const auto err = stream_error(l.bytes);
  ASSERT_TRUE(err.has_value());
  EXPECT_EQ(err->offset, ai.offset);
  EXPECT_NE(err->detail.find("CRC"), std::string::npos) << err->message();
  MemorySource src(l.bytes);
  IndexedReader r;
  ASSERT_TRUE(r.open(src));
  EXPECT_FALSE(r.read_attachment(r.attachment_indexes().at(0)).has_value());
  EXPECT_NE(r.error()->detail.find("CRC"), std::string::npos);
}

TEST(McapCrc, SummaryDamageFailsTheIndexedOpen) {
  Layout l = sample(Compression::kZstd);
  l.bytes[l.summary_start + 20] ^= 0x01;
  MemorySource src(l.bytes);
  IndexedReader r;
  EXPECT_FALSE(r.open(src));
  ASSERT_TRUE(r.error().has_value());
  EXPECT_NE(r.error()->detail.find("summary CRC"), std::string::npos) << r.error()->message();
  const auto err = stream_error(l.bytes);
  ASSERT_TRUE(err.has_value());  // the streaming reader sees it too
}

TEST(McapValidation, AbsurdLengthsAreRejectedWithoutAllocating) {
  Layout l = sample(Compression::kZstd);
  // A record length of 2^60 in the first chunk.
  auto bytes = l.bytes;
  mcap::store_u64_le(bytes.data() + l.chunks[0].chunk_start_offset + 1, 1ull << 60);
  auto err = stream_error(bytes);
  ASSERT_TRUE(err.has_value());
  EXPECT_EQ(err->offset, l.chunks[0].chunk_start_offset);
  EXPECT_NE(err->detail.find("exceeds the limit"), std::string::npos) << err->message();

  // An uncompressed_size of 2^40 (the chunk's third u64 field).
  bytes = l.bytes;
  mcap::store_u64_le(bytes.data() + l.chunks[0].chunk_start_offset + 9 + 16, 1ull << 40);
  err = stream_error(bytes);
  ASSERT_TRUE(err.has_value());
  EXPECT_NE(err->detail.find("uncompressed_size"), std::string::npos) << err->message();

  // An uncompressed_size smaller than what the zstd data holds: decompression stops at the bound.
  bytes = l.bytes;
  mcap::store_u64_le(bytes.data() + l.chunks[0].chunk_start_offset + 9 + 16,
                     l.chunks[0].uncompressed_size - 1);
  err = stream_error(bytes);
  ASSERT_TRUE(err.has_value());
  EXPECT_NE(err->detail.find("zstd"), std::string::npos) << err->message();
}

// A zstd frame that does not state its content size: only the bounded decompression itself can
// notice a wrong uncompressed_size.
TEST(McapValidation, DecompressionNeverWritesPastTheDeclaredSize) {
  std::vector<uint8_t> records;
  const std::vector<uint8_t> payload(5000, 0x11);
  mcap::append_message_record(records, 1, 0, 10, 10, payload);
  ZSTD_CCtx* cctx = ZSTD_createCCtx();
  ASSERT_NE(cctx, nullptr);
  ZSTD_CCtx_setParameter(cctx, ZSTD_c_contentSizeFlag, 0);
  std::vector<uint8_t> z(ZSTD_compressBound(records.size()));
  const size_t zn = ZSTD_compress2(cctx, z.data(), z.size(), records.data(), records.size());
  ZSTD_freeCCtx(cctx);
  ASSERT_FALSE(ZSTD_isError(zn));
  z.resize(zn);
  ASSERT_EQ(ZSTD_getFrameContentSize(z.data(), z.size()), ZSTD_CONTENTSIZE_UNKNOWN);

  auto file_with = [&](uint64_t declared) {
    std::vector<uint8_t> bytes(mcap::kMagic.begin(), mcap::kMagic.end());
    mcap::append_record(bytes, mcap::Header{"", "hand-made"});
    mcap::append_record(bytes, mcap::Channel{1, 0, "/x", "", {}});
    mcap::ChunkHeader h;
    h.message_start_time_ns = h.message_end_time_ns = 10;
    h.uncompressed_size = declared;
    h.uncompressed_crc = crc32(records);
    h.compression = "zstd";
    mcap::append_chunk_record(bytes, h, z);
    return bytes;
  };
  auto err = stream_error(file_with(records.size() - 100));
  ASSERT_TRUE(err.has_value());
  EXPECT_NE(err->detail.find("zstd decompression failed"), std::string::npos) << err->message();
  err = stream_error(file_with(records.size() + 100));
  ASSERT_TRUE(err.has_value());
  EXPECT_NE(err->detail.find("decompressed to " + std::to_string(records.size())),
            std::string::npos)
      << err->message();
  // The right size reads, up to the missing Footer.
  err = stream_error(file_with(records.size()));
  ASSERT_TRUE(err.has_value());
  EXPECT_NE(err->detail.find("without a Footer"), std::string::npos) << err->message();
}

TEST(McapValidation, NotAnMcapFileAndTruncationAreNamed) {
  const std::vector<uint8_t> junk = {'h', 'e', 'l', 'l', 'o', ' ', 'w', 'o', 'r', 'l', 'd', '!'};
  auto err = stream_error(junk);
  ASSERT_TRUE(err.has_value());
  EXPECT_EQ(err->offset, 0u);
  EXPECT_EQ(err->record, "magic");

  Layout l = sample(Compression::kZstd);
  std::vector<uint8_t> cut(
      l.bytes.begin(), l.bytes.begin() + static_cast<long>(l.chunks[1].chunk_start_offset + 100));
  err = stream_error(cut);
  ASSERT_TRUE(err.has_value());
  EXPECT_EQ(err->offset, l.chunks[1].chunk_start_offset);
  EXPECT_NE(err->detail.find("truncated"), std::string::npos) << err->message();

  MemorySource src(cut);
  IndexedReader r;
  EXPECT_FALSE(r.open(src));
  EXPECT_NE(r.error()->detail.find("recover()"), std::string::npos) << r.error()->message();
}

TEST(McapValidation, MessageOnAnUndefinedChannelIsAnError) {
  std::vector<uint8_t> bytes(mcap::kMagic.begin(), mcap::kMagic.end());
  mcap::append_record(bytes, mcap::Header{"", "hand-made"});
  mcap::append_message_record(bytes, 7, 0, 1, 1, test::as_bytes("x"));
  const auto err = stream_error(bytes);
  ASSERT_TRUE(err.has_value());
  EXPECT_EQ(err->offset, 8u + 9u + 4u + 4u + 9u);
  EXPECT_NE(err->detail.find("channel 7"), std::string::npos) << err->message();
}

TEST(Recover, ADamagedChunkInTheMiddleIsSkippedAndTheRestKept) {
  test::TempDir dir;
  McapWriterOptions options;
  options.chunk_duration_ns = 500'000'000;
  const auto expected = test::write_sample_log(dir / "in.mcap", options, 2'000'000'000);
  Layout l = sample(Compression::kZstd);  // the same file (same seed, options, duration)
  const auto& bad = l.chunks.at(1);
  l.bytes[bad.chunk_start_offset + bad.chunk_length - 10] ^= 0x40;
  test::write_file(dir / "damaged.mcap", l.bytes);

  const RecoverReport rep = recover(dir / "damaged.mcap", dir / "out.mcap");
  EXPECT_EQ(rep.damaged_chunks, 1u) << rep.summary();
  ASSERT_EQ(rep.skipped.size(), 1u);
  EXPECT_EQ(rep.skipped[0].offset, bad.chunk_start_offset);
  EXPECT_EQ(rep.chunks, l.chunks.size() - 1);
  EXPECT_TRUE(rep.stop_error.has_value());  // the data section CRC no longer matches at DataEnd
  std::vector<ExpectedMessage> want;
  for (const auto& m : expected) {
    if (m.log_time_ns < bad.message_start_time_ns || m.log_time_ns > bad.message_end_time_ns) {
      want.push_back(m);
    }
  }
  EXPECT_EQ(rep.messages, want.size());
  FileSource src(dir / "out.mcap");
  std::optional<FormatError> err;
  bool complete = false;
  EXPECT_TRUE(test::same_messages(test::stream_messages(src, &err, &complete), want));
  EXPECT_FALSE(err.has_value()) << err->message();
  EXPECT_TRUE(complete);
}

TEST(Recover, ACompleteFileIsCopiedWithEveryMessage) {
  test::TempDir dir;
  McapWriterOptions options;
  options.chunk_duration_ns = 300'000'000;
  const auto expected = test::write_sample_log(dir / "in.mcap", options);
  const RecoverReport rep = recover(dir / "in.mcap", dir / "out.mcap");
  EXPECT_TRUE(rep.input_complete) << rep.summary();
  EXPECT_FALSE(rep.stop_error.has_value());
  EXPECT_EQ(rep.messages, expected.size());
  EXPECT_EQ(rep.metadata, 1u);
  EXPECT_EQ(rep.attachments, 1u);
  EXPECT_EQ(rep.channels, 3u);
  EXPECT_EQ(rep.schemas, 2u);
  FileSource src(dir / "out.mcap");
  IndexedReader r;
  ASSERT_TRUE(r.open(src)) << r.error()->message();
  EXPECT_EQ(r.header().profile, "ros2");
  std::vector<ExpectedMessage> got;
  ASSERT_TRUE(r.read_messages([&](const MessageView& v) {
    got.push_back({v.channel->topic, v.message->sequence, v.message->log_time_ns,
                   v.message->publish_time_ns, v.message->data});
  }));
  EXPECT_TRUE(test::same_messages(got, expected));
}

}  // namespace
}  // namespace kestrel::log
