// Strict reader for the project's YAML configuration files.
//
// Project rule: every key has a default, unit and meaning documented in the file that ships it; an
// unknown key, a missing required key or a value out of range is an error naming file, line and
// key. A loader reads every key it knows through a ConfigNode (each read names its default and
// range), then calls finish() on the root: any key present in the file but never read is reported
// as unknown.
//
//   auto cfg = ConfigNode::load_file(path);
//   auto mpc = cfg.child("mpc");
//   double q = mpc.number("q", 1.0, 0.0, 100.0);  // error key "mpc.q"
//   cfg.finish();                                  // also checks everything under "mpc"
//
// Conventions: ranges are inclusive; numbers must be finite and unquoted (a quoted "1.5" is a
// string); booleans are true/false (also True/TRUE/False/FALSE, not yes/no/on/off); a key with no
// value (`q:`) is an error for scalars but an empty mapping for child()/children(). Duplicate keys,
// non-scalar keys and a second YAML document are rejected when the file is loaded. An empty file is
// an empty mapping.
#pragma once

#include <cstddef>
#include <initializer_list>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace swarm::config {

namespace detail {
struct ConfigState;  // a mapping: its yaml-cpp node, where it is, keys read, children given out
}  // namespace detail

// Thrown for any problem with a configuration file. what() is "FILE:LINE: KEY: MESSAGE" with a
// 1-based LINE and KEY the dotted path ("mpc.horizontal.q", "blocks[3].gain"). Line 0 means no line
// is known (e.g. the file does not exist) and ":LINE" is left out; an empty key leaves out "KEY: ".
class ConfigError : public std::runtime_error {
 public:
  ConfigError(std::string file, int line, std::string key, std::string message);
  const std::string& file() const { return file_; }
  int line() const { return line_; }
  const std::string& key() const { return key_; }
  const std::string& message() const { return message_; }

 private:
  std::string file_;
  int line_;
  std::string key_;
  std::string message_;
};

// The largest configuration file a program reads: far above any the project ships (the largest is
// a few kB), so that a wrong path (/dev/zero, a recording) is an error, not gigabytes of memory.
inline constexpr std::size_t kMaxConfigFileBytes = 1 << 20;

// The whole of a small regular file: "" and `error` set (what is wrong, without the file's name)
// when it is not a regular file (a device, a FIFO, a directory), is larger than max_bytes, cannot
// be read or does not exist. Only what fits is read, so a file growing meanwhile is caught too.
std::string read_bounded_file(const std::string& path, std::size_t max_bytes, std::string& error);

// A YAML mapping being read. Copies share the record of which keys were read, and a child obtained
// twice for the same key shares it too, so finish() on the root sees every read made anywhere
// below.
class ConfigNode {
 public:
  // Missing/unreadable file, not a regular file, over kMaxConfigFileBytes, or YAML syntax error ->
  // ConfigError (with yaml-cpp's line). The root must be a mapping.
  static ConfigNode load_file(const std::string& path);
  // Same for text already in memory; `name` stands in for the file name in errors.
  static ConfigNode load_string(const std::string& text, const std::string& name);

  // True if the key is present (with any value). Does not count as reading it.
  bool has(const std::string& key) const;

  double number(const std::string& key, double default_value, double min, double max) const;
  double required_number(const std::string& key, double min, double max) const;
  int integer(const std::string& key, int default_value, int min, int max) const;  // rejects 1.5
  bool boolean(const std::string& key, bool default_value) const;
  std::string string(const std::string& key, const std::string& default_value) const;
  std::string choice(const std::string& key, const std::string& default_value,
                     std::initializer_list<const char*> allowed) const;
  // A YAML sequence of numbers, each in [min, max]; its length in [min_count, max_count].
  std::vector<double> numbers(const std::string& key, std::vector<double> default_value,
                              std::size_t min_count, std::size_t max_count, double min,
                              double max) const;

  // Nested mapping. If absent, an empty mapping (its keys take their defaults) whose errors still
  // name the path and the line of this mapping.
  ConfigNode child(const std::string& key) const;
  // Sequence of mappings, paths "key[i]". Absent: empty.
  std::vector<ConfigNode> children(const std::string& key) const;

  // Throws for the first key (in file order, depth first) present but never read, naming its line.
  // Recurses into the mappings obtained through child()/children(); a nested mapping never obtained
  // is itself an unknown key of its parent.
  void finish() const;

  const std::string& file() const;
  // The mapping's line: that of its key; for the root and list items that of their first key; for
  // an absent mapping the parent's.
  int line() const;
  std::string path() const;

 private:
  explicit ConfigNode(std::shared_ptr<detail::ConfigState> state) : state_(std::move(state)) {}
  std::shared_ptr<detail::ConfigState> state_;
};

}  // namespace swarm::config
