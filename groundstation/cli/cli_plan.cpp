// swarm-gs formation | trajectory | goto: plans for the targets from where they are, prints the
// plan, and (unless --dry-run) sends it with a ready barrier and one start time, then waits until
// every vehicle has flown it.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <numbers>
#include <optional>
#include <thread>

#include "cli.hpp"
#include "swarm/cli/json_output.hpp"
#include "swarm/config/ids.hpp"
#include "swarm/groundstation/commander.hpp"
#include "swarm/groundstation/mission.hpp"
#include "swarm/groundstation/plan_sender.hpp"

namespace swarm::gs::cli {

namespace {

struct PlanCli {
  std::string command;  // formation, trajectory, goto
  bool json = false;
  std::string agents = "all";
  double wait_s = 10.0;   // at most
  double settle_s = 1.0;  // all: nothing new heard for this long
  double separation_m = 0.5;
  double margin_m = 0.15;
  double lead_s = 2.0;
  double timeout_s = 5.0;
  bool governed = false;
  bool allow_partial = false;
  bool dry_run = false;
  bool no_wait = false;
  // What to fly, filled by the subcommand's own options.
  MissionStep step;
  std::vector<double> centre, to, position;
  std::string shape, kind, axis = "y", points, offsets;
  double heading_deg = 0;
};

std::vector<Point3> parse_points(const std::string& text, const char* option) {
  std::vector<Point3> out;
  std::size_t at = 0;
  while (at < text.size()) {
    const std::size_t end = std::min(text.find(';', at), text.size());
    const std::string one = text.substr(at, end - at);
    double x, y, z;
    char tail;
    if (std::sscanf(one.c_str(), " %lf , %lf , %lf %c", &x, &y, &z, &tail) != 3) {
      throw CLI::ValidationError(option, fmt::format("'{}' is not x,y,z", one));
    }
    out.push_back({x, y, z});
    at = end + 1;
  }
  return out;
}

std::string describe(const Plan& plan, const Positions& from) {
  std::string out;
  for (const auto& [id, path] : plan.paths) {
    const Point3 a = from.at(id), b = path.points.back().position_m;
    out += fmt::format(
        "  vehicle {:>3}: ({:6.2f} {:6.2f} {:5.2f}) -> ({:6.2f} {:6.2f} {:5.2f}){}\n", id, a.x, a.y,
        a.z, b.x, b.y, b.z, plan.slot.count(id) ? fmt::format("  slot {}", plan.slot.at(id)) : "");
  }
  if (plan.paths.size() > 1) {
    out += fmt::format(
        "minimum separation {:.2f} m (vehicles {} and {} at t = {:.1f} s); kept at least {:.2f} "
        "m\n",
        plan.closest.min_m, plan.closest.a, plan.closest.b, plan.closest.at_s, plan.required_m);
  }
  out += fmt::format("duration {:.1f} s, peak speed {:.2f} m/s, total travel {:.2f} m\n",
                     plan.duration_s, plan.peak_speed_m_s, plan.total_travel_m);
  for (const std::string& n : plan.notes) out += "note: " + n + "\n";
  return out;
}

nlohmann::json vec3(const Point3& p) { return {p.x, p.y, p.z}; }

nlohmann::json plan_json(const Plan& plan, const Positions& from) {
  nlohmann::json vehicles = nlohmann::json::array();
  for (const auto& [id, path] : plan.paths) {
    vehicles.push_back(
        {{"id", id},
         {"from_m", vec3(from.at(id))},
         {"to_m", vec3(path.points.back().position_m)},
         {"slot", plan.slot.count(id) ? nlohmann::json(plan.slot.at(id)) : nlohmann::json()}});
  }
  const bool pairs = plan.paths.size() > 1;  // a closest approach needs two
  return {{"vehicles", vehicles},
          {"min_separation_m", pairs ? nlohmann::json(plan.closest.min_m) : nlohmann::json()},
          {"closest", pairs ? nlohmann::json({plan.closest.a, plan.closest.b}) : nlohmann::json()},
          {"closest_at_s", pairs ? nlohmann::json(plan.closest.at_s) : nlohmann::json()},
          {"required_separation_m", plan.required_m},
          {"duration_s", plan.duration_s},
          {"peak_speed_m_s", plan.peak_speed_m_s},
          {"total_travel_m", plan.total_travel_m},
          {"notes", plan.notes}};
}

nlohmann::json problems_json(const std::vector<SendProblem>& problems) {
  nlohmann::json out = nlohmann::json::array();
  for (const SendProblem& p : problems) {
    out.push_back({{"vehicle", p.vehicle}, {"problem", to_string(p.kind)}, {"reason", p.reason}});
  }
  return out;
}

// Where a refused plan breaks what: the trajectory file, the limit, the separation.
nlohmann::json plan_error_where(const PlanError& e) {
  nlohmann::json where = nlohmann::json::object();
  if (!e.file().empty()) where["file"] = e.file();
  if (const auto& l = e.limit()) {
    where["limit"] = {{"kind", to_string(l->kind)}, {"axis", l->axis},     {"value", l->value},
                      {"limit", l->limit},          {"from_s", l->from_s}, {"to_s", l->to_s},
                      {"lines", l->lines}};
  }
  if (e.kind() == PlanError::Kind::kUnsafe) {
    where.update({{"distance_m", e.distance_m()}, {"required_m", e.required_m()}});
  }
  return where;
}

// What --json prints at the end: the command, its targets and plan, what became of it (outcome:
// planned, started, done, refused, not_started, unfinished) and why (error).
class PlanReport {
 public:
  explicit PlanReport(const PlanCli& c)
      : json_(c.json),
        out_{{"command", c.command},
             {"dry_run", c.dry_run},
             {"targets", nlohmann::json::array()},
             {"plan", nullptr},
             {"flying", nlohmann::json::array()},
             {"left_out", nlohmann::json::array()},
             {"unfinished", nlohmann::json::array()}} {}
  nlohmann::json& operator[](const char* key) { return out_[key]; }
  int finish(int status, const char* outcome) {
    if (json_) {
      out_["outcome"] = outcome;
      std::cout << out_.dump(2) << std::endl;
    }
    return status;
  }
  // Said in the log, and the error of the report.
  int refuse(int status, const char* outcome, const std::string& kind, const std::string& message,
             const nlohmann::json& where = nlohmann::json::object()) {
    spdlog::error("{}", message);
    out_["error"] = swarm::cli::error_json(kind, message, where);
    return finish(status, outcome);
  }
  // Where the plan's words go: stdout, or with --json (stdout is the report's) the log's stream.
  std::ostream& text() const { return json_ ? std::cerr : std::cout; }

