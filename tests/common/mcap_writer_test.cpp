// McapWriter: the files it writes are checked by a minimal MCAP parser written here from the spec
// (https://mcap.dev/spec), independent of the writer: magic at both ends, the record sequence, chunk
// and data section and summary CRCs (a bitwise CRC-32, not the writer's table), message index
// entries landing on their messages, chunk indexes, summary offsets, statistics. Then the crash
// cases: a file after flush() without close() (a copy of its bytes, and a child killed with
// SIGKILL) holds every flushed message as complete records; a write that fails (the file size limit
// RLIMIT_FSIZE in a child: EFBIG) throws, and leaves a readable file cut back to its last complete
// record and ended with DataEnd + Footer(0, 0, 0) + magic; /dev/full (ENOSPC) and an unwritable path
// throw McapError naming the file.
//
// The files are also read by tests/tools/mcap-reader/read.mjs (node, @mcap/core), which must decode
// every message with the same bytes, CRC validation on: the script named by MCAP_NODE_READER, or,
// in the CMake build (SWARM_SOURCE_DIR), the tree's own once `npm ci` has installed its
// node_modules; else that test is skipped (MCAP_NODE_READER="" skips it too). MCAP_NODE names the
// node binary (default: node on PATH). With MCAP_TEST_OUT set to a folder, the test files are kept
// there (else they go to a temporary folder that is removed).
#include "swarm/mcap/mcap_writer.hpp"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

using swarm::mcap::McapError;
using swarm::mcap::McapWriter;
using swarm::mcap::McapWriterOptions;
using Bytes = std::vector<std::uint8_t>;

constexpr std::array<std::uint8_t, 8> kMagic = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};
constexpr std::uint8_t kHeader = 0x01, kFooter = 0x02, kSchema = 0x03, kChannel = 0x04, kMessage = 0x05,
                       kChunk = 0x06, kMessageIndex = 0x07, kChunkIndex = 0x08, kStatistics = 0x0B,
                       kSummaryOffset = 0x0E, kDataEnd = 0x0F;

// ---------------------------------------------------------------------------------------------
// A minimal MCAP parser, from the spec. Throws std::runtime_error naming what is wrong.

std::uint32_t crc32_bitwise(const std::uint8_t* p, std::size_t n) {
  std::uint32_t c = 0xFFFFFFFFU;
  for (std::size_t i = 0; i < n; ++i) {
    c ^= p[i];
    for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xEDB88320U & (0U - (c & 1U)));
  }
  return ~c;
}

