// The McapWriter tests' files and readers. The files the writer writes are read back by two
// readers that share none of its code. The project's McapReader (swarm/mcap/mcap_reader.hpp)
// checks the magic at both ends, the records' bounds, the chunk, data section and summary CRCs, the
// summary offsets in the Footer and the Statistics' message count, and gives the header, schemas,
// channels, messages and whether the file was cut. The official TypeScript library @mcap/core, run
// by node (tests/tools/mcap-reader/read.mjs), reads it again with its stream and indexed readers
// (CRCs validated) and checks and reports its layout: the record sequence, each chunk and its
// message indexes (every entry landing on its message), the chunk indexes, the summary offsets and
// the statistics.
//
// The node reader is the script named by MCAP_NODE_READER, or, in the CMake build (SWARM_SOURCE_DIR),
// the tree's own once `npm ci` has installed its node_modules. Without it (MCAP_NODE_READER="" too)
// the tests that use it are skipped: ItsIndexesAndSummaryDescribeTheFile and
// NodeReaderDecodesEveryMessage (which reads the crash cases' files too); the others use McapReader
// alone. MCAP_NODE names the node binary (default: node on PATH). With MCAP_TEST_OUT set to a
// folder, the test files are kept there (else they go to a temporary folder that is removed).
#pragma once

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "mcap_node_reader.hpp"
#include "mcap_test_bytes.hpp"
#include "mcap_test_records.hpp"
#include "swarm/mcap/mcap_reader.hpp"
#include "swarm/mcap/mcap_writer.hpp"

