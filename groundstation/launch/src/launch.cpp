// swarm-gs launch (launch.hpp): a launch's preparation (programs, log folder, identities, the
// recording), its run from start to summary, and the names of its outcomes.
#include "swarm/groundstation/launch.hpp"

#include "launch_run.hpp"
#include "swarm/idl/participant_ports.hpp"

namespace swarm::gs {

namespace launching {

namespace {

// The scenario name as part of a folder name: nothing that could leave the log folder.
std::string file_name_part(const std::string& name) {
  std::string out;
  for (char ch : name)
    out += std::isalnum(static_cast<unsigned char>(ch)) || ch == '-' || ch == '_' ? ch : '_';
  return out.empty() ? "scenario" : out;
}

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
  return (self.parent_path().parent_path().parent_path() / "build-mcu" / "bin" / "swarm-fw.elf")
      .string();
}

std::string end_text(LaunchEnd end, double duration_s) {
  switch (end) {
    case LaunchEnd::kNotStarted:
      return "it did not start";
    case LaunchEnd::kMissionComplete:
      return "the mission is complete";
    case LaunchEnd::kDuration:
      return fmt::format("the duration ({} s) has passed", duration_s);
    case LaunchEnd::kSignal:
      return "stopped by a signal";
    case LaunchEnd::kProcessEnded:
      return "a vehicle process ended";
    case LaunchEnd::kRadioEnded:
      return "the radio link ended";
    case LaunchEnd::kRecorderEnded:
      return "the recorder ended";
    case LaunchEnd::kDiscoveryFailed:
      return "discovery failed";
    case LaunchEnd::kVehicleFailed:
      return "a vehicle failed";
    case LaunchEnd::kMissionFailed:
      return "the mission failed";
  }
  return "?";
}

}  // namespace

// The whole of a small text file, "" if it cannot be read.
std::string read_text(const std::string& path) {
  std::ifstream in(path);
  return {std::istreambuf_iterator<char>(in), {}};
}

int Launch::prepare() {
  speed_ = o_.speed > 0 ? o_.speed : s_.speed;
  duration_s_ = o_.duration_s >= 0 ? o_.duration_s : s_.duration_s;
  agent_bin_ = o_.agent_bin.empty() ? default_agent_bin() : o_.agent_bin;
  const char* tmp = std::getenv("TMPDIR");
  log_dir_ = !o_.log_dir.empty() ? o_.log_dir
                                 : fmt::format("{}/swarm-launch/{}-{}", tmp && *tmp ? tmp : "/tmp",
                                               file_name_part(s_.name), ::getpid());
  report_.log_dir = log_dir_;
  report_.speed = speed_;
  if (!o_.progress_file.empty()) {
    progress_ = std::make_unique<std::ofstream>(o_.progress_file, std::ios::trunc);
    if (!*progress_) {
      progress_.reset();
      return refuse(2, fmt::format("--progress {}: cannot be written", o_.progress_file));
    }
  }
  std::error_code ec;
  std::filesystem::create_directories(log_dir_, ec);
  if (ec) return refuse(1, fmt::format("log folder {}: {}", log_dir_, ec.message()));
  if (!s_.qemu_ids().empty()) {
    qemu_bin_ = on_path("qemu-system-arm");
    if (qemu_bin_.empty()) {
      return refuse(
          2,
          fmt::format("{}: firmware: qemu needs qemu-system-arm on PATH (Debian's qemu-system-arm; "
                      "scripts/setup.sh installs it)",
                      s_.source));
    }
    firmware_image_ = s_.firmware_image.empty() ? default_firmware_image() : s_.firmware_image;
    if (!std::filesystem::is_regular_file(firmware_image_, ec)) {
      return refuse(
          2, fmt::format(
                 "{}: firmware: qemu needs the MCU image {}: not found (build it: SWARM_WERROR=ON "
                 "cmake --preset mcu && cmake --build build-mcu, or give firmware_image:)",
                 s_.source, firmware_image_));
    }
  }
  if (!secure_identities()) return 2;
  choose_discovery();
  if (const int refused = plan_participants(); refused != 0) return refused;
  if (const int refused = resolve_via(); refused != 0) return refused;
  record_file_ = !o_.record.empty() ? o_.record : s_.record;
  if (const int refused = check_instance_limit(); refused != 0) return refused;
  report_.record = record_file_;
  if (!record_file_.empty() && std::filesystem::exists(record_file_, ec)) {
    return refuse(
        2, fmt::format(
               "{}: exists; the launch does not replace a recording (choose another record: file)",
               record_file_));
  }
  return 0;
}

namespace {

// A host holds kParticipantIds - 1 swarm participants per domain (their ports planned,
// participant_ports.hpp). A launch keeps to kLaunchParticipants, leaving the rest to the tools an
// operator runs beside it.
constexpr std::size_t kHostParticipants = idl::kParticipantIds - 1;
constexpr std::size_t kLaunchParticipants = kHostParticipants - 10;

}  // namespace

// Vehicles grouped into fewer processes when one each would need more participants than the host
// gives a domain.
int Launch::plan_participants() {
  const std::size_t others =
      1 + (!o_.record.empty() || !s_.record.empty()) + s_.xbee +
      (s_.discovery && s_.discovery->server() ? discovery_.servers.size() : 0);
  const std::size_t asked = dds_processes(s_);
  report_.vehicles_per_process = s_.vehicles_per_process;
  if (asked + others <= kLaunchParticipants) return 0;
  const std::size_t per_asked = s_.vehicles_per_process;
  const auto per = vehicles_per_process_within(s_, others, kLaunchParticipants);
  if (!per) {
    return refuse(2,
                  fmt::format("{}: {} DDS participants on this host ({} vehicle processes and {} "
                              "of the launch) even with every simulated vehicle in one process, "
                              "more than the {} a launch may use of the {} Fast DDS gives a "
                              "host per domain: fly fewer MCU images per host",
                              s_.source, asked + others, asked, others, kLaunchParticipants,
                              kHostParticipants));
  }
  s_.vehicles_per_process = *per;
  report_.vehicles_per_process = *per;
  events_.warn(fmt::format(
      "{} vehicle processes would need {} DDS participants on this host, more than the {} a "
      "launch may use of the {} Fast DDS gives a host per domain: {} vehicles per process "
      "instead of {} (processes: {})",
      asked, asked + others, kLaunchParticipants, kHostParticipants, s_.vehicles_per_process,
      per_asked, s_.vehicles_per_process));
  return 0;
}

// The ground station reads (and the recorder records) an instance of each keyed topic per vehicle.
int Launch::check_instance_limit() {
  std::vector<std::string> profiles = {"status_reader", "telemetry_reader", "command_writer",
                                       "command_reader", "trajectory_writer"};
  if (!record_file_.empty()) {
    for (const char* p :
         {"recorder_best_effort_reader", "recorder_reliable_reader", "recorder_durable_reader"})
      profiles.push_back(p);
  }
  try {
    if (const auto e = idl::instance_limit_error(s_.vehicles.size(), profiles))
      return refuse(2, fmt::format("{}: {}", s_.source, *e));
  } catch (const idl::DdsError& e) {
    return refuse(2, e.what());
  }
  return 0;
}

// The programs of the command prefixes, by their full paths (the children are started with exec).
int Launch::resolve_via() {
  for (auto [from, to, key] :
       {std::tuple{&s_.run_vehicles_with, &vehicles_via_, "run_vehicles_with"},
        std::tuple{&s_.run_radio_with, &radio_via_, "run_radio_with"}}) {
    *to = *from;
    if (to->empty() || to->front().find('/') != std::string::npos) continue;
    const std::string found = on_path(to->front());
    if (found.empty()) {
      return refuse(2, fmt::format("{}: {}: {} is not on PATH", s_.source, key, to->front()));
    }
    to->front() = found;
  }
  return 0;
}

void Launch::choose_discovery() {
  discovery_ = s_.discovery ? *s_.discovery : idl::process_discovery();
  idl::set_process_discovery(discovery_);
  report_.discovery = discovery_.server() ? "server" : "simple";
  report_.discovery_servers = discovery_.servers_text();
  if (discovery_.server()) {
    events_.info(fmt::format("discovery: clients of Discovery Server {} ({})",
                             discovery_.servers_text(),
                             s_.discovery ? "started by this launch" : discovery_.source));
  }
}

bool Launch::secure_identities() {
  std::string root = s_.secure;
  if (root.empty() && idl::process_security())
    root = Credentials::root_of_identity(idl::process_security()->dir);
  if (root.empty()) return true;
  try {
    credentials_.emplace(root);
    idl::set_process_security(idl::check_security_dir(credentials_->ground_station()));
    // Radio vehicles are on DDS through the bridge; an MCU vehicle's HIL plant publishes its truth.
    for (const auto& group : process_groups(s_)) {
      std::vector<std::uint16_t> ids;
      for (const ScenarioVehicle* v : group) {
        if (!v->xbee || v->qemu) ids.push_back(v->id);
      }
      if (!ids.empty()) credentials_->vehicles(ids);
    }
    if (s_.xbee) credentials_->bridge();
  } catch (const std::runtime_error& e) {
    refuse(2, fmt::format("{}: {}", s_.source, e.what()));
    return false;
  }
  events_.info(fmt::format("secured with DDS Security: identities from {}", root));
  return true;
}

// Each vehicle process's own count of the commands it executed (its --json summary).
void Launch::collect_commands() {
  for (const ChildProcess& c : procs_.children()) {
    if (c.stdout_path.empty() || c.failed()) continue;
    const nlohmann::json j = nlohmann::json::parse(read_text(c.stdout_path), nullptr, false);
    if (j.is_discarded() || !j.contains("vehicles")) {
      events_.warn(
          fmt::format("vehicle {}: no summary in {}", config::format_ids(c.ids), c.stdout_path));
      continue;
    }
    for (const nlohmann::json& v : j["vehicles"]) {
      report_.commands.push_back({v.value<std::uint16_t>("id", 0),
                                  v.value<std::uint32_t>("commands_executed", 0),
                                  v.value<std::uint32_t>("commands_refused", 0),
                                  v.value<std::uint32_t>("resends_answered", 0)});
    }
  }
}

void Launch::summarise() {
  collect_commands();
  report_.simulated_s = sim_now();
  report_.wall_s = wall_now();
  report_.flown_s = discovered_ ? sim_now() - flight_started_s_ : 0.0;
  if (mission_) report_.steps = mission_->records();
  const auto& failures = report_.failures;
  const std::string summary = fmt::format(
      "launch {}: {} vehicles, {:.1f} s simulated in {:.1f} s ({:.1f} s after discovery); {}",
      s_.name, s_.vehicles.size(), report_.simulated_s, report_.wall_s, report_.flown_s,
      failures.empty() ? "no failures" : fmt::format("{} failure(s)", failures.size()));
  stopped_ = true;
  draw(true);
  const std::string failsafes =
      report_.failsafes.empty() ? std::string()
                                : fmt::format("; {} failsafe(s) acted", report_.failsafes.size());
  report_.exit_code = failures.empty() ? 0 : bad_input_ ? 2 : 1;
  if (failures.empty()) {
    spdlog::info("{}{}", summary, failsafes);
  } else {
    spdlog::error("{}{}", summary, failsafes);
    for (const LaunchFailure& f : failures) spdlog::error("  {}", f.reason);
  }
  for (const LaunchFailsafe& f : report_.failsafes) {
    spdlog::warn("  vehicle {}: failsafe: {} (t = {:.1f} s)", f.vehicle, f.failsafe, f.t_s);
  }
}

LaunchReport Launch::run() {
  report_.scenario = s_.name;
  report_.domain = domain_;
  report_.vehicles = s_.ids();
  install_stop_signals();
  started_ = clock_type::now();
  epoch_ns_ = static_cast<std::int64_t>(stamp::wall_clock_ns());  // with started_: the shared clock
  if (const std::size_t n = process_groups(s_).size(); n > 60) {
    events_.warn(
        fmt::format("{} vehicle processes on {} cores: if they cannot keep up, give processes: "
                    "one, or a number of vehicles per process",
                    n, std::thread::hardware_concurrency()));
  }
  const auto ended_early = [&](int exit_code) {
    report_.exit_code = exit_code;
    progress("end", {{"exit_code", exit_code}, {"failures", report_.failures.size()}});
    return report_;
  };
  if (const int refused = prepare(); refused != 0) return ended_early(refused);
  if (const int failed = start_children(); failed != 0) return ended_early(failed);
  int signals_seen = 0;  // signals that had arrived when the flight ended
  report_.end = fly(signals_seen);
  report_.end_text = end_text(report_.end, duration_s_);
  draw(true);
  events_.info(fmt::format("stopping: {}", report_.end_text));
  progress("stopping", {{"end", to_string(report_.end)}, {"end_text", report_.end_text}});
  land_the_flying(signals_seen);
  if (!report_.landing.flying.empty()) progress("landing", to_json(report_.landing));
  stop_children(signals_seen);
  summarise();
  progress("end", {{"exit_code", report_.exit_code}, {"failures", report_.failures.size()}});
  return report_;
}

}  // namespace launching

