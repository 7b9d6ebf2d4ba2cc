// swarm-gs launch: starts a scenario's simulated vehicles, waits until all are discovered, flies the
// mission, shows the swarm live and stops every child cleanly at the end, on Ctrl-C or on SIGTERM.
#include <fmt/format.h>
#include <signal.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <atomic>
#include <cctype>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <set>
#include <string_view>
#include <thread>

#include "cli.hpp"
#include "swarm/groundstation/agent_processes.hpp"
#include "swarm/groundstation/commander.hpp"
#include "swarm/groundstation/credentials.hpp"
#include "swarm/groundstation/mission.hpp"
#include "swarm/groundstation/scenario.hpp"
#include "swarm/firmware/provisioning.hpp"
#include "swarm/config/config_reader.hpp"
#include "swarm/config/radios_config.hpp"
#include "swarm/config/ids.hpp"
#include "swarm/config/config_dir.hpp"

namespace swarm::gs::cli {

namespace {

// A vehicle LOST this long (wall clock) is hung or gone, not just late: the launch has failed.
constexpr double kLostFailure_s = 3.0;

// The scenario name as part of a folder name: nothing that could leave the log folder.
std::string file_name_part(const std::string& name) {
  std::string out;
  for (char ch : name) out += std::isalnum(static_cast<unsigned char>(ch)) || ch == '-' || ch == '_' ? ch : '_';
  return out.empty() ? "scenario" : out;
}

struct Options {
  std::string scenario;
  double duration_s = -1;  // -1: the scenario's
  double speed = -1;
  std::string agent_bin;
  std::string log_dir;
  double refresh_s = 0.5;
  double grace_s = 5;
  std::string record;  // overrides the scenario's record:
  bool no_land = false;  // stop the vehicles' processes without landing those in the air
};

// swarm-agent beside the running swarm-gs (both land in build/bin).
std::string default_agent_bin() { return swarm::cli::sibling_program("swarm-agent"); }

// A program on PATH, by its full path ("" if there is none).
std::string on_path(const std::string& name) {
  const char* path = std::getenv("PATH");
  std::string dirs = path ? path : "/usr/bin:/bin";
  for (std::size_t at = 0; at <= dirs.size();) {
    const std::size_t end = std::min(dirs.find(':', at), dirs.size());
    const std::filesystem::path candidate = std::filesystem::path(dirs.substr(at, end - at)) / name;
    if (::access(candidate.c_str(), X_OK) == 0) return candidate.string();
    at = end + 1;
  }
  return "";
}

// The MCU image of the mcu build beside this program's build (build/bin -> build-mcu/bin).
std::string default_firmware_image() {
  const std::filesystem::path self = swarm::cli::executable();
  if (self.empty()) return "build-mcu/bin/swarm-fw.elf";
  return (self.parent_path().parent_path().parent_path() / "build-mcu" / "bin" / "swarm-fw.elf").string();
}

// Writes the vehicle's provisioning record (radio id and key, API mode, its start) where QEMU loads it
// into the image's flash. Throws std::runtime_error naming what is wrong.
void write_provisioning(const std::string& path, const ScenarioVehicle& v, const RadioSpec& radio) {
  const std::uint16_t id = v.id;
  const std::string radios_path = radio.radios.empty() ? config::config_dir() + "/radios.yaml" : radio.radios;
  const config::RadiosConfig radios = config::load_radios(radios_path);
  const config::RadioEntry* entry = radios.find(id);
  if (!entry) throw std::runtime_error(fmt::format("{} has no radio for vehicle {}", radios_path, id));
  fw::Provisioning p;
  p.vehicle_id = id;
  p.api_mode = radio.api_mode == 1 ? fw::XbeeApiMode::kUnescaped : fw::XbeeApiMode::kEscaped;
  std::memcpy(p.key.bytes, entry->key.data(), sizeof p.key.bytes);
  for (int a = 0; a < 3; ++a) p.start_m[a] = static_cast<fw::Real>(v.start_m[a]);
  std::uint8_t record[fw::kProvisioningBytes];
  const std::size_t n = fw::encode(p, record, sizeof record);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(record), static_cast<std::streamsize>(n));
  if (n == 0 || !out.flush()) throw std::runtime_error("cannot write the provisioning record " + path);
}

// The pty QEMU made for its first serial port, from what it printed into its log: "char device
// redirected to /dev/pts/N (label serial0)"; "" if it has not printed it (yet).
std::string qemu_pty(const std::string& log) {
  std::ifstream in(log);
  const std::string text{std::istreambuf_iterator<char>(in), {}};
  const std::size_t at = text.find("redirected to /dev/pts/");
  if (at == std::string::npos) return "";
  const std::size_t from = at + std::string("redirected to ").size();
  const std::size_t end = text.find(' ', from);
  return end == std::string::npos ? "" : text.substr(from, end - from);
}

// What the launch tells its user: as log lines when the output is not a terminal; on a terminal
// the latest of them are drawn under the live table instead, so they do not tear it.
class Events {
 public:
  explicit Events(bool tty) : tty_(tty) {}
  void info(const std::string& s) { add(spdlog::level::info, s); }
  void warn(const std::string& s) { add(spdlog::level::warn, s); }
  void error(const std::string& s) { add(spdlog::level::err, s); }
  std::string recent() const {
    std::string out;
    for (const std::string& l : recent_) out += l + '\n';
    return out;
  }