 private:
  bool json_;
  nlohmann::json out_;
};

// Each step below returns nothing to go on, or the exit status once the report is finished.
using Ended = std::optional<int>;

// Listens until every target has told where it is (all: until discovery has settled, at most the
// wait); for all, the targets are those heard. Refused if none was.
Ended find_targets(const Common& common, const PlanCli& c, SwarmView& view,
                   std::vector<std::uint16_t>& targets, PlanReport& report) {
  if (!targets.empty()) {
    const auto until = clock_type::now() + std::chrono::duration_cast<clock_type::duration>(
                                               std::chrono::duration<double>(c.wait_s));
    const auto ready = [&] {
      for (std::uint16_t id : targets) {
        const auto it = view.vehicles().find(id);
        if (it == view.vehicles().end() || !it->second.telemetry || !it->second.status)
          return false;
      }
      return true;
    };
    for (view.poll(); !ready() && clock_type::now() < until; view.poll())
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    return std::nullopt;
  }
  listen_until_settled(view, c.wait_s, c.settle_s);
  for (const auto& [id, v] : view.vehicles()) {
    if (v.telemetry && v.status && v.state() == VehicleState::kOk) targets.push_back(id);
  }
  if (targets.empty()) {
    return report.refuse(
        1, "refused", "no_vehicles",
        fmt::format("no vehicle answered on domain {} within {} s", common.domain, c.wait_s),
        {{"domain", common.domain}, {"wait_s", c.wait_s}});
  }
  return std::nullopt;
}

// The plan from where the targets are; refused if it cannot be made.
Ended make_plan(const PlanCli& c, const SwarmView& view, const std::vector<std::uint16_t>& targets,
                const PlanOptions& o, PlanInputs& in, Plan& plan, PlanReport& report) {
  try {
    in = plan_inputs(view, targets);
    double spread_s = 0;
    view.swarm_clock_ns(targets, &spread_s);
    if (spread_s > 0.1 * in.clock_rate) {
      throw PlanError(
          fmt::format("the targets disagree on the swarm clock by {:.2f} s: fly them from one "
                      "launch (swarm-gs launch), or in real time (speed 1)",
                      spread_s),
          PlanError::Kind::kClock);
    }
    plan = plan_step(c.step, in, o);
  } catch (const PathFileError& e) {
    return report.refuse(
        2, "refused", "bad_file", e.what(),
        {{"file", e.file()}, {"line", e.line() > 0 ? nlohmann::json(e.line()) : nlohmann::json()}});
  } catch (const FormationError& e) {
    return report.refuse(2, "refused", "bad_formation", e.what());
  } catch (const PlanError& e) {
    return report.refuse(1, "refused", to_string(e.kind()), fmt::format("refused: {}", e.what()),
                         plan_error_where(e));
  }
  report["plan"] = plan_json(plan, in.from);
  return std::nullopt;
}

// Sends the plan and waits for its ready barrier: nothing once started; if it failed, the
// targets are told to hold.
Ended start_plan(const PlanCli& c, SwarmView& view, Commander& commander, PlanSender& sender,
                 const std::vector<std::uint16_t>& targets, PlanReport& report) {
  PlanSender::State st;
  while ((st = sender.poll(view.swarm_clock_ns(targets))) != PlanSender::State::kStarted &&
         st != PlanSender::State::kFailed) {
    view.poll();
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  for (const std::string& w : sender.warnings()) spdlog::warn("{}", w);
  report["left_out"] = problems_json(sender.left_out());
  if (st == PlanSender::State::kFailed) {
    spdlog::error("{}", sender.failure());
    // Whoever had scheduled the plan holds instead of starting it alone.
    commander.send(targets, msg::CMD_HOLD, 0,
                   std::chrono::milliseconds(static_cast<long>(c.timeout_s * 1000)));
    report["error"] = swarm::cli::error_json(to_string(sender.failure_kind()), sender.failure(),
                                             {{"problems", problems_json(sender.problems())}});
    return report.finish(1, "not_started");
  }
  report["flying"] = sender.flying();
  return std::nullopt;
}

// Until every vehicle has flown it (on the swarm clock's rate; a minute to spare); refused, with
// them, if some did not.
Ended wait_until_flown(const PlanCli& c, SwarmView& view, const PlanSender& sender,
                       const PlanInputs& in, const Plan& plan, PlanReport& report) {
  const double rate = in.clock_rate;
  const auto deadline =
      clock_type::now() +
      std::chrono::duration_cast<clock_type::duration>(
          std::chrono::duration<double>((c.lead_s + plan.duration_s) / std::max(rate, 0.01) + 60));
  std::vector<std::uint16_t> left;
  while (clock_type::now() < deadline) {
    view.poll();
    left = unfinished(view, sender);
    if (left.empty()) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  if (!left.empty()) {
    report["unfinished"] = left;
    std::string why;
    nlohmann::json reasons = nlohmann::json::object();
    for (std::uint16_t id : left) {
      const char* reason = to_string(plan_progress(view, sender, id));
      reasons[std::to_string(id)] = reason;
      why += fmt::format("{}{}: {}", why.empty() ? "" : "; ", id, reason);
    }
    return report.refuse(
        1, "unfinished", "unfinished",
        fmt::format("vehicles {} did not finish the plan ({})", config::format_ids(left), why),
        {{"vehicles", left}, {"reasons", reasons}});
  }
  return std::nullopt;
}

int run_plan(const Common& common, PlanCli& c) {
  PlanReport report(c);
  std::vector<std::uint16_t> targets;
  try {
    targets = config::parse_ids(c.agents);
  } catch (const std::invalid_argument& e) {
    return report.refuse(2, "refused", "bad_option", fmt::format("--agents: {}", e.what()),
                         {{"option", "--agents"}});
  }
  idl::Participant participant(common.domain, "swarm-gs plan");
  SwarmView view(participant);
  Commander commander(participant);
  PlanSender sender(participant);
  if (const Ended e = find_targets(common, c, view, targets, report)) return *e;
  c.step.agents = targets;
  report["targets"] = targets;
  PlanOptions o;
  o.separation_m = c.separation_m;
  o.margin_m = c.margin_m;
  o.governed = c.governed;
  PlanInputs in;
  Plan plan;
  if (const Ended e = make_plan(c, view, targets, o, in, plan, report)) return *e;
  report.text() << "plan for vehicles " << config::format_ids(targets) << ":\n"
                << describe(plan, in.from) << std::flush;
  if (c.dry_run) return report.finish(0, "planned");

  c.step.lead_s = c.lead_s;
  c.step.ack_timeout_s = c.timeout_s;
  c.step.allow_partial = c.allow_partial;
  sender.begin(plan, send_options(c.step, in, o));
  if (const Ended e = start_plan(c, view, commander, sender, targets, report)) return *e;
  report.text() << fmt::format(
                       "started: {} vehicles begin together {} s (swarm clock) after all were "
                       "ready\n",
                       sender.flying().size(), c.lead_s)
                << std::flush;
  if (c.no_wait) return report.finish(0, "started");
  if (const Ended e = wait_until_flown(c, view, sender, in, plan, report)) return *e;
  report.text() << "done: every vehicle has flown its path and holds\n";
  return report.finish(0, "done");
}

// Options every plan command shares.
void add_plan_options(CLI::App* sub, PlanCli& c) {
  sub->add_option("--agents", c.agents, "Targets: all, or ids and ranges like 1,3-5");
  sub->add_option("--wait", c.wait_s, "Listen at most this long for the targets [s]")
      ->check(CLI::Range(0.0, 600.0));
  sub->add_option("--settle", c.settle_s,
                  "With --agents all: discovery has settled once nothing new was heard for this "
                  "long [s]")
      ->check(CLI::Range(0.1, 60.0));
  sub->add_option("--separation", c.separation_m, "Distance every pair keeps [m]")
      ->check(CLI::Range(0.05, 100.0));
  sub->add_option("--margin", c.margin_m,
                  "Planned on top of the separation for estimate drift and tracking [m]")
      ->check(CLI::Range(0.0, 100.0));
  sub->add_option("--lead", c.lead_s,
                  "Start this long after every vehicle is ready [s, swarm clock]")
      ->check(CLI::Range(0.2, 60.0));
  sub->add_option("--timeout", c.timeout_s, "Wait this long for the vehicles' answers [s]")
      ->check(CLI::Range(0.1, 600.0));
  sub->add_flag("--governed", c.governed,
                "Let the vehicles' governors slow a too fast plan instead of refusing it");
  sub->add_flag("--allow-partial", c.allow_partial,
                "Start without vehicles that are not ready (if still safe)");
  sub->add_flag("--dry-run", c.dry_run, "Print the plan; send nothing");
  sub->add_flag("--no-wait", c.no_wait,
                "Return once started instead of when every vehicle is done");
  sub->add_flag("--json", c.json,
                "At the end, print one JSON object on stdout: the targets, the plan (each "
                "vehicle's start and end, minimum separation, duration), the outcome (planned, "
                "started, done, refused, not_started, unfinished), the vehicles flying and left "
                "out and why, or the error (kind, message, file, limit, ...); the plan's text goes "
                "to stderr");
}

Point3 point3(const std::vector<double>& v) { return {v[0], v[1], v[2]}; }

constexpr double kDeg = std::numbers::pi / 180.0;

// The formation's options into its mission step, then the plan flown.
int fly_formation(const Common& common, PlanCli& f) {
  f.step.action = MissionStep::Action::kFormation;
  parse_shape(f.shape, &f.step.formation.shape);
  f.step.formation.heading_rad = f.heading_deg * kDeg;
  f.step.centre_given = !f.centre.empty();
  if (f.step.centre_given) f.step.formation.centre_m = point3(f.centre);
  try {
    if (!f.offsets.empty()) f.step.formation.offsets_m = parse_points(f.offsets, "--offsets");
  } catch (const CLI::ValidationError& e) {
    return PlanReport(f).refuse(2, "refused", "bad_option", e.what(), {{"option", "--offsets"}});
  }
  return run_plan(common, f);
}

Command add_formation(CLI::App& app, const Common& common) {
  auto f = std::make_shared<PlanCli>();
  f->command = "formation";
  CLI::App* fm = app.add_subcommand("formation", "Fly the targets into a formation");
  fm->add_option("shape", f->shape, "line, column, grid, circle, wedge or custom")
      ->required()
      ->check(CLI::IsMember({"line", "column", "grid", "circle", "wedge", "custom"}));
  fm->add_option("--spacing", f->step.formation.spacing_m, "Between neighbours [m]")
      ->check(CLI::Range(0.1, 100.0));
  fm->add_option("--radius", f->step.formation.radius_m, "circle: radius [m] (0: from the spacing)")
      ->check(CLI::Range(0.0, 1000.0));
  fm->add_option("--heading", f->heading_deg,
                 "Direction the formation faces [deg from east, counter-clockwise]")
      ->check(CLI::Range(-360.0, 360.0));
  fm->add_option("--centre", f->centre, "Centre x,y,z [m] (default: where the targets are)")
      ->delimiter(',')
      ->expected(3);
  fm->add_option("--offsets", f->offsets, "custom: slot offsets \"x,y,z;x,y,z;...\" [m]");
  add_plan_options(fm, *f);
  return {fm, [f, &common] { return fly_formation(common, *f); }};
}

// The trajectory's options into its path, each kind's required one checked, then the plan flown.
int fly_trajectory(const Common& common, PlanCli& t) {
  t.step.action = MissionStep::Action::kTrajectory;
  PathSpec& ps = t.step.path;
  parse_path_kind(t.kind, &ps.kind);
  ps.angle_rad = t.heading_deg * kDeg;
  ps.axis = t.axis == "x" ? 0 : t.axis == "y" ? 1 : 2;
  if (!t.centre.empty()) {
    ps.has_centre = true;
    ps.centre_m = point3(t.centre);
  }
  const auto missing = [&](const char* what) {
    return PlanReport(t).refuse(2, "refused", "bad_option",
                                fmt::format("{} is required for this kind", what),
                                {{"option", what}});
  };
  if (ps.kind == PathSpec::Kind::kLine) {
    if (t.to.empty()) return missing("--to");
    ps.to_m = point3(t.to);
  }
  if (ps.kind == PathSpec::Kind::kFile && ps.file.empty()) return missing("--file");
  if (ps.kind == PathSpec::Kind::kRotate && ps.angle_rad == 0) return missing("--angle");
  if (ps.kind == PathSpec::Kind::kWaypoints) {
    if (t.points.empty()) return missing("--points");
    try {
      ps.waypoints_m = parse_points(t.points, "--points");
    } catch (const CLI::ValidationError& e) {
      return PlanReport(t).refuse(2, "refused", "bad_option", e.what(), {{"option", "--points"}});
    }
  }
  return run_plan(common, t);
}

Command add_trajectory(CLI::App& app, const Common& common) {
  auto t = std::make_shared<PlanCli>();
  t->command = "trajectory";
  CLI::App* tr =
      app.add_subcommand("trajectory", "Fly the targets, as a rigid group, along a trajectory");
  tr->add_option("kind", t->kind, "line, circle, sine, figure8, waypoints, file or rotate")
      ->required()
      ->check(CLI::IsMember({"line", "circle", "sine", "figure8", "waypoints", "file", "rotate"}));
  PathSpec& p = t->step.path;
  tr->add_option("--to", t->to, "line: end x,y,z [m]")->delimiter(',')->expected(3);
  tr->add_option("--speed", p.speed_m_s,
                 "line, waypoints: cruise speed [m/s] (default: the limits')")
      ->check(CLI::Range(0.0, 10.0));
  tr->add_option("--centre", t->centre,
                 "circle: centre x,y,z [m] (default: radius west of the group)")
      ->delimiter(',')
      ->expected(3);
  tr->add_option("--radius", p.radius_m, "circle: radius [m]")->check(CLI::Range(0.05, 1000.0));
  tr->add_option("--period", p.period_s, "circle, sine, figure8: one cycle [s]")
      ->check(CLI::Range(0.5, 1e5));
  tr->add_option("--cycles", p.cycles, "circle, sine, figure8: how many")
      ->check(CLI::Range(0.01, 1000.0));
  tr->add_option("--axis", t->axis, "sine: x, y or z")->check(CLI::IsMember({"x", "y", "z"}));
  tr->add_option("--amplitude", p.amplitude_m, "sine: amplitude; figure8: half width [m]")
      ->check(CLI::Range(0.01, 1000.0));
  tr->add_option("--points", t->points, "waypoints: \"x,y,z;x,y,z;...\" [m]");
  tr->add_option("--file", p.file, "file: CSV t,x,y,z[,yaw] with a header (s, m, rad)");
  tr->add_option("--angle", t->heading_deg,
                 "rotate: turn the group about its centre [deg, counter-clockwise]")
      ->check(CLI::Range(-3600.0, 3600.0));
  add_plan_options(tr, *t);
  return {tr, [t, &common] { return fly_trajectory(common, *t); }};
}

Command add_goto(CLI::App& app, const Common& common) {
  auto g = std::make_shared<PlanCli>();
  g->command = "goto";
  CLI::App* gt = app.add_subcommand("goto", "Fly the targets (as a rigid group) to a point");
  gt->add_option("position", g->position, "x,y,z [m]: where the target (the group's centre) goes")
      ->required()
      ->delimiter(',')
      ->expected(3);
  add_plan_options(gt, *g);
  return {gt, [g, &common] {
            g->step.action = MissionStep::Action::kGoto;
            g->step.path.kind = PathSpec::Kind::kGoto;
            g->step.path.to_m = point3(g->position);
            return run_plan(common, *g);
          }};
}

}  // namespace

std::vector<Command> add_plan_commands(CLI::App& app, const Common& common) {
  return {add_formation(app, common), add_trajectory(app, common), add_goto(app, common)};
}

}  // namespace swarm::gs::cli
