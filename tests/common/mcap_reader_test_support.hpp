// The McapReader tests' recordings (written by McapWriter), what a read of one gives, and their
// fixture: a fresh folder per test, and the check that a file is refused with a McapReadError
// that names the file.
#pragma once

#include <gtest/gtest.h>
#include <stdlib.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <ostream>
#include <stdexcept>
#include <string>
#include <vector>

#include "mcap_test_bytes.hpp"
#include "swarm/mcap/mcap_reader.hpp"
#include "swarm/mcap/mcap_writer.hpp"

namespace swarm::mcap {

// For the definitions in a failed expectation, field by field rather than as bytes.
inline void PrintTo(const McapSchema& s, std::ostream* os) {
  *os << "{id " << s.id << ", " << ::testing::PrintToString(s.name) << ", "
      << ::testing::PrintToString(s.encoding) << ", " << s.data.size() << " bytes}";
}
inline void PrintTo(const McapChannel& c, std::ostream* os) {
  *os << "{id " << c.id << ", schema " << c.schema_id << ", " << ::testing::PrintToString(c.topic)
      << ", " << ::testing::PrintToString(c.message_encoding) << ", "
      << ::testing::PrintToString(c.metadata) << "}";
}

}  // namespace swarm::mcap

namespace swarm::mcap::test {

namespace fs = std::filesystem;

// Files and messages.

// Overwrites one byte of a file in place.
inline void patch_byte(const std::string& path, std::size_t offset, std::uint8_t value) {
  std::fstream f(path, std::ios::binary | std::ios::in | std::ios::out);
  f.seekp(static_cast<std::streamoff>(offset));
  f.put(static_cast<char>(value));
  ASSERT_TRUE(f.good()) << path;
}

struct Msg {
  std::uint16_t channel = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time = 0, publish_time = 0;
  Bytes data;
  bool operator==(const Msg&) const = default;
};
inline void PrintTo(const Msg& m, std::ostream* os) {
  *os << "{channel " << m.channel << ", seq " << m.sequence << ", log " << m.log_time << ", "
      << m.data.size() << " bytes}";
}

struct Result {
  std::vector<Msg> messages;
  bool truncated = false, has_summary = false;
  std::uint64_t message_count = 0;
  std::string warning;
  std::map<std::uint16_t, McapSchema> schemas;
  std::map<std::uint16_t, McapChannel> channels;
};

inline Result read_all(const std::string& path, McapReadOptions options = {}) {
  McapReader reader(path, options);
  Result r;
  reader.read([&](const McapMessage& m) {
    // Every message's channel, and the channel's schema, are known when it is handed out.
    const auto c = reader.channels().find(m.channel_id);
    if (c == reader.channels().end()) throw std::logic_error("message before its channel");
    if (c->second.schema_id != 0 && reader.schemas().count(c->second.schema_id) == 0) {
      throw std::logic_error("message before its schema");
    }
    r.messages.push_back(Msg{m.channel_id, m.sequence, m.log_time_ns, m.publish_time_ns, m.data});
  });
  r.truncated = reader.truncated();
  r.has_summary = reader.has_summary();
  r.message_count = reader.message_count();
  r.warning = reader.warning();
  r.schemas = reader.schemas();
  r.channels = reader.channels();
  return r;
}

inline bool is_prefix(const std::vector<Msg>& part, const std::vector<Msg>& all) {
  return part.size() <= all.size() && std::equal(part.begin(), part.end(), all.begin());
}

inline bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

// The sample recording: 2 schemas, 3 channels, payloads of varying size (0 to 299 bytes).
struct Sample {
  std::vector<Msg> messages;
  std::map<std::uint16_t, McapSchema> schemas;
  std::map<std::uint16_t, McapChannel> channels;
};

inline Msg sample_message(std::uint32_t i) {
  Msg m;
  m.channel =
      static_cast<std::uint16_t>(i % 3 == 2 ? (i / 3) % 2 : i % 3);  // uneven mix of 0, 1, 2
  m.sequence = i;
  m.log_time = 1'700'000'000'000'000'000ULL + std::uint64_t{i} * 1'000'000ULL;
  m.publish_time = m.log_time - 5000;
  m.data.resize((i * 37U) % 300U);
  for (std::size_t k = 0; k < m.data.size(); ++k)
    m.data[k] = static_cast<std::uint8_t>((i * 131U + k * 7U) % 251U);
  return m;
}

struct SampleWriter {
  SampleWriter(const std::string& path, std::size_t chunk_bytes)
      : writer(path, options(chunk_bytes)) {
    const std::uint16_t s1 =
        writer.add_schema("swarm_msgs::msg::Telemetry", "ros2msg", "float64 x\nfloat64 y\n");
    const std::uint16_t s2 =
        writer.add_schema("swarm_msgs::msg::Command", "omgidl", std::string("\0\x01\xff", 3));
    sample.schemas[s1] =
        McapSchema{s1, "swarm_msgs::msg::Telemetry", "ros2msg", "float64 x\nfloat64 y\n"};
    sample.schemas[s2] =
        McapSchema{s2, "swarm_msgs::msg::Command", "omgidl", std::string("\0\x01\xff", 3)};
    add(s1, "/mav1/telemetry", {{"vehicle", "1"}, {"qos", "best_effort"}});
    add(s1, "/mav2/telemetry", {});
    add(s2, "/fleet/command", {{"empty", ""}});
  }
  static McapWriterOptions options(std::size_t chunk_bytes) {
    McapWriterOptions o;
    o.chunk_bytes = chunk_bytes;
    return o;
  }
  void add(std::uint16_t schema, const std::string& topic,
           const std::map<std::string, std::string>& metadata) {
    const std::uint16_t id = writer.add_channel(schema, topic, "cdr", metadata);
    sample.channels[id] = McapChannel{id, schema, topic, "cdr", metadata};
  }
  void write(std::uint32_t count) {
    for (std::uint32_t k = 0; k < count; ++k) {
      const Msg m = sample_message(static_cast<std::uint32_t>(sample.messages.size()));
      writer.write(m.channel, m.sequence, m.log_time, m.publish_time, m.data.data(), m.data.size());
      sample.messages.push_back(m);
    }
  }
  McapWriter writer;
  Sample sample;
};

inline void expect_same_definitions(const Result& r, const Sample& s) {
  EXPECT_EQ(r.schemas, s.schemas);
  EXPECT_EQ(r.channels, s.channels);
}

// ---------------------------------------------------------------------------------------------

class McapReaderTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string tmpl = (fs::temp_directory_path() / "mcap_reader_test.XXXXXX").string();
    ASSERT_NE(::mkdtemp(tmpl.data()), nullptr) << std::strerror(errno);
    dir_ = tmpl;
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  // Writes a file into the test's folder; returns its path.
  std::string put(const std::string& name, const Bytes& bytes) const {
    write_bytes(path(name), bytes);
    return path(name);
  }

