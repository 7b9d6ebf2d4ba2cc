// What the subcommands share: the status table and the progress of long reads.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <memory>

#include "cli.hpp"

namespace swarm::gs::cli {

std::string status_table(const SwarmView& view, clock_type::time_point now) {
  std::string out = fmt::format("{:>5} {:<15} {:<8} {:<4} {:>22} {:>8} {:>8}  {}\n", "id", "mode",
                                "state", "link", "position_m", "dist_y", "age_s", "failsafe");
  for (const auto& [id, v] : view.vehicles()) {
    std::string pos = "-";
    double dist = 0;
    if (v.telemetry) {
      const msg::Vec3& p = v.telemetry->position_m();
      pos = fmt::format("{:6.2f} {:6.2f} {:6.2f}", p.x(), p.y(), p.z());
      dist = v.telemetry->disturbance_m_s2().y();
    }
    out += fmt::format("{:>5} {:<15} {:<8} {:<4} {:>22} {:8.3f} {:8.2f}  {}\n", id, v.mode_name(),
                       to_string(v.state()), v.link_name(), pos, dist,
                       std::chrono::duration<double>(now - v.last_seen).count(), v.failsafe_text());
  }
  return out;
}


std::function<void(std::uint64_t, std::uint64_t)> read_progress(const std::string& what) {
  auto last = std::make_shared<int>(-1);
  return [what, last](std::uint64_t done, std::uint64_t total) {
    const int pct = total ? static_cast<int>(100 * done / total) : 100;
    if (pct / 10 > *last / 10 || (*last < 0 && pct > 0)) {
      if (total > (64u << 20) || pct == 100) spdlog::info("{}: {}%", what, pct);
      *last = pct;
    }
  };
}

}  // namespace swarm::gs::cli
