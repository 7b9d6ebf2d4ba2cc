// A launch's child processes: the vehicle processes (agents, or the MCU image under QEMU), the
// radio emulator and bridge, the recorder; started, watched for their end, and stopped.
#include "launch_run.hpp"

namespace swarm::gs::launching {

namespace {

// Writes the vehicle's provisioning record (radio id and key, API mode, its start) where QEMU loads it
// into the image's flash. Throws std::runtime_error naming what is wrong.
void write_provisioning(const std::string& path, const ScenarioVehicle& v, const RadioSpec& radio) {
  const std::uint16_t id = v.id;
  const std::string radios_path =
      radio.radios.empty() ? config::config_dir() + "/radios.yaml" : radio.radios;
  const config::RadiosConfig radios = config::load_radios(radios_path);
  const config::RadioEntry* entry = radios.find(id);
  if (!entry)
    throw std::runtime_error(fmt::format("{} has no radio for vehicle {}", radios_path, id));
  fw::Provisioning p;
  p.vehicle_id = id;
  p.api_mode = radio.api_mode;
  std::memcpy(p.key.bytes, entry->key.data(), sizeof p.key.bytes);
  for (int a = 0; a < 3; ++a) p.start_m[a] = static_cast<fw::Real>(v.start_m[a]);
  std::uint8_t record[fw::kProvisioningBytes];
  const std::size_t n = fw::encode(p, record, sizeof record);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(record), static_cast<std::streamsize>(n));
  if (n == 0 || !out.flush())
    throw std::runtime_error("cannot write the provisioning record " + path);
}

// The pty QEMU made for its first serial port, from what it printed into its log: "char device
// redirected to /dev/pts/N (label serial0)"; "" if it has not printed it (yet).
std::string qemu_pty(const std::string& log) {
  const std::string text = read_text(log);
  const std::size_t at = text.find("redirected to /dev/pts/");
  if (at == std::string::npos) return "";
  const std::size_t from = at + std::string("redirected to ").size();
  const std::size_t end = text.find(' ', from);
  return end == std::string::npos ? "" : text.substr(from, end - from);
}

}  // namespace

std::vector<std::string> Launch::via(const std::vector<std::string>& prefix,
                                     std::vector<std::string> argv) {
  argv.insert(argv.begin(), prefix.begin(), prefix.end());
  return argv;
}

void Launch::with_discovery(std::vector<std::string>& argv) const {
  const std::vector<std::string> options = idl::discovery_arguments(discovery_);
  argv.insert(argv.end(), options.begin(), options.end());
}

std::vector<std::string> Launch::agent_argv(const std::vector<const ScenarioVehicle*>& vs) const {
  std::vector<std::string> a = {agent_bin_,
                                "run",
                                "--json",
                                "--domain",
                                std::to_string(domain_),
                                "--speed",
                                fmt::format("{}", speed_),
                                "--epoch-ns",
                                std::to_string(epoch_ns_)};
  std::vector<std::uint16_t> ids;
  std::string starts;
  for (const ScenarioVehicle* v : vs) {
    ids.push_back(v->id);
    starts += fmt::format("{}{},{},{}", starts.empty() ? "" : ",", v->start_m[0], v->start_m[1],
                          v->start_m[2]);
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
    a.insert(a.end(), {"--link", fmt::format("xbee:{}/vehicle-{}", radio_links_, ids[0]),
                       "--api-mode", std::to_string(fw::ap_parameter(s_.radio.api_mode))});
    if (!s_.radio.radios.empty()) a.insert(a.end(), {"--radios", s_.radio.radios});
    // A vehicle process that restarts within the launch still refuses what it executed before.
    a.insert(a.end(), {"--radio-state", fmt::format("{}/radio-state-{}", log_dir_, ids[0])});
  }
  if (!vs[0]->vehicle_file.empty()) a.insert(a.end(), {"--vehicle", vs[0]->vehicle_file});
  if (!vs[0]->controller.empty()) a.insert(a.end(), {"--controller", vs[0]->controller});
  if (!vs[0]->xbee) {
    with_discovery(a);
  }
  return a;
}

