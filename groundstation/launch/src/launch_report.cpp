// The launch's report as JSON: names of enums as strings, times in seconds, absent values null.
#include <nlohmann/json.hpp>

#include "swarm/groundstation/launch.hpp"

namespace swarm::gs {

nlohmann::json to_json(const StepRecord& r) {
  nlohmann::json problems = nlohmann::json::array();
  for (const StepProblem& p : r.problems) {
    problems.push_back(
        {{"vehicle", p.vehicle}, {"problem", to_string(p.kind)}, {"reason", p.reason}});
  }
  const auto time = [](double t) { return t < 0 ? nlohmann::json() : nlohmann::json(t); };
  return {{"step", r.number},
          {"text", r.text},
          {"line", r.line},
          {"outcome", to_string(r.outcome)},
          {"started_s", time(r.started_s)},
          {"ended_s", time(r.ended_s)},
          {"failure", r.failure},
          {"problems", problems}};
}

nlohmann::json to_json(const LaunchFailure& f) {
  return {{"kind", to_string(f.kind)}, {"vehicles", f.vehicles}, {"reason", f.reason}};
}

nlohmann::json to_json(const LaunchFailsafe& f) {
  return {{"vehicle", f.vehicle}, {"failsafe", f.failsafe}, {"t_s", f.t_s}};
}

nlohmann::json to_json(const LaunchLanding& l) {
  return {
      {"outcome", to_string(l.outcome)}, {"flying", l.flying}, {"still_flying", l.still_flying}};
}

nlohmann::json to_json(const LaunchReport& r) {
  nlohmann::json steps = nlohmann::json::array();
  for (const StepRecord& s : r.steps) steps.push_back(to_json(s));
  nlohmann::json failures = nlohmann::json::array();
  for (const LaunchFailure& f : r.failures) failures.push_back(to_json(f));
  nlohmann::json failsafes = nlohmann::json::array();
  for (const LaunchFailsafe& f : r.failsafes) failsafes.push_back(to_json(f));
  nlohmann::json commands = nlohmann::json::array();
  for (const VehicleCommands& c : r.commands) {
    commands.push_back({{"vehicle", c.vehicle},
                        {"executed", c.executed},
                        {"refused", c.refused},
                        {"resends_answered", c.resends_answered}});
  }
  const nlohmann::json j = {
      {"scenario", r.scenario},
      {"domain", r.domain},
      {"vehicles", r.vehicles},
      {"processes", r.processes},
      {"vehicles_per_process", r.vehicles_per_process},
      {"discovery", r.discovery},
      {"discovery_servers", r.discovery_servers},
      {"log_dir", r.log_dir},
      {"record", r.record.empty() ? nlohmann::json() : nlohmann::json(r.record)},
      {"speed", r.speed},
      {"end", to_string(r.end)},
      {"end_text", r.end_text},
      {"discovered_s", r.discovered_s ? nlohmann::json(*r.discovered_s) : nlohmann::json()},
      {"simulated_s", r.simulated_s},
      {"flown_s", r.flown_s},
      {"wall_s", r.wall_s},
      {"steps", steps},
      {"failures", failures},
      {"failsafes", failsafes},
      {"landing", to_json(r.landing)},
      {"commands", commands},
      {"exit_code", r.exit_code},
  };
  return j;
}

}  // namespace swarm::gs