std::uint64_t le(const std::uint8_t* p, int bytes) {
  std::uint64_t v = 0;
  for (int i = bytes - 1; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}

[[noreturn]] void malformed(const std::string& what) { throw std::runtime_error(what); }

class Cursor {
 public:
  Cursor(const std::uint8_t* p, std::size_t n) : p_(p), n_(n) {}
  std::uint8_t u8() { return static_cast<std::uint8_t>(take(1)); }
  std::uint16_t u16() { return static_cast<std::uint16_t>(take(2)); }
  std::uint32_t u32() { return static_cast<std::uint32_t>(take(4)); }
  std::uint64_t u64() { return take(8); }
  std::string raw(std::size_t len) {
    need(len);
    std::string s(reinterpret_cast<const char*>(p_ + pos_), len);
    pos_ += len;
    return s;
  }
  std::string str() { return raw(u32()); }
  std::size_t left() const { return n_ - pos_; }
  void expect_end(const char* record) const {
    if (pos_ != n_) malformed(std::string(record) + " record has " + std::to_string(n_ - pos_) + " extra bytes");
  }

 private:
  void need(std::size_t k) const {
    if (n_ - pos_ < k) malformed("record content too short");
  }
  std::uint64_t take(int bytes) {
    need(static_cast<std::size_t>(bytes));
    const std::uint64_t v = le(p_ + pos_, bytes);
    pos_ += static_cast<std::size_t>(bytes);
    return v;
  }
  const std::uint8_t* p_;
  std::size_t n_;
  std::size_t pos_ = 0;
};

struct SchemaRec {
  std::uint16_t id = 0;
  std::string name, encoding, data;
  bool operator==(const SchemaRec&) const = default;
};
struct ChannelRec {
  std::uint16_t id = 0, schema_id = 0;
  std::string topic, encoding;
  std::map<std::string, std::string> metadata;
  bool operator==(const ChannelRec&) const = default;
};
struct MsgRec {
  std::uint16_t channel = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time = 0, publish_time = 0;
  std::string data;
  bool operator==(const MsgRec&) const = default;
};
struct ChunkInfo {
  std::uint64_t offset = 0, length = 0, start_time = 0, end_time = 0, records_size = 0;
  std::map<std::uint16_t, std::uint64_t> message_index_offsets;
  std::uint64_t message_index_length = 0;
  std::size_t messages = 0;
  bool operator==(const ChunkInfo&) const = default;
};
struct Stats {
  std::uint64_t message_count = 0;
  std::uint16_t schema_count = 0;
  std::uint32_t channel_count = 0, attachment_count = 0, metadata_count = 0, chunk_count = 0;
  std::uint64_t start_time = 0, end_time = 0;
  std::map<std::uint16_t, std::uint64_t> channel_counts;
};

struct Parsed {
  std::string profile, library;
  std::vector<std::uint8_t> opcodes;  // the top-level records, in order
  std::map<std::uint16_t, SchemaRec> schemas;
  std::map<std::uint16_t, ChannelRec> channels;
  std::size_t definitions_outside_chunks = 0;  // Schema/Channel records at the top level
  std::vector<MsgRec> messages;               // in file order
  std::vector<ChunkInfo> chunks;
  bool cut = false;  // the file ends inside a record
  std::uint64_t complete_end = 0;  // end of the last complete top-level record
  bool has_data_end = false, has_footer = false, has_summary = false;
  std::uint64_t data_end_offset = 0;
  std::vector<SchemaRec> summary_schemas;
  std::vector<ChannelRec> summary_channels;
  std::optional<Stats> stats;
  std::vector<ChunkInfo> chunk_indexes;
  std::map<std::uint8_t, std::pair<std::uint64_t, std::uint64_t>> summary_offsets;  // opcode -> (start, length)
};

SchemaRec parse_schema(Cursor c) {
  SchemaRec s;
  s.id = c.u16();
  s.name = c.str();
  s.encoding = c.str();
  s.data = c.str();
  c.expect_end("Schema");
  if (s.id == 0) malformed("Schema record with id 0");
  return s;
}

ChannelRec parse_channel(Cursor c) {
  ChannelRec ch;
  ch.id = c.u16();
  ch.schema_id = c.u16();
  ch.topic = c.str();
  ch.encoding = c.str();
  const std::uint32_t map_len = c.u32();
  if (map_len > c.left()) malformed("Channel metadata map longer than its record");
  const std::string map_bytes = c.raw(map_len);
  Cursor mc(reinterpret_cast<const std::uint8_t*>(map_bytes.data()), map_bytes.size());
  while (mc.left() > 0) {
    std::string k = mc.str();
    std::string v = mc.str();
    if (!ch.metadata.emplace(std::move(k), std::move(v)).second) malformed("duplicate Channel metadata key");
  }
  c.expect_end("Channel");
  return ch;
}

template <typename Rec>
void define(std::map<std::uint16_t, Rec>& known, const Rec& rec, const char* what) {
  auto [it, inserted] = known.emplace(rec.id, rec);
  if (!inserted && !(it->second == rec)) malformed(std::string(what) + " " + std::to_string(rec.id) + " redefined");
}

struct Top {
  std::uint8_t op;
  std::size_t offset, body, length;  // length of the content
};

// Parses a whole file. A file without a footer (crash-cut) parses up to its last complete record.
Parsed parse_mcap(const Bytes& f) {
  Parsed out;
  if (f.size() < 8 || !std::equal(kMagic.begin(), kMagic.end(), f.begin())) malformed("no leading magic");

  std::vector<Top> tops;
  std::size_t pos = 8;
  while (pos < f.size()) {
    if (f.size() - pos < 9) {
      out.cut = true;
      break;
    }
    const std::uint64_t len = le(&f[pos + 1], 8);
    if (len > f.size() - pos - 9) {
      out.cut = true;
      break;
    }
    tops.push_back(Top{f[pos], pos, pos + 9, static_cast<std::size_t>(len)});
    out.opcodes.push_back(f[pos]);
    pos += 9 + static_cast<std::size_t>(len);
    if (tops.back().op == kFooter) break;
  }
  out.complete_end = pos;
  auto body = [&](const Top& t) { return Cursor(&f[t.body], t.length); };

  if (tops.empty() || tops[0].op != kHeader) malformed("the first record is not a Header");
  {
    Cursor c = body(tops[0]);
    out.profile = c.str();
    out.library = c.str();
    c.expect_end("Header");
  }

  std::size_t i = 1;
  for (; i < tops.size() && tops[i].op != kDataEnd; ++i) {
    const Top& t = tops[i];
    if (t.op == kSchema) {
      define(out.schemas, parse_schema(body(t)), "schema");
      ++out.definitions_outside_chunks;
    } else if (t.op == kChannel) {
      const ChannelRec ch = parse_channel(body(t));
      if (ch.schema_id != 0 && out.schemas.count(ch.schema_id) == 0) malformed("channel before its schema");
      define(out.channels, ch, "channel");
      ++out.definitions_outside_chunks;
    } else if (t.op == kChunk) {
      Cursor c = body(t);
      ChunkInfo info;
      info.offset = t.offset;
      info.length = 9 + t.length;
      info.start_time = c.u64();
      info.end_time = c.u64();
      const std::uint64_t uncompressed_size = c.u64();
      const std::uint32_t crc = c.u32();
      if (!c.str().empty()) malformed("compressed chunk");
      const std::uint64_t records_len = c.u64();
      if (records_len != uncompressed_size || records_len > c.left()) malformed("chunk sizes disagree");
      info.records_size = records_len;
      const std::string records = c.raw(static_cast<std::size_t>(records_len));
      c.expect_end("Chunk");
      const auto* r = reinterpret_cast<const std::uint8_t*>(records.data());
      if (crc == 0 || crc != crc32_bitwise(r, records.size())) malformed("chunk CRC mismatch at " + std::to_string(t.offset));

      std::map<std::uint64_t, std::size_t> message_at;  // offset in the chunk -> index in out.messages
      std::uint64_t lo = UINT64_MAX, hi = 0;
      std::size_t p = 0;
      while (p < records.size()) {
        if (records.size() - p < 9) malformed("cut record inside a chunk");
        const std::uint8_t op = r[p];
        const std::uint64_t len = le(r + p + 1, 8);
        if (len > records.size() - p - 9) malformed("record overruns its chunk");
        Cursor rc(r + p + 9, static_cast<std::size_t>(len));
        if (op == kSchema) {
          define(out.schemas, parse_schema(rc), "schema");
        } else if (op == kChannel) {
          const ChannelRec ch = parse_channel(rc);
          if (ch.schema_id != 0 && out.schemas.count(ch.schema_id) == 0) malformed("channel before its schema");
          define(out.channels, ch, "channel");
        } else if (op == kMessage) {
          MsgRec m;
          m.channel = rc.u16();
          m.sequence = rc.u32();
          m.log_time = rc.u64();
          m.publish_time = rc.u64();
          m.data = rc.raw(rc.left());
          if (out.channels.count(m.channel) == 0) malformed("message before its channel");
          lo = std::min(lo, m.log_time);
          hi = std::max(hi, m.log_time);
          message_at[p] = out.messages.size();
          out.messages.push_back(std::move(m));
        } else {
          malformed("record " + std::to_string(op) + " inside a chunk");
        }
        p += 9 + static_cast<std::size_t>(len);
      }
      info.messages = message_at.size();
      if (message_at.empty() ? (info.start_time != 0 || info.end_time != 0)
                             : (info.start_time != lo || info.end_time != hi)) {
        malformed("chunk start/end times are not its messages' log times");
      }

      // The MessageIndex records right after the chunk: each entry must land on a message record of
      // its channel with its log time, and every message must be indexed exactly once.
      std::set<std::uint64_t> covered;
      std::set<std::uint16_t> channels_in_chunk;
      for (const auto& [off, k] : message_at) channels_in_chunk.insert(out.messages[k].channel);
      std::size_t j = i + 1;
      for (; j < tops.size() && tops[j].op == kMessageIndex; ++j) {
        Cursor mc = body(tops[j]);
        const std::uint16_t channel = mc.u16();
        const std::uint32_t array_len = mc.u32();
        if (array_len % 16 != 0 || array_len != mc.left()) malformed("MessageIndex array length");
        if (!info.message_index_offsets.emplace(channel, tops[j].offset).second) malformed("two MessageIndex for a channel");
        info.message_index_length += 9 + tops[j].length;
        for (std::uint32_t e = 0; e < array_len / 16; ++e) {
          const std::uint64_t log_time = mc.u64();
          const std::uint64_t offset = mc.u64();
          const auto it = message_at.find(offset);
          if (it == message_at.end()) malformed("message index offset does not land on a message record");
          const MsgRec& m = out.messages[it->second];
          if (m.channel != channel || m.log_time != log_time) malformed("message index entry does not match its message");
          if (!covered.insert(offset).second) malformed("message indexed twice");
        }
      }
      const bool indexes_cut = j == tops.size() && out.cut;  // killed while writing them
      if (!indexes_cut) {
        if (covered.size() != message_at.size()) malformed("messages missing from the message index");
        std::set<std::uint16_t> indexed;
        for (const auto& [ch, off] : info.message_index_offsets) indexed.insert(ch);
        if (indexed != channels_in_chunk) malformed("MessageIndex records are not one per channel in the chunk");
      }
      out.chunks.push_back(info);
      i = j - 1;
    } else {
      malformed("record " + std::to_string(t.op) + " not expected in the data section at " + std::to_string(t.offset));
    }
  }
  if (i == tops.size()) return out;  // no DataEnd: a crash-cut file

  const Top& data_end = tops[i];
  {
    Cursor c = body(data_end);
    const std::uint32_t crc = c.u32();
    c.expect_end("DataEnd");
    if (crc == 0 || crc != crc32_bitwise(f.data(), data_end.offset)) malformed("data section CRC mismatch");
  }
  out.has_data_end = true;
  out.data_end_offset = data_end.offset;

  const std::size_t summary_begin = ++i;
  std::size_t first_summary_offset = 0;
  std::vector<std::uint8_t> group_order;
  std::map<std::uint8_t, std::pair<std::uint64_t, std::uint64_t>> groups;  // opcode -> (start, length)
  for (; i < tops.size() && tops[i].op != kFooter; ++i) {
    const Top& t = tops[i];
    if (t.op == kSummaryOffset) {
      if (first_summary_offset == 0) first_summary_offset = i;
      Cursor c = body(t);
      const std::uint8_t op = c.u8();
      const std::uint64_t start = c.u64();
      const std::uint64_t length = c.u64();
      c.expect_end("SummaryOffset");
      out.summary_offsets[op] = {start, length};
      continue;
    }
    if (first_summary_offset != 0) malformed("summary record after the summary offsets");
    if (group_order.empty() || group_order.back() != t.op) {
      if (std::find(group_order.begin(), group_order.end(), t.op) != group_order.end()) {
        malformed("summary records not grouped by opcode");
      }
      group_order.push_back(t.op);
      groups[t.op] = {t.offset, 0};
    }
    groups[t.op].second += 9 + t.length;
    Cursor c = body(t);
    if (t.op == kSchema) {
      out.summary_schemas.push_back(parse_schema(c));
    } else if (t.op == kChannel) {
      out.summary_channels.push_back(parse_channel(c));
    } else if (t.op == kStatistics) {
      if (out.stats) malformed("two Statistics records");
      Stats s;
      s.message_count = c.u64();
      s.schema_count = c.u16();
      s.channel_count = c.u32();
      s.attachment_count = c.u32();
      s.metadata_count = c.u32();
      s.chunk_count = c.u32();
      s.start_time = c.u64();
      s.end_time = c.u64();
      const std::uint32_t map_len = c.u32();
      if (map_len % 10 != 0 || map_len != c.left()) malformed("Statistics channel_message_counts length");
      for (std::uint32_t e = 0; e < map_len / 10; ++e) {
        const std::uint16_t ch = c.u16();
        s.channel_counts[ch] = c.u64();
      }
      c.expect_end("Statistics");
      out.stats = s;
    } else if (t.op == kChunkIndex) {
      ChunkInfo ci;
      ci.start_time = c.u64();
      ci.end_time = c.u64();
      ci.offset = c.u64();
      ci.length = c.u64();
      const std::uint32_t map_len = c.u32();
      if (map_len % 10 != 0 || map_len > c.left()) malformed("ChunkIndex message_index_offsets length");
      for (std::uint32_t e = 0; e < map_len / 10; ++e) {
        const std::uint16_t ch = c.u16();
        ci.message_index_offsets[ch] = c.u64();
      }
      ci.message_index_length = c.u64();
      if (!c.str().empty()) malformed("ChunkIndex compression");
      const std::uint64_t compressed = c.u64();
      ci.records_size = c.u64();
      if (compressed != ci.records_size) malformed("ChunkIndex sizes of an uncompressed chunk differ");
      c.expect_end("ChunkIndex");
      out.chunk_indexes.push_back(ci);
    } else {
      malformed("record " + std::to_string(t.op) + " not expected in the summary");
    }
  }
  if (i == tops.size()) malformed("no Footer after DataEnd");
  const Top& footer = tops[i];
  out.has_footer = true;
  if (f.size() - out.complete_end != 8 || !std::equal(kMagic.begin(), kMagic.end(), f.begin() + static_cast<long>(out.complete_end))) {
    malformed("the Footer is not followed by the trailing magic and the end of the file");
  }
  Cursor c = body(footer);
  const std::uint64_t summary_start = c.u64();
  const std::uint64_t summary_offset_start = c.u64();
  const std::uint32_t summary_crc = c.u32();
  c.expect_end("Footer");

  if (summary_begin == i) {
    if (summary_start != 0 || summary_offset_start != 0 || summary_crc != 0) malformed("Footer of an empty summary");
    return out;
  }
  out.has_summary = true;
  if (summary_start != tops[summary_begin].offset) malformed("Footer summary_start is not the first summary record");
  if (summary_offset_start != (first_summary_offset == 0 ? 0 : tops[first_summary_offset].offset)) {
    malformed("Footer summary_offset_start is not the first SummaryOffset record");
  }
  if (summary_crc == 0 || summary_crc != crc32_bitwise(&f[summary_start], footer.offset + 9 + 16 - summary_start)) {
    malformed("summary CRC mismatch");
  }
  if (out.summary_offsets != groups) malformed("SummaryOffset records do not match the summary's groups");

  // Every summary definition duplicates the data section's; every chunk has its index.
  for (const SchemaRec& s : out.summary_schemas) {
    if (out.schemas.count(s.id) == 0 || !(out.schemas.at(s.id) == s)) malformed("summary schema not in the data section");
  }
  for (const ChannelRec& ch : out.summary_channels) {
    if (out.channels.count(ch.id) == 0 || !(out.channels.at(ch.id) == ch)) malformed("summary channel not in the data section");
  }
  if (out.chunk_indexes.size() != out.chunks.size()) malformed("not one ChunkIndex per chunk");
  for (std::size_t k = 0; k < out.chunks.size(); ++k) {
    ChunkInfo expected = out.chunks[k];
    expected.messages = 0;
    if (!(out.chunk_indexes[k] == expected)) malformed("ChunkIndex " + std::to_string(k) + " does not describe its chunk");
  }
  return out;
}

// Parses, or fails the test with the parser's reason.
std::optional<Parsed> parse_or_fail(const Bytes& f) {
  try {
    return parse_mcap(f);
  } catch (const std::exception& e) {
    ADD_FAILURE() << "malformed MCAP: " << e.what();
    return std::nullopt;
  }
}

// ---------------------------------------------------------------------------------------------
// Deterministic test data.

constexpr std::uint64_t kBaseTime = 1'700'000'000'000'000'000ULL;  // > 2^53: needs 64-bit handling

std::vector<MsgRec> make_messages(std::size_t n, std::uint16_t channels = 3) {
  std::vector<MsgRec> out;
  std::uint32_t state = 12345;
  auto next = [&state] {
    state = state * 1664525U + 1013904223U;
    return state >> 8;
  };
  std::map<std::uint16_t, std::uint32_t> sequence;
  for (std::size_t i = 0; i < n; ++i) {
    MsgRec m;
    m.channel = static_cast<std::uint16_t>(next() % channels);
    m.sequence = ++sequence[m.channel];
    // Mostly increasing, with now and then a message logged a little before the one before it.
    m.log_time = kBaseTime + i * 1000 - (i % 11 == 5 ? 1700 : 0);
    m.publish_time = m.log_time - 17;
    const std::size_t size = i % 97 == 0 ? 0 : next() % 300;
    for (std::size_t b = 0; b < size; ++b) m.data.push_back(static_cast<char>(next() & 0xFF));
    out.push_back(std::move(m));
  }
  return out;
}

struct Definitions {
  std::map<std::uint16_t, SchemaRec> schemas;
  std::map<std::uint16_t, ChannelRec> channels;
};

const std::string kJsonSchema = R"({"type":"object","properties":{"x":{"type":"number"}}})";
const std::string kProtoSchema("\x0a\x05plan\x12\x00\x1a\x03\xff\xfe\x00", 12);  // binary, with NULs

// 2 schemas, 3 channels.
Definitions define_standard(McapWriter& w) {
  Definitions d;
  const std::string& json_schema = kJsonSchema;
  const std::string& proto_schema = kProtoSchema;
  const std::uint16_t s1 = w.add_schema("swarm.VehicleStatus", "jsonschema", json_schema);
  const std::uint16_t s2 = w.add_schema("swarm.Plan", "protobuf", proto_schema);
  EXPECT_EQ(s1, 1);
  EXPECT_EQ(s2, 2);
  d.schemas[s1] = SchemaRec{s1, "swarm.VehicleStatus", "jsonschema", json_schema};
  d.schemas[s2] = SchemaRec{s2, "swarm.Plan", "protobuf", proto_schema};
  const std::map<std::string, std::string> meta1 = {{"vehicle", "1"}, {"rate_hz", "50"}};
  const std::uint16_t c0 = w.add_channel(s1, "/vehicle/1/status", "json", meta1);
  const std::uint16_t c1 = w.add_channel(s1, "/vehicle/2/status", "json", {{"vehicle", "2"}});
  const std::uint16_t c2 = w.add_channel(s2, "/swarm/plan", "protobuf");
  EXPECT_EQ(c0, 0);
  EXPECT_EQ(c1, 1);
  EXPECT_EQ(c2, 2);
  d.channels[c0] = ChannelRec{c0, s1, "/vehicle/1/status", "json", meta1};
  d.channels[c1] = ChannelRec{c1, s1, "/vehicle/2/status", "json", {{"vehicle", "2"}}};
  d.channels[c2] = ChannelRec{c2, s2, "/swarm/plan", "protobuf", {}};
  return d;
}

void write_range(McapWriter& w, const std::vector<MsgRec>& ms, std::size_t from, std::size_t to) {
  for (std::size_t i = from; i < to; ++i) {
    const MsgRec& m = ms[i];
    w.write(m.channel, m.sequence, m.log_time, m.publish_time, m.data.data(), m.data.size());
  }
}

Bytes read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return Bytes(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

std::uint64_t file_size(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return 0;
  return static_cast<std::uint64_t>(st.st_size);
}

McapWriterOptions small_chunks() {
  McapWriterOptions o;
  o.chunk_bytes = 16 * 1024;
  o.profile = "x-mav-swarm";
  return o;
}

constexpr std::size_t kMessages = 3000;

class McapWriterTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (const char* keep = std::getenv("MCAP_TEST_OUT"); keep != nullptr && *keep != '\0') {
      dir_ = keep;
      keep_ = true;
      std::filesystem::create_directories(dir_);
    } else {
      std::string tmpl = (std::filesystem::temp_directory_path() / "mcap_writer_test.XXXXXX").string();
      ASSERT_NE(::mkdtemp(tmpl.data()), nullptr) << std::strerror(errno);
      dir_ = tmpl;
    }
  }
  void TearDown() override {
    if (!keep_) {
      std::error_code ec;
      std::filesystem::remove_all(dir_, ec);
    }
  }
  std::string path(const std::string& name) const {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    return dir_ + "/" + info->name() + "." + name;
  }

  // The reference file: 2 schemas, 3 channels, kMessages messages, small chunks, closed.
  std::string write_full(const std::string& name) {
    const std::string p = path(name);
    McapWriter w(p, small_chunks());
    define_standard(w);
    write_range(w, messages_, 0, messages_.size());
    w.close();
    return p;
  }

  std::string dir_;
  bool keep_ = false;
  const std::vector<MsgRec> messages_ = make_messages(kMessages);
};

