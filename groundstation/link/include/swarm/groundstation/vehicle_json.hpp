// The swarm as JSON, one shape wherever it is shown: `swarm-gs status --json`, the dashboard's
// state, and the answers to commands (the CLI's --json and the dashboard's).
#pragma once

#include <chrono>
#include <nlohmann/json.hpp>

#include "swarm/groundstation/commander.hpp"
#include "swarm/groundstation/swarm_view.hpp"

namespace swarm::gs {

// {"id", "mode", "state", "link", "position_m", "velocity_m_s", "disturbance_m_s2",
// "reference_m", "stamp_ns" (the last telemetry's swarm-clock stamp, as a string; all null before
// telemetry), "failsafe" ({"cause", "action"} or null),
// "failsafe_present" (causes in effect, once a status came), "last_seen_s"}.
nlohmann::json vehicle_json(const VehicleView& v, std::chrono::steady_clock::time_point now);

// A bridge's statistics of one radio link: {"frames_good", "frames_bad_checksum", "packets_bad",
// "bytes_per_s_up", "bytes_per_s_down", "delivery_failures", "retries", "latency_estimate_s"}.
nlohmann::json link_stats_json(const msg::LinkStats& l);

// "accepted", "refused", "no_answer".
const char* to_string(CommandOutcome::Result r);
// {"vehicle", "result", "reason", "mode_after" (null if unanswered), "answer_s" (likewise)}.
nlohmann::json outcome_json(const CommandOutcome& o);

}  // namespace swarm::gs
