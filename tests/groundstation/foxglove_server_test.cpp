// The Foxglove WebSocket server against the official client (@foxglove/ws-protocol, run by node:
// tests/tools/live-view/foxglove-client.mjs): what it advertises and sends, what it refuses, and a
// client that stops reading is dropped while the publisher and the other clients go on.
#include "swarm/groundstation/foxglove_server.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <nlohmann/json.hpp>
#include <thread>

#include "child.hpp"
#include "eventually.hpp"
#include "node_tools.hpp"
#include "scratch_dir.hpp"

namespace {

using namespace swarm::gs::web;
using swarm::test::Child;
using swarm::test::ScratchDir;

std::string client_script() {
  return swarm::test::node_tool("live-view", "foxglove-client.mjs", "@foxglove/ws-protocol");
}

struct ClientRun {
  std::unique_ptr<Child> child;
  nlohmann::json result() {
    child->wait(30);
    return child->output();
  }
};

ClientRun start_client(const ScratchDir& dir, const std::string& name, std::uint16_t port,
                       double seconds, const std::string& mode = "") {
  std::vector<std::string> argv = {swarm::test::node_program(), client_script(),
                                   "ws://127.0.0.1:" + std::to_string(port), "--seconds",
                                   std::to_string(seconds)};
  if (!mode.empty()) argv.push_back(mode);
  // posix_spawn does not search PATH: node through env, which does.
  argv.insert(argv.begin(), "/usr/bin/env");
  return {std::make_unique<Child>(argv, dir / (name + ".json"), dir / (name + ".log"))};
}

// Publishes on `channel` until `until` holds: a message every millisecond, `size` bytes each.
void publish_while(FoxgloveServer& s, std::uint32_t channel, std::size_t size,
                   const std::function<bool()>& until) {
  const std::string payload(size, 'x');
  while (!until()) {
    s.publish(channel, 1, payload.data(), payload.size());
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
}

TEST(FoxgloveServer, TheOfficialClientSeesTheChannelsAndDecodesTheMessages) {
  ASSERT_NE(client_script(), "") << swarm::test::missing_tool("live-view");
  ScratchDir dir("foxglove_server_test");
  FoxgloveServer server("127.0.0.1", 0, "test server", {"time"}, 8 << 20);
  const std::uint32_t json_channel =
      server.add_channel({"test/json", "json", "test.Thing", R"({"type":"object"})", "jsonschema"});
  ClientRun client = start_client(dir, "client", server.port(), 2.0);
  // A channel added while the client is connected is advertised to it too.
  ASSERT_TRUE(swarm::test::eventually(10, [&] { return server.counts().clients == 1; }));
  const std::uint32_t late =
      server.add_channel({"test/late", "json", "test.Late", R"({"type":"object"})", "jsonschema"});
  ASSERT_TRUE(swarm::test::eventually(5, [&] { return server.subscribed(late); }));
  int n = 0;
  publish_while(server, json_channel, 0, [&] { return ++n > 50; });
  const std::string thing = R"({"value": 42})";
  server.publish(json_channel, 2, thing.data(), thing.size());
  server.publish(late, 3, thing.data(), thing.size());
  server.time(123456789);

  const nlohmann::json r = client.result();
  ASSERT_TRUE(r.is_object()) << client.child->log();
  EXPECT_EQ(r["subprotocol"], kFoxgloveSubprotocol);
  EXPECT_EQ(r["server_info"]["name"], "test server");
  EXPECT_EQ(r["server_info"]["capabilities"], nlohmann::json::array({"time"}));
  ASSERT_EQ(r["channels"].size(), 2u);
  EXPECT_EQ(r["channels"][0]["topic"], "test/json");
  EXPECT_EQ(r["channels"][0]["schemaEncoding"], "jsonschema");
  EXPECT_EQ(r["channels"][1]["topic"], "test/late");
  // The 50 empty payloads are not JSON: the client's decoder says so, which shows it got them.
  EXPECT_EQ(r["messages"]["test/json"], 51);
  EXPECT_EQ(r["decode_errors"]["test/json"], 50);
  EXPECT_EQ(r["messages"]["test/late"], 1);
  EXPECT_EQ(r["time_messages"], 1);
  EXPECT_EQ(r["last_time_ns"], "123456789");
  EXPECT_TRUE(r["statuses"].empty()) << r["statuses"];
}

TEST(FoxgloveServer, ARequestItCannotHonourIsAnsweredWithAStatusNamingIt) {
  ASSERT_NE(client_script(), "") << swarm::test::missing_tool("live-view");
  ScratchDir dir("foxglove_server_test");
  FoxgloveServer server("127.0.0.1", 0, "test server", {}, 8 << 20);
  server.add_channel({"test/a", "json", "test.A", "{}", "jsonschema"});
  ClientRun client = start_client(dir, "probe", server.port(), 2.0, "--probe");
  const nlohmann::json r = client.result();
  ASSERT_TRUE(r.is_object()) << client.child->log();
  std::vector<std::string> messages;
  std::vector<int> levels;
  for (const auto& s : r["statuses"]) {
    messages.push_back(s["message"]);
    levels.push_back(s["level"]);
  }
  // In the order the client sent them: bad JSON, unknown channel, a reused subscription id, an
  // unknown subscription, an operation this server does not offer (a warning, not an error).
  const std::vector<std::string> expected = {
      "not a JSON object with a string 'op'", "subscribe: subscription 1: no channel 101",
      "subscribe: subscription id 2 is already in use", "unsubscribe: no subscription 77",
      "operation 'getParameters' is not supported by this server"};
  EXPECT_EQ(messages, expected);
  EXPECT_EQ(levels, (std::vector<int>{2, 2, 2, 2, 1}));
  EXPECT_EQ(server.counts().refused, 4u);
  // The server is still there for the next client.
  ClientRun next = start_client(dir, "next", server.port(), 1.0);
  EXPECT_EQ(next.result()["channels"].size(), 1u);
}

TEST(FoxgloveServer, AClientThatStopsReadingIsDroppedAndTheOthersGoOn) {
  ASSERT_NE(client_script(), "") << swarm::test::missing_tool("live-view");
  ScratchDir dir("foxglove_server_test");
  // 256 KiB of queue: the stalled client holds that plus the kernel's buffers before it is cut.
  FoxgloveServer server("127.0.0.1", 0, "test server", {}, 256 << 10);
  const std::uint32_t channel =
      server.add_channel({"test/bulk", "json", "test.Bulk", "{}", "jsonschema"});
  ClientRun stalled = start_client(dir, "stalled", server.port(), 8.0, "--stall");
  ClientRun reader = start_client(dir, "reader", server.port(), 8.0);
  ASSERT_TRUE(swarm::test::eventually(10, [&] { return server.counts().clients == 2; }));
  ASSERT_TRUE(swarm::test::eventually(5, [&] { return server.subscribed(channel); }));
  // About 8 MB/s for as long as the clients run: every publish returns at once, whatever the
  // stalled client does.
  const auto start = std::chrono::steady_clock::now();
  std::uint64_t published = 0;
  publish_while(server, channel, 8000, [&] {
    ++published;
    return std::chrono::steady_clock::now() - start > std::chrono::seconds(7);
  });
  const FoxgloveCounts c = server.counts();
  EXPECT_EQ(c.dropped, 1u);
  EXPECT_EQ(c.clients, 1u);
  const nlohmann::json s = stalled.result(), r = reader.result();
  ASSERT_TRUE(s.is_object()) << stalled.child->log();
  ASSERT_TRUE(r.is_object()) << reader.child->log();
  // The stalled one was closed by the server: with a policy violation (1008) if the close frame
  // got through behind its backlog, else cut (1006). The reader was not, and it got (nearly)
  // everything: a few messages may still be in flight when it stops.
  ASSERT_TRUE(s["closed"].is_object()) << s;
  EXPECT_TRUE(s["closed"]["code"] == 1008 || s["closed"]["code"] == 1006) << s["closed"];
  EXPECT_TRUE(r["closed"].is_null()) << r["closed"];
  EXPECT_GT(r["messages"]["test/bulk"].get<double>(), 0.9 * static_cast<double>(published));
  EXPECT_LT(s["messages"].value("test/bulk", 0), r["messages"]["test/bulk"].get<int>());
}

}  // namespace