TEST(McapCrcTest, TheTestParsersCrcIsCrc32Ieee) {
  const std::string check = "123456789";
  EXPECT_EQ(crc32_bitwise(reinterpret_cast<const std::uint8_t*>(check.data()), check.size()), 0xCBF43926U);
  EXPECT_EQ(crc32_bitwise(nullptr, 0), 0U);
}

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
  const Bytes f = read_file(p);
  EXPECT_EQ(bytes_on_close, f.size());
  ASSERT_GE(f.size(), 16U);
  EXPECT_TRUE(std::equal(kMagic.begin(), kMagic.end(), f.begin()));
  EXPECT_TRUE(std::equal(kMagic.begin(), kMagic.end(), f.end() - 8));

  const auto parsed = parse_or_fail(f);
  ASSERT_TRUE(parsed);
  const Parsed& m = *parsed;
  EXPECT_EQ(m.profile, "x-mav-swarm");
  EXPECT_EQ(m.library, "mav-swarm");
  EXPECT_FALSE(m.cut);
  EXPECT_TRUE(m.has_data_end);
  EXPECT_TRUE(m.has_footer);
  EXPECT_TRUE(m.has_summary);

  // Several chunks, every schema and channel inside a chunk before its first message.
  EXPECT_GE(m.chunks.size(), 10U);
  EXPECT_EQ(m.definitions_outside_chunks, 0U);
  EXPECT_EQ(m.schemas, defs.schemas);
  EXPECT_EQ(m.channels, defs.channels);
  EXPECT_EQ(m.messages.size(), messages_.size());
  EXPECT_TRUE(m.messages == messages_);
  // Each chunk but the last reached chunk_bytes; none is much larger than that.
  for (std::size_t k = 0; k < m.chunks.size(); ++k) {
    if (k + 1 < m.chunks.size()) {
      EXPECT_GE(m.chunks[k].records_size, small_chunks().chunk_bytes);
    }
    EXPECT_LT(m.chunks[k].records_size, small_chunks().chunk_bytes + 400);
  }

  // Record sequence: Header, (Chunk MessageIndex+)*, DataEnd, Schema*2, Channel*3, Statistics,
  // ChunkIndex*n, SummaryOffset*4, Footer.
  std::vector<std::uint8_t> expected = {kHeader};
  for (const ChunkInfo& c : m.chunks) {
    expected.push_back(kChunk);
    expected.insert(expected.end(), c.message_index_offsets.size(), kMessageIndex);
  }
  expected.insert(expected.end(), {kDataEnd, kSchema, kSchema, kChannel, kChannel, kChannel, kStatistics});
  expected.insert(expected.end(), m.chunks.size(), kChunkIndex);
  expected.insert(expected.end(), {kSummaryOffset, kSummaryOffset, kSummaryOffset, kSummaryOffset, kFooter});
  EXPECT_EQ(m.opcodes, expected);

  std::vector<SchemaRec> schemas;
  for (const auto& [id, s] : defs.schemas) schemas.push_back(s);
  std::vector<ChannelRec> channels;
  for (const auto& [id, c] : defs.channels) channels.push_back(c);
  EXPECT_EQ(m.summary_schemas, schemas);
  EXPECT_EQ(m.summary_channels, channels);
  EXPECT_EQ(m.summary_offsets.size(), 4U);

  ASSERT_TRUE(m.stats);
  const Stats& st = *m.stats;
  EXPECT_EQ(st.message_count, kMessages);
  EXPECT_EQ(st.schema_count, 2);
  EXPECT_EQ(st.channel_count, 3U);
  EXPECT_EQ(st.attachment_count, 0U);
  EXPECT_EQ(st.metadata_count, 0U);
  EXPECT_EQ(st.chunk_count, m.chunks.size());
  std::map<std::uint16_t, std::uint64_t> counts;
  std::uint64_t lo = UINT64_MAX, hi = 0;
  for (const MsgRec& msg : messages_) {
    ++counts[msg.channel];
    lo = std::min(lo, msg.log_time);
    hi = std::max(hi, msg.log_time);
  }
  EXPECT_EQ(st.channel_counts, counts);
  EXPECT_EQ(st.start_time, lo);
  EXPECT_EQ(st.end_time, hi);
  EXPECT_EQ(counts.size(), 3U);
}

