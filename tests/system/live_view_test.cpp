// swarm-gs serve against a launch of three vehicles, checked by independent clients
// (tests/tools/live-view): the official Foxglove client decodes the live telemetry with Foxglove's
// own omgidl/cdr readers, and what it decodes matches `swarm-gs status --json`; a recording is
// played back the same way; the dashboard, in Debian's headless Chromium driven by playwright-core,
// shows the vehicles, arms and takes them off on confirmed clicks, and is read-only without the
// token. The screenshot is written to the build folder (build/live-view-dashboard.png).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "node_tools.hpp"
#include "scratch_dir.hpp"
#include "system_test_support.hpp"

namespace {

using nlohmann::json;
using swarm::test::Child;
using swarm::test::ScratchDir;

const std::string kBin = SWARM_BIN_DIR;

std::string tool(const std::string& script, const std::string& package) {
  return swarm::test::node_tool("live-view", script, package);
}

// Three vehicles, no mission: they wait on the ground for the operator.
std::string write_scenario(const std::filesystem::path& dir) {
  const std::string path = (dir / "three.yaml").string();
  std::ofstream(path) << "name: live\n"
                      << "vehicle: " << SWARM_SOURCE_DIR
                      << "/configs/vehicles/tricopter-2015.yaml\n"
                      << "vehicles:\n"
                      << "  - {id: 1, start_m: [0, 0, 0]}\n"
                      << "  - {id: 2, start_m: [1.5, 0, 0]}\n"
                      << "  - {id: 3, start_m: [3, 0.5, 0]}\n";
  return path;
}

class LiveView : public ::testing::Test {
 protected:
  // Slots 45-49: see system_test_support.hpp.
  void start(int slot) {
    ASSERT_NE(tool("foxglove-client.mjs", "@foxglove/ws-protocol"), "")
        << swarm::test::missing_tool("live-view");
    domain_ = swarm::test::test_domain(slot);
    const swarm::test::LaunchFiles files(dir_.path());
    launch_ = std::make_unique<swarm::test::BackgroundCommand>(
        swarm::test::time_limited(files.command(domain_, write_scenario(dir_.path())), 240));
    ASSERT_TRUE(swarm::test::eventually(60, [&] {
      return !swarm::test::progress_event(files.progress, "discovered").is_null();
    })) << launch_->out();
  }

  // swarm-gs serve on free ports; its ready file once it listens.
  json serve(const std::vector<std::string>& extra = {}) {
    const std::string ready = (dir_ / "serve.ready").string();
    std::filesystem::remove(ready);
    std::vector<std::string> argv = {
        kBin + "/swarm-gs", "--domain", std::to_string(domain_), "serve", "--port", "0",
        "--http-port",      "0",        "--ready-file",          ready,   "--json"};
    argv.insert(argv.end(), extra.begin(), extra.end());
    serve_ = std::make_unique<Child>(argv, dir_ / "serve.json", dir_ / "serve.log");
    json r;
    swarm::test::eventually(20, [&] {
      r = json::parse(swarm::test::read_file(ready), nullptr, false);
      return r.is_object();
    });
    return r;
  }

  json node(const std::string& name, std::vector<std::string> argv, double timeout_s) {
    argv.insert(argv.begin(), {"/usr/bin/env", swarm::test::node_program()});
    Child c(argv, dir_ / (name + ".json"), dir_ / (name + ".log"));
    EXPECT_GE(c.wait(timeout_s), 0) << name << " did not finish";
    const json out = c.output();
    EXPECT_TRUE(out.is_object()) << name << ": " << c.log();
    return out;
  }

  json status() {
    return swarm::test::run_json(kBin + "/swarm-gs --domain " + std::to_string(domain_) +
                                 " status --json --wait 1.5")
        .json;
  }

  void TearDown() override {
    if (serve_) serve_->stop();
    if (launch_) {
      for (pid_t p : swarm::test::processes_on_domain("swarm-gs", domain_)) ::kill(p, SIGTERM);
      launch_->finish();
    }
  }

