// McapWriter when its program or its disk fails: a file after flush() without close() (a copy of
// its bytes, and a child killed with SIGKILL) holds every flushed message as complete records; a
// write that fails (the file size limit RLIMIT_FSIZE in a child: EFBIG) throws, and leaves a
// readable file cut back to its last complete record and ended with DataEnd + Footer(0, 0, 0) +
// magic; /dev/full (ENOSPC) and an unwritable path throw McapError naming the file.
#include "mcap_writer_test_support.hpp"

namespace swarm::mcap::test {
namespace {

// What a crash after a flush leaves, as McapReader reads it: a file cut after its last complete
// record (no Data End or Footer), holding the first `count` of `messages`.
void expect_cut_holding(const std::string& file, const std::vector<MsgRec>& messages,
                        std::size_t count) {
  const auto m = read_back(file);
  ASSERT_TRUE(m);
  EXPECT_TRUE(m->truncated);
  EXPECT_NE(m->warning.find("after the last complete record, with no Data End or Footer record"),
            std::string::npos)
      << m->warning;
  ASSERT_EQ(m->messages.size(), count);
  EXPECT_TRUE(std::equal(m->messages.begin(), m->messages.end(), messages.begin()));
}

// A copy of the bytes on disk after flush(), before close(): what a crash right then would leave.
TEST_F(McapWriterTest, FlushedMessagesAreCompleteRecordsBeforeClose) {
  const std::string p = path("open.mcap");
  McapWriter w(p, small_chunks());
  define_standard(w);
  write_range(w, messages_, 0, 1234);
  w.flush();
  EXPECT_EQ(w.bytes_written(), file_size(p));
  const Bytes after_flush = read_bytes(p);
  write_range(w, messages_, 1234, 1240);  // buffered in the open chunk only
  EXPECT_TRUE(read_bytes(p) == after_flush);
  w.flush();
  const Bytes after_second_flush = read_bytes(p);
  write_range(w, messages_, 1240, messages_.size());
  w.close();

  // Each copy: every message flushed so far, the file ending after a complete record (no Data End
  // or Footer yet).
  const std::vector<std::pair<std::string, std::size_t>> copies = {
      {write_bytes(path("flushed-copy.mcap"), after_flush), 1234},
      {write_bytes(path("flushed-again-copy.mcap"), after_second_flush), 1240}};
  for (const auto& [copy, count] : copies) expect_cut_holding(copy, messages_, count);
  const auto full = read_back(p);
  ASSERT_TRUE(full);
  EXPECT_FALSE(full->truncated);
  EXPECT_TRUE(full->messages == messages_);

  // As @mcap/core's stream reader reads such a file: NodeReaderDecodesEveryMessage.
}

TEST_F(McapWriterTest, FlushedMessagesSurviveSigkill) {
  const std::string p = path("killed.mcap");
  constexpr std::size_t kFlushed = 2000;
  ASSERT_TRUE(write_flush_and_get_killed(p, messages_, kFlushed));

  // Every flushed message, the file ending after a complete record (no Data End or Footer).
  expect_cut_holding(p, messages_, kFlushed);
}

TEST_F(McapWriterTest, UnwritablePathThrowsNamingIt) {
  const std::string p = dir_ + "/no-such-dir/x.mcap";
  try {
    McapWriter w(p);
    FAIL() << "no exception";
  } catch (const McapError& e) {
    EXPECT_EQ(std::string(e.what()), p + ": " + std::strerror(ENOENT));
  }
  try {
    McapWriter w(dir_);  // a directory
    FAIL() << "no exception";
  } catch (const McapError& e) {
    EXPECT_EQ(std::string(e.what()), dir_ + ": " + std::strerror(EISDIR));
  }
}

TEST_F(McapWriterTest, DevFullThrowsEnospc) {
  ASSERT_EQ(::access("/dev/full", W_OK), 0) << "/dev/full: " << std::strerror(errno);
  try {
    McapWriter w("/dev/full");  // the header's write fails; /dev/full cannot be truncated
    FAIL() << "no exception";
  } catch (const McapError& e) {
    EXPECT_EQ(std::string(e.what()), std::string("/dev/full: write: ") + std::strerror(ENOSPC));
  }
}

TEST_F(McapWriterTest, FailedWriteThrowsAndLeavesAReadableFile) {
  std::vector<ChunkEnd> ends;
  const std::string reference = write_full("reference.mcap", &ends);
  const auto r = write_until_efbig(ends, path("recovered.mcap"), messages_);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->error, r->path + ": write: " + std::strerror(EFBIG));

  const std::uint64_t size = file_size(r->path);
  EXPECT_EQ(size, r->bytes_written);
  // Cut back to the end of the 3rd chunk's indexes, then DataEnd (13) + Footer (29) + magic (8).
  EXPECT_EQ(size, r->cut_at + 13 + 29 + 8);
  // Complete (McapReader checks the data section CRC the writer computed anew), without summary.
  const auto m = read_back(r->path);
  ASSERT_TRUE(m);
  EXPECT_FALSE(m->truncated);
  EXPECT_FALSE(m->has_summary);
  ASSERT_EQ(m->messages.size(), r->messages);
  EXPECT_TRUE(std::equal(m->messages.begin(), m->messages.end(), messages_.begin()));

  // The chunks where the writer said, and the records at the end: NodeReaderDecodesEveryMessage.
}

}  // namespace
}  // namespace swarm::mcap::test
