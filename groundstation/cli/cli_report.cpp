// swarm-gs report FILE.mcap [--json]: the numbers of a recorded flight (see flight_report.hpp).
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "cli.hpp"
#include "swarm/cli/json_output.hpp"
#include "swarm/groundstation/flight_plots.hpp"
#include "swarm/groundstation/flight_report.hpp"
#include "swarm/groundstation/vehicle_json.hpp"

namespace swarm::gs::cli {

namespace {

struct ReportOptions {
  std::string file;
  bool json = false;
  std::string plot_dir;
};

double round2(double v) { return std::round(v * 100) / 100; }

nlohmann::json axes(const DeviationStats* s) {
  nlohmann::json j;
  const char* names[] = {"x", "y", "z"};
  for (int a = 0; a < 3; ++a)
    j[names[a]] = {{"sigma", round2(s[a].sigma_cm)}, {"max", round2(s[a].max_cm)}};
  return j;
}

nlohmann::json to_json(const FlightReport& r) {
  nlohmann::json vehicles = nlohmann::json::array();
  for (const VehicleFlight& v : r.vehicles) {
    nlohmann::json j;
    j["id"] = v.id;
    j["tracking_cm"] = axes(v.tracking);
    j["true_tracking_cm"] =
        v.true_tracking ? axes(v.true_tracking->data()) : nlohmann::json(nullptr);
    j["samples"] = v.tracking[0].samples;
    j["flight_s"] = round2(v.flight_s);
    nlohmann::json modes = nlohmann::json::array();
    for (const auto& [t, m] : v.modes) modes.push_back({{"t_s", round2(t)}, {"mode", m}});
    j["modes"] = modes;
    j["link"] = {{"kind", v.link_kind}};
    if (v.link) {
      j["link"].update(gs::link_stats_json(*v.link));
    }
    vehicles.push_back(j);
  }
  nlohmann::json swarm;
  if (r.min_separation_m >= 0) {
    swarm = {{"min_separation_m", std::round(r.min_separation_m * 1000) / 1000},
             {"at_s", round2(r.min_separation_at_s)},
             {"between", {r.closest_a, r.closest_b}},
             {"from", r.separation_source}};
  } else {
    swarm = {{"min_separation_m", nullptr}, {"at_s", nullptr}};
  }
  return {{"vehicles", vehicles},
          {"swarm", swarm},
          {"duration_s", round2(r.duration_s)},
          {"truncated", r.truncated}};
}

std::string table(const FlightReport& r) {
  std::string out = fmt::format("{:>5} | {:>27} | {:>27} | {:>8}\n", "id",
                                "estimate - reference (cm)", "truth - reference (cm)", "flight");
  out += fmt::format("{:>5} | {:>6} {:>6} {:>6} {:>6} | {:>6} {:>6} {:>6} {:>6} | {:>8}\n", "",
                     "sig_x", "max_x", "sig_y", "max_y", "sig_x", "max_x", "sig_y", "max_y", "s");
  for (const VehicleFlight& v : r.vehicles) {
    const auto& t = v.tracking;
    std::string truth = fmt::format("{:>27}", "-");
    if (v.true_tracking) {
      const auto& u = *v.true_tracking;
      truth = fmt::format("{:6.2f} {:6.2f} {:6.2f} {:6.2f}", u[0].sigma_cm, u[0].max_cm,
                          u[1].sigma_cm, u[1].max_cm);
    }
    out += fmt::format("{:>5} | {:6.2f} {:6.2f} {:6.2f} {:6.2f} | {} | {:8.1f}\n", v.id,
                       t[0].sigma_cm, t[0].max_cm, t[1].sigma_cm, t[1].max_cm, truth, v.flight_s);
  }
  if (r.min_separation_m >= 0) {
    out += fmt::format("closest approach: {:.3f} m, vehicles {} and {} at t = {:.1f} s ({})\n",
                       r.min_separation_m, r.closest_a, r.closest_b, r.min_separation_at_s,
                       r.separation_source);
  }
  return out;
}

int run_report(const ReportOptions& o) {
  try {
    mcap::McapReader reader(o.file);
    const FlightReport r = flight_report(reader, read_progress(o.file));
    if (r.truncated) spdlog::warn("{}", r.warning);
    if (r.vehicles.empty()) {
      return swarm::cli::refuse(o.json, 1, "no_telemetry",
                                fmt::format("{}: no telemetry in it", o.file), {{"file", o.file}});
    }
    std::cout << (o.json ? to_json(r).dump() + "\n" : table(r)) << std::flush;
    if (!o.plot_dir.empty()) {
      std::error_code ec;
      std::filesystem::create_directories(o.plot_dir, ec);
      if (ec) {
        // The report is out already: the error is the log's (a second document would break --json).
        spdlog::error("{}: {}", o.plot_dir, ec.message());
        return 1;
      }
      try {
        const auto files = write_flight_plots(r, o.plot_dir);
        spdlog::info("{} pictures in {}", files.size(), o.plot_dir);
      } catch (const std::runtime_error& e) {
        spdlog::error("{}", e.what());
        return 1;
      }
    }
  } catch (const mcap::McapReadError& e) {
    return swarm::cli::refuse(o.json, 2, to_string(e.kind()), e.what(), mcap_error_where(e));
  }
  return 0;
}

}  // namespace

Command add_report(CLI::App& app) {
  auto o = std::make_shared<ReportOptions>();
  CLI::App* sub = app.add_subcommand(
      "report",
      "The numbers of a recorded flight (thesis Table 8.1), per vehicle and for the swarm");
  sub->add_option("file", o->file, "MCAP recording")->required();
  sub->add_flag("--json", o->json,
                "Print one JSON object {\"vehicles\":[...],\"swarm\":{...}}, or the error "
                "{\"error\":{\"kind\":...,\"file\":...}}");
  sub->add_option("--plot", o->plot_dir,
                  "Also write pictures (SVG) here: reference, estimate, truth per axis, "
                  "disturbance, the swarm from above");
  return {sub, [o] { return run_report(*o); }};
}

}  // namespace swarm::gs::cli