TEST_F(McapWriterTest, TheSameInputGivesTheSameBytes) {
  const Bytes a = read_file(write_full("a.mcap"));
  const Bytes b = read_file(write_full("b.mcap"));
  EXPECT_FALSE(a.empty());
  EXPECT_TRUE(a == b);
}

TEST_F(McapWriterTest, EmptyFileAndUnusedDefinitions) {
  {
    const std::string p = path("empty.mcap");
    McapWriter w(p);
    w.close();
    const auto m = parse_or_fail(read_file(p));
    ASSERT_TRUE(m);
    EXPECT_TRUE(m->has_summary);  // Statistics alone
    EXPECT_TRUE(m->chunks.empty());
    ASSERT_TRUE(m->stats);
    EXPECT_EQ(m->stats->message_count, 0U);
    EXPECT_EQ(m->stats->start_time, 0U);
    EXPECT_EQ(m->opcodes, (std::vector<std::uint8_t>{kHeader, kDataEnd, kStatistics, kSummaryOffset, kFooter}));
  }
  {
    // A channel without schema (id 0) with messages; a schema and a channel never used: those two
    // go into the data section at close, outside chunks.
    const std::string p = path("unused.mcap");
    McapWriter w(p);
    const std::uint16_t unused_schema = w.add_schema("unused", "jsonschema", "{}");
    const std::uint16_t raw = w.add_channel(0, "/raw", "x-bytes");
    const std::uint16_t unused = w.add_channel(unused_schema, "/never", "json");
    EXPECT_THROW(w.add_channel(7, "/bad", "json"), McapError);
    EXPECT_THROW(w.write(9, 1, 1, 1, "x", 1), McapError);
    w.write(raw, 1, 10, 10, "abc", 3);
    w.write(raw, 2, 20, 20, nullptr, 0);
    w.close();
    const auto m = parse_or_fail(read_file(p));
    ASSERT_TRUE(m);
    EXPECT_EQ(m->definitions_outside_chunks, 2U);
    EXPECT_EQ(m->channels.at(unused).schema_id, unused_schema);
    EXPECT_EQ(m->channels.at(raw).schema_id, 0);
    ASSERT_EQ(m->messages.size(), 2U);
    EXPECT_EQ(m->messages[0].data, "abc");
    EXPECT_EQ(m->messages[1].data, "");
    ASSERT_TRUE(m->stats);
    EXPECT_EQ(m->stats->channel_counts, (std::map<std::uint16_t, std::uint64_t>{{raw, 2}}));
    EXPECT_EQ(m->stats->chunk_count, 1U);
  }
}

