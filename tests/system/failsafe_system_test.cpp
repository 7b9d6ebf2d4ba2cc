// Faults injected into real processes (issue 13): three vehicles, each its own swarm-agent process,
// a ground station (swarm-gs heartbeat, the operator's console), a recorder; then the ground station
// is killed or stopped, a vehicle is stopped, a sensor fails or a gust pushes a vehicle out of its
// volume. Every test judges the recording: the vehicles' true positions over time and their modes,
// as telemetry and status carry them, never log text.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "scratch_dir.hpp"
#include "swarm/groundstation/commander.hpp"
#include "swarm/groundstation/swarm_view.hpp"
#include "swarm/idl/dds.hpp"
#include "swarm/stamp/stamps.hpp"
#include "system_test_support.hpp"

namespace {

using namespace swarm;
using namespace swarm::test;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

const std::string kBin = SWARM_BIN_DIR;

using Row = std::map<std::string, std::string>;

std::vector<Row> read_csv(const fs::path& file) {
  std::vector<Row> rows;
  std::ifstream in(file);
  std::string line;
  if (!std::getline(in, line)) return rows;
  std::vector<std::string> header;
  std::stringstream h(line);
  for (std::string cell; std::getline(h, cell, ',');) header.push_back(cell);
  while (std::getline(in, line)) {
    Row r;
    std::stringstream v(line);
    std::size_t i = 0;
    for (std::string cell; std::getline(v, cell, ',') && i < header.size(); ++i)
      r[header[i]] = cell;
    rows.push_back(r);
  }
  return rows;
}

// From a to b by w (0: a, 1: b): a value between two samples.
double between(double a, double b, double w) { return (1 - w) * a + w * b; }

double seconds(const Row& r, const char* stamp, std::uint64_t origin_ns) {
  return (std::stod(r.at(stamp)) - static_cast<double>(origin_ns)) * 1e-9;
}

// Three vehicles at (id, 0, 0) in processes of their own, in real time (the swarm clock is the
// wall clock), recorded from the start.
class FailsafeSwarm : public ::testing::Test {
 protected:
  void start(int slot, const std::map<int, std::vector<std::string>>& extra = {}) {
    domain_ = test_domain(slot);
    scratch_.emplace("failsafe_system_test_" + std::to_string(slot));
    dir_ = scratch_->path();
    const std::string d = std::to_string(domain_);
    const fs::path ready = dir_ / "ready";
    recorder_ = spawn_logged(
        {kBin + "/swarm-gs", "--domain", d, "record", (dir_ / "flight.mcap").string(), "--flush",
         "0.5", "--ready-file", ready.string(), "--ready-vehicles", "1,2,3"},
        (dir_ / "recorder.log").string());
    for (int id = 1; id <= 3; ++id) {
      std::vector<std::string> args = {kBin + "/swarm-agent", "run",         "--domain", d, "--id",
                                       std::to_string(id),    "--log-level", "warn"};
      std::vector<std::string> more = {"--start", std::to_string(id) + ",0,0"};
      if (const auto e = extra.find(id); e != extra.end()) {
        if (std::find(e->second.begin(), e->second.end(), "--start") != e->second.end())
          more.clear();
        more.insert(more.end(), e->second.begin(), e->second.end());
      }
      args.insert(args.end(), more.begin(), more.end());
      agents_[id] = spawn_logged(args, (dir_ / ("agent-" + std::to_string(id) + ".log")).string());
    }
    ground_station_ =
        spawn_logged({kBin + "/swarm-gs", "--domain", d, "heartbeat"}, (dir_ / "gs.log").string());
    participant_ = std::make_unique<idl::Participant>(domain_, "failsafe test view");
    view_ = std::make_unique<gs::SwarmView>(*participant_);
    ASSERT_TRUE(wait_for(15, [&] { return view_->with_status() == 3 && fs::exists(ready); }))
        << "the swarm and the recorder did not come up";
  }

