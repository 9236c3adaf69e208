// Robustness of kestrel_log on damaged input: truncation at every byte of the file's last part,
// a writer killed with SIGKILL, and seeded random corruption. The readers must never crash, must
// report the damage, and recover() must keep every message of every complete chunk.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/mman.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <random>
#include <thread>

#include "common/log/mcap_reader.h"
#include "common/log/mcap_writer.h"
#include "tests/log/mcap_test_util.h"

namespace kestrel::log {
namespace {

using test::ExpectedMessage;

std::vector<ExpectedMessage> indexed_messages(const ByteSource& src) {
  IndexedReader r;
  EXPECT_TRUE(r.open(src)) << (r.error() ? r.error()->message() : "");
  std::vector<ExpectedMessage> out;
  EXPECT_TRUE(r.read_messages([&](const MessageView& v) {
    out.push_back({v.channel->topic, v.message->sequence, v.message->log_time_ns,
                   v.message->publish_time_ns, v.message->data});
  })) << (r.error() ? r.error()->message() : "");
  return out;
}

TEST(Truncation, EveryCutOfTheLastPartIsReportedAndRecovered) {
  test::TempDir dir;
  const auto path = dir / "full.mcap";
  McapWriterOptions options;
  options.chunk_duration_ns = 250'000'000;
  const auto expected = test::write_sample_log(path, options, 1'500'000'000);
  const auto bytes = test::read_file(path);

  // The chunks and which messages each one holds (file order is log order here).
  MemorySource full(bytes);
  IndexedReader index;
  ASSERT_TRUE(index.open(full));
  const auto chunks = index.chunk_indexes();
  ASSERT_GE(chunks.size(), 4u);
  std::vector<uint64_t> messages_through_chunk;  // messages in chunks [0, i]
  {
    uint64_t n = 0;
    for (const auto& ci : chunks) {
      IndexedReader::Query q;
      q.start_time_ns = ci.message_start_time_ns;
      q.end_time_ns = ci.message_end_time_ns;
      uint64_t in_chunk = 0;
      ASSERT_TRUE(index.read_messages([&](const MessageView&) { ++in_chunk; }, q));
      n += in_chunk;
      messages_through_chunk.push_back(n);
    }
    ASSERT_EQ(n, expected.size());
  }

  // The last part: from the start of the second-to-last chunk to the end (last two chunks, their
  // message indexes, the attachment, DataEnd, the summary, the footer, the magic).
  const uint64_t from = chunks[chunks.size() - 2].chunk_start_offset;
  ASSERT_GT(bytes.size() - from, 1000u);
  const auto out_path = dir / "recovered.mcap";
  McapWriterOptions recover_options;
  recover_options.compression = Compression::kNone;  // the loop's cost is compression otherwise
  uint64_t cuts = 0;
  for (uint64_t cut = from; cut <= bytes.size(); ++cut) {
    SCOPED_TRACE("cut at " + std::to_string(cut) + " of " + std::to_string(bytes.size()));
    const std::span<const uint8_t> prefix(bytes.data(), static_cast<size_t>(cut));
    MemorySource src(prefix);

    // Streaming: never crashes; an error unless the file is whole; every message it yields is
    // one of the file's, in order.
    std::optional<FormatError> err;
    bool complete = false;
    const auto got = test::stream_messages(src, &err, &complete);
    ASSERT_EQ(complete, cut == bytes.size());
    ASSERT_EQ(err.has_value(), cut != bytes.size());
    ASSERT_LE(got.size(), expected.size());
    ASSERT_TRUE(test::same_messages(
        got, std::vector<ExpectedMessage>(expected.begin(), expected.begin() + got.size())));

    // Recovery: exactly the messages of the chunks that are complete in the prefix.
    uint64_t want = 0;
    for (size_t i = 0; i < chunks.size(); ++i) {
      if (chunks[i].chunk_start_offset + chunks[i].chunk_length <= cut)
        want = messages_through_chunk[i];
    }
    std::filesystem::remove(out_path);  // a new file, not an overwrite (which ext4 flushes)
    const RecoverReport rep = recover(src, out_path, recover_options);
    ASSERT_EQ(rep.messages, want) << rep.summary();
    ASSERT_EQ(rep.metadata, 1u);
    ASSERT_EQ(rep.channels, 3u);

    // Check the recovered file fully for a sample of cuts (every 97th and the last ones).
    if (cut % 97 == 0 || cut + 2 >= bytes.size()) {
      const auto out_bytes = test::read_file(out_path);
      MemorySource out_src(out_bytes);
      std::optional<FormatError> out_err;
      bool out_complete = false;
      const auto streamed = test::stream_messages(out_src, &out_err, &out_complete);
      ASSERT_FALSE(out_err.has_value()) << out_err->message();
      ASSERT_TRUE(out_complete);
      const std::vector<ExpectedMessage> want_msgs(expected.begin(),
                                                   expected.begin() + static_cast<long>(want));
      ASSERT_TRUE(test::same_messages(streamed, want_msgs));
      ASSERT_TRUE(test::same_messages(indexed_messages(out_src), want_msgs));
    }
    ++cuts;
  }
  EXPECT_EQ(cuts, bytes.size() - from + 1);
}

// The payload of message i of the kill test: deterministic, so that the recovered bytes can be
// checked.
std::vector<uint8_t> kill_payload(uint32_t i) {
  std::vector<uint8_t> p(100);
  for (size_t k = 0; k < p.size(); ++k) p[k] = static_cast<uint8_t>(i * 31 + k);
  return p;
}

TEST(KillNine, AWriterKilledMidFlightLosesAtMostTheOpenChunk) {
  test::TempDir dir;
  const auto path = dir / "killed.mcap";
  constexpr int64_t kStepNs = 1'000'000;     // one message per ms of log time
  constexpr int64_t kChunkNs = 100'000'000;  // 100 messages per chunk
  constexpr uint64_t kPerChunk = kChunkNs / kStepNs;
  constexpr uint64_t kKillAfter = 5'000;  // messages written before the kill

  // Shared with the child: how many write() calls have returned.
  void* shared = ::mmap(nullptr, sizeof(std::atomic<uint64_t>), PROT_READ | PROT_WRITE,
                        MAP_SHARED | MAP_ANONYMOUS, -1, 0);
  ASSERT_NE(shared, MAP_FAILED);
  auto* written = new (shared) std::atomic<uint64_t>(0);

  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    // Child: write until killed (bounded, in case the parent dies).
    try {
      McapWriterOptions options;
      options.chunk_duration_ns = kChunkNs;
      McapWriter w;
      w.open(path, "ros2", "kestrel-kill-test", options);
      const uint16_t s = w.add_schema("std_msgs/msg/UInt8MultiArray", "ros2msg",
                                      std::string_view("uint8[] data\n"));
      const uint16_t ch = w.add_channel(s, "/kestrel/raw", "cdr",
                                        test::ros2_channel_metadata(Ros2Qos::sensor_data()));
      w.add_metadata("kestrel.config", {{"k", "v"}});
      for (uint32_t i = 0; i < 50'000'000; ++i) {
        w.write(ch, i, 1'000'000'000 + i * kStepNs, 1'000'000'000 + i * kStepNs, kill_payload(i));
        written->store(i + 1, std::memory_order_release);
        if (i >= kKillAfter) std::this_thread::sleep_for(std::chrono::microseconds(50));
      }
    } catch (...) {
    }
    ::_exit(1);
  }

  // Parent: wait (bounded) until the child has written enough, then SIGKILL it mid-chunk.
  for (int i = 0; i < 60'000 && written->load(std::memory_order_acquire) < kKillAfter + 37; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  ASSERT_EQ(::kill(pid, SIGKILL), 0);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFSIGNALED(status));
  ASSERT_EQ(WTERMSIG(status), SIGKILL);
  const uint64_t n_written = written->load();
  ::munmap(shared, sizeof(std::atomic<uint64_t>));
  ASSERT_GE(n_written, kKillAfter + 37) << "the child did not get far enough";

  // The killed file has no summary: the indexed reader refuses it, recover() rebuilds it.
  FileSource killed(path);
  IndexedReader refused;
  EXPECT_FALSE(refused.open(killed));
  const auto out = dir / "recovered.mcap";
  const RecoverReport rep = recover(path, out);
  EXPECT_FALSE(rep.input_complete);
  EXPECT_EQ(rep.metadata, 1u);
  // Chunks hold exactly 100 messages each (1 ms apart, closed at 100 ms of log time), so the
  // recovered count is a whole number of chunks, and what is lost is at most the open chunk
  // (plus the one write() that may have been under way when the signal came).
  EXPECT_EQ(rep.messages % kPerChunk, 0u) << rep.summary();
  EXPECT_LE(rep.messages, n_written + 1) << rep.summary();
  EXPECT_LE(n_written - std::min(n_written, rep.messages), kPerChunk) << rep.summary();
  EXPECT_GE(rep.messages, kKillAfter - kPerChunk);

  FileSource src(out);
  IndexedReader r;
  ASSERT_TRUE(r.open(src)) << r.error()->message();
  uint32_t i = 0;
  bool ok = true;
  ASSERT_TRUE(r.read_messages([&](const MessageView& v) {
    ok = ok && v.channel->topic == "/kestrel/raw" && v.message->sequence == i &&
         v.message->log_time_ns == 1'000'000'000 + i * static_cast<uint64_t>(kStepNs) &&
         v.message->data == kill_payload(i);
    ++i;
  }));
  EXPECT_TRUE(ok);
  EXPECT_EQ(i, rep.messages);
}

// Seeded random damage: bit flips, overwritten runs, cuts, inserted and deleted bytes.
std::vector<uint8_t> mutate(std::vector<uint8_t> b, std::mt19937& rng, int mode) {
  auto pos = [&] { return static_cast<size_t>(rng() % b.size()); };
  switch (mode) {
    case 0:
      b[pos()] ^= static_cast<uint8_t>(1u << (rng() % 8));
      break;   // one bit
    case 1: {  // a run of random bytes
      const size_t p = pos();
      const size_t n = std::min<size_t>(1 + rng() % 64, b.size() - p);
      for (size_t k = 0; k < n; ++k) b[p + k] = static_cast<uint8_t>(rng());
      break;
    }
    case 2:
      b.resize(pos());
      break;   // a cut
    case 3: {  // inserted bytes
      const size_t p = pos();
      std::vector<uint8_t> ins(1 + rng() % 16);
      for (auto& x : ins) x = static_cast<uint8_t>(rng());
      b.insert(b.begin() + static_cast<long>(p), ins.begin(), ins.end());
      break;
    }
    case 4: {  // deleted bytes
      const size_t p = pos();
      const size_t n = std::min<size_t>(1 + rng() % 16, b.size() - p);
      b.erase(b.begin() + static_cast<long>(p), b.begin() + static_cast<long>(p + n));
      break;
    }
    default: {  // a length field set to a large value: 0xFF bytes somewhere
      const size_t p = pos();
      const size_t n = std::min<size_t>(8, b.size() - p);
      for (size_t k = 0; k < n; ++k) b[p + k] = 0xFF;
      break;
    }
  }
  return b;
}

TEST(Fuzz, SeededRandomCorruptionNeverCrashesAndIsAlwaysDetected) {
  test::TempDir dir;
  McapWriterOptions options;
  options.chunk_duration_ns = 200'000'000;
  const auto expected = test::write_sample_log(dir / "base.mcap", options, 1'000'000'000);
  const auto base = test::read_file(dir / "base.mcap");
  std::mt19937 rng(20240611);
  int detected_by_stream = 0;
  int indexed_ok = 0;
  constexpr int kIterations = 1500;
  for (int it = 0; it < kIterations; ++it) {
    const int mode = static_cast<int>(rng() % 6);
    std::vector<uint8_t> bytes = mutate(base, rng, mode);
    if (rng() % 4 == 0) bytes = mutate(bytes, rng, static_cast<int>(rng() % 6));
    if (bytes == base) continue;
    SCOPED_TRACE("iteration " + std::to_string(it) + " mode " + std::to_string(mode));
    MemorySource src(bytes);

    // Streaming: every change to a file this writer made is caught (framing, CRCs, magic).
    std::optional<FormatError> err;
    bool complete = false;
    const auto got = test::stream_messages(src, &err, &complete);
    ASSERT_TRUE(err.has_value()) << "undetected damage";
    ASSERT_FALSE(complete);
    ASSERT_FALSE(err->message().empty());
    ++detected_by_stream;
    // Messages yielded before the damage are intact ones: their times and payloads are covered
    // by the chunk CRC. (Schema and Channel records sit outside the chunks, so that a crash never
    // loses them; damage to them is caught by the data section CRC at DataEnd, after the messages
    // that use them were yielded, so a topic name may be wrong until then.)
    for (const auto& m : got) {
      ASSERT_TRUE(std::any_of(expected.begin(), expected.end(), [&](const ExpectedMessage& e) {
        return e.log_time_ns == m.log_time_ns && e.sequence == m.sequence && e.data == m.data;
      }));
    }

    // Indexed: either refuses, or reads; never crashes, never yields more than there was.
    IndexedReader r;
    if (r.open(src)) {
      uint64_t n = 0;
      r.read_messages([&](const MessageView&) { ++n; });
      for (const auto& mi : r.metadata_indexes()) r.read_metadata(mi);
      for (const auto& ai : r.attachment_indexes()) r.read_attachment(ai);
      ASSERT_LE(n, expected.size());
      ++indexed_ok;
    } else {
      ASSERT_TRUE(r.error().has_value());
    }

    // Recovery always produces a valid file (checked on a subset to keep the test short).
    if (it % 10 == 0) {
      std::filesystem::remove(dir / "rec.mcap");
      const RecoverReport rep = recover(src, dir / "rec.mcap");
      ASSERT_LE(rep.messages, expected.size());
      const auto rec = test::read_file(dir / "rec.mcap");
      MemorySource rec_src(rec);
      std::optional<FormatError> rec_err;
      bool rec_complete = false;
      const auto rec_msgs = test::stream_messages(rec_src, &rec_err, &rec_complete);
      ASSERT_FALSE(rec_err.has_value()) << rec_err->message();
      ASSERT_TRUE(rec_complete);
      ASSERT_EQ(rec_msgs.size(), rep.messages);
    }
  }
  EXPECT_GT(detected_by_stream, kIterations * 9 / 10);
  RecordProperty("indexed_opened", indexed_ok);
}

}  // namespace
}  // namespace kestrel::log
