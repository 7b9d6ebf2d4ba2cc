// A radio vehicle (swarm-agent --link xbee on the radio emulator) against a ground station that
// plays the bridge itself on the coordinator's pty: authentic commands are executed once and
// answered with authentic acks; a resend is answered again, not executed again; a forged command
// and a replayed one from an older session are refused without an answer.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "radio_endpoint.hpp"
#include "swarm/config/radios_config.hpp"
#include "swarm/firmware/radio_packets.hpp"
#include "swarm/firmware/xbee_frame.hpp"
#include "system_test_support.hpp"

namespace {

namespace fs = std::filesystem;
using namespace swarm;

using Ground = swarm::test::RadioGround;

TEST(RadioSecurity, ForgedAndReplayedCommandsAreRefusedAndAResendIsNotExecutedAgain) {
  const fs::path dir =
      fs::temp_directory_path() / ("radio_security_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string bin = SWARM_BIN_DIR;
  const pid_t sim = swarm::test::start_radio_sim(dir);
  ASSERT_TRUE(fs::exists(dir / "radio" / "vehicle-1"))
      << swarm::test::read_file(dir / "radio-sim.log");
  const pid_t agent =
      swarm::test::spawn_logged({bin + "/swarm-agent", "run", "--json", "--id", "1", "--link",
                                 "xbee:" + (dir / "radio" / "vehicle-1").string()},
                                dir / "agent.log", dir / "agent.json");
  const config::RadiosConfig radios =
      config::load_radios(std::string(SWARM_SOURCE_DIR) + "/configs/radios.yaml");
  {
    Ground ground((dir / "radio" / "coordinator").string(), *radios.find(1));
    const std::uint32_t session = 1000;
    // A vehicle with no session asks for one first.
    ASSERT_TRUE(ground.agree_session(session, 0, 5000))
        << swarm::test::read_file(dir / "agent.log");

    // Authentic: executed and answered.
    const auto arm = ground.command(session, 1, fw::RadioCommandKind::kArm, ground.key());
    ground.send(arm);
    auto a = ground.ack(session, 1);
    ASSERT_TRUE(a) << swarm::test::read_file(dir / "agent.log");
    EXPECT_TRUE(a->body.accepted);
    EXPECT_EQ(a->body.mode_after, fw::FlightMode::kArmed);

    // The same frame again (a resend, or someone replaying it at once): the same answer, no second
    // execution.
    ground.send(arm);
    a = ground.ack(session, 1);
    ASSERT_TRUE(a);
    EXPECT_TRUE(a->body.accepted);

    // Forged: a tag made without the vehicle's key. No answer.
    fw::MacKey wrong = ground.key();
    wrong.bytes[0] ^= 0x01;
    ground.send(ground.command(session, 2, fw::RadioCommandKind::kDisarm, wrong));
    EXPECT_FALSE(ground.ack(session, 2, 1000));

    // A newer session moves the vehicle on; a command recorded in the older one is refused.
    ground.send(ground.command(session + 1, 1, fw::RadioCommandKind::kDisarm, ground.key()));
    a = ground.ack(session + 1, 1);
    ASSERT_TRUE(a);
    EXPECT_TRUE(a->body.accepted);
    EXPECT_EQ(a->body.mode_after, fw::FlightMode::kDisarmed);
    ground.send(ground.command(session, 3, fw::RadioCommandKind::kArm, ground.key()));
    EXPECT_FALSE(ground.ack(session, 3, 1000));
  }
  swarm::test::stop_process(agent);
  swarm::test::stop_process(sim);
  // The vehicle's own count: two executed, the resend answered again, the forgery and the replay
  // refused.
  const nlohmann::json summary = swarm::test::read_json(dir / "agent.json");
  ASSERT_TRUE(summary.is_object()) << swarm::test::read_file(dir / "agent.log");
  ASSERT_EQ(summary["vehicles"].size(), 1u) << summary.dump(2);
  EXPECT_EQ(summary["vehicles"][0]["id"], 1);
  EXPECT_EQ(summary["vehicles"][0]["commands_executed"], 2) << summary.dump(2);
  EXPECT_EQ(summary["vehicles"][0]["commands_refused"], 0) << summary.dump(2);
  EXPECT_EQ(summary["vehicles"][0]["resends_answered"], 1) << summary.dump(2);
  EXPECT_EQ(summary["radio"]["forged_refused"], 1) << summary.dump(2);
  EXPECT_EQ(summary["radio"]["replayed_refused"], 1) << summary.dump(2);
  fs::remove_all(dir);
}

// Recorded radio bytes played to a vehicle that restarted. With its radio state kept
// (--radio-state) the commands it executed before are answered "answer lost" and do nothing, and the
// bridge's next command executes. Without it the vehicle asks for a session and executes nothing
// until the bridge grants one to this boot: the recording is refused unanswered, the grant recorded
// from its earlier boot too, and once granted the recording is spent ("answer lost").
TEST(RadioSecurity, ARestartedVehicleRefusesRecordedCommandsItExecutedBefore) {
  const fs::path dir =
      fs::temp_directory_path() / ("radio_restart_test_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string bin = SWARM_BIN_DIR;
  const pid_t sim = swarm::test::start_radio_sim(dir);
  ASSERT_TRUE(fs::exists(dir / "radio" / "vehicle-1"))
      << swarm::test::read_file(dir / "radio-sim.log");
  const config::RadiosConfig radios =
      config::load_radios(std::string(SWARM_SOURCE_DIR) + "/configs/radios.yaml");
  const auto vehicle = [&](bool keep_state) {
    std::vector<std::string> args = {bin + "/swarm-agent",
                                     "run",
                                     "--id",
                                     "1",
                                     "--link",
                                     "xbee:" + (dir / "radio" / "vehicle-1").string()};
    if (keep_state) args.insert(args.end(), {"--radio-state", (dir / "radio-state").string()});
    return swarm::test::spawn_logged(args, dir / "agent.log");
  };
  for (const bool keep_state : {true, false}) {
    SCOPED_TRACE(keep_state ? "radio state kept" : "session agreed");
    fs::remove(dir / "radio-state");
    Ground ground((dir / "radio" / "coordinator").string(), *radios.find(1));
    const std::uint32_t session = keep_state ? 2000 : 3000;
    const auto arm = ground.command(session, 1, fw::RadioCommandKind::kArm, ground.key());
    const auto disarm = ground.command(session, 2, fw::RadioCommandKind::kDisarm, ground.key());
    pid_t agent = vehicle(keep_state);
    const auto first_nonce =
        ground.agree_session(session, 0, 5000);  // nothing kept yet: it asks either way
    ASSERT_TRUE(first_nonce) << swarm::test::read_file(dir / "agent.log");
    const auto first_grant = ground.grant(*first_nonce, session, 0);
    ground.send(arm);
    auto a = ground.ack(session, 1);
    ASSERT_TRUE(a) << swarm::test::read_file(dir / "agent.log");
    EXPECT_TRUE(a->body.accepted);
    ground.send(disarm);
    a = ground.ack(session, 2);
    ASSERT_TRUE(a);
    EXPECT_EQ(a->body.mode_after, fw::FlightMode::kDisarmed);
    swarm::test::stop_process(agent);

    agent = vehicle(keep_state);
    if (keep_state) {
      std::this_thread::sleep_for(std::chrono::milliseconds(500));
    } else {
      const auto nonce = ground.session_request(5000);
      ASSERT_TRUE(nonce) << swarm::test::read_file(dir / "agent.log");
      EXPECT_NE(*nonce, *first_nonce) << "a boot's nonce must be its own";
      ground.send(first_grant);  // the recording of the earlier boot's grant
      ground.send(arm);          // and of its first command
      EXPECT_FALSE(ground.ack(session, 1, 1000))
          << "a command executed before the session was agreed";
      const auto granted =
          ground.agree_session(session, 2, 5000);  // what the bridge answers: up to 2 spent
      ASSERT_TRUE(granted) << swarm::test::read_file(dir / "agent.log");
      EXPECT_NE(*granted, *first_nonce);
    }
    ground.send(arm);  // the recording of the first command, played back
    a = ground.ack(session, 1);
    ASSERT_TRUE(a) << swarm::test::read_file(dir / "agent.log");
    EXPECT_FALSE(a->body.accepted);
    EXPECT_EQ(a->body.reason, fw::AckReason::kAnswerLost);
    // Still disarmed, as it says on the radio; the bridge's next command executes.
    const std::vector<fw::FlightMode> modes =
        ground.modes(3000);  // the budget lets telemetry out slowly
    EXPECT_FALSE(modes.empty());
    EXPECT_EQ(std::count(modes.begin(), modes.end(), fw::FlightMode::kDisarmed),
              static_cast<long>(modes.size()));
    ground.send(ground.command(session, 3, fw::RadioCommandKind::kArm, ground.key()));
    a = ground.ack(session, 3);
    ASSERT_TRUE(a);
    EXPECT_TRUE(a->body.accepted);
    EXPECT_EQ(a->body.mode_after, fw::FlightMode::kArmed);
    swarm::test::stop_process(agent);
  }
  swarm::test::stop_process(sim);
  fs::remove_all(dir);
}

}  // namespace