  void TearDown() override {
    for (pid_t p : {ground_station_, recorder_}) {
      if (p > 0) ::kill(p, SIGCONT);
    }
    for (auto& [id, p] : agents_) ::kill(p, SIGCONT);
    for (auto& [id, p] : agents_) stop_process(p);
    stop_process(ground_station_);
    stop_process(recorder_);
  }

  // Polls the view until pred() holds or timeout_s passes; whether it held.
  bool wait_for(double timeout_s, const std::function<bool()>& pred) {
    return swarm::test::eventually(timeout_s, [&] {
      view_->poll();
      return pred();
    });
  }
  bool all_in(msg::FlightMode mode, const std::vector<int>& ids = {1, 2, 3}) {
    for (int id : ids) {
      const auto it = view_->vehicles().find(static_cast<std::uint16_t>(id));
      if (it == view_->vehicles().end() || !it->second.telemetry ||
          it->second.telemetry->mode() != mode)
        return false;
    }
    return true;
  }
  CommandResult gs(const std::string& args) {
    return run_command(kBin + "/swarm-gs --domain " + std::to_string(domain_) + " " + args, 60);
  }
  // Armed, up at 1 m and holding; then a plan that carries the group 6 m north at 0.3 m/s.
  void take_off_and_fly_north() {
    ASSERT_EQ(gs("arm").status, 0);
    ASSERT_EQ(gs("takeoff --altitude 1").status, 0);
    ASSERT_TRUE(wait_for(20, [&] { return all_in(msg::MODE_HOLD); })) << gs("status").out;
    // Two seconds in hold, as an operator would let them settle, before the plan: the estimators'
    // disturbance settles after the climb, and the formation's tracking is compared to 10 cm.
    // (The commands used to spend that long listening for "all"; they now stop once discovery has
    // settled.)
    std::this_thread::sleep_for(std::chrono::seconds(2));
    const CommandResult plan = gs("trajectory line --to 2,6,1 --speed 0.3 --lead 1 --no-wait");
    ASSERT_EQ(plan.status, 0) << plan.out;
    ASSERT_TRUE(wait_for(10, [&] { return all_in(msg::MODE_TRACKING); })) << gs("status").out;
  }
  // The recording so far, as CSV per topic and vehicle.
  void stop_recording() {
    std::this_thread::sleep_for(
        std::chrono::milliseconds(600));  // the status after the last change
    stop_process(recorder_);
    recorder_ = -1;
    const CommandResult e =
        run_command(kBin + "/swarm-gs export " + (dir_ / "flight.mcap").string() + " --csv " +
                    (dir_ / "csv").string());
    ASSERT_EQ(e.status, 0) << e.out;
  }
  std::vector<Row> rows(const std::string& topic, int id) {
    return read_csv(dir_ / "csv" / (topic + "_" + std::to_string(id) + ".csv"));
  }
  // When vehicle `id` first reported `mode` (telemetry) after `after_s`, in seconds since `origin`;
  // -1 if never.
  double first_mode(int id, const std::string& mode, std::uint64_t origin, double after_s = 0) {
    for (const Row& r : rows("telemetry", id)) {
      const double t = seconds(r, "sample_stamp_ns", origin);
      if (t >= after_s && r.at("mode") == mode) return t;
    }
    return -1;
  }
  // The true position of vehicle `id` at t (seconds since origin), between the samples on either
  // side; NaN outside them.
  std::array<double, 3> truth_at(int id, std::uint64_t origin, double t) {
    return truth_at(rows("sim_truth", id), origin, t);
  }
  // The same from a vehicle's sim_truth rows, read once by a caller that asks many times.
  static std::array<double, 3> truth_at(const std::vector<Row>& truth, std::uint64_t origin,
                                        double t) {
    auto position = [](const Row& r) {
      return std::array<double, 3>{std::stod(r.at("position_x_m")), std::stod(r.at("position_y_m")),
                                   std::stod(r.at("position_z_m"))};
    };
    for (std::size_t k = 1; k < truth.size(); ++k) {
      const double before = seconds(truth[k - 1], "sample_stamp_ns", origin);
      const double after = seconds(truth[k], "sample_stamp_ns", origin);
      if (after < t) continue;
      if (before > t) break;
      const double w = after > before ? (t - before) / (after - before) : 1.0;
      const auto p = position(truth[k - 1]), q = position(truth[k]);
      return {between(p[0], q[0], w), between(p[1], q[1], w), between(p[2], q[2], w)};
    }
    return {NAN, NAN, NAN};
  }
  Row last_status(int id) {
    const std::vector<Row> s = rows("status", id);
    return s.empty() ? Row{} : s.back();
  }

