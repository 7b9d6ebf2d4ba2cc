#include "swarm/groundstation/vehicle_json.hpp"

#include "swarm/firmware/failsafe.hpp"

namespace swarm::gs {

namespace {
nlohmann::json vec(const msg::Vec3& v) { return {v.x(), v.y(), v.z()}; }
}  // namespace

nlohmann::json vehicle_json(const VehicleView& v, std::chrono::steady_clock::time_point now) {
  nlohmann::json j;
  j["id"] = v.id;
  j["mode"] = v.mode_name();
  j["state"] = to_string(v.state());
  j["link"] = v.link_name();
  if (v.telemetry) {
    j["position_m"] = vec(v.telemetry->position_m());
    j["velocity_m_s"] = vec(v.telemetry->velocity_m_s());
    j["disturbance_m_s2"] = vec(v.telemetry->disturbance_m_s2());
    j["reference_m"] = vec(v.telemetry->reference_m());
    // A string: a swarm-clock nanosecond count does not fit a JSON reader's double.
    j["stamp_ns"] = std::to_string(v.telemetry->sample_stamp_ns());
  } else {
    j["position_m"] = j["velocity_m_s"] = j["disturbance_m_s2"] = j["reference_m"] = nullptr;
    j["stamp_ns"] = nullptr;
  }
  if (v.status && v.status->failsafe_cause() != msg::FAILSAFE_NONE) {
    j["failsafe"] = {
        {"cause", fw::to_string(static_cast<fw::FailsafeCause>(v.status->failsafe_cause()))},
        {"action", fw::to_string(static_cast<fw::FailsafeAction>(v.status->failsafe_action()))}};
  } else {
    j["failsafe"] = nullptr;
  }
  if (v.status) {
    nlohmann::json present = nlohmann::json::array();
    for (int cause = 1; cause < fw::kFailsafeCauseCount; ++cause) {
      if (v.status->failsafe_present() & (1u << cause)) {
        present.push_back(fw::to_string(static_cast<fw::FailsafeCause>(cause)));
      }
    }
    j["failsafe_present"] = present;
  }
  j["last_seen_s"] = std::chrono::duration<double>(now - v.last_seen).count();
  return j;
}

nlohmann::json link_stats_json(const msg::LinkStats& l) {
  return {{"frames_good", l.frames_good()},
          {"frames_bad_checksum", l.frames_bad_checksum()},
          {"packets_bad", l.packets_bad()},
          {"bytes_per_s_up", l.bytes_per_s_up()},
          {"bytes_per_s_down", l.bytes_per_s_down()},
          {"delivery_failures", l.delivery_failures()},
          {"retries", l.retries()},
          {"latency_estimate_s", l.latency_estimate_s()}};
}

const char* to_string(CommandOutcome::Result r) {
  switch (r) {
    case CommandOutcome::Result::kAccepted:
      return "accepted";
    case CommandOutcome::Result::kRefused:
      return "refused";
    case CommandOutcome::Result::kNoAnswer:
      return "no_answer";
  }
  return "?";
}

nlohmann::json outcome_json(const CommandOutcome& o) {
  const bool answered = o.result != CommandOutcome::Result::kNoAnswer;
  return {{"vehicle", o.id},
          {"result", to_string(o.result)},
          {"reason", o.reason},
          {"mode_after", answered ? nlohmann::json(to_string(o.mode_after)) : nlohmann::json()},
          {"answer_s", answered ? nlohmann::json(o.answer_s) : nlohmann::json()}};
}

}  // namespace swarm::gs
