// McapWriter's files of every kind (closed, flushed and copied, killed, cut by a failed write) as
// the official reader @mcap/core reads them (see mcap_writer_test_support.hpp).
#include "mcap_writer_test_support.hpp"

namespace swarm::mcap::test {
namespace {

// The official reader decodes every message of every kind of file the writer leaves, and refuses a
// flipped bit.
TEST_F(McapWriterTest, NodeReaderDecodesEveryMessage) {
  ASSERT_FALSE(node_.empty()) << kNoNode;

  // Closed, indexed.
  std::vector<ChunkEnd> ends;
  const std::string full = write_full("full.mcap", &ends);
  const auto j = node_read(node_, full);
  ASSERT_TRUE(j);
  EXPECT_TRUE(j->at("indexed").get<bool>());
  EXPECT_EQ(j->at("schemas"),
            Json::parse(R"([{"id":1,"name":"swarm.VehicleStatus","encoding":"jsonschema",)"
                        R"("data_length":)" +
                        std::to_string(kJsonSchema.size()) +
                        R"(},{"id":2,"name":"swarm.Plan","encoding":"protobuf","data_length":)" +
                        std::to_string(kProtoSchema.size()) + "}]"));
  EXPECT_EQ(
      j->at("channels"),
      Json::parse(R"([{"id":0,"topic":"/vehicle/1/status","schema_id":1,"message_encoding":"json",)"
                  R"("metadata":{"rate_hz":"50","vehicle":"1"}},)"
                  R"({"id":1,"topic":"/vehicle/2/status","schema_id":1,"message_encoding":"json",)"
                  R"("metadata":{"vehicle":"2"}},)"
                  R"({"id":2,"topic":"/swarm/plan","schema_id":2,"message_encoding":"protobuf",)"
                  R"("metadata":{}}])"));
  EXPECT_TRUE(node_messages(*j) == messages_);
  ASSERT_TRUE(j->at("statistics").is_object());
  EXPECT_EQ(j->at("statistics").at("message_count"), "3000");
  EXPECT_EQ(j->at("statistics").at("schema_count"), 2);
  EXPECT_EQ(j->at("statistics").at("channel_count"), 3);

  // Flushed, never closed (a crash): the stream reader alone, every flushed message, the file ending
  // after a complete record (no Data End or Footer).
  const std::string open_file = path("open.mcap");
  {
    McapWriter w(open_file, small_chunks());
    define_standard(w);
    write_range(w, messages_, 0, 1500);
    w.flush();
    const Bytes copy = read_bytes(open_file);
    const std::string cut = write_bytes(path("crashed.mcap"), copy);
    const auto c = node_read(node_, cut);
    ASSERT_TRUE(c);
    EXPECT_FALSE(c->at("indexed").get<bool>());
    EXPECT_TRUE(c->at("statistics").is_null());
    EXPECT_TRUE(c->at("footer").is_null());
    EXPECT_EQ(c->at("cut_bytes"), 0);
    const std::vector<std::string> types = record_types(*c);
    EXPECT_EQ(std::count(types.begin(), types.end(), "DataEnd"), 0);
    const std::vector<MsgRec> ms = node_messages(*c);
    ASSERT_EQ(ms.size(), 1500U);
    EXPECT_TRUE(std::equal(ms.begin(), ms.end(), messages_.begin()));

    // ... and one cut in the middle of its last chunk: the messages of the chunks before it (both
    // readers).
    const Json& chunks = c->at("chunks");
    ASSERT_GE(chunks.size(), 2U);
    std::size_t before = 0;
    for (std::size_t k = 0; k + 1 < chunks.size(); ++k)
      before += chunks[k].at("message_count").get<std::size_t>();
    const std::string mid =
        write_bytes(path("cut-mid-chunk.mcap"), copy, u64(chunks.back().at("offset")) + 100);
    const auto cm = node_read(node_, mid);
    ASSERT_TRUE(cm);
    EXPECT_EQ(cm->at("cut_bytes"), 100);
    const std::vector<MsgRec> cut_ms = node_messages(*cm);
    ASSERT_EQ(cut_ms.size(), before);
    EXPECT_TRUE(std::equal(cut_ms.begin(), cut_ms.end(), messages_.begin()));
    const auto rm = read_back(mid);
    ASSERT_TRUE(rm);
    EXPECT_TRUE(rm->truncated);
    EXPECT_NE(rm->warning.find("inside a Chunk record"), std::string::npos) << rm->warning;
    EXPECT_TRUE(rm->messages == cut_ms);
  }

  // Killed with SIGKILL after a flush: the same.
  const std::string killed = path("killed.mcap");
  ASSERT_TRUE(write_flush_and_get_killed(killed, messages_, 2000));
  const auto k = node_read(node_, killed);
  ASSERT_TRUE(k);
  EXPECT_TRUE(k->at("footer").is_null());
  EXPECT_EQ(k->at("cut_bytes"), 0);
  const std::vector<MsgRec> killed_ms = node_messages(*k);
  ASSERT_EQ(killed_ms.size(), 2000U);
  EXPECT_TRUE(std::equal(killed_ms.begin(), killed_ms.end(), messages_.begin()));

  // After a failed write: a data section without summary. Its chunks end where the writer said (what
  // the cut relies on): where the next chunk of the full file starts.
  const Json& full_chunks = j->at("chunks");
  ASSERT_GT(full_chunks.size(), ends.size());
  std::size_t in_chunks = 0;
  for (std::size_t c = 0; c < ends.size(); ++c) {
    in_chunks += full_chunks[c].at("message_count").get<std::size_t>();
    EXPECT_EQ(u64(full_chunks[c + 1].at("offset")), ends[c].offset) << "chunk " << c + 1;
    EXPECT_EQ(in_chunks, ends[c].messages) << "chunk " << c;
  }
  const auto rec = write_until_efbig(ends, path("recovered.mcap"), messages_);
  ASSERT_TRUE(rec);
  const auto rj = node_read(node_, rec->path);
  ASSERT_TRUE(rj);
  EXPECT_FALSE(rj->at("indexed").get<bool>());
  EXPECT_TRUE(rj->at("statistics").is_null());
  const std::vector<MsgRec> rec_ms = node_messages(*rj);
  ASSERT_EQ(rec_ms.size(), rec->messages);
  EXPECT_TRUE(std::equal(rec_ms.begin(), rec_ms.end(), messages_.begin()));
  // Three chunks with their indexes, DataEnd with the CRC of what is left, Footer(0, 0, 0), magic.
  EXPECT_EQ(rj->at("chunks").size(), 3U);
  const std::vector<std::string> rec_types = record_types(*rj);
  ASSERT_GE(rec_types.size(), 3U);
  EXPECT_EQ(rec_types[rec_types.size() - 3], "MessageIndex");
  EXPECT_EQ(rec_types[rec_types.size() - 2], "DataEnd");
  EXPECT_EQ(rec_types.back(), "Footer");
  EXPECT_EQ(rj->at("footer"),
            Json::parse(R"({"summary_start":"0","summary_offset_start":"0","summary_crc":0})"));
  EXPECT_TRUE(rj->at("crcs").at("data_section").get<bool>());
  EXPECT_EQ(rj->at("crcs").at("chunks"), 3);
  EXPECT_EQ(rj->at("cut_bytes"), 0);
  EXPECT_EQ(rj->at("inexact_records"), 0);

  // CRC validation is on: one flipped payload bit in a chunk, or in the summary, is refused (by
  // McapReader too).
  const Bytes f = read_bytes(full);
  const std::string err = path("node.stderr");
  Bytes bad = f;
  bad[u64(j->at("chunks")[2].at("offset")) + 49 + 200] ^=
      0x01;  // 49: the Chunk record up to its records
  const std::string bad_chunk = write_bytes(path("bad-chunk.mcap"), bad);
  NodeResult r = run_reader(node_, bad_chunk, err);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("CRC"), std::string::npos) << r.err;
  EXPECT_NE(read_error(bad_chunk).find("CRC"), std::string::npos) << read_error(bad_chunk);

  bad = f;
  std::uint64_t statistics_at = 0;
  for (const Json& g : j->at("summary_offsets")) {
    if (g.at("group_opcode") == kStatisticsOpcode) statistics_at = u64(g.at("group_start"));
  }
  ASSERT_NE(statistics_at, 0U);
  bad[statistics_at + 9 + 1] ^= 0x01;  // the summary's Statistics.message_count
  const std::string bad_summary = write_bytes(path("bad-summary.mcap"), bad);
  r = run_reader(node_, bad_summary, err);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("CRC"), std::string::npos) << r.err;
  EXPECT_NE(read_error(bad_summary), "");
}

}  // namespace
}  // namespace swarm::mcap::test
