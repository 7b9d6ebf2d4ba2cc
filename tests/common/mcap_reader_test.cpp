// McapReader reads back what McapWriter writes: many chunks, an unused schema and channel, an empty
// file, a file flushed but not closed; its progress reports, and a reader moved.
#include <chrono>
#include <thread>

#include "mcap_reader_test_support.hpp"

namespace swarm::mcap::test {
namespace {

TEST_F(McapReaderTest, RoundTripManyChunks) {
  const std::string file = path("round.mcap");
  constexpr std::size_t kChunkBytes = 16 * 1024;
  Sample sample;
  {
    SampleWriter w(file, kChunkBytes);
    w.write(6000);
    w.writer.close();
    sample = w.sample;
  }
  McapReader reader(file);
  EXPECT_EQ(reader.library(), "mav-swarm");
  EXPECT_EQ(reader.profile(), "");
  const std::uint64_t size = reader.file_size();
  EXPECT_EQ(size, fs::file_size(file));
  EXPECT_GT(size, 40 * kChunkBytes);  // so: more than 40 chunks
  std::vector<std::pair<std::uint64_t, std::uint64_t>> progress;
  std::vector<Msg> got;
  reader.read(
      [&](const McapMessage& m) {
        got.push_back(Msg{m.channel_id, m.sequence, m.log_time_ns, m.publish_time_ns, m.data});
      },
      [&](std::uint64_t done, std::uint64_t total) { progress.emplace_back(done, total); });
  ASSERT_EQ(got.size(), sample.messages.size());
  for (std::size_t i = 0; i < got.size(); ++i)
    ASSERT_EQ(got[i], sample.messages[i]) << "message " << i;
  EXPECT_EQ(reader.message_count(), 6000U);
  EXPECT_FALSE(reader.truncated());
  EXPECT_TRUE(reader.has_summary());
  EXPECT_EQ(reader.warning(), "");
  Result r;
  r.schemas = reader.schemas();
  r.channels = reader.channels();
  expect_same_definitions(r, sample);

  ASSERT_FALSE(progress.empty());
  EXPECT_EQ(progress.back(), std::make_pair(size, size));
  for (std::size_t i = 0; i < progress.size(); ++i) {
    EXPECT_EQ(progress[i].second, size);
    if (i > 0) {
      EXPECT_LE(progress[i - 1].first, progress[i].first);
    }
  }

  // Again, and without CRC checks: the same.
  reader.read([&](const McapMessage&) {});
  EXPECT_EQ(reader.message_count(), 6000U);
  const Result unchecked = read_all(file, McapReadOptions{true, false});
  EXPECT_EQ(unchecked.messages, sample.messages);
  EXPECT_TRUE(unchecked.has_summary);
}

TEST_F(McapReaderTest, UnusedDefinitionsAndEmptyFile) {
  const std::string file = path("small.mcap");
  const Sample sample = small_file(file);
  const Result r = read_all(file);
  EXPECT_EQ(r.messages, sample.messages);
  expect_same_definitions(r, sample);  // the unused schema and channel too

  const std::string empty = path("empty.mcap");
  McapWriter(empty).close();
  const Result e = read_all(empty);
  EXPECT_TRUE(e.messages.empty());
  EXPECT_FALSE(e.truncated);
  EXPECT_TRUE(e.has_summary);  // the writer always writes a Statistics record
}

TEST_F(McapReaderTest, FlushedButNotClosedIsTruncatedWithEveryFlushedMessage) {
  const std::string file = path("open.mcap");
  const std::string copy = path("copy.mcap");
  const std::string cut = path("cut.mcap");
  SampleWriter w(file, 4096);
  w.write(1000);
  w.writer.flush();
  const Bytes flushed = read_bytes(file);
  ASSERT_EQ(flushed.size(), w.writer.bytes_written());
  w.write(10);  // one chunk more (less than chunk_bytes), closed by the flush
  w.writer.flush();
  const Bytes more = read_bytes(file);
  w.writer.close();
  const std::vector<Msg> first(w.sample.messages.begin(), w.sample.messages.begin() + 1000);

  write_bytes(copy, flushed);
  const Result r = read_all(copy);
  EXPECT_TRUE(r.truncated);
  EXPECT_FALSE(r.has_summary);
  EXPECT_EQ(r.messages, first);
  EXPECT_TRUE(contains(r.warning, copy + ": truncated at byte " + std::to_string(flushed.size())))
      << r.warning;
  EXPECT_TRUE(contains(r.warning, "not closed: 1000 messages are readable")) << r.warning;
  expect_error(copy, {"truncated", "1000 messages"}, McapReadOptions{false, true});

  // Cut inside the first chunk written after the flush: that chunk is not read.
  write_bytes(cut, more, flushed.size() + (more.size() - flushed.size()) / 2);
  const Result c = read_all(cut);
  EXPECT_TRUE(c.truncated);
  EXPECT_EQ(c.messages, first);
  EXPECT_TRUE(
      contains(c.warning, "inside a Chunk record at byte " + std::to_string(flushed.size())))
      << c.warning;
  EXPECT_TRUE(contains(c.warning, "the recording was cut: 1000 messages before it are readable"))
      << c.warning;
  expect_error(cut, {"truncated", "inside a Chunk record"}, McapReadOptions{false, true});
}

TEST_F(McapReaderTest, ProgressIsThrottled) {
  const std::string file = path("slow.mcap");
  {
    SampleWriter w(file, 4096);
    w.write(3000);
    w.writer.close();
  }
  McapReader reader(file);
  std::vector<std::chrono::steady_clock::time_point> calls;
  const auto start = std::chrono::steady_clock::now();
  reader.read(
      [](const McapMessage&) { std::this_thread::sleep_for(std::chrono::microseconds(200)); },
      [&](std::uint64_t, std::uint64_t) { calls.push_back(std::chrono::steady_clock::now()); });
  const auto elapsed = std::chrono::steady_clock::now() - start;
  ASSERT_GE(calls.size(), 2U);
  EXPECT_LE(calls.size(), static_cast<std::size_t>(elapsed / std::chrono::milliseconds(100)) + 2);
  for (std::size_t i = 1; i + 1 < calls.size(); ++i)
    EXPECT_GE(calls[i] - calls[i - 1], std::chrono::milliseconds(99));
}

TEST_F(McapReaderTest, ReaderCanBeMoved) {
  const std::string file = path("small.mcap");
  const Sample sample = small_file(file);
  McapReader a(file);
  McapReader b(std::move(a));
  std::size_t n = 0;
  b.read([&](const McapMessage&) { ++n; });
  EXPECT_EQ(n, sample.messages.size());
}

}  // namespace
}  // namespace swarm::mcap::test
