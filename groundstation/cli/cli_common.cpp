// What the subcommands share: the progress of long reads.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <memory>

#include "cli.hpp"

namespace swarm::gs::cli {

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
