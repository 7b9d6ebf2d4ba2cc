// The flight image's radio session across a restart, with nothing kept on the board: swarm-fw.elf
// under QEMU on the radio emulator's link, the test playing the bridge on the coordinator. Each
// boot asks for a session with a nonce of its own and executes nothing until a grant to that boot
// is in; recorded radio bytes played to the restarted image (its first command, the grant of its
// earlier boot) do nothing, before the grant or after it; the bridge's next command executes.
// Asserts on the packets the image sends: acks, session requests and the modes it reports.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include "radio_endpoint.hpp"
#include "run_command.hpp"
#include "swarm/config/radios_config.hpp"
#include "system_test_support.hpp"

namespace {

namespace fs = std::filesystem;
using namespace swarm;

TEST(McuSession, ARestartedImageRefusesRecordedRadioBytesUntilAndAfterItAgreesASession) {
  const fs::path image = fs::path(SWARM_MCU_BUILD_DIR) / "bin" / "swarm-fw.elf";
  ASSERT_TRUE(fs::exists(image)) << image << " not built";
  const fs::path dir = fs::temp_directory_path() / ("mcu_session_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  ASSERT_EQ(test::provision(dir / "prov.bin"), 0);
  const pid_t sim = test::start_radio_sim(dir);
  ASSERT_TRUE(fs::exists(dir / "radio" / "vehicle-1"))
      << swarm::test::read_file(dir / "radio-sim.log");
  const auto boot = [&] {
    return test::spawn_logged(
        {"/usr/bin/qemu-system-arm", "-M", "netduinoplus2", "-nographic", "-monitor", "none",
         "-serial", "null", "-chardev",
         "serial,id=radio,path=" + (dir / "radio" / "vehicle-1").string(), "-serial",
         "chardev:radio", "-device",
         "loader,file=" + (dir / "prov.bin").string() + ",addr=0x080E0000,force-raw=on", "-kernel",
         image.string()},
        (dir / "qemu.log").string());
  };
  const config::RadiosConfig radios =
      config::load_radios(std::string(SWARM_SOURCE_DIR) + "/configs/radios.yaml");
  test::RadioGround ground((dir / "radio" / "coordinator").string(), *radios.find(1));
  constexpr std::uint32_t kSession = 4000;
  const auto arm = ground.command(kSession, 1, fw::RadioCommandKind::kArm, ground.key());
  const auto disarm = ground.command(kSession, 2, fw::RadioCommandKind::kDisarm, ground.key());

  // First boot: a session agreed, then arm and disarm executed.
  pid_t qemu = boot();
  const auto first = ground.agree_session(kSession, 0, 10000);
  ASSERT_TRUE(first) << "no session agreed with the first boot\n"
                     << swarm::test::read_file(dir / "qemu.log");
  const auto first_grant = ground.grant(*first, kSession, 0);
  ground.send(arm);
  auto a = ground.ack(kSession, 1);
  ASSERT_TRUE(a);
  EXPECT_TRUE(a->body.accepted);
  EXPECT_EQ(a->body.mode_after, fw::FlightMode::kArmed);
  ground.send(disarm);
  a = ground.ack(kSession, 2);
  ASSERT_TRUE(a);
  EXPECT_EQ(a->body.mode_after, fw::FlightMode::kDisarmed);
  test::stop_process(qemu);

  // Restarted: a nonce of its own; the recordings played before the grant do nothing.
  qemu = boot();
  const auto second = ground.session_request(10000);
  ASSERT_TRUE(second) << swarm::test::read_file(dir / "qemu.log");
  EXPECT_NE(*second, *first) << "two boots drew the same nonce: the earlier grant would be taken";
  ground.send(first_grant);
  ground.send(arm);
  EXPECT_FALSE(ground.ack(kSession, 1, 1500))
      << "a recorded command executed before the session was agreed";
  std::vector<fw::FlightMode> modes = ground.modes(500);
  EXPECT_EQ(std::count(modes.begin(), modes.end(), fw::FlightMode::kArmed), 0);

  // The bridge's grant: up to 2 spent. The recording is answered "answer lost" and does nothing.
  const auto granted = ground.agree_session(kSession, 2, 5000);
  ASSERT_TRUE(granted);
  EXPECT_EQ(*granted, *second);
  ground.send(arm);
  a = ground.ack(kSession, 1);
  ASSERT_TRUE(a);
  EXPECT_FALSE(a->body.accepted);
  EXPECT_EQ(a->body.reason, fw::AckReason::kAnswerLost);
  modes = ground.modes(3000);
  EXPECT_FALSE(modes.empty());
  EXPECT_EQ(std::count(modes.begin(), modes.end(), fw::FlightMode::kDisarmed),
            static_cast<long>(modes.size()));
  // The bridge's next command executes.
  ground.send(ground.command(kSession, 3, fw::RadioCommandKind::kArm, ground.key()));
  a = ground.ack(kSession, 3);
  ASSERT_TRUE(a);
  EXPECT_TRUE(a->body.accepted);
  EXPECT_EQ(a->body.mode_after, fw::FlightMode::kArmed);
  test::stop_process(qemu);
  test::stop_process(sim);
  fs::remove_all(dir);
}

}  // namespace
