// The independent MCAP reader: node tests/tools/mcap-reader/read.mjs FILE (@mcap/core), which shares
// no code with the project's writer or reader; its JSON is described at the top of read.mjs. Found
// and run as the tests' other node clients are (node_tools.hpp), once `npm ci` has installed it.
#pragma once

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "mcap_test_bytes.hpp"
#include "mcap_test_records.hpp"
#include "node_tools.hpp"

namespace swarm::mcap::test {

using Json = nlohmann::json;

// described at the top of read.mjs.

inline const std::string kNoNode = swarm::test::missing_tool("mcap-reader");

struct NodeResult {
  int exit_code = -1;
  std::string out, err;
};

inline NodeResult run_reader(const std::string& script, const std::string& file,
                             const std::string& err_path) {
  const std::string node = swarm::test::node_program();
  const std::string cmd = "'" + node + "' '" + script + "' '" + file + "' 2>'" + err_path + "'";
  NodeResult r;
  FILE* pipe = ::popen(cmd.c_str(), "r");
  if (pipe == nullptr) return r;
  char buf[65536];
  for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, pipe)) > 0;) r.out.append(buf, n);
  const int status = ::pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  const Bytes err = read_bytes(err_path);
  r.err.assign(err.begin(), err.end());
  return r;
}

// read.mjs, or "" if its packages are not installed.
inline std::string node_reader_script() {
  return swarm::test::node_tool("mcap-reader", "read.mjs", "@mcap/core");
}

// read.mjs's JSON for a file it must accept, or fails the test with its reason.
inline std::optional<Json> node_read(const std::string& script, const std::string& file) {
  const NodeResult r = run_reader(script, file, file + ".stderr");
  if (r.exit_code != 0) {
    ADD_FAILURE() << "read.mjs " << file << ": exit " << r.exit_code << ": " << r.err;
    return std::nullopt;
  }
  try {
    return Json::parse(r.out);
  } catch (const Json::exception& e) {
    ADD_FAILURE() << "read.mjs " << file << ": not JSON (" << e.what()
                  << "): " << r.out.substr(0, 600);
    return std::nullopt;
  }
}

// A 64-bit value in read.mjs's JSON: a decimal string, since a JSON number loses digits past 2^53
// (get<std::string> throws, failing the test, when it is not one).
inline std::uint64_t u64(const Json& v) { return std::stoull(v.get<std::string>()); }

inline std::string from_hex(const std::string& hex) {
  std::string out;
  for (std::size_t i = 0; i + 1 < hex.size(); i += 2) {
    out.push_back(static_cast<char>(std::stoi(hex.substr(i, 2), nullptr, 16)));
  }
  return out;
}

inline std::vector<MsgRec> node_messages(const Json& j) {
  std::vector<MsgRec> out;
  for (const Json& m : j.at("messages")) {
    out.push_back(MsgRec{m.at("channel_id").get<std::uint16_t>(),
                         m.at("sequence").get<std::uint32_t>(), u64(m.at("log_time")),
                         u64(m.at("publish_time")), from_hex(m.at("data_hex").get<std::string>())});
  }
  return out;
}

// The top-level records' types, in file order.
inline std::vector<std::string> record_types(const Json& j) {
  std::vector<std::string> out;
  for (const Json& r : j.at("records")) out.push_back(r.at("type").get<std::string>());
  return out;
}

}  // namespace swarm::mcap::test