// A copy of the bytes on disk after flush(), before close(): what a crash right then would leave.
TEST_F(McapWriterTest, FlushedMessagesAreCompleteRecordsBeforeClose) {
  const std::string p = path("open.mcap");
  McapWriter w(p, small_chunks());
  define_standard(w);
  write_range(w, messages_, 0, 1234);
  w.flush();
  EXPECT_EQ(w.bytes_written(), file_size(p));
  const Bytes after_flush = read_file(p);
  write_range(w, messages_, 1234, 1240);  // buffered in the open chunk only
  EXPECT_TRUE(read_file(p) == after_flush);
  w.flush();
  const Bytes after_second_flush = read_file(p);
  write_range(w, messages_, 1240, messages_.size());
  w.close();

  for (const auto& [bytes, count] : {std::pair{after_flush, std::size_t{1234}}, std::pair{after_second_flush, std::size_t{1240}}}) {
    const auto m = parse_or_fail(bytes);
    ASSERT_TRUE(m);
    EXPECT_FALSE(m->cut);
    EXPECT_FALSE(m->has_data_end);
    EXPECT_EQ(m->complete_end, bytes.size());
    ASSERT_EQ(m->messages.size(), count);
    EXPECT_TRUE(std::equal(m->messages.begin(), m->messages.end(), messages_.begin()));
  }
  std::ofstream(path("flushed-copy.mcap"), std::ios::binary)
      .write(reinterpret_cast<const char*>(after_flush.data()), static_cast<std::streamsize>(after_flush.size()));
  const auto full = parse_or_fail(read_file(p));
  ASSERT_TRUE(full);
  EXPECT_TRUE(full->messages == messages_);
}