// discovery: server: a `swarm-gs discovery-server` per listed server, each also connected to the
// servers listed before it (so two redundant ones share what they know), up before any client.
void Launch::spawn_discovery_servers() {
  const std::string self = swarm::cli::sibling_program("swarm-gs");
  std::vector<idl::DiscoveryServerAddress> before;
  for (const idl::DiscoveryServerAddress& s : discovery_.servers) {
    const std::string ready = fmt::format("{}/discovery-server-{}.ready", log_dir_, s.id);
    const std::string log = fmt::format("{}/discovery-server-{}.log", log_dir_, s.id);
    std::error_code ec;
    std::filesystem::remove(ready, ec);
    std::vector<std::string> argv = {
        self,     "--domain", std::to_string(domain_), "discovery-server", "--listen",
        s.text(), "--id",     std::to_string(s.id),    "--ready-file",     ready};
    if (!before.empty()) {
      idl::DiscoveryConfig peers;
      peers.servers = before;
      argv.insert(argv.end(), {"--peers", peers.servers_text()});
    }
    servers_.spawn(argv, log, {});
    const auto deadline = clock_type::now() + std::chrono::seconds(10);
    while (!std::filesystem::exists(ready, ec) && clock_type::now() < deadline &&
           servers_.children().back().running) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      servers_.reap();
    }
    if (!std::filesystem::exists(ready, ec)) {
      throw std::runtime_error(
          fmt::format("Discovery Server {} on {} did not start; see {}:\n    | {}", s.id, s.text(),
                      log, tail_of_file(log, 3)));
    }
    before.push_back(s);
  }
  events_.info(fmt::format("started {} Discovery Server(s): {}", discovery_.servers.size(),
                           discovery_.servers_text()));
}

void Launch::spawn_radio() {
  // The emulated radio network first, then the bridge on its coordinator, then the vehicles.
  radio_links_ = log_dir_ + "/radio";
  const auto ids = s_.xbee_ids();
  std::vector<std::string> sim = {swarm::cli::sibling_program("swarm-bridge"),
                                  "radio-sim",
                                  "--vehicles",
                                  std::to_string(ids.back()),
                                  "--latency-ms",
                                  fmt::format("{}", s_.radio.latency_ms),
                                  "--kbps",
                                  fmt::format("{}", s_.radio.kbps),
                                  "--loss",
                                  fmt::format("{}", s_.radio.loss),
                                  "--mac-retries",
                                  std::to_string(s_.radio.mac_retries),
                                  "--api-mode",
                                  std::to_string(fw::ap_parameter(s_.radio.api_mode)),
                                  "--links",
                                  radio_links_};
  if (!s_.radio.radios.empty()) sim.insert(sim.end(), {"--radios", s_.radio.radios});
  radio_.spawn(via(radio_via_, sim), log_dir_ + "/radio-sim.log", {});
  const std::string coordinator = radio_links_ + "/coordinator";
  const auto deadline = clock_type::now() + std::chrono::seconds(10);
  while (!std::filesystem::exists(coordinator) && clock_type::now() < deadline &&
         radio_.reap().empty()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  if (!std::filesystem::exists(coordinator)) {
    throw std::runtime_error("the radio emulator did not start; see " + log_dir_ +
                             "/radio-sim.log:\n    | " +
                             tail_of_file(log_dir_ + "/radio-sim.log", 3));
  }
  // The bridge serves the scenario's radio vehicles only (a vehicle on DDS may have a radio in the
  // file too), and the MCU images keep their own clock (their steps count from their boot).
  std::vector<std::string> bridge = {swarm::cli::sibling_program("swarm-bridge"),
                                     "--port",
                                     coordinator,
                                     "--domain",
                                     std::to_string(domain_),
                                     "--epoch-ns",
                                     std::to_string(epoch_ns_),
                                     "--speed",
                                     fmt::format("{}", speed_),
                                     "--api-mode",
                                     std::to_string(fw::ap_parameter(s_.radio.api_mode)),
                                     "--vehicles",
                                     config::format_ids(ids)};
  if (!s_.qemu_ids().empty())
    bridge.insert(bridge.end(), {"--own-clock", config::format_ids(s_.qemu_ids())});
  if (!s_.radio.radios.empty()) bridge.insert(bridge.end(), {"--radios", s_.radio.radios});
  if (credentials_) bridge.insert(bridge.end(), {"--secure", credentials_->bridge()});
  with_discovery(bridge);
  radio_.spawn(via(radio_via_, bridge), log_dir_ + "/bridge.log", {});
}

void Launch::spawn_mcu(const ScenarioVehicle& v) {
  // The image under QEMU, with this vehicle's provisioning record in its last flash sector, its
  // sensor port (USART1) on a pty of QEMU's and its radio port (USART2) on the emulator's link.
  const std::string provisioning = fmt::format("{}/provisioning-{}.bin", log_dir_, v.id);
  write_provisioning(provisioning, v, s_.radio);
  const std::string qemu_log = fmt::format("{}/qemu-{}.log", log_dir_, v.id);
  procs_.spawn(
      via(radio_via_,
          {qemu_bin_, "-M", "netduinoplus2", "-nographic", "-monitor", "none", "-serial", "pty",
           "-chardev", fmt::format("serial,id=radio,path={}/vehicle-{}", radio_links_, v.id),
           "-serial", "chardev:radio", "-device",
           fmt::format("loader,file={},addr=0x080E0000,force-raw=on", provisioning), "-kernel",
           firmware_image_}),
      qemu_log, {v.id});
  std::string pty;
  const auto deadline = clock_type::now() + std::chrono::seconds(10);
  while ((pty = qemu_pty(qemu_log)).empty() && clock_type::now() < deadline &&
         procs_.children().back().running) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    procs_.reap();
  }
  if (pty.empty()) {
    throw std::runtime_error(fmt::format("QEMU of vehicle {} did not start; see {}:\n    | {}",
                                         v.id, qemu_log, tail_of_file(qemu_log, 3)));
  }
  // Its airframe and sensors: the hardware-in-the-loop plant on that pty, truth on DDS.
  std::vector<std::string> hil = {
      agent_bin_, "hil",
      "--serial", pty,
      "--id",     std::to_string(v.id),
      "--domain", std::to_string(domain_),
      "--start",  fmt::format("{},{},{}", v.start_m[0], v.start_m[1], v.start_m[2])};
  if (!v.vehicle_file.empty()) hil.insert(hil.end(), {"--vehicle", v.vehicle_file});
  if (credentials_) hil.insert(hil.end(), {"--secure", credentials_->vehicles({v.id})});
  with_discovery(hil);
  procs_.spawn(via(radio_via_, hil), fmt::format("{}/hil-{}.log", log_dir_, v.id), {v.id});
}

