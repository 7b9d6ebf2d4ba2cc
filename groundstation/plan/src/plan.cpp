#include "swarm/groundstation/plan.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>
#include <set>

#include "swarm/groundstation/assignment.hpp"
#include "swarm/groundstation/closest_pair.hpp"

namespace swarm::gs {

namespace {

constexpr double kPi = std::numbers::pi;

// Duration of a smooth (cosine-profile) move by d within the options' share of the limits: the
// profile's peak speed is pi/2 d/T and its peak acceleration pi^2/2 d/T^2.
double move_duration(const Point3& d, const PlanOptions& o) {
  const double f = o.speed_fraction;
  const double axis[3] = {std::fabs(d.x), std::fabs(d.y), std::fabs(d.z)};
  double t = 0;
  for (int a = 0; a < 3; ++a) {
    if (axis[a] == 0) continue;
    const double v = (a == 2 ? o.limits.vertical_speed_m_s : o.limits.speed_m_s) * f;
    t = std::max(t, kPi * axis[a] / (2 * v));
    t = std::max(t, kPi * std::sqrt(axis[a] / (2 * o.limits.acceleration_m_s2 * f)));
  }
  return t;
}

double profile(double t, double duration) {
  return duration <= 0 ? 1.0 : 0.5 - 0.5 * std::cos(kPi * std::clamp(t / duration, 0.0, 1.0));
}

// Paths through a sequence of formations: in phase k every vehicle moves from phases[k] to
// phases[k+1], all on one time profile, so they start and arrive together.
std::map<std::uint16_t, Path> through_phases(const std::vector<Positions>& phases,
                                             const PlanOptions& o) {
  std::map<std::uint16_t, Path> paths;
  for (const auto& [id, p] : phases.front()) paths[id].points.push_back({0, p, 0, 0});
  double t0 = 0;
  for (std::size_t k = 0; k + 1 < phases.size(); ++k) {
    double duration = 0;
    for (const auto& [id, p] : phases[k])
      duration = std::max(duration, move_duration(phases[k + 1].at(id) - p, o));
    if (duration == 0) continue;
    // The last step is at least a millisecond: the wire carries times as float32.
    const int steps = std::max(1, static_cast<int>(std::ceil(duration / kPathStep_s - 0.01)));
    for (int i = 1; i <= steps; ++i) {
      const double t = i == steps ? duration : i * kPathStep_s;
      for (const auto& [id, p] : phases[k]) {
        paths[id].points.push_back(
            {t0 + t, lerp(p, phases[k + 1].at(id), profile(t, duration)), 0, 0});
      }
    }
    t0 += duration;
  }
  // A plan where nobody moves still has a start and an end.
  for (auto& [id, path] : paths) {
    if (path.points.size() == 1)
      path.points.push_back({kPathStep_s, path.points[0].position_m, 0, 0});
  }
  return paths;
}

double path_length(const Path& p) {
  double l = 0;
  for (std::size_t i = 1; i < p.points.size(); ++i)
    l += distance(p.points[i].position_m, p.points[i - 1].position_m);
  return l;
}

Plan finish(std::map<std::uint16_t, Path> paths, const PlanOptions& o) {
  Plan plan;
  for (const auto& [id, path] : paths) {
    if (path.points.size() > kMaxPathPoints) {
      throw PlanError(fmt::format(
          "vehicle {}: the plan has {} samples ({:.0f} s); a trajectory holds at most {} "
          "({:.0f} s at {} s per sample)",
          id, path.points.size(), path.duration_s(), kMaxPathPoints,
          (kMaxPathPoints - 1) * kPathStep_s, kPathStep_s));
    }
    for (std::size_t i = 1; i < path.points.size(); ++i) {
      if (!(static_cast<float>(path.points[i].t_s) > static_cast<float>(path.points[i - 1].t_s))) {
        throw PlanError(fmt::format(
            "vehicle {}: samples {} and {} are too close in time ({:.6f} s) to be told apart", id,
            i - 1, i, path.points[i].t_s));
      }
    }
    if (auto why = find_limit_violation(path, o.limits, o.governed)) {
      throw PlanError(fmt::format("vehicle {}: {}", id, why->text), *why);
    }
    plan.duration_s = std::max(plan.duration_s, path.duration_s());
    plan.peak_speed_m_s = std::max(plan.peak_speed_m_s, peak_speed_m_s(path));
    plan.total_travel_m += path_length(path);
  }
  plan.closest = min_separation(paths);
  plan.paths = std::move(paths);
  return plan;
}

double min_distance(const Positions& p) {
  double d = 1e9;
  for (auto a = p.begin(); a != p.end(); ++a) {
    for (auto b = std::next(a); b != p.end(); ++b) d = std::min(d, distance(a->second, b->second));
  }
  return d;
}

std::string describe(const Separation& s) {
  return fmt::format("vehicles {} and {} would come {:.2f} m apart at t = {:.1f} s", s.a, s.b,
                     s.min_m, s.at_s);
}

// Vehicles on their slots are as close as the slots: slots closer than separation + margin cannot be flown.
void check_slots_apart(const std::vector<Point3>& slots, const PlanOptions& o) {
  const double wanted = o.separation_m + o.margin_m;
  for (std::size_t i = 0; i < slots.size(); ++i) {
    for (std::size_t j = i + 1; j < slots.size(); ++j) {
      if (distance(slots[i], slots[j]) < wanted - 1e-9) {
        throw PlanError::unsafe(
            fmt::format("the formation's slots {} and {} are {:.2f} m apart: below the separation "
                        "{} m plus margin {} m",
                        i, j, distance(slots[i], slots[j]), o.separation_m, o.margin_m),
            distance(slots[i], slots[j]), wanted);
      }
    }
  }
}

// What the plan keeps between every pair: separation + margin, except that vehicles that start
// closer than that may stay that close, no closer. Throws if they already break the separation.
double required_separation_m(const Positions& from, const PlanOptions& o) {
  const double start_min = min_distance(from);
  if (start_min < o.separation_m) {
    throw PlanError::unsafe(
        fmt::format("two vehicles are already {:.2f} m apart, closer than the separation {} m",
                    start_min, o.separation_m),
        start_min, o.separation_m);
  }
  return std::min(o.separation_m + o.margin_m, start_min) - 1e-6;
}

// What every way of planning a formation works from.
struct FormationProblem {
  const Positions& from;
  const PlanOptions& o;
  std::vector<Point3> slots;
  double wanted_m;                                   // separation + margin
  double required_m;                                 // see required_separation_m
  std::vector<std::uint16_t> ids;                    // the vehicles, in the order of the rows below
  std::vector<std::vector<double>> travel, squared;  // [vehicle][slot]: the distance, its square
};

FormationProblem formation_problem(const Positions& from, std::vector<Point3> slots,
                                   double required_m, const PlanOptions& o) {
  FormationProblem f{from, o, std::move(slots), o.separation_m + o.margin_m, required_m, {},
                     {},   {}};
  for (const auto& [id, p] : from) {
    f.ids.push_back(id);
    f.travel.emplace_back();
    f.squared.emplace_back();
    for (const Point3& s : f.slots) {
      f.travel.back().push_back(distance(p, s));
      f.squared.back().push_back(distance(p, s) * distance(p, s));
    }
  }
  return f;
}

// Where each vehicle goes under an assignment (slot[i]: the slot of the i-th vehicle).
Positions goals_of(const FormationProblem& f, const std::vector<std::size_t>& slot) {
  Positions g;
  for (std::size_t i = 0; i < f.ids.size(); ++i) g[f.ids[i]] = f.slots[slot[i]];
  return g;
}

// The checked plan (see finish) with its assignment, its slots and how it was made safe.
Plan finished(const FormationProblem& f, std::map<std::uint16_t, Path> paths,
              const std::vector<std::size_t>& slot, std::vector<std::string> notes) {
  Plan p = finish(std::move(paths), f.o);
  for (std::size_t i = 0; i < f.ids.size(); ++i) p.slot[f.ids[i]] = slot[i];
  p.slots = f.slots;
  p.notes = std::move(notes);
  p.required_m = f.required_m;
  return p;
}

// 2. Least total squared travel: straight lines in step under that assignment do not cross
//    closer than the starts and goals are spaced (Turpin et al., CAPT, 2014).
std::optional<Plan> by_least_squared_travel(const FormationProblem& f,
                                            const std::vector<std::size_t>& shortest,
                                            const Separation& first) {
  const std::vector<std::size_t> capt = optimal_assignment(f.squared);
  if (capt == shortest) return std::nullopt;
  auto paths = through_phases({f.from, goals_of(f, capt)}, f.o);
  if (min_separation(paths).min_m >= f.required_m) {
    return finished(f, std::move(paths), capt,
                    {fmt::format("least total travel: {}; assigned by least squared travel instead",
                                 describe(first))});
  }
  return std::nullopt;
}

// The pairs of vehicles that would come closer than required on their direct paths.
std::set<std::pair<std::uint16_t, std::uint16_t>> conflicts_of(
    const std::map<std::uint16_t, Path>& direct, double required_m) {
  std::set<std::pair<std::uint16_t, std::uint16_t>> conflicts;
  for (auto a = direct.begin(); a != direct.end(); ++a) {
    for (auto b = std::next(a); b != direct.end(); ++b) {
      if (min_separation({{a->first, a->second}, {b->first, b->second}}).min_m < required_m) {
        conflicts.insert({a->first, b->first});
      }
    }
  }
  return conflicts;
}

// Greedy colouring of the conflict graph in id order: no two vehicles in conflict share a colour.
std::map<std::uint16_t, int> colour_conflicts(
    const std::vector<std::uint16_t>& ids,
    const std::set<std::pair<std::uint16_t, std::uint16_t>>& conflicts) {
  std::map<std::uint16_t, int> colour;
  for (std::uint16_t id : ids) {
    std::set<int> taken;
    for (const auto& [a, b] : conflicts) {
      if (a == id && colour.count(b)) taken.insert(colour[b]);
      if (b == id && colour.count(a)) taken.insert(colour[a]);
    }
    int c = 0;
    while (taken.count(c)) ++c;
    colour[id] = c;
  }
  return colour;
}

// 3. Altitude layers: vehicles that would meet climb to layers of their own (one per colour of
//    the conflict graph), cross, and descend onto their slots.
std::optional<Plan> on_altitude_layers(const FormationProblem& f,
                                       const std::map<std::uint16_t, Path>& direct,
                                       const Positions& goals,
                                       const std::vector<std::size_t>& shortest,
                                       const Separation& first) {
  const std::map<std::uint16_t, int> colour =
      colour_conflicts(f.ids, conflicts_of(direct, f.required_m));
  double top = 0;
  for (const auto& [id, p] : f.from) top = std::max({top, p.z, goals.at(id).z});
  int layers = 0;
  for (const auto& [id, c] : colour) layers = std::max(layers, c);
  if (top + layers * f.wanted_m <= f.o.limits.volume_max_m.z) {
    Positions up = f.from, across = goals;
    std::vector<std::uint16_t> layered;
    for (const auto& [id, c] : colour) {
      if (c == 0) continue;
      up[id].z = top + c * f.wanted_m;
      across[id].z = up[id].z;
      layered.push_back(id);
    }
    // Vehicles on layer 0 fly straight from start to slot during the crossing.
    auto paths = through_phases({f.from, up, across, goals}, f.o);
    if (min_separation(paths).min_m >= f.required_m) {
      return finished(
          f, std::move(paths), shortest,
          {fmt::format("in step: {}; vehicles {} crossed on altitude layers up to {:.2f} m",
                       describe(first), fmt::join(layered, ","), top + layers * f.wanted_m)});
    }
  }
  return std::nullopt;
}

// 4. One vehicle at a time, each while the others hold: a vehicle whose straight line passes
//    clear of everyone where they are goes next.
std::optional<Plan> one_at_a_time(const FormationProblem& f, const Positions& goals,
                                  const std::vector<std::size_t>& shortest,
                                  const Separation& first) {
  Positions now = f.from;
  std::vector<Positions> phases{f.from};
  std::vector<std::uint16_t> order, left = f.ids;
  while (!left.empty()) {
    bool moved = false;
    for (std::size_t k = 0; k < left.size() && !moved; ++k) {
      Positions next = now;
      next[left[k]] = goals.at(left[k]);
      if (min_separation(through_phases({now, next}, f.o)).min_m >= f.required_m) {
        phases.push_back(next);
        now = next;
        order.push_back(left[k]);
        left.erase(left.begin() + static_cast<long>(k));
        moved = true;
      }
    }
    if (!moved) break;
  }
  if (!left.empty()) return std::nullopt;
  return finished(f, through_phases(phases, f.o), shortest,
                  {fmt::format("in step: {}; vehicles moved one at a time, in the order {}",
                               describe(first), fmt::join(order, ","))});
}

}  // namespace

Point3 centroid(const Positions& p) {
  Point3 c;
  for (const auto& [id, q] : p) c = c + q;
  return p.empty() ? c : (1.0 / static_cast<double>(p.size())) * c;
}

Separation min_separation(const std::map<std::uint16_t, Path>& paths, double step_s) {
  Separation s;
  double end = 0;
  for (const auto& [id, p] : paths) end = std::max(end, p.duration_s());
  const int steps = static_cast<int>(std::ceil(end / step_s));
  std::vector<std::pair<std::uint16_t, const Path*>> list;
  for (const auto& [id, p] : paths) list.emplace_back(id, &p);
  std::vector<Point3> at(list.size());
  for (int k = 0; k <= steps; ++k) {
    const double t = std::min(end, k * step_s);
    for (std::size_t i = 0; i < list.size(); ++i) at[i] = list[i].second->at(t);
    // Only a pair closer than the closest so far changes the answer.
    if (const auto c = closest_pair_below(at, s.min_m)) {
      s = {c->distance_m, list[c->i].first, list[c->j].first, t};
    }
  }
  return s;
}

Path smooth_move(const Point3& from, const Point3& to, const PlanOptions& options) {
  return through_phases({{{0, from}}, {{0, to}}}, options).at(0);
}

const char* to_string(PlanError::Kind kind) {
  switch (kind) {
    case PlanError::Kind::kInvalid:
      return "invalid";
    case PlanError::Kind::kUnsafe:
      return "unsafe";
    case PlanError::Kind::kLimits:
      return "limits";
    case PlanError::Kind::kNoData:
      return "no_data";
    case PlanError::Kind::kClock:
      return "clock";
  }
  return "?";
}

Plan plan_formation(const Positions& from, const FormationSpec& spec, const PlanOptions& o) {
  if (from.empty()) throw PlanError("no vehicles to plan for");
  std::vector<Point3> slots = formation_slots(spec, from.size());
  check_slots_apart(slots, o);
  const double required = required_separation_m(from, o);
  const FormationProblem f = formation_problem(from, std::move(slots), required, o);

  // 1. Least total travel, everyone in step.
  const std::vector<std::size_t> shortest = optimal_assignment(f.travel);
  const Positions goals = goals_of(f, shortest);
  auto direct = through_phases({from, goals}, o);
  const Separation first = min_separation(direct);
  if (first.min_m >= required) return finished(f, std::move(direct), shortest, {});

  // Made safe, in this order of preference (2.-4.); each gives none when it does not keep them apart.
  if (auto p = by_least_squared_travel(f, shortest, first)) return std::move(*p);
  if (auto p = on_altitude_layers(f, direct, goals, shortest, first)) return std::move(*p);
  if (auto p = one_at_a_time(f, goals, shortest, first)) return std::move(*p);
  throw PlanError::unsafe(
      fmt::format("no safe plan: {} (at least {:.2f} m needed), and neither another assignment, "
                  "altitude layers nor one vehicle at a time keeps them apart",
                  describe(first), required),
      first.min_m, required);
}

Plan plan_group(const Positions& from, const Path& centre, bool rotate_with_yaw,
                const PlanOptions& o) {
  if (from.empty()) throw PlanError("no vehicles to plan for");
  if (centre.points.size() < 2) throw PlanError("a trajectory needs at least 2 points");
  if (auto why = find_limit_violation(centre, o.limits, o.governed))
    throw PlanError(why->text, *why);
  const Point3 c0 = centroid(from);
  // First, rigidly, to where the centre path begins.
  Path lead_in;
  if (distance(c0, centre.points.front().position_m) > 0.02)
    lead_in = smooth_move(c0, centre.points.front().position_m, o);
  const double t_in = lead_in.duration_s();
  const double yaw0 = centre.points.front().yaw_rad;
  std::map<std::uint16_t, Path> paths;
  for (const auto& [id, p] : from) {
    const Point3 offset = p - c0;
    Path& path = paths[id];
    for (const PathPoint& q : lead_in.points)
      path.points.push_back({q.t_s, q.position_m + offset, yaw0, 0});
    for (std::size_t i = lead_in.points.empty() ? 0 : 1; i < centre.points.size(); ++i) {
      const PathPoint& q = centre.points[i];
      const Point3 o_t = rotate_with_yaw ? rotate_z(offset, q.yaw_rad - yaw0) : offset;
      path.points.push_back({t_in + q.t_s, q.position_m + o_t, q.yaw_rad, q.line});
    }
  }
  Plan plan = finish(std::move(paths), o);
  const double start_min = min_distance(from);
  const double required = std::min(o.separation_m + o.margin_m, start_min) - 1e-6;
  if (plan.closest.min_m < required) {
    throw PlanError::unsafe(fmt::format("no safe plan: {} (at least {:.2f} m needed)",
                                        describe(plan.closest), required),
                            plan.closest.min_m, required);
  }
  plan.required_m = required;
  if (t_in > 0)
    plan.notes.push_back(fmt::format("first {:.1f} s: to the trajectory's start", t_in));
  return plan;
}

}  // namespace swarm::gs