// A child writes, flushes, writes a few more (unflushed) and is killed with SIGKILL.
TEST_F(McapWriterTest, FlushedMessagesSurviveSigkill) {
  const std::string p = path("killed.mcap");
  constexpr std::size_t kFlushed = 2000;
  int ready[2];
  ASSERT_EQ(::pipe(ready), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ::close(ready[0]);
    try {
      McapWriter w(p, small_chunks());
      define_standard(w);
      write_range(w, messages_, 0, kFlushed);
      w.flush();
      write_range(w, messages_, kFlushed, kFlushed + 10);
      const char byte = 'k';
      if (::write(ready[1], &byte, 1) != 1) ::_exit(3);
      for (;;) ::pause();
    } catch (...) {
      ::_exit(2);
    }
  }
  ::close(ready[1]);
  char byte = 0;
  const ssize_t got = ::read(ready[0], &byte, 1);
  ::close(ready[0]);
  EXPECT_EQ(got, 1);
  ::kill(child, SIGKILL);
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL) << "child status " << status;

  const Bytes f = read_file(p);
  const auto m = parse_or_fail(f);
  ASSERT_TRUE(m);
  EXPECT_FALSE(m->cut);
  EXPECT_FALSE(m->has_data_end);
  EXPECT_EQ(m->complete_end, f.size());
  ASSERT_EQ(m->messages.size(), kFlushed);
  EXPECT_TRUE(std::equal(m->messages.begin(), m->messages.end(), messages_.begin()));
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
  if (::access("/dev/full", W_OK) != 0) GTEST_SKIP() << "no writable /dev/full";
  try {
    McapWriter w("/dev/full");  // the header's write fails; /dev/full cannot be truncated
    FAIL() << "no exception";
  } catch (const McapError& e) {
    EXPECT_EQ(std::string(e.what()), std::string("/dev/full: write: ") + std::strerror(ENOSPC));
  }
}