const char* to_string(LaunchEnd end) {
  switch (end) {
    case LaunchEnd::kNotStarted:
      return "not_started";
    case LaunchEnd::kMissionComplete:
      return "mission_complete";
    case LaunchEnd::kDuration:
      return "duration";
    case LaunchEnd::kSignal:
      return "signal";
    case LaunchEnd::kProcessEnded:
      return "process_ended";
    case LaunchEnd::kRadioEnded:
      return "radio_ended";
    case LaunchEnd::kRecorderEnded:
      return "recorder_ended";
    case LaunchEnd::kDiscoveryFailed:
      return "discovery_failed";
    case LaunchEnd::kVehicleFailed:
      return "vehicle_failed";
    case LaunchEnd::kMissionFailed:
      return "mission_failed";
  }
  return "?";
}

const char* to_string(LaunchFailure::Kind kind) {
  switch (kind) {
    case LaunchFailure::Kind::kSetup:
      return "setup";
    case LaunchFailure::Kind::kProcessEnded:
      return "process_ended";
    case LaunchFailure::Kind::kNotDiscovered:
      return "not_discovered";
    case LaunchFailure::Kind::kConflict:
      return "conflict";
    case LaunchFailure::Kind::kLost:
      return "lost";
    case LaunchFailure::Kind::kMission:
      return "mission";
    case LaunchFailure::Kind::kDurationEnded:
      return "duration_ended";
    case LaunchFailure::Kind::kRadioEnded:
      return "radio_ended";
    case LaunchFailure::Kind::kRecorderEnded:
      return "recorder_ended";
    case LaunchFailure::Kind::kNotLanded:
      return "not_landed";
    case LaunchFailure::Kind::kUncleanStop:
      return "unclean_stop";
  }
  return "?";
}

const char* to_string(LaunchLanding::Outcome outcome) {
  switch (outcome) {
    case LaunchLanding::Outcome::kNoneFlying:
      return "none_flying";
    case LaunchLanding::Outcome::kLanded:
      return "landed";
    case LaunchLanding::Outcome::kSkippedNoLand:
      return "skipped_no_land";
    case LaunchLanding::Outcome::kSkippedSignal:
      return "skipped_signal";
    case LaunchLanding::Outcome::kTimedOut:
      return "timed_out";
  }
  return "?";
}

LaunchReport run_launch(const LaunchOptions& options, const Scenario& scenario, int domain) {
  return launching::Launch(options, scenario, domain).run();
}

}  // namespace swarm::gs