  ScratchDir dir_{"live_view_test"};
  int domain_ = 0;
  std::unique_ptr<swarm::test::BackgroundCommand> launch_;
  std::unique_ptr<Child> serve_;
};

TEST_F(LiveView, FoxgloveDecodesTheLiveTelemetryAsTheStatusCommandReportsIt) {
  start(45);
  const json ready = serve();
  ASSERT_TRUE(ready.is_object()) << serve_->log();
  const json got = node("foxglove",
                        {tool("foxglove-client.mjs", "@foxglove/ws-protocol"),
                         ready["foxglove_url"], "--seconds", "3"},
                        30);
  const json st = status();
  ASSERT_TRUE(st.is_array()) << st;

  EXPECT_EQ(got["subprotocol"], "foxglove.websocket.v1");
  std::map<std::string, json> channels;
  for (const json& c : got["channels"]) channels[c["topic"]] = c;
  for (const char* topic : {"swarm/telemetry", "swarm/status", "swarm/command", "swarm/command_ack",
                            "swarm/trajectory", "swarm/link_stats", "swarm/sim_truth"}) {
    ASSERT_TRUE(channels.count(topic)) << topic;
    EXPECT_EQ(channels[topic]["encoding"], "cdr") << topic;
    EXPECT_EQ(channels[topic]["schemaEncoding"], "omgidl") << topic;
  }
  EXPECT_EQ(channels["swarm/telemetry"]["schemaName"], "swarm::msg::Telemetry");
  EXPECT_EQ(channels["swarm/scene"]["schemaName"], "foxglove.SceneUpdate");
  EXPECT_EQ(channels["swarm/transforms"]["schemaName"], "foxglove.FrameTransforms");
  EXPECT_TRUE(got["decode_errors"].empty()) << got["first_error"];
  EXPECT_GT(got["messages"].value("swarm/telemetry", 0), 30);
  EXPECT_GT(got["messages"].value("swarm/status", 0), 3);

  // Every vehicle the status command sees, where it sees it (they wait on the ground): in the
  // decoded telemetry, in the scene and in the transforms.
  ASSERT_EQ(st.size(), 3u);
  for (const json& v : st) {
    const std::string id = std::to_string(v["id"].get<int>());
    ASSERT_TRUE(got["vehicles"].contains(id)) << id;
    const std::string frame = "vehicle/" + id;
    for (int k = 0; k < 3; ++k) {
      const double expected = v["position_m"][k];
      EXPECT_NEAR(got["vehicles"][id]["position_m"][k].get<double>(), expected, 0.02) << id;
      EXPECT_NEAR(got["scene_positions"][frame][k].get<double>(), expected, 0.02) << frame;
      EXPECT_NEAR(got["transforms"][frame][k].get<double>(), expected, 0.02) << frame;
    }
  }
  EXPECT_EQ(got["scene_entities"], json::array({"vehicle/1", "vehicle/2", "vehicle/3"}));
}

TEST_F(LiveView, ARecordingIsPlayedBackInTimeOrderWithItsScene) {
  start(46);
  const std::string file = (dir_ / "live.mcap").string();
  const auto rec = swarm::test::run_json(kBin + "/swarm-gs --domain " + std::to_string(domain_) +
                                         " record " + file + " --duration 3 --json");
  ASSERT_TRUE(rec.json.is_object()) << rec.log;
  std::map<std::string, int> recorded;
  for (const json& t : rec.json["topics"]) recorded[t["topic"]] = t["messages"];
  ASSERT_GT(recorded["swarm/telemetry"], 30);

  // Played at 4x: it waits for a client, then sends everything, in log-time order, with time.
  const json ready = serve({"--file", file, "--rate", "4", "--duration", "20"});
  ASSERT_TRUE(ready.is_object()) << serve_->log();
  const json got = node("playback",
                        {tool("foxglove-client.mjs", "@foxglove/ws-protocol"),
                         ready["foxglove_url"], "--seconds", "4"},
                        30);
  EXPECT_EQ(got["server_info"]["capabilities"], json::array({"time"}));
  EXPECT_TRUE(got["decode_errors"].empty()) << got["first_error"];
  for (const auto& [topic, n] : recorded) {
    EXPECT_EQ(got["messages"].value(topic, 0), n) << topic;
  }
  EXPECT_TRUE(got["log_times_ordered"].get<bool>());
  EXPECT_GT(got["time_messages"].get<int>(), 3);
  EXPECT_EQ(got["scene_entities"], json::array({"vehicle/1", "vehicle/2", "vehicle/3"}));
  EXPECT_EQ(serve_->stop(), 0);
  const json summary = serve_->output();
  EXPECT_EQ(summary["messages_played"], summary["messages"]) << summary;
}

TEST_F(LiveView, TheDashboardShowsTheSwarmAndTakesItOffOnConfirmedClicks) {
  ASSERT_NE(tool("dashboard.mjs", "playwright-core"), "") << swarm::test::missing_tool("live-view");
  ASSERT_TRUE(std::filesystem::exists("/usr/bin/chromium")) << "Debian's chromium is not installed";
  start(47);
  const json ready = serve();
  ASSERT_TRUE(ready.is_object()) << serve_->log();
  const std::string shot = std::string(SWARM_BIN_DIR) + "/../live-view-dashboard.png";
  const json got = node("dashboard",
                        {tool("dashboard.mjs", "playwright-core"), ready["dashboard_url"],
                         "--vehicles", "3", "--screenshot", shot},
                        120);
  ASSERT_TRUE(got["error"].is_null()) << got;
  EXPECT_EQ(got["access"], "commands");
  ASSERT_EQ(got["rows_before"].size(), 3u);
  for (const json& r : got["rows_before"]) {
    EXPECT_EQ(r["mode"], "disarmed") << r;
    EXPECT_EQ(r["state"], "OK") << r;
  }
  // Each vehicle answered the arm and the takeoff, through the same commander as the CLI's.
  std::map<int, int> accepted;
  for (const json& a : got["answers"]) {
    EXPECT_EQ(a["result"], "accepted") << a;
    ++accepted[a["vehicle"].get<int>()];
  }
  EXPECT_EQ(accepted, (std::map<int, int>{{1, 2}, {2, 2}, {3, 2}}));
  EXPECT_TRUE(got["canvas_changed"].get<bool>());
  EXPECT_TRUE(std::filesystem::exists(shot));
  // What the page showed is what the status command sees: in the air.
  const json st = status();
  ASSERT_TRUE(st.is_array());
  for (const json& v : st) {
    EXPECT_TRUE(v["mode"] == "takeoff" || v["mode"] == "hold") << v;
    EXPECT_GT(v["position_m"][2].get<double>(), 0.5) << v;
  }
  // Without the token the page is read-only, and the server refuses a command sent anyway.
  EXPECT_EQ(got["read_only"]["access"], "read-only");
  EXPECT_TRUE(got["read_only"]["buttons_disabled"].get<bool>());
  EXPECT_EQ(got["read_only"]["refusal"]["error"], "not_authorised");
  EXPECT_EQ(serve_->stop(), 0);
  const json summary = serve_->output();
  EXPECT_EQ(summary["dashboard"]["commands_run"], 2);
  EXPECT_EQ(summary["dashboard"]["commands_refused"], 1);
}

// Bad settings are refused by name, with the --json error, before anything is served.
TEST(LiveViewSettings, AreRefusedByName) {
  ScratchDir dir("live_view_test");
  const std::string domain = std::to_string(swarm::test::test_domain(48));
  const std::string gs = kBin + "/swarm-gs --domain " + domain + " serve --json ";
  auto bad_address = swarm::test::run_json(gs + "--bind not-an-address --port 0 --http-port 0");
  EXPECT_EQ(bad_address.status, 2);
  EXPECT_EQ(bad_address.json["error"]["kind"], "bad_address") << bad_address.log;
  EXPECT_EQ(bad_address.json["error"]["bind"], "not-an-address");
  // A port another socket holds: the Foxglove port is taken by a first server.
  Child first({kBin + "/swarm-gs", "--domain", domain, "serve", "--port", "0", "--http-port", "0",
               "--ready-file", (dir / "first.ready").string()},
              dir / "first.out", dir / "first.log");
  json ready;
  ASSERT_TRUE(swarm::test::eventually(20, [&] {
    ready = json::parse(swarm::test::read_file((dir / "first.ready").string()), nullptr, false);
    return ready.is_object();
  })) << first.log();
  const std::string port = std::to_string(ready["port"].get<int>());
  auto taken = swarm::test::run_json(gs + "--port " + port + " --http-port 0");
  EXPECT_EQ(taken.status, 1);
  EXPECT_EQ(taken.json["error"]["kind"], "cannot_listen") << taken.log;
  EXPECT_EQ(taken.json["error"]["port"], ready["port"]);
  // A file that is not a recording, named with where it is wrong.
  const std::string junk = (dir / "junk.mcap").string();
  std::ofstream(junk) << "not an MCAP file at all";
  auto not_mcap = swarm::test::run_json(gs + "--file " + junk + " --port 0");
  EXPECT_EQ(not_mcap.status, 2);
  EXPECT_EQ(not_mcap.json["error"]["kind"], "not_mcap") << not_mcap.log;
  EXPECT_EQ(not_mcap.json["error"]["file"], junk);
  // Out of range on the command line (CLI11's check).
  EXPECT_EQ(swarm::test::run_command(gs + "--port 70000").status, 2);
}

}  // namespace
