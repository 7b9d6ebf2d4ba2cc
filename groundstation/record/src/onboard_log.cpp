#include "swarm/groundstation/onboard_log.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>

#include "swarm/groundstation/cdr_decode.hpp"
#include "swarm/groundstation/swarm_view.hpp"

namespace swarm::gs {

OnboardLog read_onboard_log(mcap::McapReader& reader, std::uint16_t vehicle_id,
                            double min_altitude_m,
                            const std::function<void(std::uint64_t, std::uint64_t)>& progress) {
  struct Step {
    std::uint64_t stamp_ns;
    bool airborne;
    double altitude_m;
    double input[3];
    double measurement[3];
  };
  std::vector<Step> steps;
  std::set<std::uint16_t> logged;
  std::size_t undecodable = 0;
  const std::string topic = fmt::format("vehicle/{}/log", vehicle_id);
  reader.read(
      [&](const mcap::McapMessage& m) {
        const mcap::McapChannel& c = reader.channels().at(m.channel_id);
        const auto s = reader.schemas().find(c.schema_id);
        if (s == reader.schemas().end() || s->second.name != "swarm::msg::VehicleLog") return;
        msg::VehicleLog l;
        if (!decode_cdr<msg::VehicleLogPubSubType>(m.data.data(), m.data.size(), l)) {
          undecodable += c.topic == topic;
          return;
        }
        logged.insert(l.vehicle_id());
        if (l.vehicle_id() != vehicle_id) return;
        Step st{l.stamp_ns(), airborne(l.mode()), l.axis()[2].estimate()[0], {}, {}};
        for (std::size_t a = 0; a < 3; ++a) {
          const msg::AxisLog& x = l.axis()[a];
          st.input[a] = x.input();
          // Only samples the estimator accepted: the others are sensor faults.
          st.measurement[a] = x.sampled() && x.verdict() == 0
                                  ? x.measurement()
                                  : std::numeric_limits<double>::quiet_NaN();
        }
        steps.push_back(st);
      },
      progress);
  if (steps.empty()) {
    std::string held;
    for (std::uint16_t id : logged) held += (held.empty() ? "" : ", ") + std::to_string(id);
    IdentifyError e(
        IdentifyError::Kind::kNoVehicleLog,
        fmt::format(
            "holds no onboard log of vehicle {} ({}); identification needs every control step, "
            "written by "
            "`swarm-agent run --log FILE.mcap` or `swarm-agent experiment --log FILE.mcap`",
            vehicle_id,
            held.empty() ? "no vehicle's onboard log at all" : "it holds vehicles " + held) +
            (reader.truncated() ? "; " + reader.warning() : ""));
    e.vehicles_held.assign(logged.begin(), logged.end());
    throw e;
  }
  std::sort(steps.begin(), steps.end(),
            [](const Step& a, const Step& b) { return a.stamp_ns < b.stamp_ns; });
  OnboardLog log;
  log.vehicle_id = vehicle_id;
  log.steps = steps.size();
  log.warning = reader.warning();
  if (undecodable > 0) {
    log.warning += fmt::format("{}{} records of {} do not decode and were skipped",
                               log.warning.empty() ? "" : "; ", undecodable, topic);
  }
  std::vector<std::uint64_t> d;
  for (std::size_t i = 1; i < steps.size(); ++i)
    d.push_back(steps[i].stamp_ns - steps[i - 1].stamp_ns);
  if (!d.empty()) {
    std::nth_element(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2), d.end());
    log.period_s = static_cast<double>(d[d.size() / 2]) * 1e-9;
  }
  const auto period_ns = static_cast<std::uint64_t>(std::llround(log.period_s * 1e9));
  for (std::size_t i = 0; i < steps.size(); ++i) {
    const Step& s = steps[i];
    // A missing step breaks the equal spacing the fit relies on: the stretch ends there.
    const bool gap = i > 0 && s.stamp_ns - steps[i - 1].stamp_ns > period_ns + period_ns / 2;
    log.gaps += gap;
    const bool usable = s.airborne && s.altitude_m >= min_altitude_m && !gap;
    log.usable_steps += usable;
    for (int a = 0; a < 3; ++a) {
      log.axis[a].input.push_back(s.input[a]);
      log.axis[a].measurement.push_back(s.measurement[a]);
      log.axis[a].usable.push_back(usable);
    }
  }
  return log;
}

}  // namespace swarm::gs