  // Expects McapReader to throw a McapReadError that starts with the path and contains each of
  // `parts`; returns its message.
  std::string expect_error(const std::string& file, const std::vector<std::string>& parts,
                           McapReadOptions options = {}) {
    try {
      (void)read_all(file, options);
    } catch (const McapReadError& e) {
      const std::string what = e.what();
      EXPECT_EQ(what.rfind(file + ": ", 0), 0U) << what;
      for (const std::string& p : parts)
        EXPECT_TRUE(contains(what, p)) << "'" << p << "' not in: " << what;
      return what;
    }
    ADD_FAILURE() << file << ": no McapReadError";
    return "";
  }
  std::string expect_error(const Bytes& bytes, const std::vector<std::string>& parts,
                           McapReadOptions options = {}) {
    const std::string file = path("crafted.mcap");
    write_bytes(file, bytes);
    return expect_error(file, parts, options);
  }

  // A small closed recording: a few chunks, 40 messages, an unused schema and channel.
  Sample small_file(const std::string& file) {
    SampleWriter w(file, 1500);
    const std::uint16_t unused = w.writer.add_schema("unused", "ros2msg", "");
    w.sample.schemas[unused] = McapSchema{unused, "unused", "ros2msg", ""};
    w.add(0, "/unused", {});
    w.write(40);
    w.writer.close();
    return w.sample;
  }

  fs::path dir_;
};

}  // namespace swarm::mcap::test
