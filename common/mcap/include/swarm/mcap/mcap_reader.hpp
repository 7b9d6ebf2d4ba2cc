// Reads an MCAP file (https://mcap.dev/spec, major version 0) from start to end: recordings of
// `swarm-gs record` and files of other MCAP writers whose chunks are uncompressed. Not thread-safe.
// What it reads, what it checks, truncation: common/mcap/docs/mcap-reader.md.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace swarm::mcap {

// What is wrong with the file, as data (what() says it in words, starting with the path).
class McapReadError : public std::runtime_error {
 public:
  enum class Kind {
    kCannotOpen,   // missing, no permission, cannot stat
    kReadFailed,   // a read failed, or the file shrank while being read
    kNotMcap,      // empty, a directory or device, no MCAP magic, no Header first
    kUnsupported,  // another major version, compressed chunks
    kTruncated,    // cut short where nothing is readable, or truncation not allowed
    kMalformed,    // anything else the format forbids (lengths, CRCs, ids, summary pointers)
  };
  McapReadError(Kind kind, std::string path, std::optional<std::uint64_t> offset,
                const std::string& what);
  Kind kind() const { return kind_; }
  const std::string& path() const { return path_; }
  // The byte the problem is at (a record's first byte, a truncated file's size), when it has one.
  const std::optional<std::uint64_t>& offset() const { return offset_; }

 private:
  Kind kind_;
  std::string path_;
  std::optional<std::uint64_t> offset_;
};
// "cannot_open", "read_failed", "not_mcap", "unsupported", "truncated", "malformed".
const char* to_string(McapReadError::Kind kind);

struct McapSchema {
  std::uint16_t id = 0;
  std::string name, encoding;
  std::string data;
  bool operator==(const McapSchema&) const = default;
};

struct McapChannel {
  std::uint16_t id = 0;
  std::uint16_t schema_id = 0;  // 0: no schema
  std::string topic, message_encoding;
  std::map<std::string, std::string> metadata;
  bool operator==(const McapChannel&) const = default;
};

struct McapMessage {
  std::uint16_t channel_id = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time_ns = 0, publish_time_ns = 0;
  std::vector<std::uint8_t> data;
};

struct McapReadOptions {
  // A file cut short (crash) is read up to the last complete record, and `truncated()` says so.
  bool allow_truncated = true;
  bool check_crcs = true;
};

class McapReader {
 public:
  // Opens the file and checks the leading magic and Header. Throws McapReadError naming the file:
  // missing, unreadable, a directory, empty, no magic, cut inside the magic or the Header.
  explicit McapReader(const std::string& path, McapReadOptions options = {});
  ~McapReader();
  McapReader(McapReader&&) noexcept;
  McapReader& operator=(McapReader&&) noexcept;
  McapReader(const McapReader&) = delete;
  McapReader& operator=(const McapReader&) = delete;

  // Reads messages in file order (sequentially through the data section, into uncompressed
  // chunks). Calls `on_message` for each (the reference is valid during the call only); schemas()
  // and channels() know a message's channel and schema before it is handed out. `progress`
  // (optional) is called with (bytes read, file size) at most ~10 times a second, and once at the
  // end. Throws McapReadError for a malformed file (a truncated file is not malformed when
  // allow_truncated); an exception from a callback goes through. Calling read() again reads the
  // file again from the start.
  void read(const std::function<void(const McapMessage&)>& on_message,
            const std::function<void(std::uint64_t, std::uint64_t)>& progress = nullptr);

  // Schemas and channels found so far (data section, then summary). Ids as in the file.
  const std::map<std::uint16_t, McapSchema>& schemas() const;
  const std::map<std::uint16_t, McapChannel>& channels() const;
  bool truncated() const;  // after read(): the file ended before its Footer (or inside its magic)
  bool has_summary()
      const;  // after read(): a summary section was found (Footer summary_start != 0)
  std::uint64_t message_count() const;  // after read(): messages handed to on_message
  std::uint64_t file_size() const;      // bytes, when opened

  // After read(), when truncated(): what was cut and how much was readable, e.g. "PATH: truncated
  // at byte 12345 inside a Chunk record at byte 10000 (the recording was cut: 678 messages before
  // it are readable)"; else empty. Meant to be shown to the user as a warning.
  const std::string& warning() const;
  // The Header's profile and library strings.
  const std::string& profile() const;
  const std::string& library() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace swarm::mcap
