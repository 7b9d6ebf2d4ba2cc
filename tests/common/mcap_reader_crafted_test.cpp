// McapReader on files crafted byte by byte (mcap_crafted_bytes.hpp): messages outside chunks, no
// Data End, unknown opcodes, compressed chunks, bad CRCs, lengths running past their record, chunk
// or file, undefined channels and schemas, a bad footer. Each refusal is a McapReadError that says
// its kind, the file and the byte.
#include <optional>

#include "mcap_crafted_bytes.hpp"
#include "mcap_reader_test_support.hpp"

namespace swarm::mcap::test {
namespace {

TEST_F(McapReaderTest, NotMcapFilesAreClearErrors) {
  const std::string text = path("notes.txt");
  std::ofstream(text) << "this is a text file, long enough to hold a magic and more\n";
  expect_error(text, {"not an MCAP file (no magic)"});
  const std::string empty = path("empty.mcap");
  std::ofstream(empty).close();
  expect_error(empty, {"empty", "no magic"});
  const std::string short_text = path("short.txt");
  std::ofstream(short_text) << "hi";
  expect_error(short_text, {"not an MCAP file (no magic)"});
  expect_error(dir_.string(), {"is a directory"});
  expect_error(path("missing.mcap"), {"cannot open: No such file or directory"});
  Bytes v1(kMagic.begin(), kMagic.end());
  v1[5] = '1';
  v1.insert(v1.end(), 64, 0);
  expect_error(v1, {"major version \"1\" is not supported"});
  expect_error(concat({Bytes(kMagic.begin(), kMagic.end()), channel(0, 0, "/x"), footer(),
                       Bytes(kMagic.begin(), kMagic.end())}),
               {"first record (at byte 8) is a Channel record, not a Header"});
}

// The error as data, for a program's --json: what kind of problem, in which file, at which byte.
TEST_F(McapReaderTest, ErrorsSayTheirKindFileAndByte) {
  using Kind = McapReadError::Kind;
  struct Case {
    std::string what, file;
    Kind kind;
    std::optional<std::uint64_t> offset;
    McapReadOptions options = {};
  };
  const std::string text = path("notes.txt");
  std::ofstream(text) << "this is a text file, long enough to hold a magic and more\n";
  Bytes v1(kMagic.begin(), kMagic.end());
  v1[5] = '1';
  v1.insert(v1.end(), 64, 0);
  const Bytes records = concat({channel(0, 0, "/a"), message(0, 1, "payload")});
  Bytes cut_header = mcap_file({});
  cut_header.resize(12);
  const Bytes open_file = concat({Bytes(kMagic.begin(), kMagic.end()), header(), records});
  const std::vector<Case> cases = {
      {"missing", path("missing.mcap"), Kind::kCannotOpen, std::nullopt},
      {"a directory", dir_.string(), Kind::kNotMcap, std::nullopt},
      {"text", text, Kind::kNotMcap, 0},
      {"version 1", put("v1.mcap", v1), Kind::kUnsupported, 5},
      {"lz4", put("lz4.mcap", mcap_file({chunk(records, "lz4")})), Kind::kUnsupported, 29},
      {"chunk CRC", put("crc.mcap", mcap_file({chunk(records, "", 0x12345678)})), Kind::kMalformed,
       29},
      {"second Header", put("header.mcap", mcap_file({header()})), Kind::kMalformed, 29},
      {"cut in the Header", put("cut.mcap", cut_header), Kind::kTruncated, 12},
      {"not closed, truncation not allowed", put("open.mcap", open_file), Kind::kTruncated,
       open_file.size(), McapReadOptions{false, true}},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    try {
      (void)read_all(c.file, c.options);
      ADD_FAILURE() << "no McapReadError";
    } catch (const McapReadError& e) {
      EXPECT_EQ(e.kind(), c.kind) << e.what();
      EXPECT_EQ(e.path(), c.file);
      EXPECT_EQ(e.offset(), c.offset) << e.what();
    }
  }
  EXPECT_STREQ(to_string(Kind::kCannotOpen), "cannot_open");
  EXPECT_STREQ(to_string(Kind::kReadFailed), "read_failed");
  EXPECT_STREQ(to_string(Kind::kNotMcap), "not_mcap");
  EXPECT_STREQ(to_string(Kind::kUnsupported), "unsupported");
  EXPECT_STREQ(to_string(Kind::kTruncated), "truncated");
  EXPECT_STREQ(to_string(Kind::kMalformed), "malformed");
}

TEST_F(McapReaderTest, CompressedChunksAreAnErrorNamingTheCompression) {
  const Bytes records = concat({channel(0, 0, "/a"), message(0, 1, "payload")});
  expect_error(mcap_file({chunk(Bytes{0x04, 0x22, 0x4D, 0x18, 0x60, 0x40, 0x82}, "lz4")}),
               {"chunk at byte 29 is compressed with \"lz4\"", "uncompressed chunks only"});
  expect_error(mcap_file({chunk(records, "zstd")}), {"\"zstd\""});
  // A cut lz4 chunk is a cut file: its compression is not reached.
  Bytes cut = mcap_file({chunk(records, "lz4")});
  cut.resize(40);
  write_bytes(path("cut.mcap"), cut);
  EXPECT_TRUE(read_all(path("cut.mcap")).truncated);
}

TEST_F(McapReaderTest, MessagesOutsideChunksUnknownRecordsAndNoDataEnd) {
  // As in the spec's diagrams: no chunks, no Data End; unknown and unused records in between.
  const Bytes bytes = mcap_file(
      {schema(1, "A"), channel(3, 1, "/one"), record(0x80, Out().str("app").b), message(3, 1, "m1"),
       record(0x09, Out().u64(1).u64(2).str("a.txt").str("text/plain").u64(1).u8('x').u32(0).b),
       channel(4, 0, "/no-schema"),
       chunk(concat(
           {record(0x81, Bytes(5, 0xFF)), message(4, 2, ""), record(0x07, Out().u16(4).u32(0).b)})),
       message(3, 3, "m3")},
      false);
  write_bytes(path("plain.mcap"), bytes);
  const Result r = read_all(path("plain.mcap"));
  ASSERT_EQ(r.messages.size(), 3U);
  EXPECT_EQ(r.messages[0], (Msg{3, 1, 101, 91, Bytes{'m', '1'}}));
  EXPECT_EQ(r.messages[1], (Msg{4, 2, 102, 92, Bytes{}}));
  EXPECT_EQ(r.messages[2], (Msg{3, 3, 103, 93, Bytes{'m', '3'}}));
  EXPECT_FALSE(r.truncated);
  EXPECT_FALSE(r.has_summary);
  EXPECT_EQ(r.channels.at(4).schema_id, 0);
  EXPECT_EQ(r.schemas.at(1).name, "A");

  // Records may grow fields at their end: ignored. A Schema with id 0 is ignored.
  Bytes longer_channel = Out().u16(5).u16(0).str("/long").str("cdr").u32(0).u64(77).b;
  const Result g = read_all(
      put("grown.mcap",
          mcap_file({schema(0, "zero"), record(0x04, longer_channel), message(5, 1, "x")})));
  EXPECT_EQ(g.messages.size(), 1U);
  EXPECT_TRUE(g.schemas.empty());
}

TEST_F(McapReaderTest, CrcErrorsNameWhereAndBothValues) {
  const Bytes records = concat({channel(0, 0, "/a"), message(0, 1, "payload")});
  expect_error(mcap_file({chunk(records, "", 0x12345678)}),
               {"chunk at byte 29 fails its CRC (stored 0x12345678, computed 0x"});
  EXPECT_EQ(read_all(put("n.mcap", mcap_file({chunk(records, "", 0x12345678)})),
                     McapReadOptions{true, false})
                .messages.size(),
            1U);
  // A CRC of 0 means "not available".
  EXPECT_EQ(read_all(put("z.mcap", mcap_file({chunk(records, "", 0)}, true, 0))).messages.size(),
            1U);
  expect_error(mcap_file({chunk(records)}, true, 0xCAFEF00D),
               {"data section (bytes 0 to ",
                "fails its CRC (stored in the Data End record at byte ", "0xcafef00d"});
  // The summary CRC: a Footer storing a wrong one.
  Bytes f = mcap_file({chunk(records)});
  f[f.size() - 8 - 4] = 0x01;
  expect_error(f, {"summary (bytes ", "fails its CRC", "Footer record at byte"});
}

TEST_F(McapReaderTest, LengthsPastTheirRecordChunkOrFile) {
  // A record inside a chunk longer than the chunk.
  Bytes inner = channel(0, 0, "/a");
  inner[1] = 0xF0;
  expect_error(mcap_file({chunk(inner)}), {"Channel record at byte 78 inside the chunk at byte 29",
                                           "past the end of its chunk"});
  // A string longer than its record.
  Bytes topic = Out().u16(0).u16(0).u32(1000).b;
  expect_error(mcap_file({record(0x04, topic)}),
               {"Channel record at byte 29: field 'topic'", "runs past the end of its record"});
  // A map entry longer than the map.
  Bytes meta = Out().u16(0).u16(0).str("/t").str("cdr").u32(6).u32(50).u16(0).b;
  expect_error(mcap_file({record(0x04, meta)}),
               {"field 'metadata'", "runs past the end of its map"});
  // A record length of 2^63 in a file ending with the magic: an error, no allocation.
  Bytes huge = mcap_file({record(0x05, Bytes(30, 0))});
  for (int i = 0; i < 8; ++i) huge[29 + 1 + i] = i == 7 ? 0x80 : 0;
  expect_error(huge, {"Message record at byte 29 declares 9223372036854775808 bytes",
                      "damaged rather than cut short"});
  // The same without the trailing magic: a cut file (readable, with no messages).
  huge.resize(huge.size() - 3);
  write_bytes(path("cut.mcap"), huge);
  const Result r = read_all(path("cut.mcap"));
  EXPECT_TRUE(r.truncated);
  EXPECT_TRUE(contains(r.warning, "inside a Message record at byte 29")) << r.warning;
  // A chunk whose records field claims more than the record holds.
  Bytes c = chunk(concat({channel(0, 0, "/a")}));
  c[9 + 8 + 8 + 8 + 4 + 4] = 0xFF;  // records length
  expect_error(mcap_file({c}),
               {"Chunk record at byte 29: field 'records' runs past the end of the record"});
  // Stray bytes at the end of a chunk's records.
  expect_error(mcap_file({chunk(concat({channel(0, 0, "/a"), Bytes{0x05, 0x01}}))}),
               {"2 stray bytes"});
}

TEST_F(McapReaderTest, UndefinedAndConflictingDefinitions) {
  expect_error(mcap_file({message(7, 1, "x")}),
               {"Message record at byte 29 refers to channel id 7"});
  expect_error(mcap_file({channel(1, 9, "/t")}),
               {"refers to schema id 9, which no earlier Schema record defines"});
  expect_error(mcap_file({channel(1, 0, "/t"), channel(1, 0, "/other")}),
               {"differs from an earlier Channel record"});
  expect_error(mcap_file({schema(2, "A"), schema(2, "B")}),
               {"differs from an earlier Schema record"});
  expect_error(mcap_file({chunk(concat({header()}))}),
               {"unexpected Header record at byte 78 inside the chunk at byte 29"});
  expect_error(mcap_file({header()}), {"a second Header record at byte 29"});
  // Identical duplicates are fine.
  write_bytes(
      path("dup.mcap"),
      mcap_file({channel(1, 0, "/t"), chunk(concat({channel(1, 0, "/t"), message(1, 1, "")}))}));
  // (Data End + Footer(0, 0, 0), as McapWriter leaves a file after a failed write: complete, no summary.)
  const Result r = read_all(path("dup.mcap"));
  EXPECT_EQ(r.messages.size(), 1U);
  EXPECT_FALSE(r.truncated);
  EXPECT_FALSE(r.has_summary);
}

TEST_F(McapReaderTest, SummaryFooterAndTrailingMagic) {
  // Data End, then a summary with a Channel and a Statistics record counting 3 (2 are there).
  Out o;
  o.raw(Bytes(kMagic.begin(), kMagic.end()))
      .raw(header())
      .raw(channel(0, 0, "/a"))
      .raw(message(0, 1, ""))
      .raw(message(0, 2, ""));
  o.raw(record(0x0F, Out().u32(crc32(o.b)).b));
  const std::uint64_t summary_start = o.b.size();
  auto finish = [&](std::uint64_t count, std::uint64_t start) {
    Out f = o;
    f.raw(channel(0, 0, "/a"))
        .raw(record(0x0B,
                    Out().u64(count).u16(0).u32(1).u32(0).u32(0).u32(0).u64(0).u64(0).u32(0).b));
    const std::size_t footer_at = f.b.size();
    f.raw(footer(start, 0, 0));
    // The summary CRC, from the summary's start through summary_offset_start.
    const Bytes covered(f.b.begin() + static_cast<std::ptrdiff_t>(summary_start),
                        f.b.begin() + static_cast<std::ptrdiff_t>(footer_at + 25));
    const std::uint32_t crc = crc32(covered);
    for (int i = 0; i < 4; ++i) f.b[footer_at + 25 + i] = static_cast<std::uint8_t>(crc >> (8 * i));
    return f.raw(Bytes(kMagic.begin(), kMagic.end())).b;
  };
  write_bytes(path("good.mcap"), finish(2, summary_start));
  const Result r = read_all(path("good.mcap"));
  EXPECT_EQ(r.messages.size(), 2U);
  EXPECT_TRUE(r.has_summary);
  expect_error(finish(3, summary_start),
               {"Statistics record at byte", "counts 3 messages, but the data section holds 2"});
  expect_error(finish(2, summary_start + 1),
               {"summary_start is " + std::to_string(summary_start + 1)});

  Bytes extra = finish(2, summary_start);
  extra.push_back('x');
  expect_error(extra, {"1 bytes after the trailing magic"});
  Bytes bad_magic = finish(2, summary_start);
  bad_magic.back() = 'X';
  expect_error(bad_magic, {"no trailing magic after the Footer record"});
  Bytes long_footer = mcap_file({});
  long_footer.erase(long_footer.end() - 8 - 29, long_footer.end());
  long_footer =
      concat({long_footer, record(0x02, Bytes(21, 0)), Bytes(kMagic.begin(), kMagic.end())});
  expect_error(long_footer, {"Footer record at byte", "has 21 bytes of content (a Footer has 20)"});
  // Ends with the magic but has no Footer: damaged.
  expect_error(concat({Bytes(kMagic.begin(), kMagic.end()), header(),
                       channel(0, 0, "/abcdefghijklmnopqrstuvwxyz0123456789"),
                       Bytes(kMagic.begin(), kMagic.end())}),
               {"damaged rather than cut short"});
}

}  // namespace
}  // namespace swarm::mcap::test