 private:
  void add(spdlog::level::level_enum level, const std::string& s) {
    if (!tty_) {
      spdlog::log(level, "{}", s);
      return;
    }
    recent_.push_back(fmt::format("{:<5} {}", level == spdlog::level::info ? "" : spdlog::level::to_string_view(level), s));
    if (recent_.size() > 12) recent_.erase(recent_.begin());
  }
  bool tty_;
  std::vector<std::string> recent_;
};

class Launch {
 public:
  Launch(const Options& o, const Scenario& s, int domain)
      : o_(o), s_(s), domain_(domain), tty_(::isatty(STDOUT_FILENO)), events_(tty_) {}

  int run();

 private:
  std::vector<std::string> agent_argv(const std::vector<const ScenarioVehicle*>& vs) const;
  void spawn_all();
  void spawn_radio();
  void spawn_mcu(const ScenarioVehicle& v);
  // A secured launch (the scenario's secure:, or --secure ROOT/gs): every identity it will hand out
  // found and checked before anything starts, and the launch's own set. False (logged) if not.
  bool secure_identities();
  // The shared clock: the wall clock is read once (at the epoch), then the steady clock runs it,
  // so a step of the system clock moves no deadline.
  double sim_now() const {
    return std::chrono::duration<double>(clock_type::now() - started_).count() * speed_;
  }
  void watch_children();
  void watch_vehicles();
  // Lands the vehicles still in the air before their processes are stopped (a process stopped in
  // the air drops its vehicle); skipped by --no-land or a signal after signals_seen.
  void land_the_flying(int signals_seen);
  // The live view; once the children are stopped it shows the swarm as it was before.
  void draw(bool force);
  void fail(const std::string& why) {
    failures_.push_back(why);
    events_.error(why);
  }