void Launch::spawn_all() {
  if (s_.xbee) spawn_radio();
  if (s_.one_process) {
    std::vector<const ScenarioVehicle*> all;
    for (const ScenarioVehicle& v : s_.vehicles) all.push_back(&v);
    procs_.spawn(via(vehicles_via_, agent_argv(all)), log_dir_ + "/agents.log", s_.ids(),
                 log_dir_ + "/agents.json");
    return;
  }
  for (const auto& group : process_groups(s_)) {
    const ScenarioVehicle& first = *group.front();
    if (first.qemu) {
      spawn_mcu(first);
      continue;
    }
    std::vector<std::uint16_t> ids;
    for (const ScenarioVehicle* v : group) ids.push_back(v->id);
    const std::string name = group.size() == 1 ? fmt::format("agent-{}", first.id)
                                               : fmt::format("agents-{}", config::format_ids(ids));
    procs_.spawn(via(first.xbee ? radio_via_ : vehicles_via_, agent_argv(group)),
                 fmt::format("{}/{}.log", log_dir_, name), ids,
                 fmt::format("{}/{}.json", log_dir_, name));
  }
}

void Launch::spawn_recorder() {
  std::error_code ec;
  const std::string self = swarm::cli::sibling_program("swarm-gs");
  record_ready_ = log_dir_ + "/recorder.ready";
  recorder_ready_ = false;
  std::filesystem::remove(record_ready_, ec);
  std::vector<std::string> recorder = {self, "--domain", std::to_string(domain_)};
  with_discovery(recorder);
  if (credentials_) recorder.insert(recorder.end(), {"--secure", credentials_->ground_station()});
  std::string ids;  // --ready-vehicles takes a plain list
  for (std::uint16_t id : s_.ids()) ids += (ids.empty() ? "" : ",") + std::to_string(id);
  recorder.insert(recorder.end(),
                  {"record", record_file_, "--ready-file", record_ready_, "--ready-vehicles", ids});
  recorder_.spawn(recorder, log_dir_ + "/recorder.log", {});
  events_.info(fmt::format("recording into {}", record_file_));
}

