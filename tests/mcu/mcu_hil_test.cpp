// Hardware in the loop: the flight image (swarm-fw.elf) under QEMU with its sensor port on a pty
// (-serial pty), and swarm-agent hil on the other end as the vehicle's hardware: OPTICAL_FLOW in,
// SERVO_OUTPUT_RAW, HEARTBEAT and SYS_STATUS out, in real time (no -icount). The plant corrupts
// flow frames for a while and then stalls the port; the image must count every corrupted frame
// and keep answering at the control rate throughout. Asserts on hil's JSON report.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <string>
#include <thread>

#include "swarm/agent/vehicle_config.hpp"
#include "swarm/firmware/ppm.hpp"
#include "swarm/firmware/vehicle_report.hpp"
#include "swarm/idl/dds.hpp"
#include "system_test_support.hpp"

namespace {

namespace fs = std::filesystem;
using namespace swarm;

constexpr double kControlHz = 1 / 0.0114;

// The pty QEMU's log names once it has made it; "" if it does not within the timeout.
std::string wait_for_pty(const std::string& log, int timeout_s) {
  const std::regex pts("(/dev/pts/[0-9]+)");
  for (int i = 0; i < timeout_s * 10; ++i) {
    std::ifstream in(log);
    std::stringstream text;
    text << in.rdbuf();
    std::smatch m;
    const std::string s = text.str();
    if (std::regex_search(s, m, pts)) return m[1];
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  return "";
}

TEST(McuHil, TheImageAnswersThePlantAtTheControlRateThroughCorruptFramesAndAStalledPort) {
  const fs::path image = fs::path(SWARM_MCU_BUILD_DIR) / "bin" / "swarm-fw.elf";
  ASSERT_TRUE(fs::exists(image)) << image
                                 << " not built: cmake --preset mcu && cmake --build --preset mcu";
  const std::string log =
      (fs::temp_directory_path() / ("mcu_hil_" + std::to_string(::getpid()) + ".log")).string();
  fs::remove(log);
  const pid_t qemu =
      test::spawn_logged({"/usr/bin/qemu-system-arm", "-M", "netduinoplus2", "-nographic",
                          "-monitor", "none", "-serial", "pty", "-kernel", image.string()},
                         log);
  ASSERT_GT(qemu, 0) << "cannot start qemu-system-arm (scripts/setup.sh installs it)";
  const std::string pty = wait_for_pty(log, 10);
  if (pty.empty()) test::stop_process(qemu);
  ASSERT_FALSE(pty.empty()) << "QEMU named no pty";

  const double duration = 8, corrupt_until = 4, stall_at = 5, stall_for = 1.5;
  const test::CommandResult hil = test::run_command(
      std::string(SWARM_BIN_DIR) + "/swarm-agent hil --serial " + pty +
          " --duration 8 --json --domain " + std::to_string(test::test_domain(68)) +
          " --corrupt-every 20 --corrupt-from 1 --corrupt-until 4" +
          " --stall-at 5 --stall-for 1.5",
      60);
  test::stop_process(qemu);
  fs::remove(log);
  ASSERT_EQ(hil.status, 0) << hil.out;
  const nlohmann::json r = nlohmann::json::parse(hil.out.substr(hil.out.find('{')), nullptr, false);
  ASSERT_FALSE(r.is_discarded()) << hil.out;
  std::printf("%s\n", r.dump().c_str());

  // The image answers every control step (QEMU notices the pty's other end within a second).
  EXPECT_GE(r["servo_messages"].get<double>(), 0.8 * kControlHz * (duration - 1.5));
  EXPECT_LE(r["servo_messages"].get<double>(), 1.05 * kControlHz * duration);
  // ...while its port is silent too.
  EXPECT_GE(r["servo_during_stall"].get<double>(), 0.8 * kControlHz * stall_for);
  EXPECT_GE(r["heartbeats"].get<int>(), 5);
  EXPECT_GE(r["sys_status"].get<int>(), 5);
  EXPECT_EQ(r["from_image"]["bad_crc"], 0);

  // Every corrupted frame counted by the image (the last report comes after the corruption ends).
  EXPECT_GT(r["frames_corrupted"].get<int>(), 5);
  EXPECT_EQ(r["image_status"]["malformed_frames"], r["frames_corrupted"]);
  EXPECT_EQ(r["image_status"]["crash_kind"], 0);
  EXPECT_LT(stall_at + stall_for, duration);
  EXPECT_LT(corrupt_until + 1, duration);

  // Disarmed on the ground: the idle pulses of the vehicle's ppm mapping, and no motion.
  const agent::VehicleConfig v =
      agent::load_vehicle(SWARM_SOURCE_DIR "/configs/vehicles/tricopter-2015.yaml");
  const fw::Real idle[fw::kAxes] = {0, 0, v.core.mpc_altitude.input_min};
  const fw::PpmPulses expected = fw::ppm_pulses(v.core.ppm, idle, 0);
  for (int ch = 0; ch < fw::kPpmChannels; ++ch)
    EXPECT_EQ(r["pulses_us"][ch], expected.width_us[ch]) << ch;
  EXPECT_EQ(r["image_mode"], static_cast<int>(fw::FlightMode::kDisarmed));
  EXPECT_FALSE(r["image_armed"].get<bool>());
  EXPECT_EQ(r["truth_m"][2], 0.0);
}

// The same faults with the radio on: the image provisioned as vehicle 1 on an emulated XBee link
// to the bridge, its status on DDS. Corrupted flow frames show as kHealthSensorMalformed while they
// come, the stalled port as kHealthSensorStale while it lasts, and the status keeps coming through
// both (its control steps go on), the bits clearing once the sensor is back.
TEST(McuHil, TheRadioStatusReportsMalformedFramesAndAStalledSensorPortAndFliesOn) {
  const fs::path image = fs::path(SWARM_MCU_BUILD_DIR) / "bin" / "swarm-fw.elf";
  ASSERT_TRUE(fs::exists(image)) << image << " not built";
  const fs::path dir = fs::temp_directory_path() / ("mcu_hil_radio_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string bin = SWARM_BIN_DIR;
  const int domain = test::test_domain(69);
  ASSERT_EQ(test::provision(dir / "prov.bin"), 0);
  const pid_t sim = test::start_radio_sim(dir);
  const pid_t bridge =
      test::spawn_logged({bin + "/swarm-bridge", "--port", (dir / "radio" / "coordinator").string(),
                          "--domain", std::to_string(domain), "--own-clock", "1"},
                         (dir / "bridge.log").string());
  const std::string log = (dir / "qemu.log").string();
  const pid_t qemu = test::spawn_logged(
      {"/usr/bin/qemu-system-arm", "-M", "netduinoplus2", "-nographic", "-monitor", "none",
       "-serial", "pty", "-chardev",
       "serial,id=radio,path=" + (dir / "radio" / "vehicle-1").string(), "-serial", "chardev:radio",
       "-device", "loader,file=" + (dir / "prov.bin").string() + ",addr=0x080E0000,force-raw=on",
       "-kernel", image.string()},
      log);
  const std::string pty = wait_for_pty(log, 10);
  ASSERT_FALSE(pty.empty()) << "QEMU named no pty";

  idl::load_qos_profiles();
  idl::Participant participant(domain, "mcu hil radio test");
  auto* status_reader = participant.reader(
      participant.topic<msg::StatusPubSubType>(idl::kStatusTopic), "status_reader");
  // hil's clock: corruption from 3 s to 6 s (1 frame in 5), the port silent from 8 s to 10 s.
  const auto started = std::chrono::steady_clock::now();
  const pid_t hil = test::spawn_logged(
      {bin + "/swarm-agent", "hil", "--serial", pty, "--duration", "13", "--json", "--domain",
       std::to_string(domain), "--corrupt-every", "5", "--corrupt-from", "3", "--corrupt-until",
       "6", "--stall-at", "8", "--stall-for", "2"},
      (dir / "hil.log").string());
  struct Seen {
    double t_s;
    std::uint32_t health;
    std::uint64_t steps;
  };
  std::vector<Seen> seen;
  while (std::chrono::steady_clock::now() - started < std::chrono::seconds(13)) {
    msg::Status st;
    while (idl::take_next(status_reader, st)) {
      if (st.vehicle_id() != 1) continue;
      seen.push_back(
          {std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count(),
           st.health(), st.control_steps()});
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  test::stop_process(hil);
  test::stop_process(qemu);
  test::stop_process(bridge);
  test::stop_process(sim);
  ASSERT_FALSE(seen.empty()) << "no status of vehicle 1 on DDS";
  // The bridge publishes a heard status again every second; the image's own go out on news.
  const auto any = [&](double from, double to, std::uint32_t bit) {
    for (const Seen& s : seen) {
      if (s.t_s >= from && s.t_s < to && (s.health & bit) != 0) return true;
    }
    return false;
  };
  // (Before hil sends its first frame the sensor is stale, rightly; from then on it is not.)
  EXPECT_FALSE(any(1.5, 2.5, fw::kHealthSensorMalformed | fw::kHealthSensorStale));
  EXPECT_TRUE(any(3, 7, fw::kHealthSensorMalformed));
  EXPECT_FALSE(any(1.5, 7.5, fw::kHealthSensorStale));
  EXPECT_TRUE(any(8, 11, fw::kHealthSensorStale));
  EXPECT_FALSE(any(12, 13, fw::kHealthSensorMalformed | fw::kHealthSensorStale));
  EXPECT_FALSE(any(0, 13, fw::kHealthRebootedAfterFault));
  // It flew on throughout: the status that said the port was stale came from a later control step
  // than every status before the stall, and its steps kept counting at the control rate.
  std::uint64_t before_stall = 0, during_stall = 0;
  for (const Seen& s : seen) {
    if (s.t_s < 8) before_stall = std::max(before_stall, s.steps);
    if (s.t_s >= 8 && s.t_s < 11 && (s.health & fw::kHealthSensorStale) != 0)
      during_stall = std::max(during_stall, s.steps);
  }
  EXPECT_GT(during_stall, before_stall);
  EXPECT_GE(static_cast<double>(during_stall), 0.8 * kControlHz * 8);
  fs::remove_all(dir);
}

}  // namespace
