// Reads an MCAP file (https://mcap.dev/spec, major version 0) from start to end: the ground
// station's `export`, `report` and `replay` read recordings of `swarm-gs record` (McapWriter) with
// it, and files of other MCAP writers whose chunks are uncompressed.
// Pure C++ and POSIX (open/pread/fstat on a file descriptor), no other library.
//
// What it reads: the leading magic and Header; the data section record by record, into every
// Chunk (loaded whole, one at a time, through a 1 MiB read buffer: a multi-GB file is never in
// memory at once); Schema, Channel and Message records in and outside chunks; Data End; the
// summary (Schema, Channel and Statistics records are read, the rest skipped); the Footer and the
// trailing magic. Records with an unknown opcode, and known records it has no use for (Message
// Index, Attachment, Metadata, Chunk Index, ...), are skipped, as the spec says. Unknown fields at
// the end of a record (the spec lets records grow) are ignored.
//
// What it checks (each failure throws McapReadError "PATH: WHAT, at byte OFFSET ..."):
//  - the magic at both ends, a Header first, a Footer of 20 bytes last, nothing after the magic;
//  - every record length fits the file (or its chunk), every string, byte array and map inside a
//    record fits the record: no allocation larger than what the file holds;
//  - with check_crcs: every chunk's uncompressed_crc, the Data End record's data section CRC and
//    the Footer's summary CRC, each when it is not 0 (0 means "not available");
//  - compressed chunks ("lz4", "zstd", ...) are an error naming the compression;
//  - a Message refers to a Channel, and a Channel to a Schema, defined earlier; records sharing an
//    id are identical; a summary Statistics record counts the messages the data section holds;
//    the Footer's summary offsets point where the summary is.
// Messages are handed to on_message as they are read, so on_message may have seen messages of a
// file whose later part then fails (e.g. the data section CRC, known only at its end).
//
// Truncation: a file cut short (the recorder crashed or was killed: it has no Footer, or ends
// inside a record) is read up to its last complete record when allow_truncated; truncated() and
// warning() then say so. A chunk cut in the middle is not read at all (its CRC cannot be checked).
// A file that ends with the MCAP magic is taken to be complete: a record running past its end is
// then an error, not a truncation. Without allow_truncated a truncated file throws.
//
// Not thread-safe: one reader belongs to one thread.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace swarm::mcap {

class McapReadError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct McapSchema {
  std::uint16_t id = 0;
  std::string name, encoding;
  std::string data;
};

struct McapChannel {
  std::uint16_t id = 0;
  std::uint16_t schema_id = 0;  // 0: no schema
  std::string topic, message_encoding;
  std::map<std::string, std::string> metadata;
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
  bool truncated() const;               // after read(): the file ended before its Footer (or inside its magic)
  bool has_summary() const;             // after read(): a summary section was found (Footer summary_start != 0)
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
