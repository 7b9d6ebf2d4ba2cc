// Plans over the radio when the vehicle no longer holds them, with real processes (radio emulator,
// bridge, an agent speaking XBee frames): a vehicle that restarted between the load of a plan and
// its start answers the start "plan unknown", and the bridge sends the plan again with the start in
// its chunks, so the start is accepted and flown as if nothing had happened. The vehicle's answers
// carry its own time, so the ground station knows when it answered, one way. A vehicle that says it
// no longer has its answer to a plan gets the plan again (this test plays that vehicle).
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <thread>

#include "radio_endpoint.hpp"
#include "scratch_dir.hpp"
#include "swarm/config/radios_config.hpp"
#include "swarm/groundstation/commander.hpp"
#include "swarm/groundstation/swarm_view.hpp"
#include "swarm/stamp/stamps.hpp"
#include "system_test_support.hpp"

namespace {

namespace fs = std::filesystem;
using namespace swarm;
using clock_type = std::chrono::steady_clock;

class RadioPlan : public ::testing::Test {
 protected:
  // The emulator with one vehicle's module and the bridge, on the test's own domain.
  void start_radio(int slot) {
    domain_ = test::test_domain(slot);
    scratch_.emplace("radio_plan_test");
    dir_ = scratch_->path();
    sim_ = test::start_radio_sim(dir_);
    ASSERT_TRUE(fs::exists(dir_ / "radio" / "coordinator"))
        << swarm::test::read_file(dir_ / "radio-sim.log");
    // One swarm clock for the bridge and every life of the vehicle, as a launch gives them.
    bridge_ = test::spawn_logged(
        {bin_ + "/swarm-bridge", "--port", (dir_ / "radio" / "coordinator").string(), "--domain",
         std::to_string(domain_), "--epoch-ns", std::to_string(epoch_ns_)},
        dir_ / "bridge.log");
  }

  void TearDown() override {
    for (pid_t p : {agent_, bridge_, sim_}) {
      if (p > 0) test::stop_process(p);
    }
    if (HasFailure()) {
      for (const char* f : {"bridge.log", "agent-1.log", "agent-2.log"})
        std::printf("---- %s\n%s\n", f, swarm::test::read_file(dir_ / f).c_str());
    }
  }

  void start_agent(const std::string& log) {
    agent_ = test::spawn_logged(
        {bin_ + "/swarm-agent", "run", "--id", "1", "--epoch-ns", std::to_string(epoch_ns_),
         "--link", "xbee:" + (dir_ / "radio" / "vehicle-1").string()},
        dir_ / log);
  }