  const Options& o_;
  const Scenario& s_;
  int domain_;
  bool tty_;
  Events events_;
  double speed_ = 1;
  double duration_s_ = 0;
  std::string agent_bin_;
  std::string qemu_bin_;        // firmware: qemu
  std::string firmware_image_;
  std::string log_dir_;
  std::int64_t epoch_ns_ = 0;
  std::optional<Credentials> credentials_;  // a secured launch's identities
  AgentProcesses procs_;
  AgentProcesses recorder_;  // swarm-gs record, when the launch records
  AgentProcesses radio_;     // link: xbee: the radio emulator and the bridge
  std::string radio_links_;  // their devices' stable names
  std::string record_file_;
  std::string record_ready_;  // the recorder's ready file ("": not recording)
  bool recorder_ready_ = true;  // it exists (once it does, it is not looked for again)
  bool recorder_ready() {
    std::error_code ec;
    if (!recorder_ready_) recorder_ready_ = std::filesystem::exists(record_ready_, ec);
    return recorder_ready_;
  }
  std::unique_ptr<idl::Participant> participant_;
  std::unique_ptr<SwarmView> view_;
  std::unique_ptr<Commander> commander_;
  std::unique_ptr<PlanSender> sender_;
  std::unique_ptr<MissionRunner> mission_;
  bool discovered_ = false;
  bool bad_input_ = false;  // an agent refused its configuration
  std::map<std::uint16_t, VehicleState> last_state_;
  std::map<std::uint16_t, clock_type::time_point> lost_since_;
  double flight_started_s_ = 0;  // shared clock when every vehicle had been discovered
  std::set<std::uint16_t> ended_;  // vehicles whose process has ended
  std::vector<std::string> failures_;
  std::map<std::uint16_t, std::string> last_failsafe_;  // VehicleView::failsafe_text() last seen
  std::vector<std::string> failsafes_;                  // every failsafe that acted, in order
  clock_type::time_point started_{};
  clock_type::time_point next_draw_{};
  bool stopped_ = false;
  std::string last_table_;
};

std::vector<std::string> Launch::agent_argv(const std::vector<const ScenarioVehicle*>& vs) const {
  std::vector<std::string> a = {agent_bin_, "run", "--domain", std::to_string(domain_), "--speed",
                                fmt::format("{}", speed_), "--epoch-ns", std::to_string(epoch_ns_)};
  std::vector<std::uint16_t> ids;
  std::string starts;
  for (const ScenarioVehicle* v : vs) {
    ids.push_back(v->id);
    starts += fmt::format("{}{},{},{}", starts.empty() ? "" : ",", v->start_m[0], v->start_m[1], v->start_m[2]);
  }
  // A radio vehicle is on DDS through the bridge's identity only.
  if (credentials_ && !vs[0]->xbee) a.insert(a.end(), {"--secure", credentials_->vehicles(ids)});
  if (vs.size() == 1) {
    a.insert(a.end(), {"--id", std::to_string(ids[0])});
  } else {
    a.insert(a.end(), {"--ids", config::format_ids(ids)});
  }
  a.insert(a.end(), {"--start", starts});
  if (vs[0]->xbee) {
    a.insert(a.end(), {"--link", fmt::format("xbee:{}/vehicle-{}", radio_links_, ids[0]), "--api-mode",
                       std::to_string(s_.radio.api_mode)});
    if (!s_.radio.radios.empty()) a.insert(a.end(), {"--radios", s_.radio.radios});
    // A vehicle process that restarts within the launch still refuses what it executed before.
    a.insert(a.end(), {"--radio-state", fmt::format("{}/radio-state-{}", log_dir_, ids[0])});
  }
  if (!vs[0]->vehicle_file.empty()) a.insert(a.end(), {"--vehicle", vs[0]->vehicle_file});
  if (!vs[0]->controller.empty()) a.insert(a.end(), {"--controller", vs[0]->controller});
  return a;
}

void Launch::land_the_flying(int signals_seen) {
  if (!view_ || !commander_) return;
  const auto in_the_air = [&] {
    std::vector<std::uint16_t> ids;
    for (const auto& [id, v] : view_->vehicles()) {
      if (ended_.count(id) || !v.status || v.state() != VehicleState::kOk) continue;
      // The freshest mode: telemetry comes four times as often as status.
      const msg::FlightMode mode = v.telemetry ? v.telemetry->mode() : v.status->mode();
      if (airborne(mode)) ids.push_back(id);
    }
    return ids;
  };
  const std::vector<std::uint16_t> flying = in_the_air();
  if (flying.empty()) return;
  if (o_.no_land) {
    events_.warn(fmt::format("not landing {} (--no-land): they drop when their processes stop",
                             config::format_ids(flying)));
    return;
  }
  events_.warn(fmt::format("landing {} before stopping them (another Ctrl-C skips it)", config::format_ids(flying)));
  // From the volume's top at the governor's vertical speed is well under a minute of the swarm clock.
  const double timeout_s = std::max(10.0, 60.0 / speed_) + (s_.xbee ? 20.0 : 5.0);
  const auto deadline = clock_type::now() + std::chrono::milliseconds(static_cast<long>(timeout_s * 1000));
  commander_->begin(flying, msg::CMD_LAND, 0, std::chrono::milliseconds(s_.xbee ? 20000 : 5000));
  bool answered = false;
  std::vector<std::uint16_t> still = flying;
  while (!still.empty() && clock_type::now() < deadline && stop_signals() == signals_seen) {
    view_->poll();
    watch_children();
    if (!answered && commander_->poll()) {
      answered = true;
      for (const CommandOutcome& c : commander_->outcomes()) {
        // Refused because it has landed meanwhile is no failure.
        if (c.result != CommandOutcome::Result::kAccepted &&
            !(c.result == CommandOutcome::Result::kRefused && !airborne(c.mode_after))) {
          fail(fmt::format("vehicle {} did not accept the landing before the stop: {}", c.id,
                           c.result == CommandOutcome::Result::kNoAnswer ? "no answer" : c.reason));
        }
      }
    }
    still = in_the_air();
    draw(false);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  if (stop_signals() != signals_seen) {
    events_.warn(fmt::format("landing skipped on a signal: {} still in the air", config::format_ids(still)));
  } else if (!still.empty()) {
    fail(fmt::format("{} still in the air {:.0f} s after the landing command", config::format_ids(still), timeout_s));
  } else {
    events_.info(fmt::format("landed {} before stopping them", config::format_ids(flying)));
  }
}

void Launch::spawn_radio() {
  // The emulated radio network first, then the bridge on its coordinator, then the vehicles.
  radio_links_ = log_dir_ + "/radio";
  const auto ids = s_.xbee_ids();
  std::vector<std::string> sim = {swarm::cli::sibling_program("swarm-bridge"), "radio-sim", "--vehicles", std::to_string(ids.back()),
                                  "--latency-ms", fmt::format("{}", s_.radio.latency_ms), "--kbps",
                                  fmt::format("{}", s_.radio.kbps), "--loss", fmt::format("{}", s_.radio.loss),
                                  "--mac-retries", std::to_string(s_.radio.mac_retries),
                                  "--api-mode", std::to_string(s_.radio.api_mode), "--links", radio_links_};
  if (!s_.radio.radios.empty()) sim.insert(sim.end(), {"--radios", s_.radio.radios});
  radio_.spawn(sim, log_dir_ + "/radio-sim.log", {});
  const std::string coordinator = radio_links_ + "/coordinator";
  const auto deadline = clock_type::now() + std::chrono::seconds(10);
  while (!std::filesystem::exists(coordinator) && clock_type::now() < deadline && radio_.reap().empty()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  if (!std::filesystem::exists(coordinator)) {
    throw std::runtime_error("the radio emulator did not start; see " + log_dir_ + "/radio-sim.log:\n    | " +
                             tail_of_file(log_dir_ + "/radio-sim.log", 3));
  }
  // The bridge serves the scenario's radio vehicles only (a vehicle on DDS may have a radio in the
  // file too), and the MCU images keep their own clock (their steps count from their boot).
  std::vector<std::string> bridge = {swarm::cli::sibling_program("swarm-bridge"), "--port", coordinator, "--domain",
                                     std::to_string(domain_), "--epoch-ns", std::to_string(epoch_ns_), "--speed",
                                     fmt::format("{}", speed_), "--api-mode", std::to_string(s_.radio.api_mode),
                                     "--vehicles", config::format_ids(ids)};
  if (!s_.qemu_ids().empty()) bridge.insert(bridge.end(), {"--own-clock", config::format_ids(s_.qemu_ids())});
  if (!s_.radio.radios.empty()) bridge.insert(bridge.end(), {"--radios", s_.radio.radios});
  if (credentials_) bridge.insert(bridge.end(), {"--secure", credentials_->bridge()});
  radio_.spawn(bridge, log_dir_ + "/bridge.log", {});
}

void Launch::spawn_mcu(const ScenarioVehicle& v) {
  // The image under QEMU, with this vehicle's provisioning record in its last flash sector, its
  // sensor port (USART1) on a pty of QEMU's and its radio port (USART2) on the emulator's link.
  const std::string provisioning = fmt::format("{}/provisioning-{}.bin", log_dir_, v.id);
  write_provisioning(provisioning, v, s_.radio);
  const std::string qemu_log = fmt::format("{}/qemu-{}.log", log_dir_, v.id);
  procs_.spawn({qemu_bin_, "-M", "netduinoplus2", "-nographic", "-monitor", "none", "-serial", "pty", "-chardev",
                fmt::format("serial,id=radio,path={}/vehicle-{}", radio_links_, v.id), "-serial", "chardev:radio",
                "-device", fmt::format("loader,file={},addr=0x080E0000,force-raw=on", provisioning), "-kernel",
                firmware_image_},
               qemu_log, {v.id});
  std::string pty;
  const auto deadline = clock_type::now() + std::chrono::seconds(10);
  while ((pty = qemu_pty(qemu_log)).empty() && clock_type::now() < deadline && procs_.children().back().running) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    procs_.reap();
  }
  if (pty.empty()) {
    throw std::runtime_error(fmt::format("QEMU of vehicle {} did not start; see {}:\n    | {}", v.id, qemu_log,
                                         tail_of_file(qemu_log, 3)));
  }
  // Its airframe and sensors: the hardware-in-the-loop plant on that pty, truth on DDS.
  std::vector<std::string> hil = {agent_bin_, "hil", "--serial", pty, "--id", std::to_string(v.id), "--domain",
                                  std::to_string(domain_), "--start",
                                  fmt::format("{},{},{}", v.start_m[0], v.start_m[1], v.start_m[2])};
  if (!v.vehicle_file.empty()) hil.insert(hil.end(), {"--vehicle", v.vehicle_file});
  if (credentials_) hil.insert(hil.end(), {"--secure", credentials_->vehicles({v.id})});
  procs_.spawn(hil, fmt::format("{}/hil-{}.log", log_dir_, v.id), {v.id});
}

bool Launch::secure_identities() {
  std::string root = s_.secure;
  if (root.empty() && idl::process_security()) root = Credentials::root_of_identity(idl::process_security()->dir);
  if (root.empty()) return true;
  try {
    credentials_.emplace(root);
    idl::set_process_security(idl::check_security_dir(credentials_->ground_station()));
    if (s_.one_process) {
      credentials_->vehicles(s_.ids());
    } else {
      // Radio vehicles are on DDS through the bridge; an MCU vehicle's HIL plant publishes its truth.
      for (const ScenarioVehicle& v : s_.vehicles) {
        if (!v.xbee || v.qemu) credentials_->vehicles({v.id});
      }
    }
    if (s_.xbee) credentials_->bridge();
  } catch (const std::runtime_error& e) {
    spdlog::error("{}: {}", s_.source, e.what());
    return false;
  }
  events_.info(fmt::format("secured with DDS Security: identities from {}", root));
  return true;
}

void Launch::spawn_all() {
  if (s_.xbee) spawn_radio();
  if (s_.one_process) {
    std::vector<const ScenarioVehicle*> all;
    for (const ScenarioVehicle& v : s_.vehicles) all.push_back(&v);
    procs_.spawn(agent_argv(all), log_dir_ + "/agents.log", s_.ids());
    return;
  }
  for (const ScenarioVehicle& v : s_.vehicles) {
    if (v.qemu) {
      spawn_mcu(v);
    } else {
      procs_.spawn(agent_argv({&v}), fmt::format("{}/agent-{}.log", log_dir_, v.id), {v.id});
    }
  }
}

void Launch::watch_children() {
  for (std::size_t i : procs_.reap()) {
    const ChildProcess& c = procs_.children()[i];
    if (!discovered_ && c.exit_code == 2) bad_input_ = true;
    ended_.insert(c.ids.begin(), c.ids.end());
    const std::string last_lines = tail_of_file(c.log_path, 5);
    std::string tail;
    for (std::string_view rest = last_lines; !rest.empty();) {
      const std::size_t eol = std::min(rest.find('\n'), rest.size());
      tail += fmt::format("\n    | {}", rest.substr(0, eol));
      rest.remove_prefix(std::min(eol + 1, rest.size()));
    }
    fail(fmt::format("vehicle {} (pid {}) {}; the end of {}:{}", config::format_ids(c.ids), c.pid,
                     c.describe(), c.log_path, tail.empty() ? " (empty)" : tail));
  }
}

void Launch::watch_vehicles() {
  const auto now = clock_type::now();
  for (const auto& [id, v] : view_->vehicles()) {
    if (!v.status || ended_.count(id)) continue;  // a process that ended is a failure of its own
    // A failsafe is the vehicle's own decision, said in its status: reported, and kept for the
    // summary (the mission's steps fail on their own if it leaves them undone).
    const std::string failsafe = v.failsafe_text();
    if (auto& last = last_failsafe_[id]; failsafe != last) {
      last = failsafe;
      if (failsafe != "-") {
        const std::string line = fmt::format("vehicle {}: failsafe: {} (t = {:.1f} s)", id, failsafe, sim_now());
        events_.warn(line);
        failsafes_.push_back(line);
      }
    }
    const VehicleState state = v.state();
    auto [it, fresh] = last_state_.emplace(id, state);
    const VehicleState before = fresh ? VehicleState::kOk : it->second;
    it->second = state;
    if (state == VehicleState::kConflict && before != VehicleState::kConflict) {
      fail(fmt::format("vehicle {}: another process flies this id (CONFLICT)", id));
    } else if (state == VehicleState::kLost && before != VehicleState::kLost) {
      events_.warn(fmt::format("vehicle {} is LOST: its liveliness lapsed", id));
      lost_since_[id] = now;
    } else if (state == VehicleState::kOk && before == VehicleState::kLost) {
      events_.warn(fmt::format("vehicle {} is alive again", id));
      lost_since_.erase(id);
    }
  }
  for (auto it = lost_since_.begin(); it != lost_since_.end();) {
    if (std::chrono::duration<double>(now - it->second).count() > kLostFailure_s) {
      fail(fmt::format("vehicle {} has been LOST for {} s: hung or gone", it->first, kLostFailure_s));
      it = lost_since_.erase(it);
    } else {
      ++it;
    }
  }
}

void Launch::draw(bool force) {
  const auto now = clock_type::now();
  if (!force && now < next_draw_) return;
  if (!stopped_) last_table_ = status_table(*view_, now);
  // Off a terminal the table is a periodic snapshot in the log, not an animation.
  next_draw_ = now + std::chrono::duration_cast<clock_type::duration>(
                         std::chrono::duration<double>(tty_ ? o_.refresh_s : 10.0));
  const bool recorder_waits = !recorder_ready();
  const std::string progress = !discovered_ ? fmt::format("discovering: {}/{} vehicles seen{}", view_->with_status(),
                                                          s_.vehicles.size(), recorder_waits ? ", recorder starting" : "")
                               : !s_.mission.empty() ? mission_->progress()
                               : duration_s_ > 0     ? "no mission: flying until the duration ends"
                                                     : "no mission: flying until Ctrl-C or SIGTERM";
  const std::string head = fmt::format(
      "launch {} on domain {}: {} vehicles, {}x, t = {:.1f} s{}\n{}\n", s_.name, domain_,
      s_.vehicles.size(), speed_, sim_now(),
      duration_s_ > 0 ? fmt::format(" (flying {:.0f} s after discovery)", duration_s_) : "", progress);
  if (tty_) {
    std::cout << "\x1b[H\x1b[2J" << head << last_table_ << '\n' << events_.recent() << std::flush;
  } else if (!stopped_) {
    std::cout << head << last_table_ << std::flush;
  }
}

int Launch::run() {
  speed_ = o_.speed > 0 ? o_.speed : s_.speed;
  duration_s_ = o_.duration_s >= 0 ? o_.duration_s : s_.duration_s;
  agent_bin_ = o_.agent_bin.empty() ? default_agent_bin() : o_.agent_bin;
  const char* tmp = std::getenv("TMPDIR");
  log_dir_ = !o_.log_dir.empty() ? o_.log_dir
                                 : fmt::format("{}/swarm-launch/{}-{}", tmp && *tmp ? tmp : "/tmp",
                                               file_name_part(s_.name), ::getpid());
  std::error_code ec;
  std::filesystem::create_directories(log_dir_, ec);
  if (ec) {
    spdlog::error("log folder {}: {}", log_dir_, ec.message());
    return 1;
  }
  install_stop_signals();
  started_ = clock_type::now();
  epoch_ns_ = static_cast<std::int64_t>(idl::wall_clock_ns());  // with started_: the shared clock
  if (!s_.one_process && s_.vehicles.size() > 60) {
    events_.warn(fmt::format("{} vehicle processes on {} cores: if they cannot keep up, use "
                             "processes: one", s_.vehicles.size(), std::thread::hardware_concurrency()));
  }
  if (!s_.qemu_ids().empty()) {
    qemu_bin_ = on_path("qemu-system-arm");
    if (qemu_bin_.empty()) {
      spdlog::error("{}: firmware: qemu needs qemu-system-arm on PATH (Debian's qemu-system-arm; scripts/setup.sh "
                    "installs it)", s_.source);
      return 2;
    }
    firmware_image_ = s_.firmware_image.empty() ? default_firmware_image() : s_.firmware_image;
    if (!std::filesystem::is_regular_file(firmware_image_, ec)) {
      spdlog::error("{}: firmware: qemu needs the MCU image {}: not found (build it: SWARM_WERROR=ON cmake "
                    "--preset mcu && cmake --build build-mcu, or give firmware_image:)", s_.source, firmware_image_);
      return 2;
    }
  }
  if (!secure_identities()) return 2;
  record_file_ = !o_.record.empty() ? o_.record : s_.record;
  if (!record_file_.empty() && std::filesystem::exists(record_file_, ec)) {
    spdlog::error("{}: exists; the launch does not replace a recording (choose another record: file)", record_file_);
    return 2;
  }
  // Children first: they must not inherit anything of this process's participant. The recorder
  // before the vehicles, so that it hears them from their first sample.
  try {
    if (!record_file_.empty()) {
      const std::string self = swarm::cli::sibling_program("swarm-gs");
      std::string ids;
      for (std::uint16_t id : s_.ids()) ids += (ids.empty() ? "" : ",") + std::to_string(id);
      record_ready_ = log_dir_ + "/recorder.ready";
      recorder_ready_ = false;
      std::filesystem::remove(record_ready_, ec);
      std::vector<std::string> recorder = {self, "--domain", std::to_string(domain_)};
      if (credentials_) recorder.insert(recorder.end(), {"--secure", credentials_->ground_station()});
      recorder.insert(recorder.end(), {"record", record_file_, "--ready-file", record_ready_, "--ready-vehicles", ids});
      recorder_.spawn(recorder, log_dir_ + "/recorder.log", {});
      events_.info(fmt::format("recording into {}", record_file_));
    }
    spawn_all();
  } catch (const std::runtime_error& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
  events_.info(fmt::format("started {} vehicles in {} process(es) on domain {}{}; logs in {}",
                           s_.vehicles.size(), procs_.children().size(), domain_,
                           s_.xbee ? fmt::format(", {} over emulated XBee radios ({} kbit/s, {} ms, loss {}){}",
                                                 config::format_ids(s_.xbee_ids()), s_.radio.kbps, s_.radio.latency_ms,
                                                 s_.radio.loss,
                                                 s_.qemu_ids().empty()
                                                     ? ""
                                                     : fmt::format(", {} the MCU image under QEMU",
                                                                   config::format_ids(s_.qemu_ids())))
                                   : "",
                           log_dir_));
  participant_ = std::make_unique<idl::Participant>(domain_, "swarm-gs launch");
  view_ = std::make_unique<SwarmView>(*participant_);
  commander_ = std::make_unique<Commander>(*participant_);
  sender_ = std::make_unique<PlanSender>(*participant_);

  const std::vector<std::uint16_t> ids = s_.ids();
  std::string end_reason;
  int signals_seen = 0;  // signals that had arrived when the loop ended
  while (end_reason.empty()) {
    signals_seen = stop_signals();
    if (signals_seen > 0) {
      end_reason = "stopped by a signal";
      break;
    }
    view_->poll();
    watch_children();
    if (!ended_.empty()) {
      end_reason = "a vehicle process ended";
      break;
    }
    if (!radio_.reap().empty()) {
      for (const ChildProcess& r : radio_.children()) {
        if (r.running) continue;
        fail(fmt::format("the radio {} (pid {}) {}; the end of {}:\n    | {}",
                         r.log_path.find("bridge") != std::string::npos ? "bridge" : "emulator", r.pid, r.describe(),
                         r.log_path, tail_of_file(r.log_path, 1)));
      }
      end_reason = "the radio link ended";
      break;
    }
    if (!recorder_.reap().empty()) {
      const ChildProcess& r = recorder_.children().front();
      fail(fmt::format("the recorder (pid {}) {}; the end of {}:\n    | {}", r.pid, r.describe(), r.log_path,
                       tail_of_file(r.log_path, 1)));
      end_reason = "the recorder ended";
      break;
    }
    const double wall_s = std::chrono::duration<double>(clock_type::now() - started_).count();
    if (!discovered_) {
      bool all = true;
      for (std::uint16_t id : ids) {
        const auto it = view_->vehicles().find(id);
        all = all && it != view_->vehicles().end() && it->second.status &&
              it->second.state() == VehicleState::kOk;
      }
      // A recorded mission waits for the recording to hold every vehicle too.
      if (all && recorder_ready()) {
        discovered_ = true;
        events_.info(fmt::format("all {} vehicles discovered after {:.2f} s", ids.size(), wall_s));
        flight_started_s_ = sim_now();
        mission_ = std::make_unique<MissionRunner>(s_.mission, s_.separation, *commander_, *sender_, *view_);
      } else if (wall_s > s_.discovery_timeout_s) {
        std::string missing;
        for (std::uint16_t id : ids) {
          const auto it = view_->vehicles().find(id);
          const bool ok = it != view_->vehicles().end() && it->second.status &&
                          it->second.state() == VehicleState::kOk;
          if (!ok) {
            missing += fmt::format("{}{} ({})", missing.empty() ? "" : ", ", id,
                                   it == view_->vehicles().end() || !it->second.status
                                       ? "never seen"
                                       : to_string(it->second.state()));
          }
        }
        fail(missing.empty() ? fmt::format("the recorder had not heard every vehicle within {} s (see {}/recorder.log)",
                                           s_.discovery_timeout_s, log_dir_)
                             : fmt::format("not every vehicle was discovered within {} s: {}", s_.discovery_timeout_s,
                                           missing));
        end_reason = "discovery failed";
        break;
      }
    }
    if (discovered_) {
      watch_vehicles();
      const double t = sim_now();
      const auto swarm_now_ns = static_cast<std::uint64_t>(epoch_ns_) + static_cast<std::uint64_t>(t * 1e9);
      const MissionRunner::State st = mission_->tick(t, swarm_now_ns);
      for (const std::string& e : mission_->take_events()) events_.info(e);
      if (!failures_.empty()) {
        end_reason = "a vehicle failed";
      } else if (st == MissionRunner::State::kFailed) {
        fail(mission_->failure());
        end_reason = "the mission failed";
      } else if (duration_s_ > 0 && t - flight_started_s_ >= duration_s_) {
        end_reason = fmt::format("the duration ({} s) has passed", duration_s_);
        if (st == MissionRunner::State::kRunning) {
          fail(fmt::format("the duration ended the mission at {}", mission_->progress()));
        }
      } else if (duration_s_ == 0 && st == MissionRunner::State::kDone && !s_.mission.empty()) {
        end_reason = "the mission is complete";
      }
    }
    draw(false);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  draw(true);
  events_.info(fmt::format("stopping: {}", end_reason));
  land_the_flying(signals_seen);
  // Children first, then the view: the ground station would otherwise see them go LOST.
  std::set<std::size_t> already_failed;
  for (std::size_t i = 0; i < procs_.children().size(); ++i) {
    if (!procs_.children()[i].running) already_failed.insert(i);
  }
  // A signal more than those that ended the loop means: do not wait for them.
  bool hurried = false;
  procs_.stop_all(std::chrono::milliseconds(static_cast<long>(o_.grace_s * 1000)), [&] {
    return hurried = stop_signals() > signals_seen;
  });
  for (std::size_t i = 0; i < procs_.children().size(); ++i) {
    const ChildProcess& c = procs_.children()[i];
    if (!already_failed.count(i) && c.failed()) {
      fail(fmt::format("vehicle {} (pid {}) did not stop cleanly: {}{}", config::format_ids(c.ids), c.pid,
                       c.describe(),
                       !c.killed ? "" : hurried ? " (killed on a second signal)" : " after the grace period"));
    }
  }
  if (radio_.running() > 0) {
    radio_.stop_all(std::chrono::seconds(5), [&] { return stop_signals() > signals_seen + 1; });
  }
  // The recorder last, so that it has the vehicles' last samples.
  if (recorder_.running() > 0) {
    recorder_.stop_all(std::chrono::seconds(20), [&] { return stop_signals() > signals_seen + 1; });
    const ChildProcess& r = recorder_.children().front();
    if (r.failed()) {
      fail(fmt::format("the recorder (pid {}) did not stop cleanly: {}; see {}", r.pid, r.describe(), r.log_path));
    } else {
      events_.info(fmt::format("recorded into {} (messages per topic: {})", record_file_, r.log_path));
    }
  }
  const double wall_s = std::chrono::duration<double>(clock_type::now() - started_).count();
  const std::string summary = fmt::format(
      "launch {}: {} vehicles, {:.1f} s simulated in {:.1f} s ({:.1f} s after discovery); {}", s_.name,
      ids.size(), sim_now(), wall_s, discovered_ ? sim_now() - flight_started_s_ : 0.0,
                  failures_.empty() ? "no failures" : fmt::format("{} failure(s)", failures_.size()));
  stopped_ = true;
  draw(true);
  const std::string failsafes =
      failsafes_.empty() ? std::string() : fmt::format("; {} failsafe(s) acted", failsafes_.size());
  if (failures_.empty()) {
    spdlog::info("{}{}", summary, failsafes);
    for (const std::string& f : failsafes_) spdlog::warn("  {}", f);
    return 0;
  }
  spdlog::error("{}{}", summary, failsafes);
  for (const std::string& f : failures_) spdlog::error("  {}", f);
  for (const std::string& f : failsafes_) spdlog::warn("  {}", f);
  return bad_input_ ? 2 : 1;
}

}  // namespace

Command add_launch(CLI::App& app, const Common& common) {
  auto o = std::make_shared<Options>();
  CLI::App* sub = app.add_subcommand(
      "launch", "Start a scenario's simulated swarm, fly its mission, stop it cleanly");
  sub->add_option("scenario", o->scenario, "Scenario file (see configs/scenarios/)")->required();
  sub->add_option("--duration", o->duration_s,
                  "Stop after this much simulated time [s] (0: with the mission, or on Ctrl-C; "
                  "default: the scenario's)")
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--speed", o->speed, "Run K times faster than real time (default: the scenario's)")
      ->check(CLI::Range(0.01, 100.0));
  sub->add_option("--agent-bin", o->agent_bin, "swarm-agent to start (default: the one beside swarm-gs)");
  sub->add_option("--log-dir", o->log_dir,
                  "Folder for the vehicles' logs (default $TMPDIR/swarm-launch/NAME-PID)");
  sub->add_option("--refresh", o->refresh_s, "Redraw the live view every this many seconds")
      ->check(CLI::Range(0.05, 60.0));
  sub->add_option("--record", o->record, "Record the swarm into this MCAP file (overrides the scenario's record:)");
  sub->add_flag("--no-land", o->no_land,
                "At the end (a failure, a signal, the duration), stop vehicles in the air without landing them "
                "first (by default they are landed; a second Ctrl-C skips it too)");
  sub->add_option("--grace", o->grace_s,
                  "Seconds a vehicle process gets to stop after SIGTERM before it is killed")
      ->check(CLI::Range(0.1, 60.0));
  return {sub, [o, &common] {
            Scenario s;
            try {
              s = load_scenario(o->scenario);
            } catch (const config::ConfigError& e) {
              spdlog::error("{}", e.what());
              return 2;
            }
            return Launch(*o, s, common.domain).run();
          }};
}

}  // namespace swarm::gs::cli
