// swarm-agent provision --id N --out FILE: the provisioning record of one vehicle (its radio id,
// key and API mode from the radios file, and where it stands), the 48 bytes a programmer writes into the MCU's last
// flash sector beside the image (firmware/provisioning.hpp), e.g.
//   st-flash write FILE 0x080E0000
// and what swarm-gs launch loads into QEMU's flash for a vehicle with `firmware: qemu`.
#include <spdlog/spdlog.h>

#include <cstring>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "cli.hpp"
#include "swarm/config/config_reader.hpp"
#include "swarm/config/radios_config.hpp"
#include "swarm/firmware/provisioning.hpp"

namespace swarm::agent::cli {

namespace {

struct Options {
  int id = 0;
  std::string radios;
  fw::XbeeApiMode api_mode = fw::kDefaultApiMode;
  std::string out;
  std::vector<double> start{0, 0, 0};
  bool json = false;
};

int run(const Options& o) {
  const std::string path = o.radios.empty() ? config_dir() + "/radios.yaml" : o.radios;
  config::RadiosConfig radios;
  try {
    radios = config::load_radios(path);
  } catch (const config::ConfigError& e) {
    spdlog::error("{}", e.what());
    return 2;
  }
  const config::RadioEntry* entry = radios.find(static_cast<std::uint16_t>(o.id));
  if (!entry) {
    spdlog::error("--id {}: {} has no radio for that vehicle", o.id, path);
    return 2;
  }
  fw::Provisioning p;
  p.vehicle_id = entry->vehicle_id;
  p.api_mode = o.api_mode;
  std::memcpy(p.key.bytes, entry->key.data(), sizeof p.key.bytes);
  for (int a = 0; a < 3; ++a) p.start_m[a] = static_cast<fw::Real>(o.start[a]);
  std::uint8_t record[fw::kProvisioningBytes];
  const std::size_t n = fw::encode(p, record, sizeof record);
  if (n == 0) {
    spdlog::error("--start: {},{},{} is not a start (finite, within 65 m of the origin)",
                  o.start[0], o.start[1], o.start[2]);
    return 2;
  }
  if (!write_if_changed(o.out, std::string(reinterpret_cast<const char*>(record), n))) return 1;
  if (o.json) {
    std::cout << nlohmann::json{{"vehicle_id", p.vehicle_id},
                                {"api_mode", fw::ap_parameter(o.api_mode)},
                                {"file", o.out},
                                {"bytes", n},
                                {"radios", path},
                                {"start_m", o.start}}
                     .dump()
              << '\n';
  }
  return 0;
}

}  // namespace

Command add_provision(CLI::App& app) {
  auto o = std::make_shared<Options>();
  CLI::App* sub = app.add_subcommand(
      "provision",
      "Write a vehicle's provisioning record (radio id, key, API mode) for the MCU's flash");
  sub->add_option("--id", o->id, "Vehicle id (1-65535), as in the radios file")
      ->required()
      ->check(CLI::Range(1, 65535));
  sub->add_option("--radios", o->radios, "Radios file (default configs/radios.yaml)");
  swarm::cli::add_api_mode_option(*sub, o->api_mode, "The module's API mode (AP)");
  sub->add_option("--start", o->start,
                  "Where the vehicle stands when it boots, x,y,z [m] (default 0,0,0)")
      ->delimiter(',')
      ->check(kFinite)
      ->expected(3);
  sub->add_option("--out", o->out, "File to write the 32-byte record to")->required();
  sub->add_flag("--json", o->json, "Print what was written as one JSON object");
  return {sub, [o] { return run(*o); }};
}

}  // namespace swarm::agent::cli