namespace swarm::mcap::test {

inline constexpr int kStatisticsOpcode = 0x0B;

// ---------------------------------------------------------------------------------------------
// Deterministic test data.

inline constexpr std::uint64_t kBaseTime =
    1'700'000'000'000'000'000ULL;  // > 2^53: needs 64-bit handling

inline std::vector<MsgRec> make_messages(std::size_t n, std::uint16_t channels = 3) {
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

inline const std::string kJsonSchema = R"({"type":"object","properties":{"x":{"type":"number"}}})";
inline const std::string kProtoSchema("\x0a\x05plan\x12\x00\x1a\x03\xff\xfe\x00",
                                      12);  // binary, with NULs

// 2 schemas, 3 channels.
inline Definitions define_standard(McapWriter& w) {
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

inline void write_range(McapWriter& w, const std::vector<MsgRec>& ms, std::size_t from,
                        std::size_t to) {
  for (std::size_t i = from; i < to; ++i) {
    const MsgRec& m = ms[i];
    w.write(m.channel, m.sequence, m.log_time, m.publish_time, m.data.data(), m.data.size());
  }
}

inline std::uint64_t file_size(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return 0;
  return static_cast<std::uint64_t>(st.st_size);
}

inline McapWriterOptions small_chunks() {
  McapWriterOptions o;
  o.chunk_bytes = 16 * 1024;
  o.profile = "x-mav-swarm";
  return o;
}

// Where a chunk ends in the file, after its message indexes, as the writer says: write() puts a chunk
// in the file when it closes it, so bytes_written() grows then. `messages`: in the file by then.
struct ChunkEnd {
  std::uint64_t offset = 0;
  std::size_t messages = 0;
};

// The reference file: 2 schemas, 3 channels, every message of `ms`, small chunks, closed. `ends`
// (optional) gets where each chunk closed by write() ends (not the last one, closed by close()).
inline void write_reference(const std::string& p, const std::vector<MsgRec>& ms,
                            std::vector<ChunkEnd>* ends = nullptr) {
  McapWriter w(p, small_chunks());
  define_standard(w);
  std::uint64_t written = w.bytes_written();
  for (std::size_t i = 0; i < ms.size(); ++i) {
    write_range(w, ms, i, i + 1);
    if (w.bytes_written() != written) {
      written = w.bytes_written();
      if (ends != nullptr) ends->push_back(ChunkEnd{written, i + 1});
    }
  }
  w.close();
}

// No definitions, no messages, closed.
inline void write_empty(const std::string& p) {
  McapWriter w(p);
  w.close();
}

// A channel without schema (id 0) with two messages; a schema and a channel never used: those two
// go into the data section at close, outside chunks.
struct UnusedIds {
  std::uint16_t schema = 0, raw = 0, unused = 0;
};

inline UnusedIds write_unused(const std::string& p) {
  UnusedIds ids;
  McapWriter w(p);
  ids.schema = w.add_schema("unused", "jsonschema", "{}");
  ids.raw = w.add_channel(0, "/raw", "x-bytes");
  ids.unused = w.add_channel(ids.schema, "/never", "json");
  EXPECT_THROW(w.add_channel(7, "/bad", "json"), McapError);
  EXPECT_THROW(w.write(9, 1, 1, 1, "x", 1), McapError);
  w.write(ids.raw, 1, 10, 10, "abc", 3);
  w.write(ids.raw, 2, 20, 20, nullptr, 0);
  w.close();
  return ids;
}

// A child writes ms[0, flushed), flushes, writes a few more (unflushed) and is killed with SIGKILL.
// False (with a test failure) when it did not go so.
inline bool write_flush_and_get_killed(const std::string& p, const std::vector<MsgRec>& ms,
                                       std::size_t flushed) {
  int ready[2];
  if (::pipe(ready) != 0) {
    ADD_FAILURE() << "pipe: " << std::strerror(errno);
    return false;
  }
  const pid_t child = ::fork();
  if (child < 0) {
    ADD_FAILURE() << "fork: " << std::strerror(errno);
    return false;
  }
  if (child == 0) {
    ::close(ready[0]);
    try {
      McapWriter w(p, small_chunks());
      define_standard(w);
      write_range(w, ms, 0, flushed);
      w.flush();
      write_range(w, ms, flushed, flushed + 10);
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
  ::kill(child, SIGKILL);
  int status = 0;
  if (::waitpid(child, &status, 0) != child || !WIFSIGNALED(status) ||
      WTERMSIG(status) != SIGKILL || got != 1) {
    ADD_FAILURE() << "child status " << status << ", its report " << got;
    return false;
  }
  return true;
}

// The failed-write recovery, deterministically: a child whose file size limit (RLIMIT_FSIZE) falls
// 200 bytes into the 4th chunk (`ends`: the reference file's, as write_reference found them). Its
// write fails with EFBIG after a short write; the writer must cut the file back to the end of the
// 3rd chunk's message indexes and end it with DataEnd + Footer + magic. Returns the path and the file
// size the child's writer reported.
struct Recovered {
  std::string path;
  std::string error;
  std::uint64_t bytes_written = 0;
  std::uint64_t cut_at = 0;  // the end of the 3rd chunk's message indexes
  std::size_t messages = 0;  // in the first three chunks
};

inline std::optional<Recovered> write_until_efbig(const std::vector<ChunkEnd>& ends,
                                                  const std::string& p,
                                                  const std::vector<MsgRec>& messages) {
  if (ends.size() < 4) {
    ADD_FAILURE() << "reference file unusable: " << ends.size() << " chunks closed by write()";
    return std::nullopt;
  }
  Recovered out;
  out.path = p;
  out.cut_at = ends[2].offset;
  out.messages = ends[2].messages;
  const std::uint64_t limit = ends[2].offset + 200;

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
    if (::write(pipefd[1], report.data(), report.size()) != static_cast<ssize_t>(report.size()))
      code = 16;
    ::_exit(code);
  }
  ::close(pipefd[1]);
  std::string report;
  char buf[256];
  for (ssize_t n; (n = ::read(pipefd[0], buf, sizeof buf)) > 0;)
    report.append(buf, static_cast<std::size_t>(n));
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

// ---------------------------------------------------------------------------------------------
// The project's reader: swarm::mcap::McapReader, CRCs checked, a truncated file read up to its cut.

struct ReadBack {
  std::string profile, library;
  std::map<std::uint16_t, SchemaRec> schemas;
  std::map<std::uint16_t, ChannelRec> channels;
  std::vector<MsgRec> messages;  // in file order
  bool truncated = false, has_summary = false;
  std::string warning;
};

// Reads the file, or fails the test with the reader's reason.
inline std::optional<ReadBack> read_back(const std::string& path) {
  try {
    McapReader reader(path);
    ReadBack out;
    reader.read([&out](const McapMessage& m) {
      out.messages.push_back(MsgRec{m.channel_id, m.sequence, m.log_time_ns, m.publish_time_ns,
                                    std::string(m.data.begin(), m.data.end())});
    });
    out.profile = reader.profile();
    out.library = reader.library();
    for (const auto& [id, s] : reader.schemas())
      out.schemas[id] = SchemaRec{s.id, s.name, s.encoding, s.data};
    for (const auto& [id, c] : reader.channels()) {
      out.channels[id] = ChannelRec{c.id, c.schema_id, c.topic, c.message_encoding, c.metadata};
    }
    out.truncated = reader.truncated();
    out.has_summary = reader.has_summary();
    out.warning = reader.warning();
    return out;
  } catch (const McapReadError& e) {
    ADD_FAILURE() << "McapReader: " << e.what();
    return std::nullopt;
  }
}

// Why McapReader refuses the file; "" when it reads it.
inline std::string read_error(const std::string& path) {
  try {
    McapReader reader(path);
    reader.read(nullptr);
    return "";
  } catch (const McapReadError& e) {
    return e.what();
  }
}

// ---------------------------------------------------------------------------------------------

inline constexpr std::size_t kMessages = 3000;

class McapWriterTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (const char* keep = std::getenv("MCAP_TEST_OUT"); keep != nullptr && *keep != '\0') {
      dir_ = keep;
      keep_ = true;
      std::filesystem::create_directories(dir_);
    } else {
      std::string tmpl =
          (std::filesystem::temp_directory_path() / "mcap_writer_test.XXXXXX").string();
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

  // The reference file (see write_reference), at path(name).
  std::string write_full(const std::string& name, std::vector<ChunkEnd>* ends = nullptr) {
    const std::string p = path(name);
    write_reference(p, messages_, ends);
    return p;
  }

  std::string dir_;
  bool keep_ = false;
  const std::vector<MsgRec> messages_ = make_messages(kMessages);
  const std::string node_ = node_reader_script();  // "": the checks that need it fail
};

}  // namespace swarm::mcap::test
