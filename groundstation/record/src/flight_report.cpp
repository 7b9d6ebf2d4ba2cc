#include "swarm/groundstation/flight_report.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <iterator>
#include <map>
#include <optional>

#include "swarm/groundstation/cdr_decode.hpp"
#include "swarm/groundstation/geometry.hpp"
#include "swarm/groundstation/swarm_view.hpp"

namespace swarm::gs {

namespace {

// The simulated truth at a telemetry stamp: the sample of that stamp (a simulated vehicle stamps
// both from one step), else between the two samples around it when they are less than 0.1 s apart
// (a hardware-in-the-loop plant samples on its own clock).
std::optional<Point3> truth_at(const std::map<std::uint64_t, Point3>& truth, std::uint64_t stamp) {
  const auto hi = truth.lower_bound(stamp);
  if (hi != truth.end() && hi->first == stamp) return hi->second;
  if (hi == truth.end() || hi == truth.begin()) return std::nullopt;
  const auto lo = std::prev(hi);
  const std::uint64_t gap = hi->first - lo->first;
  if (gap > 100'000'000) return std::nullopt;
  const double w = static_cast<double>(stamp - lo->first) / static_cast<double>(gap);
  return lerp(lo->second, hi->second, w);
}

bool controlled(msg::FlightMode m) { return m == msg::MODE_HOLD || m == msg::MODE_TRACKING; }

struct Sample {
  double t_s;
  Point3 p;
};

DeviationStats stats(const std::vector<double>& d) {
  DeviationStats s;
  s.samples = d.size();
  if (d.empty()) return s;
  double mean = 0;
  for (double v : d) mean += v;
  mean /= static_cast<double>(d.size());
  double var = 0;
  for (double v : d) {
    var += (v - mean) * (v - mean);
    s.max_cm = std::max(s.max_cm, std::fabs(v) * 100);
  }
  s.sigma_cm = std::sqrt(var / static_cast<double>(d.size())) * 100;
  return s;
}

Point3 at(const std::vector<Sample>& s, double t) {
  const auto hi =
      std::lower_bound(s.begin(), s.end(), t, [](const Sample& a, double v) { return a.t_s < v; });
  if (hi == s.begin()) return hi->p;
  if (hi == s.end()) return s.back().p;
  const auto lo = std::prev(hi);
  return lerp(lo->p, hi->p, (t - lo->t_s) / (hi->t_s - lo->t_s));
}

struct Telem {
  std::uint64_t stamp;
  msg::FlightMode mode;
  Point3 est, ref, dist;
};

// What the report is made from: the messages it uses, by vehicle, and the span of their log times.
struct Recorded {
  std::map<std::uint16_t, std::vector<Telem>> telemetry;
  std::map<std::uint16_t, std::map<std::uint64_t, Point3>> truth;  // by sample stamp
  std::map<std::uint16_t, msg::LinkStats> links;                   // the last of each vehicle
  std::uint64_t first_log = 0, last_log = 0;
};

// Messages of other types, and those that do not decode, are left out.
void add_message(const std::string& type, const mcap::McapMessage& m, Recorded& rec) {
  if (type == "swarm::msg::Telemetry") {
    msg::Telemetry t;
    if (!decode_cdr<msg::TelemetryPubSubType>(m.data.data(), m.data.size(), t)) return;
    rec.telemetry[t.vehicle_id()].push_back(
        {t.sample_stamp_ns(),
         t.mode(),
         {t.position_m().x(), t.position_m().y(), t.position_m().z()},
         {t.reference_m().x(), t.reference_m().y(), t.reference_m().z()},
         {t.disturbance_m_s2().x(), t.disturbance_m_s2().y(), t.disturbance_m_s2().z()}});
  } else if (type == "swarm::msg::SimTruth") {
    msg::SimTruth t;
    if (!decode_cdr<msg::SimTruthPubSubType>(m.data.data(), m.data.size(), t)) return;
    rec.truth[t.vehicle_id()][t.sample_stamp_ns()] = {t.position_m().x(), t.position_m().y(),
                                                      t.position_m().z()};
  } else if (type == "swarm::msg::LinkStats") {
    msg::LinkStats l;
    if (decode_cdr<msg::LinkStatsPubSubType>(m.data.data(), m.data.size(), l))
      rec.links[l.vehicle_id()] = l;
  }
}

Recorded read_recording(mcap::McapReader& reader,
                        const std::function<void(std::uint64_t, std::uint64_t)>& progress) {
  Recorded rec;
  reader.read(
      [&](const mcap::McapMessage& m) {
        if (!rec.first_log) rec.first_log = m.log_time_ns;
        rec.last_log = std::max(rec.last_log, m.log_time_ns);
        const auto& c = reader.channels().at(m.channel_id);
        const auto s = reader.schemas().find(c.schema_id);
        if (s != reader.schemas().end()) add_message(s->second.name, m, rec);
      },
      progress);
  return rec;
}

// Sorts each vehicle's telemetry by stamp; returns the earliest stamp, from which the report's
// times count.
std::uint64_t sort_by_stamp(std::map<std::uint16_t, std::vector<Telem>>& telemetry) {
  std::uint64_t t0 = ~0ULL;
  for (auto& [id, ts] : telemetry) {
    std::sort(ts.begin(), ts.end(),
              [](const Telem& a, const Telem& b) { return a.stamp < b.stamp; });
    if (!ts.empty()) t0 = std::min(t0, ts.front().stamp);
  }
  return t0;
}

double seconds_since(std::uint64_t stamp, std::uint64_t t0) {
  return static_cast<double>(stamp - t0) * 1e-9;
}

// Estimate and truth minus reference, per axis, while the vehicle held or tracked.
struct Deviations {
  std::vector<double> estimate[3], truth[3];
};

// The vehicle's mode timeline, flight time and samples from its telemetry (in stamp order); its
// estimates go to `estimates`, its deviations to `dev`.
void add_telemetry(const std::vector<Telem>& ts, const std::map<std::uint64_t, Point3>& tr,
                   std::uint64_t t0, VehicleFlight& v, std::vector<Sample>& estimates,
                   Deviations& dev) {
  const auto rel = [&](std::uint64_t stamp) { return seconds_since(stamp, t0); };
  for (std::size_t i = 0; i < ts.size(); ++i) {
    const Telem& t = ts[i];
    if (v.modes.empty() || v.modes.back().second != to_string(t.mode))
      v.modes.emplace_back(rel(t.stamp), to_string(t.mode));
    if (i > 0 && airborne(ts[i - 1].mode))
      v.flight_s += static_cast<double>(t.stamp - ts[i - 1].stamp) * 1e-9;
    estimates.push_back({rel(t.stamp), t.est});
    FlightSample fs{rel(t.stamp), t.est, t.ref, t.dist, false, {}};
    const std::optional<Point3> truth_here = truth_at(tr, t.stamp);
    if (truth_here) {
      fs.has_truth = true;
      fs.truth = *truth_here;
    }
    v.samples.push_back(fs);
    if (!controlled(t.mode)) continue;
    dev.estimate[0].push_back(t.est.x - t.ref.x);
    dev.estimate[1].push_back(t.est.y - t.ref.y);
    dev.estimate[2].push_back(t.est.z - t.ref.z);
    if (truth_here) {
      dev.truth[0].push_back(truth_here->x - t.ref.x);
      dev.truth[1].push_back(truth_here->y - t.ref.y);
      dev.truth[2].push_back(truth_here->z - t.ref.z);
    }
  }
}

// The truth's statistics only for a vehicle whose truth was recorded while under control.
void set_tracking(const Deviations& dev, VehicleFlight& v) {
  for (int a = 0; a < 3; ++a) v.tracking[a] = stats(dev.estimate[a]);
  if (!dev.truth[0].empty()) {
    std::array<DeviationStats, 3> s;
    for (int a = 0; a < 3; ++a) s[static_cast<std::size_t>(a)] = stats(dev.truth[a]);
    v.true_tracking = s;
  }
}

void set_link(const std::map<std::uint16_t, msg::LinkStats>& links, VehicleFlight& v) {
  if (const auto l = links.find(v.id); l != links.end()) {
    v.link = l->second;
    v.link_kind = l->second.link() == msg::LINK_XBEE ? "xbee" : "dds";
  }
}

VehicleFlight vehicle_flight(std::uint16_t id, const std::vector<Telem>& ts,
                             const std::map<std::uint64_t, Point3>& tr, std::uint64_t t0,
                             const std::map<std::uint16_t, msg::LinkStats>& links,
                             std::vector<Sample>& estimates) {
  VehicleFlight v;
  v.id = id;
  Deviations dev;
  add_telemetry(ts, tr, t0, v, estimates, dev);
  set_tracking(dev, v);
  set_link(links, v);
  return v;
}

// The truth from the first telemetry stamp on (the report's times count from there).
std::vector<Sample> truth_path(const std::map<std::uint64_t, Point3>& tr, std::uint64_t t0) {
  std::vector<Sample> path;
  for (const auto& [stamp, p] : tr) {
    if (stamp >= t0) path.push_back({seconds_since(stamp, t0), p});
  }
  return path;
}

// Closest approach, on a common 20 ms grid over the time every vehicle was recorded.
void set_closest_approach(const std::map<std::uint16_t, std::vector<Sample>>& paths,
                          FlightReport& r) {
  if (paths.size() < 2) return;
  double from = -1e18, to = 1e18;
  for (const auto& [id, p] : paths) {
    if (p.empty()) continue;
    from = std::max(from, p.front().t_s);
    to = std::min(to, p.back().t_s);
  }
  r.min_separation_m = 1e9;
  for (double t = from; t <= to; t += 0.02) {
    for (auto a = paths.begin(); a != paths.end(); ++a) {
      for (auto b = std::next(a); b != paths.end(); ++b) {
        const double d = distance(at(a->second, t), at(b->second, t));
        if (d < r.min_separation_m) {
          r.min_separation_m = d;
          r.min_separation_at_s = t;
          r.closest_a = a->first;
          r.closest_b = b->first;
        }
      }
    }
  }
  if (r.min_separation_m == 1e9) r.min_separation_m = -1;
}

}  // namespace

FlightReport flight_report(mcap::McapReader& reader,
                           const std::function<void(std::uint64_t, std::uint64_t)>& progress) {
  Recorded rec = read_recording(reader, progress);
  FlightReport r;
  r.truncated = reader.truncated();
  r.warning = reader.warning();
  r.duration_s = static_cast<double>(rec.last_log - rec.first_log) * 1e-9;
  const std::uint64_t t0 = sort_by_stamp(rec.telemetry);
  std::map<std::uint16_t, std::vector<Sample>> estimate_paths,
      truth_paths;  // only vehicles with samples
  for (const auto& [id, ts] : rec.telemetry) {
    const auto& tr = rec.truth[id];
    std::vector<Sample> estimates;
    r.vehicles.push_back(vehicle_flight(id, ts, tr, t0, rec.links, estimates));
    if (!estimates.empty()) estimate_paths[id] = std::move(estimates);
    if (std::vector<Sample> p = truth_path(tr, t0); !p.empty()) truth_paths[id] = std::move(p);
  }
  // The closest approach from the simulated truth when every vehicle has it, else from the estimates.
  const bool use_truth = !truth_paths.empty() && truth_paths.size() == estimate_paths.size();
  r.separation_source = use_truth ? "truth" : "estimate";
  set_closest_approach(use_truth ? truth_paths : estimate_paths, r);
  return r;
}

}  // namespace swarm::gs