  // Polls the view until `done` holds or timeout_s passes.
  template <class Pred>
  bool until(gs::SwarmView& view, double timeout_s, Pred done) {
    const auto end = clock_type::now() + std::chrono::duration<double>(timeout_s);
    while (clock_type::now() < end) {
      view.poll();
      if (done()) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return false;
  }

  // Arms and takes off; returns once the vehicle holds in the air.
  void take_off(gs::Commander& commander, gs::SwarmView& view) {
    for (msg::CommandKind k : {msg::CMD_ARM, msg::CMD_TAKEOFF}) {
      const auto out = commander.send({1}, k, 1.0f, std::chrono::seconds(10));
      ASSERT_EQ(out.size(), 1u);
      ASSERT_EQ(out[0].result, gs::CommandOutcome::Result::kAccepted) << out[0].reason;
    }
    // By the status, which goes out on news: the telemetry in the view may still be a restarted
    // vehicle's last before the restart (the budget lets telemetry out slowly).
    ASSERT_TRUE(until(view, 30, [&] {
      const auto it = view.vehicles().find(1);
      return it != view.vehicles().end() && it->second.status &&
             it->second.status->mode() == msg::MODE_HOLD && it->second.telemetry;
    }));
  }

  std::string bin_ = SWARM_BIN_DIR;
  std::optional<test::ScratchDir> scratch_;
  fs::path dir_;
  int domain_ = 0;
  std::uint64_t epoch_ns_ = stamp::wall_clock_ns();
  pid_t sim_ = -1, bridge_ = -1, agent_ = -1;
};

TEST_F(RadioPlan, AVehicleThatRestartedGetsThePlanAgainWithItsStart) {
  ASSERT_NO_FATAL_FAILURE(start_radio(63));
  start_agent("agent-1.log");
  idl::load_qos_profiles();
  idl::Participant participant(domain_, "radio plan test");
  gs::SwarmView view(participant);
  gs::Commander commander(participant);
  auto* plans =
      participant.writer(participant.topic<msg::TrajectoryPubSubType>(idl::kTrajectoryTopic),
                         "trajectory_writer", nullptr, {idl::kEveryVehicle});
  auto* acks = participant.reader(
      participant.topic<msg::CommandAckPubSubType>(idl::kCommandAckTopic), "command_reader");
  ASSERT_TRUE(until(view, 20, [&] { return view.with_status() == 1; }))
      << "the radio vehicle was not heard";
  ASSERT_NO_FATAL_FAILURE(take_off(commander, view));
  const msg::Vec3 here = view.vehicles().at(1).telemetry->position_m();

  // A short plan of 12 points (three chunks) from where the vehicle holds, 30 cm along x.
  msg::Trajectory t;
  t.vehicle_id(1);
  t.issuer(0xA11CE);
  t.sequence_number(7);
  std::vector<msg::TrajectoryPoint> points;
  for (int i = 0; i < 12; ++i) {
    msg::TrajectoryPoint p;
    p.t_s(0.5f * static_cast<float>(i));
    msg::Vec3 at = here;
    at.x(here.x() + 0.3f * static_cast<float>(i) / 11.0f);
    p.position_m(at);
    points.push_back(p);
  }
  t.points(points);
  // The answer to a sample: the ack of its issuer and sequence with its start stamp.
  const auto answer = [&](std::uint64_t start_ns, double timeout_s) {
    std::optional<msg::CommandAck> got;
    until(view, timeout_s, [&] {
      msg::CommandAck a;
      while (idl::take_next(acks, a)) {
        if (a.vehicle_id() == 1 && a.issuer() == t.issuer() &&
            a.sequence_number() == t.sequence_number() && a.trajectory_start_ns() == start_ns) {
          got = a;
        }
      }
      return got.has_value();
    });
    return got;
  };
  const std::uint64_t load_sent_ns = stamp::wall_clock_ns();
  plans->write(&t);
  const auto loaded = answer(0, 15);
  ASSERT_TRUE(loaded) << "the load was not answered";
  ASSERT_TRUE(loaded->accepted()) << loaded->reason();
  // Stamped with the vehicle's own time, between the send and the answer's return here (less a
  // vehicle a little behind the clock on a loaded machine: its stamp is its last control step's).
  EXPECT_GT(loaded->answer_stamp_ns(), load_sent_ns - 100'000'000ull);
  EXPECT_LT(loaded->answer_stamp_ns(), stamp::wall_clock_ns());

  // The vehicle restarts: it forgets the plan (and is on the ground again).
  test::stop_process(agent_);
  start_agent("agent-2.log");
  ASSERT_TRUE(until(view, 20, [&] {
    const auto it = view.vehicles().find(1);
    return it != view.vehicles().end() && it->second.status &&
           it->second.status->mode() == msg::MODE_DISARMED;
  }));
  ASSERT_NO_FATAL_FAILURE(take_off(commander, view));

  // The start: the bridge sends it as a start, the vehicle says it does not hold the plan, and the
  // bridge sends the plan again with the start in its chunks.
  const std::uint64_t start_ns = stamp::wall_clock_ns() + 4'000'000'000ull;
  t.start_stamp_ns(start_ns);
  plans->write(&t);
  const auto started = answer(start_ns, 15);
  ASSERT_TRUE(started) << "the start was not answered";
  EXPECT_TRUE(started->accepted()) << started->reason();
  EXPECT_LT(started->answer_stamp_ns(), start_ns);
  // And it flies it: the vehicle reports that plan begun at that step.
  EXPECT_TRUE(until(view, 15, [&] {
    const auto& s = view.vehicles().at(1).status;
    return s && s->trajectory_issuer() == t.issuer() &&
           s->trajectory_sequence() == t.sequence_number() && s->trajectory_started_ns() != 0;
  }));
  const auto& s = *view.vehicles().at(1).status;
  EXPECT_NEAR(static_cast<double>(s.trajectory_started_ns()), static_cast<double>(start_ns),
              0.02e9);
}

TEST_F(RadioPlan, APlanWhoseAnswerTheVehicleLostIsSentAgain) {
  ASSERT_NO_FATAL_FAILURE(start_radio(64));
  const config::RadiosConfig radios =
      config::load_radios(std::string(SWARM_SOURCE_DIR) + "/configs/radios.yaml");
  const config::RadioEntry& me = *radios.find(1);
  fw::MacKey key;
  std::memcpy(key.bytes, me.key.data(), sizeof key.bytes);
  test::RadioEndpoint vehicle((dir_ / "radio" / "vehicle-1").string());
  idl::load_qos_profiles();
  idl::Participant participant(domain_, "radio plan test");
  auto* plans =
      participant.writer(participant.topic<msg::TrajectoryPubSubType>(idl::kTrajectoryTopic),
                         "trajectory_writer", nullptr, {idl::kEveryVehicle});
  auto* acks = participant.reader(
      participant.topic<msg::CommandAckPubSubType>(idl::kCommandAckTopic), "command_reader");
  msg::Trajectory t;
  t.vehicle_id(1);
  t.issuer(0xB0B);
  t.sequence_number(3);
  std::vector<msg::TrajectoryPoint> points(7);
  for (std::size_t i = 0; i < points.size(); ++i) points[i].t_s(static_cast<float>(i));
  t.points(points);
  plans->write(&t);  // two chunks: 5 points and 2

  // The vehicle's side: the first time round, chunk 0 is stored and the answer to the completing
  // chunk is "lost"; the plan must come again, whole, under new sequences, and is then loaded.
  std::vector<std::uint32_t> sequences;
  std::vector<int> indices;
  for (int round = 0; round < 2; ++round) {
    for (int part = 0; part < 2; ++part) {
      fw::ReliableFrame f;
      fw::TrajectoryChunkBody chunk;
      const auto rx = vehicle.receive(8000, [&](const fw::XbeeReceivePacket& r) {
        return fw::decode_reliable(r.rf_data, r.rf_length, f) == fw::PacketError::kOk &&
               f.type == fw::RadioPacketType::kTrajectoryChunk &&
               std::find(sequences.begin(), sequences.end(), f.link.sequence) == sequences.end() &&
               fw::verify_tag(key, fw::MacDomain::kCommand, 1, f.link.session, f.link.sequence,
                              f.mac.data, f.mac.length, f.link.tag) &&
               fw::decode_body(f.body, f.body_length, chunk) == fw::PacketError::kOk;
      });
      ASSERT_TRUE(rx) << "round " << round << ": chunk " << part << " did not come";
      sequences.push_back(f.link.sequence);
      indices.push_back(chunk.chunk_index);
      EXPECT_EQ(chunk.chunk_count, 2);
      fw::AckBody body;
      const bool completes = part == 1;
      body.accepted = !completes || round == 1;
      body.reason = !completes
                        ? fw::AckReason::kChunkStored
                        : (round == 0 ? fw::AckReason::kAnswerLost : fw::AckReason::kPlanLoaded);
      std::snprintf(body.text, sizeof body.text, "%s", completes && round == 1 ? "loaded" : "");
      std::uint8_t b[fw::kMaxReliableBodyBytes];
      const std::size_t n = fw::encode_body(body, b, sizeof b);
      vehicle.send(0, test::signed_packet(fw::RadioPacketType::kCommandAck,
                                          {1, f.link.session, f.link.sequence, {}}, b, n, key,
                                          fw::MacDomain::kAck));
    }
  }
  EXPECT_EQ(indices, (std::vector<int>{0, 1, 0, 1}));

  // On DDS: the load answered once, as loaded (not as lost, nor refused).
  std::vector<msg::CommandAck> answers;
  const auto end = clock_type::now() + std::chrono::seconds(5);
  while (clock_type::now() < end && answers.empty()) {
    msg::CommandAck a;
    while (idl::take_next(acks, a)) {
      if (a.issuer() == t.issuer() && a.sequence_number() == t.sequence_number())
        answers.push_back(a);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  for (msg::CommandAck a; idl::take_next(acks, a);) {
    if (a.issuer() == t.issuer() && a.sequence_number() == t.sequence_number())
      answers.push_back(a);
  }
  ASSERT_EQ(answers.size(), 1u);
  EXPECT_TRUE(answers[0].accepted()) << answers[0].reason();
  EXPECT_EQ(answers[0].reason(), "loaded");
}

}  // namespace