int Launch::start_children() {
  // Children first: they must not inherit anything of this process's participant. The recorder
  // before the vehicles, so that it hears them from their first sample.
  try {
    if (s_.discovery && s_.discovery->server()) spawn_discovery_servers();
    if (!record_file_.empty()) spawn_recorder();
    spawn_all();
  } catch (const std::runtime_error& e) {
    return refuse(1, e.what());
  }
  report_.processes = procs_.children().size();
  events_.info(fmt::format(
      "started {} vehicles in {} process(es) on domain {}{}; logs in {}", s_.vehicles.size(),
      procs_.children().size(), domain_,
      s_.xbee ? fmt::format(", {} over emulated XBee radios ({} kbit/s, {} ms, loss {}){}",
                            config::format_ids(s_.xbee_ids()), s_.radio.kbps, s_.radio.latency_ms,
                            s_.radio.loss,
                            s_.qemu_ids().empty() ? ""
                                                  : fmt::format(", {} the MCU image under QEMU",
                                                                config::format_ids(s_.qemu_ids())))
              : "",
      log_dir_));
  progress("started",
           {{"vehicles", report_.vehicles},
            {"processes", report_.processes},
            {"xbee", s_.xbee_ids()},
            {"qemu", s_.qemu_ids()},
            {"domain", domain_},
            {"speed", speed_},
            {"log_dir", log_dir_},
            {"record", record_file_.empty() ? nlohmann::json() : nlohmann::json(record_file_)}});
  participant_ = std::make_unique<idl::Participant>(domain_, "swarm-gs launch");
  view_ = std::make_unique<SwarmView>(*participant_);
  commander_ = std::make_unique<Commander>(*participant_);
  sender_ = std::make_unique<PlanSender>(*participant_);
  return 0;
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
    fail(LaunchFailure::Kind::kProcessEnded, c.ids,
         fmt::format("vehicle {} (pid {}) {}; the end of {}:{}", config::format_ids(c.ids), c.pid,
                     c.describe(), c.log_path, tail.empty() ? " (empty)" : tail));
  }
}

std::optional<LaunchEnd> Launch::check_children() {
  watch_children();
  if (!ended_.empty()) return LaunchEnd::kProcessEnded;
  if (!radio_.reap().empty()) {
    for (const ChildProcess& r : radio_.children()) {
      if (r.running) continue;
      fail(LaunchFailure::Kind::kRadioEnded, {},
           fmt::format("the radio {} (pid {}) {}; the end of {}:\n    | {}",
                       r.log_path.find("bridge") != std::string::npos ? "bridge" : "emulator",
                       r.pid, r.describe(), r.log_path, tail_of_file(r.log_path, 1)));
    }
    return LaunchEnd::kRadioEnded;
  }
  if (!recorder_.reap().empty()) {
    const ChildProcess& r = recorder_.children().front();
    fail(LaunchFailure::Kind::kRecorderEnded, {},
         fmt::format("the recorder (pid {}) {}; the end of {}:\n    | {}", r.pid, r.describe(),
                     r.log_path, tail_of_file(r.log_path, 1)));
    return LaunchEnd::kRecorderEnded;
  }
  return std::nullopt;
}

void Launch::stop_children(int signals_seen) {
  // Children first, then the view: the ground station would otherwise see them go LOST.
  std::set<std::size_t> already_failed;
  for (std::size_t i = 0; i < procs_.children().size(); ++i) {
    if (!procs_.children()[i].running) already_failed.insert(i);
  }
  // A signal more than those that ended the loop means: do not wait for them.
  bool hurried = false;
  procs_.stop_all(std::chrono::milliseconds(static_cast<long>(o_.grace_s * 1000)),
                  [&] { return hurried = stop_signals() > signals_seen; });
  for (std::size_t i = 0; i < procs_.children().size(); ++i) {
    const ChildProcess& c = procs_.children()[i];
    if (!already_failed.count(i) && c.failed()) {
      fail(LaunchFailure::Kind::kUncleanStop, c.ids,
           fmt::format("vehicle {} (pid {}) did not stop cleanly: {}{}", config::format_ids(c.ids),
                       c.pid, c.describe(),
                       !c.killed ? ""
                       : hurried ? " (killed on a second signal)"
                                 : " after the grace period"));
    }
  }
  if (radio_.running() > 0) {
    radio_.stop_all(std::chrono::seconds(5), [&] { return stop_signals() > signals_seen + 1; });
  }
  // The recorder after them, so that it has the vehicles' last samples.
  if (recorder_.running() > 0) {
    recorder_.stop_all(std::chrono::seconds(20), [&] { return stop_signals() > signals_seen + 1; });
    const ChildProcess& r = recorder_.children().front();
    if (r.failed()) {
      fail(LaunchFailure::Kind::kUncleanStop, {},
           fmt::format("the recorder (pid {}) did not stop cleanly: {}; see {}", r.pid,
                       r.describe(), r.log_path));
    } else {
      events_.info(
          fmt::format("recorded into {} (messages per topic: {})", record_file_, r.log_path));
    }
  }
  // The Discovery Servers last: every other process is a client.
  servers_.stop_all(std::chrono::seconds(5), [&] { return stop_signals() > signals_seen + 1; });
  for (const ChildProcess& c : servers_.children()) {
    if (c.failed()) {
      fail(LaunchFailure::Kind::kUncleanStop, {},
           fmt::format("a Discovery Server (pid {}) did not stop cleanly: {}; see {}", c.pid,
                       c.describe(), c.log_path));
    }
  }
}

}  // namespace swarm::gs::launching