// The failed-write recovery, deterministically: a child whose file size limit (RLIMIT_FSIZE) falls
// 200 bytes into the 4th chunk. Its write fails with EFBIG after a short write; the writer must cut
// the file back to the end of the 3rd chunk's message indexes and end it with DataEnd + Footer +
// magic. Returns the path and the file size the child's writer reported.
struct Recovered {
  std::string path;
  std::string error;
  std::uint64_t bytes_written = 0;
  std::size_t messages = 0;  // in the first three chunks
};

std::optional<Recovered> write_until_efbig(const std::string& reference, const std::string& p,
                                           const std::vector<MsgRec>& messages) {
  const auto ref = parse_or_fail(read_file(reference));
  if (!ref || ref->chunks.size() < 5) {
    ADD_FAILURE() << "reference file unusable";
    return std::nullopt;
  }
  Recovered out;
  out.path = p;
  for (std::size_t k = 0; k < 3; ++k) out.messages += ref->chunks[k].messages;
  const std::uint64_t limit = ref->chunks[3].offset + 200;

  int pipefd[2];
  if (::pipe(pipefd) != 0) return std::nullopt;
  const pid_t child = ::fork();
  if (child < 0) return std::nullopt;
  if (child == 0) {
    ::close(pipefd[0]);
    ::signal(SIGXFSZ, SIG_IGN);  // get EFBIG instead of the signal
    const rlimit lim{static_cast<rlim_t>(limit), static_cast<rlim_t>(limit)};
    if (::setrlimit(RLIMIT_FSIZE, &lim) != 0) ::_exit(10);
    int code = 11;  // no exception
    std::string report;
    try {
      McapWriter w(p, small_chunks());
      define_standard(w);
      try {
        write_range(w, messages, 0, messages.size());
        w.close();
      } catch (const McapError& e) {
        report = e.what();
        code = 0;
        if (w.is_open()) code = 12;
        bool threw = false;
        try {
          w.write(0, 1, 1, 1, "x", 1);
        } catch (const McapError&) {
          threw = true;
        }
        if (!threw) code = 13;
        try {
          w.close();  // must not throw after the error
        } catch (...) {
          code = 14;
        }
        report = std::to_string(w.bytes_written()) + "\n" + report;
      }
    } catch (...) {
      code = 15;
    }
    if (::write(pipefd[1], report.data(), report.size()) != static_cast<ssize_t>(report.size())) code = 16;
    ::_exit(code);
  }
  ::close(pipefd[1]);
  std::string report;
  char buf[256];
  for (ssize_t n; (n = ::read(pipefd[0], buf, sizeof buf)) > 0;) report.append(buf, static_cast<std::size_t>(n));
  ::close(pipefd[0]);
  int status = 0;
  if (::waitpid(child, &status, 0) != child || !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    ADD_FAILURE() << "child failed, status " << status;
    return std::nullopt;
  }
  const std::size_t nl = report.find('\n');
  if (nl == std::string::npos) return std::nullopt;
  out.bytes_written = std::stoull(report.substr(0, nl));
  out.error = report.substr(nl + 1);
  return out;
}

TEST_F(McapWriterTest, FailedWriteThrowsAndLeavesAReadableFile) {
  const std::string reference = write_full("reference.mcap");
  const auto r = write_until_efbig(reference, path("recovered.mcap"), messages_);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->error, r->path + ": write: " + std::strerror(EFBIG));

  const auto ref = parse_or_fail(read_file(reference));
  ASSERT_TRUE(ref);
  const Bytes f = read_file(r->path);
  EXPECT_EQ(f.size(), r->bytes_written);
  // Cut back to the end of the 3rd chunk's indexes, then DataEnd (13) + Footer (29) + magic (8).
  EXPECT_EQ(f.size(), ref->chunks[3].offset + 13 + 29 + 8);
  const auto m = parse_or_fail(f);
  ASSERT_TRUE(m);
  EXPECT_FALSE(m->cut);
  EXPECT_TRUE(m->has_data_end);
  EXPECT_TRUE(m->has_footer);
  EXPECT_FALSE(m->has_summary);
  EXPECT_EQ(m->chunks.size(), 3U);
  ASSERT_EQ(m->messages.size(), r->messages);
  EXPECT_TRUE(std::equal(m->messages.begin(), m->messages.end(), messages_.begin()));
}

// ---------------------------------------------------------------------------------------------
// The independent reader: node tests/tools/mcap-reader/read.mjs FILE (@mcap/core).

std::string hex(const std::string& s) {
  static const char* digits = "0123456789abcdef";
  std::string out;
  for (unsigned char ch : s) {
    out.push_back(digits[ch >> 4]);
    out.push_back(digits[ch & 15]);
  }
  return out;
}

std::string messages_json(const std::vector<MsgRec>& ms, std::size_t count) {
  std::string out = "\"messages\":[";
  for (std::size_t i = 0; i < count; ++i) {
    const MsgRec& m = ms[i];
    if (i > 0) out += ",";
    out += "{\"channel_id\":" + std::to_string(m.channel) + ",\"sequence\":" + std::to_string(m.sequence) +
           ",\"log_time\":\"" + std::to_string(m.log_time) + "\",\"publish_time\":\"" +
           std::to_string(m.publish_time) + "\",\"data_hex\":\"" + hex(m.data) + "\"}";
  }
  return out + "]";
}

struct NodeResult {
  int exit_code = -1;
  std::string out, err;
};