  int domain_ = 0;
  std::optional<ScratchDir> scratch_;
  fs::path dir_;
  std::map<int, pid_t> agents_;
  pid_t ground_station_ = -1;
  pid_t recorder_ = -1;
  std::unique_ptr<idl::Participant> participant_;
  std::unique_ptr<gs::SwarmView> view_;
};

TEST_F(FailsafeSwarm, TheGroundStationKilledTheVehiclesHoldThenLand) {
  idl::load_qos_profiles();
  start(71);
  take_off_and_fly_north();
  std::this_thread::sleep_for(std::chrono::seconds(3));
  const std::uint64_t killed = stamp::wall_clock_ns();
  ::kill(ground_station_, SIGKILL);
  ::waitpid(ground_station_, nullptr, 0);
  ground_station_ = -1;
  EXPECT_TRUE(wait_for(30, [&] { return all_in(msg::MODE_LANDED); })) << gs("status").out;
  stop_recording();
  for (int id = 1; id <= 3; ++id) {
    const double hold = first_mode(id, "hold", killed);
    const double landing = first_mode(id, "landing", killed);
    EXPECT_GT(hold, 0.8) << id;  // not before the link hold time
    EXPECT_LT(hold, 1.2) << id;
    EXPECT_GT(landing, 5.8) << id;
    EXPECT_LT(landing, 7.0) << id;
    // Held where it was: the plan (still 4 m to go) was dropped.
    const auto at_hold = truth_at(id, killed, hold);
    const auto later = truth_at(id, killed, landing);
    EXPECT_LT(std::hypot(later[0] - at_hold[0], later[1] - at_hold[1]), 0.3) << id;
    EXPECT_LT(later[1], 3.0) << id;
    const Row s = last_status(id);
    EXPECT_EQ(s.at("mode"), "landed");
    EXPECT_EQ(s.at("failsafe_cause"), "link_lost");
    EXPECT_EQ(s.at("failsafe_action"), "land");
  }
}

TEST_F(FailsafeSwarm,
       AGroundStationStoppedForThreeSecondsFindsItsVehiclesHoldingAndCommandsThemAgain) {
  idl::load_qos_profiles();
  start(72);
  take_off_and_fly_north();
  std::this_thread::sleep_for(std::chrono::seconds(2));
  const std::uint64_t stopped = stamp::wall_clock_ns();
  ::kill(ground_station_, SIGSTOP);
  std::this_thread::sleep_for(std::chrono::seconds(3));
  ::kill(ground_station_, SIGCONT);
  std::this_thread::sleep_for(std::chrono::seconds(4));  // past link_land_s had it stayed away
  view_->poll();
  EXPECT_TRUE(all_in(msg::MODE_HOLD)) << gs("status").out;
  const CommandResult land = gs("land");
  EXPECT_EQ(land.status, 0) << land.out;
  EXPECT_TRUE(wait_for(20, [&] { return all_in(msg::MODE_LANDED); })) << gs("status").out;
  stop_recording();
  for (int id = 1; id <= 3; ++id) {
    const double hold = first_mode(id, "hold", stopped);
    EXPECT_GT(hold, 0.8) << id;
    EXPECT_LT(hold, 1.2) << id;
    // Nothing else until the operator's landing, 7 s after the stop: no tracking resumed, no
    // failsafe landing.
    const double next = first_mode(id, "tracking", stopped, hold);
    EXPECT_EQ(next, -1) << id;
    EXPECT_GT(first_mode(id, "landing", stopped), 7.0) << id;
    EXPECT_EQ(last_status(id).at("failsafe_cause"), "none")
        << "the operator's command ended the failsafe's say";
  }
}

TEST_F(FailsafeSwarm, AVehicleStoppedForFiveSecondsIsLostThenHoldsWhileTheOthersFlyOn) {
  idl::load_qos_profiles();
  start(73);
  take_off_and_fly_north();
  std::this_thread::sleep_for(std::chrono::seconds(2));
  const std::uint64_t stopped = stamp::wall_clock_ns();
  ::kill(agents_[2], SIGSTOP);
  const auto t0 = Clock::now();
  EXPECT_TRUE(
      wait_for(3, [&] { return view_->vehicles().at(2).state() == gs::VehicleState::kLost; }));
  const double lost_after = std::chrono::duration<double>(Clock::now() - t0).count();
  EXPECT_LT(lost_after, 1.5);
  std::this_thread::sleep_for(
      std::chrono::milliseconds(static_cast<long>((5.0 - lost_after) * 1000)));
  ::kill(agents_[2], SIGCONT);
  std::this_thread::sleep_for(std::chrono::seconds(4));
  stop_recording();
  // Vehicle 2 caught up the five seconds without hearing anyone (its telemetry shows only where
  // it ended): it held a second in, said why, and did not resume its plan.
  const Row s2 = last_status(2);
  EXPECT_EQ(s2.at("mode"), "hold");
  EXPECT_EQ(s2.at("failsafe_cause"), "link_lost");
  EXPECT_EQ(s2.at("failsafe_action"), "hold");
  EXPECT_EQ(first_mode(2, "tracking", stopped, 5.0), -1);
  const auto at_stop = truth_at(2, stopped, 0);
  const auto end = truth_at(2, stopped, 8.5);
  EXPECT_LT(end[1] - at_stop[1], 0.6)
      << "held near where it was, not where its plan had gone (2.6 m on)";
  // The others flew on in formation: the true offset between them changed as planned, within
  // 10 cm. Each positions itself by its own optical flow, whose drift since take-off (a few cm
  // each, independent) is in the true offset already at the stop: the offset's error is measured
  // from what it was at the first sample compared.
  for (int id : {1, 3}) EXPECT_EQ(first_mode(id, "hold", stopped), -1) << id;
  std::vector<Row> third = rows("telemetry", 3);
  const std::vector<Row> truth_1 = rows("sim_truth", 1), truth_3 = rows("sim_truth", 3);
  std::size_t k = 0;
  int compared = 0;
  std::optional<std::array<double, 2>> at_first;
  for (const Row& r : rows("telemetry", 1)) {
    const double t = seconds(r, "sample_stamp_ns", stopped);
    if (t < 0 || t > 8.5 || r.at("mode") != "tracking") continue;
    while (k < third.size() && seconds(third[k], "sample_stamp_ns", stopped) < t) ++k;
    if (k == 0 || k == third.size() || third[k].at("mode") != "tracking" ||
        third[k - 1].at("mode") != "tracking")
      continue;
    // Vehicle 3's reference at vehicle 1's sample time, between its samples on either side: its
    // next sample alone is up to a telemetry period later, which a moving reference turns into
    // centimetres of "formation error" that is only the comparison's.
    const double before = seconds(third[k - 1], "sample_stamp_ns", stopped);
    const double after = seconds(third[k], "sample_stamp_ns", stopped);
    const double w = after > before ? (t - before) / (after - before) : 1.0;
    auto reference_of_3 = [&](const char* key) {
      return between(std::stod(third[k - 1].at(key)), std::stod(third[k].at(key)), w);
    };
    const auto a = truth_at(truth_1, stopped, t), b = truth_at(truth_3, stopped, t);
    const double planned_x = reference_of_3("reference_x_m") - std::stod(r.at("reference_x_m"));
    const double planned_y = reference_of_3("reference_y_m") - std::stod(r.at("reference_y_m"));
    const std::array<double, 2> error = {b[0] - a[0] - planned_x, b[1] - a[1] - planned_y};
    if (std::isnan(error[0]) || std::isnan(error[1])) continue;
    if (!at_first) at_first = error;
    EXPECT_LT(std::hypot(error[0] - (*at_first)[0], error[1] - (*at_first)[1]), 0.1)
        << "at " << t << ", the offset's error there (" << error[0] << ", " << error[1]
        << ") m, at the first sample (" << (*at_first)[0] << ", " << (*at_first)[1] << ") m";
    ++compared;
  }
  EXPECT_GT(compared, 50);
}

TEST_F(FailsafeSwarm, AVehicleWhoseFlowStopsHoldsThenLandsAlone) {
  idl::load_qos_profiles();
  // Vehicle 3's optical flow stops 12 s into its flight, for good.
  start(74, {{3, {"--inject", "flow@12"}}});
  ASSERT_EQ(gs("arm").status, 0);
  ASSERT_EQ(gs("takeoff --altitude 1").status, 0);
  EXPECT_TRUE(wait_for(40, [&] { return all_in(msg::MODE_LANDED, {3}); })) << gs("status").out;
  view_->poll();
  EXPECT_TRUE(all_in(msg::MODE_HOLD, {1, 2})) << gs("status").out;
  stop_recording();
  const Row s = last_status(3);
  EXPECT_EQ(s.at("mode"), "landed");
  EXPECT_EQ(s.at("failsafe_cause"), "flow_lost");
  // Held on prediction, then landed: never far from where it took off (dead reckoning on the
  // model alone for 3 s and the landing).
  const std::vector<Row> truth = rows("sim_truth", 3);
  ASSERT_FALSE(truth.empty());
  for (const Row& r : truth) {
    EXPECT_LT(std::hypot(std::stod(r.at("position_x_m")) - 3, std::stod(r.at("position_y_m"))),
              1.0);
  }
  EXPECT_EQ(last_status(1).at("failsafe_cause"), "none");
}

TEST_F(FailsafeSwarm, AGustThatPushesAVehicleOutOfItsVolumeEndsWithItHoldingInside) {
  idl::load_qos_profiles();
  // Vehicle 1 starts 0.3 m inside the volume's west wall (x = -20) and a gust pushes it out.
  start(75, {{1, {"--start", "-19.7,0,0", "--inject", "gust@10+1.5:-0.7,0,0"}}});
  ASSERT_EQ(gs("arm").status, 0);
  ASSERT_EQ(gs("takeoff --altitude 1 --agents 1").status, 0);
  std::this_thread::sleep_for(std::chrono::seconds(16));
  stop_recording();
  double westmost = 0;
  for (const Row& r : rows("sim_truth", 1))
    westmost = std::min(westmost, std::stod(r.at("position_x_m")));
  EXPECT_LT(westmost, -20.1) << "the gust pushed it out";
  const Row s = last_status(1);
  EXPECT_EQ(s.at("mode"), "hold");
  EXPECT_EQ(s.at("failsafe_cause"), "outside_volume");
  const std::vector<Row> t = rows("telemetry", 1);
  ASSERT_FALSE(t.empty());
  EXPECT_NEAR(std::stod(t.back().at("reference_x_m")), -19.9, 0.02)
      << "held a margin inside the wall";
  const std::vector<Row> truth = rows("sim_truth", 1);
  EXPECT_NEAR(std::stod(truth.back().at("position_x_m")), -19.9, 0.15);
}

}  // namespace

