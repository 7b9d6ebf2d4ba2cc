// Planning cost: a formation for N vehicles hovering on a 1 m grid, planned as `swarm-gs formation
// grid --spacing 1.2` plans it (plan_formation: the least-travel assignment, cubic in N, then the
// separation check of every sample), without DDS. Two cases: the grid straight ahead, and the grid
// turned 40 degrees (paths that cross, so the plan has to be made safe), in a 60 m flight volume.
// Run: build/bin/bench_plan [--vehicles 10,100,500,1000]
// Prints a table, and one JSON object per line for BENCHMARKS.md.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "swarm/groundstation/plan.hpp"

namespace {

using namespace swarm::gs;

std::vector<int> parse_list(const char* text) {
  std::vector<int> out;
  std::stringstream in(text);
  for (std::string item; std::getline(in, item, ',');) out.push_back(std::stoi(item));
  return out;
}

Positions hovering_grid(int n) {
  const int side = static_cast<int>(std::ceil(std::sqrt(n)));
  Positions p;
  for (int k = 0; k < n; ++k) {
    p[static_cast<std::uint16_t>(k + 1)] = {(k % side) - 0.5 * (side - 1),
                                            (k / side) - 0.5 * (side - 1), 1.0};
  }
  return p;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<int> sizes{10, 100, 500, 1000};
  for (int i = 1; i + 1 < argc; i += 2) {
    if (std::strcmp(argv[i], "--vehicles") == 0) sizes = parse_list(argv[i + 1]);
  }
  std::printf("%-8s %-10s %10s %10s %10s  %s\n", "vehicles", "case", "plan [s]", "flight [s]",
              "closest", "how");
  for (const int n : sizes) {
    for (const double heading_deg : {0.0, 40.0}) {
      FormationSpec spec;
      spec.shape = FormationSpec::Shape::kGrid;
      spec.spacing_m = 1.2;
      spec.heading_rad = heading_deg * M_PI / 180.0;
      spec.centre_m = {0, 0, 1.5};
      PlanOptions o;
      // A flight volume that holds the turned grid of a thousand (37 m across, 49 m turned).
      o.limits.volume_min_m = {-30, -30, 0};
      o.limits.volume_max_m = {30, 30, 3.5};
      const Positions from = hovering_grid(n);
      const auto start = std::chrono::steady_clock::now();
      std::string how, error;
      Plan plan;
      try {
        plan = plan_formation(from, spec, o);
        how = plan.notes.empty() ? "direct" : plan.notes.front();
      } catch (const std::exception& e) {
        error = e.what();
      }
      const double s =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      const std::string name = heading_deg == 0 ? "straight" : "turned";
      std::printf("%-8d %-10s %10.3f %10.1f %10.2f  %s\n", n, name.c_str(), s, plan.duration_s,
                  plan.closest.min_m, error.empty() ? how.substr(0, 60).c_str() : error.c_str());
      std::printf("%s\n", nlohmann::json{{"bench", "plan"},
                                         {"vehicles", n},
                                         {"case", name},
                                         {"seconds", s},
                                         {"flight_s", plan.duration_s},
                                         {"closest_m", plan.closest.min_m},
                                         {"how", how},
                                         {"error", error}}
                              .dump()
                              .c_str());
    }
  }
  return 0;
}