NodeResult run_reader(const std::string& script, const std::string& file, const std::string& err_path) {
  const char* node_env = std::getenv("MCAP_NODE");
  const std::string node = node_env != nullptr && *node_env != '\0' ? node_env : "node";
  const std::string cmd = "'" + node + "' '" + script + "' '" + file + "' 2>'" + err_path + "'";
  NodeResult r;
  FILE* pipe = ::popen(cmd.c_str(), "r");
  if (pipe == nullptr) return r;
  char buf[65536];
  for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, pipe)) > 0;) r.out.append(buf, n);
  const int status = ::pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  const Bytes err = read_file(err_path);
  r.err.assign(err.begin(), err.end());
  return r;
}

std::string node_reader_script() {
  if (const char* script = std::getenv("MCAP_NODE_READER"); script != nullptr) return script;
#ifdef SWARM_SOURCE_DIR
  const std::string dir = std::string(SWARM_SOURCE_DIR) + "/tests/tools/mcap-reader";
  if (std::filesystem::exists(dir + "/node_modules/@mcap/core/package.json")) return dir + "/read.mjs";
#endif
  return "";
}

TEST_F(McapWriterTest, NodeReaderDecodesEveryMessage) {
  const std::string script = node_reader_script();
  if (script.empty()) {
    GTEST_SKIP() << "no node reader: set MCAP_NODE_READER to tests/tools/mcap-reader/read.mjs "
                    "(after npm ci --prefix tests/tools/mcap-reader)";
  }
  const std::string err = path("node.stderr");

  // Closed, indexed.
  const std::string full = write_full("full.mcap");
  NodeResult r = run_reader(script, full, err);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out.rfind("{\"indexed\":true,\"schemas\":[{\"id\":1,\"name\":\"swarm.VehicleStatus\","
                        "\"encoding\":\"jsonschema\",\"data_length\":" + std::to_string(kJsonSchema.size()) +
                            "},{\"id\":2,\"name\":\"swarm.Plan\",\"encoding\":\"protobuf\",\"data_length\":" +
                            std::to_string(kProtoSchema.size()) + "}],\"channels\":[{\"id\":0,\"topic\":"
                        "\"/vehicle/1/status\",\"schema_id\":1,\"message_encoding\":\"json\",\"metadata\":"
                        "{\"rate_hz\":\"50\",\"vehicle\":\"1\"}},{\"id\":1,\"topic\":\"/vehicle/2/status\","
                        "\"schema_id\":1,\"message_encoding\":\"json\",\"metadata\":{\"vehicle\":\"2\"}},"
                        "{\"id\":2,\"topic\":\"/swarm/plan\",\"schema_id\":2,\"message_encoding\":\"protobuf\","
                        "\"metadata\":{}}],",
                        0),
            0U)
      << r.out.substr(0, 600);
  EXPECT_NE(r.out.find(messages_json(messages_, messages_.size()) + ",\"statistics\":{\"message_count\":\"3000\","
                                                                     "\"schema_count\":2,\"channel_count\":3,"),
            std::string::npos);

  // Flushed, never closed (a crash): the stream reader alone, every flushed message.
  const std::string open_file = path("open.mcap");
  {
    McapWriter w(open_file, small_chunks());
    define_standard(w);
    write_range(w, messages_, 0, 1500);
    w.flush();
    const Bytes copy = read_file(open_file);
    const std::string cut = path("crashed.mcap");
    std::ofstream(cut, std::ios::binary)
        .write(reinterpret_cast<const char*>(copy.data()), static_cast<std::streamsize>(copy.size()));
    // ... and one cut in the middle of a chunk: the messages of the chunks before it.
    const auto m = parse_or_fail(copy);
    ASSERT_TRUE(m);
    const std::size_t chunk = m->chunks.size() - 1;
    std::size_t before = 0;
    for (std::size_t k = 0; k < chunk; ++k) before += m->chunks[k].messages;
    const std::string mid = path("cut-mid-chunk.mcap");
    std::ofstream(mid, std::ios::binary)
        .write(reinterpret_cast<const char*>(copy.data()), static_cast<std::streamsize>(m->chunks[chunk].offset + 100));

    r = run_reader(script, cut, err);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(r.out.rfind("{\"indexed\":false,", 0), 0U);
    EXPECT_NE(r.out.find(messages_json(messages_, 1500) + ",\"statistics\":null}"), std::string::npos);

    r = run_reader(script, mid, err);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_NE(r.out.find(messages_json(messages_, before) + ",\"statistics\":null}"), std::string::npos);
  }

  // After a failed write: a data section without summary.
  const auto rec = write_until_efbig(full, path("recovered.mcap"), messages_);
  ASSERT_TRUE(rec);
  r = run_reader(script, rec->path, err);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out.rfind("{\"indexed\":false,", 0), 0U);
  EXPECT_NE(r.out.find(messages_json(messages_, rec->messages) + ",\"statistics\":null}"), std::string::npos);

  // CRC validation is on: one flipped payload bit in a chunk, or in the summary, is refused.
  Bytes f = read_file(full);
  const auto m = parse_or_fail(f);
  ASSERT_TRUE(m);
  Bytes bad = f;
  bad[m->chunks[2].offset + 49 + 200] ^= 0x01;
  const std::string bad_chunk = path("bad-chunk.mcap");
  std::ofstream(bad_chunk, std::ios::binary)
      .write(reinterpret_cast<const char*>(bad.data()), static_cast<std::streamsize>(bad.size()));
  r = run_reader(script, bad_chunk, err);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("CRC"), std::string::npos) << r.err;

  bad = f;
  ASSERT_EQ(m->summary_offsets.count(kStatistics), 1U);
  bad[m->summary_offsets.at(kStatistics).first + 9 + 1] ^= 0x01;  // the summary's Statistics.message_count
  const std::string bad_summary = path("bad-summary.mcap");
  std::ofstream(bad_summary, std::ios::binary)
      .write(reinterpret_cast<const char*>(bad.data()), static_cast<std::streamsize>(bad.size()));
  r = run_reader(script, bad_summary, err);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("CRC"), std::string::npos) << r.err;
}

}  // namespace