namespace {

// Three radio vehicles behind the emulated XBee network and the bridge; the bridge killed under
// them: they no longer hear the ground station's heartbeat (the bridge relays it), hold, then land;
// a restarted bridge (a new session) reaches them again and a hold stops their landing.
// Kills the bridge (or the radio emulator) under three flying radio vehicles and restarts it
// `down_ms` later. Long enough (6.3 s), the vehicles are landing for the lost link by then; short
// (1.5 s), they hold and stay holding once the bridge is back (its heartbeat resumes as soon as it
// hears them fly, not at their next status, 5 s apart).
void cut_the_radio_link(int slot, bool emulator, int down_ms = 6300) {
  const bool long_outage = down_ms > 6000;
  using namespace swarm;
  using namespace swarm::test;
  idl::load_qos_profiles();
  const int domain = test_domain(slot);
  const ScratchDir scratch("failsafe_system_test_radio_" + std::to_string(slot));
  const fs::path dir = scratch.path();
  const std::string d = std::to_string(domain);
  const auto emulator_start = [&] { return start_radio_sim(dir, 3); };
  pid_t sim = emulator_start();
  ASSERT_TRUE(fs::exists(dir / "radio" / "vehicle-3"));
  const auto bridge = [&] {
    return spawn_logged(
        {kBin + "/swarm-bridge", "--port", (dir / "radio" / "coordinator").string(), "--domain", d,
         "--vehicles", "1-3", "--session-file", (dir / "session").string()},
        (dir / "bridge.log").string());
  };
  pid_t bridge_pid = bridge();
  // A status a second instead of every 5 s, so that the restarted bridge hears the landing soon.
  {
    std::ifstream in(std::string(SWARM_SOURCE_DIR) + "/configs/vehicles/tricopter-2015.yaml");
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const std::string from = "status_interval_s: 5 ",
                      to = long_outage ? "status_interval_s: 1 " : from;
    ASSERT_NE(text.find(from), std::string::npos);
    text.replace(text.find(from), from.size(), to);
    std::ofstream(dir / "vehicle.yaml") << text;
  }
  std::vector<pid_t> agents;
  for (int id = 1; id <= 3; ++id) {
    agents.push_back(spawn_logged(
        {kBin + "/swarm-agent", "run", "--id", std::to_string(id), "--link",
         "xbee:" + (dir / "radio" / ("vehicle-" + std::to_string(id))).string(), "--start",
         std::to_string(id) + ",0,0", "--vehicle", (dir / "vehicle.yaml").string()},
        (dir / ("agent-" + std::to_string(id) + ".log")).string()));
  }
  {
    idl::Participant participant(domain, "radio failsafe test");
    gs::SwarmView view(participant);
    gs::Commander commander(participant);  // the ground station, and its heartbeat
    const auto wait_for = [&](double s, const std::function<bool()>& pred) {
      return swarm::test::eventually(s, [&] {
        view.poll();
        return pred();
      });
    };
    const auto all = [&](const std::function<bool(const gs::VehicleView&)>& f) {
      if (view.vehicles().size() < 3) return false;
      for (const auto& [id, v] : view.vehicles()) {
        if (!f(v)) return false;
      }
      return true;
    };
    const auto mode_is = [](msg::FlightMode m) {
      return [m](const gs::VehicleView& v) { return v.status && v.status->mode() == m; };
    };
    const std::vector<std::uint16_t> ids = {1, 2, 3};
    const auto accepted = [](const std::vector<gs::CommandOutcome>& out) {
      int n = 0;
      for (const auto& o : out) n += o.result == gs::CommandOutcome::Result::kAccepted;
      return n;
    };
    ASSERT_TRUE(wait_for(15, [&] { return view.with_status() == 3; }))
        << "the radio vehicles were not heard";
    ASSERT_EQ(accepted(commander.send(ids, msg::CMD_ARM, 0, std::chrono::seconds(10))), 3);
    // High enough that the landing lasts (7.7 s from 2 m) while the bridge restarts and is heard.
    ASSERT_EQ(accepted(commander.send(ids, msg::CMD_TAKEOFF, 2.0f, std::chrono::seconds(10))), 3);
    ASSERT_TRUE(wait_for(20, [&] { return all(mode_is(msg::MODE_HOLD)); }));

    pid_t& cut = emulator ? sim : bridge_pid;
    ::kill(cut, SIGKILL);
    ::waitpid(cut, nullptr, 0);
    // Past the hold (1 s) and into the landing (6 s): then it is back (a bridge in a new session;
    // the emulator's devices reopened by the bridge and the vehicles).
    std::this_thread::sleep_for(std::chrono::milliseconds(down_ms));
    cut = emulator ? emulator_start() : bridge();
    if (!long_outage) {
      std::this_thread::sleep_for(std::chrono::seconds(8));  // past link_land_s, had it stayed away
      EXPECT_TRUE(wait_for(6,
                           [&] {
                             return all([](const gs::VehicleView& v) {
                               return v.status && v.status->mode() == msg::MODE_HOLD &&
                                      v.status->failsafe_cause() == msg::FAILSAFE_LINK_LOST &&
                                      v.status->failsafe_action() == msg::FAILSAFE_ACTION_HOLD;
                             });
                           }))
          << "not holding for the short outage: " << [&] {
               std::string out;
               for (const auto& [id, v] : view.vehicles())
                 out += std::to_string(id) + ": " + v.mode_name() + " " + v.failsafe_text() + "; ";
               return out;
             }();
    } else {
      EXPECT_TRUE(wait_for(10,
                           [&] {
                             return all([](const gs::VehicleView& v) {
                               return v.status &&
                                      v.status->failsafe_cause() == msg::FAILSAFE_LINK_LOST &&
                                      v.status->failsafe_action() == msg::FAILSAFE_ACTION_LAND &&
                                      v.status->mode() == msg::MODE_LANDING;
                             });
                           }))
          << "the vehicles did not say they were landing for the lost link: " << [&] {
               std::string out;
               for (const auto& [id, v] : view.vehicles()) {
                 out += std::to_string(id) + ": " + v.mode_name() + " " + v.failsafe_text() + "; ";
               }
               return out;
             }();
      EXPECT_EQ(accepted(commander.send(ids, msg::CMD_HOLD, 0, std::chrono::seconds(10))), 3);
      EXPECT_TRUE(wait_for(5,
                           [&] {
                             return all([](const gs::VehicleView& v) {
                               return v.status && v.status->mode() == msg::MODE_HOLD &&
                                      v.status->failsafe_cause() == msg::FAILSAFE_NONE &&
                                      v.telemetry && v.telemetry->position_m().z() > 0.3f &&
                                      v.telemetry->position_m().z() < 1.9f;
                             });
                           }))
          << "held again in the air: " <<
          [&] {
            std::string out;
            for (const auto& [id, v] : view.vehicles()) {
              out += std::to_string(id) + ": " + v.mode_name() + " " + v.failsafe_text() + " z " +
                     (v.telemetry ? std::to_string(v.telemetry->position_m().z()) : "-") + "; ";
            }
            return out;
          }();
    }
  }
  for (pid_t p : agents) stop_process(p);
  stop_process(bridge_pid);
  stop_process(sim);
}

// The bridge relays the ground station's heartbeat: without it the radio vehicles hold, then land.
TEST(RadioFailsafe, TheBridgeKilledTheRadioVehiclesHoldThenLandAndARestartedBridgeHoldsThemAgain) {
  cut_the_radio_link(76, false);
}

TEST(RadioFailsafe, TheRadioGoneTheVehiclesHoldThenLandAndTheRadioBackHoldsThemAgain) {
  cut_the_radio_link(77, true);
}

TEST(RadioFailsafe, ABridgeBackWithinASecondAndAHalfKeepsItsVehiclesHolding) {
  cut_the_radio_link(78, false, 1500);
}

}  // namespace
