// McapWriter: the files it writes, read back by McapReader and by @mcap/core (see
// mcap_writer_test_support.hpp): their records, indexes and summary, the same bytes for the same
// input, and the empty file and unused definitions.
#include "mcap_writer_test_support.hpp"

namespace swarm::mcap::test {
namespace {

TEST_F(McapWriterTest, WritesAValidIndexedFile) {
  const std::string p = path("full.mcap");
  std::uint64_t bytes_on_close = 0;
  Definitions defs;
  {
    McapWriter w(p, small_chunks());
    EXPECT_TRUE(w.is_open());
    defs = define_standard(w);
    write_range(w, messages_, 0, messages_.size());
    EXPECT_EQ(w.message_count(), kMessages);
    w.close();
    EXPECT_FALSE(w.is_open());
    bytes_on_close = w.bytes_written();
    EXPECT_NO_THROW(w.close());  // a second close does nothing
    EXPECT_THROW(w.write(0, 1, 1, 1, "x", 1), McapError);
    EXPECT_THROW(w.add_schema("a", "b", "c"), McapError);
  }
  const Bytes f = read_bytes(p);
  EXPECT_EQ(bytes_on_close, f.size());
  ASSERT_GE(f.size(), 16U);
  EXPECT_TRUE(std::equal(kMagic.begin(), kMagic.end(), f.begin()));
  EXPECT_TRUE(std::equal(kMagic.begin(), kMagic.end(), f.end() - 8));

  // Complete (every CRC checked), with a summary; the summary's definitions are the data section's
  // (McapReader refuses a file where records sharing an id differ).
  const auto m = read_back(p);
  ASSERT_TRUE(m);
  EXPECT_EQ(m->profile, "x-mav-swarm");
  EXPECT_EQ(m->library, "mav-swarm");
  EXPECT_FALSE(m->truncated);
  EXPECT_EQ(m->warning, "");
  EXPECT_TRUE(m->has_summary);
  EXPECT_EQ(m->schemas, defs.schemas);
  EXPECT_EQ(m->channels, defs.channels);
  EXPECT_EQ(m->messages.size(), messages_.size());
  EXPECT_TRUE(m->messages == messages_);
}

// The layout, as @mcap/core reads it: what only a reader that looks at the indexes can tell.
TEST_F(McapWriterTest, ItsIndexesAndSummaryDescribeTheFile) {
  ASSERT_FALSE(node_.empty()) << kNoNode;
  const auto j = node_read(node_, write_full("full.mcap"));
  ASSERT_TRUE(j);
  EXPECT_TRUE(j->at("indexed").get<bool>());
  EXPECT_TRUE(node_messages(*j) == messages_);

  // Every CRC set (0 would mean "not available") and so checked; every record as @mcap/core's own
  // writer would encode its fields (no stray bytes); every chunk in the chunk indexes.
  const Json& chunks = j->at("chunks");
  EXPECT_EQ(j->at("crcs").at("chunks"), chunks.size());
  EXPECT_TRUE(j->at("crcs").at("data_section").get<bool>());
  EXPECT_TRUE(j->at("crcs").at("summary").get<bool>());
  EXPECT_EQ(j->at("inexact_records"), 0);
  EXPECT_EQ(j->at("chunk_indexes"), chunks.size());

  // Several uncompressed chunks; each but the last reached chunk_bytes, none is much larger than that.
  // After each, one Message Index record per channel it holds, which index all its messages (each
  // entry lands on its message: read.mjs checks it).
  EXPECT_GE(chunks.size(), 10U);
  for (std::size_t k = 0; k < chunks.size(); ++k) {
    const Json& c = chunks[k];
    EXPECT_EQ(c.at("compression"), "");
    const std::uint64_t records_size = u64(c.at("uncompressed_size"));
    if (k + 1 < chunks.size()) {
      EXPECT_GE(records_size, small_chunks().chunk_bytes);
    }
    EXPECT_LT(records_size, small_chunks().chunk_bytes + 400);
    std::vector<int> indexed_channels;
    for (const auto& [channel, offset] : c.at("message_index_offsets").items()) {
      indexed_channels.push_back(std::stoi(channel));
    }
    std::sort(indexed_channels.begin(), indexed_channels.end());
    EXPECT_EQ(indexed_channels, c.at("channels").get<std::vector<int>>()) << "chunk " << k;
    EXPECT_EQ(c.at("indexed_messages"), c.at("message_count")) << "chunk " << k;
  }

  // Record sequence: Header, (Chunk MessageIndex+)*, DataEnd, Schema*2, Channel*3, Statistics,
  // ChunkIndex*n, SummaryOffset*4, Footer. No Schema or Channel outside a chunk in the data section:
  // each is in the chunk of its first message, before it (both readers refuse it after).
  std::vector<std::string> expected = {"Header"};
  for (const Json& c : chunks) {
    expected.push_back("Chunk");
    expected.insert(expected.end(), c.at("message_index_offsets").size(), "MessageIndex");
  }
  expected.insert(expected.end(),
                  {"DataEnd", "Schema", "Schema", "Channel", "Channel", "Channel", "Statistics"});
  expected.insert(expected.end(), chunks.size(), "ChunkIndex");
  expected.insert(expected.end(),
                  {"SummaryOffset", "SummaryOffset", "SummaryOffset", "SummaryOffset", "Footer"});
  EXPECT_EQ(record_types(*j), expected);
  // One Summary Offset per group, each giving its group's place (read.mjs checks them, and the
  // Footer's summary_start and summary_offset_start).
  std::vector<int> groups;
  for (const Json& g : j->at("summary_offsets")) groups.push_back(g.at("group_opcode").get<int>());
  EXPECT_EQ(groups, (std::vector<int>{0x03, 0x04, kStatisticsOpcode, 0x08}));

  const Json& st = j->at("statistics");
  ASSERT_TRUE(st.is_object());
  EXPECT_EQ(u64(st.at("message_count")), kMessages);
  EXPECT_EQ(st.at("schema_count"), 2);
  EXPECT_EQ(st.at("channel_count"), 3);
  EXPECT_EQ(st.at("attachment_count"), 0);
  EXPECT_EQ(st.at("metadata_count"), 0);
  EXPECT_EQ(st.at("chunk_count"), chunks.size());
  std::map<std::string, std::uint64_t> counts;
  std::uint64_t lo = UINT64_MAX, hi = 0;
  for (const MsgRec& msg : messages_) {
    ++counts[std::to_string(msg.channel)];
    lo = std::min(lo, msg.log_time);
    hi = std::max(hi, msg.log_time);
  }
  EXPECT_EQ(counts.size(), 3U);
  std::map<std::string, std::uint64_t> stat_counts;
  for (const auto& [channel, n] : st.at("channel_message_counts").items())
    stat_counts[channel] = u64(n);
  EXPECT_EQ(stat_counts, counts);
  EXPECT_EQ(u64(st.at("message_start_time")), lo);
  EXPECT_EQ(u64(st.at("message_end_time")), hi);

  // An empty file: a summary of Statistics alone.
  const std::string empty = path("empty.mcap");
  write_empty(empty);
  const auto je = node_read(node_, empty);
  ASSERT_TRUE(je);
  EXPECT_TRUE(je->at("indexed").get<bool>());
  EXPECT_TRUE(je->at("chunks").empty());
  EXPECT_EQ(record_types(*je), (std::vector<std::string>{"Header", "DataEnd", "Statistics",
                                                         "SummaryOffset", "Footer"}));
  ASSERT_TRUE(je->at("statistics").is_object());
  EXPECT_EQ(u64(je->at("statistics").at("message_count")), 0U);
  EXPECT_EQ(u64(je->at("statistics").at("message_start_time")), 0U);
  EXPECT_EQ(je->at("inexact_records"), 0);

  // Unused definitions: in the data section, outside the one chunk.
  const std::string unused_file = path("unused.mcap");
  const UnusedIds ids = write_unused(unused_file);
  const auto ju = node_read(node_, unused_file);
  ASSERT_TRUE(ju);
  EXPECT_EQ(ju->at("chunks").size(), 1U);
  std::vector<std::string>
      outside_chunks;  // Schema and Channel records of the data section's top level
  for (const std::string& type : record_types(*ju)) {
    if (type == "DataEnd") break;
    if (type == "Schema" || type == "Channel") outside_chunks.push_back(type);
  }
  EXPECT_EQ(outside_chunks, (std::vector<std::string>{"Schema", "Channel"}));
  const Json& ust = ju->at("statistics");
  ASSERT_TRUE(ust.is_object());
  EXPECT_EQ(ust.at("channel_message_counts"),
            Json::parse("{\"" + std::to_string(ids.raw) + "\":\"2\"}"));
  EXPECT_EQ(ust.at("chunk_count"), 1);
  EXPECT_EQ(ju->at("inexact_records"), 0);
}

TEST_F(McapWriterTest, TheSameInputGivesTheSameBytes) {
  const Bytes a = read_bytes(write_full("a.mcap"));
  const Bytes b = read_bytes(write_full("b.mcap"));
  EXPECT_FALSE(a.empty());
  EXPECT_TRUE(a == b);
}

TEST_F(McapWriterTest, EmptyFileAndUnusedDefinitions) {
  const std::string empty = path("empty.mcap");
  write_empty(empty);
  const auto e = read_back(empty);
  ASSERT_TRUE(e);
  EXPECT_FALSE(e->truncated);
  EXPECT_TRUE(e->has_summary);  // Statistics alone
  EXPECT_TRUE(e->schemas.empty());
  EXPECT_TRUE(e->channels.empty());
  EXPECT_TRUE(e->messages.empty());

  const std::string unused_file = path("unused.mcap");
  const UnusedIds ids = write_unused(unused_file);
  const auto m = read_back(unused_file);
  ASSERT_TRUE(m);
  EXPECT_FALSE(m->truncated);
  EXPECT_EQ(m->schemas, (std::map<std::uint16_t, SchemaRec>{
                            {ids.schema, {ids.schema, "unused", "jsonschema", "{}"}}}));
  ASSERT_EQ(m->channels.size(), 2U);
  EXPECT_EQ(m->channels.at(ids.unused).schema_id, ids.schema);
  EXPECT_EQ(m->channels.at(ids.raw).schema_id, 0);
  ASSERT_EQ(m->messages.size(), 2U);
  EXPECT_EQ(m->messages[0].data, "abc");
  EXPECT_EQ(m->messages[1].data, "");
  // Where these two definitions are, and the statistics: ItsIndexesAndSummaryDescribeTheFile.
}

}  // namespace
}  // namespace swarm::mcap::test
