#include "swarm/groundstation/closest_pair.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <unordered_map>

namespace swarm::gs {

namespace {

// Keeps the better of two candidates: less distance, then less i, then less j.
void keep(std::optional<ClosestPair>& best, double d, std::size_t i, std::size_t j) {
  if (!best || d < best->distance_m ||
      (d == best->distance_m && (i < best->i || (i == best->i && j < best->j)))) {
    best = ClosestPair{d, i, j};
  }
}

std::optional<ClosestPair> by_every_pair(const std::vector<Point3>& points, double below_m) {
  std::optional<ClosestPair> best;
  for (std::size_t i = 0; i < points.size(); ++i) {
    for (std::size_t j = i + 1; j < points.size(); ++j) {
      const double d = distance(points[i], points[j]);
      if (d < below_m) keep(best, d, i, j);
    }
  }
  return best;
}

}  // namespace

std::optional<ClosestPair> closest_pair_below(const std::vector<Point3>& points, double below_m) {
  if (points.size() < 2 || !(below_m > 0)) return std::nullopt;
  // Cells of the bound's size: a pair closer than it is in one cell or in two that touch. Cell
  // coordinates must fit 21 bits each; a bound too small for the extent (or infinite) scans every
  // pair instead.
  double extent = 0;
  for (const Point3& p : points)
    extent = std::max({extent, std::fabs(p.x), std::fabs(p.y), std::fabs(p.z)});
  const double cells = extent / below_m;
  if (!std::isfinite(cells) || cells > 1e6 || points.size() < 32) {
    return by_every_pair(points, below_m);
  }
  constexpr std::int64_t kOffset = 1 << 20;
  const auto cell = [&](double v) { return static_cast<std::int64_t>(std::floor(v / below_m)); };
  const auto key = [&](std::int64_t cx, std::int64_t cy, std::int64_t cz) {
    return ((cx + kOffset) << 42) | ((cy + kOffset) << 21) | (cz + kOffset);
  };
  std::unordered_map<std::int64_t, std::vector<std::size_t>> grid;
  grid.reserve(points.size());
  for (std::size_t i = 0; i < points.size(); ++i)
    grid[key(cell(points[i].x), cell(points[i].y), cell(points[i].z))].push_back(i);
  std::optional<ClosestPair> best;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const std::int64_t cx = cell(points[i].x), cy = cell(points[i].y), cz = cell(points[i].z);
    for (std::int64_t dx = -1; dx <= 1; ++dx) {
      for (std::int64_t dy = -1; dy <= 1; ++dy) {
        for (std::int64_t dz = -1; dz <= 1; ++dz) {
          const auto it = grid.find(key(cx + dx, cy + dy, cz + dz));
          if (it == grid.end()) continue;
          for (std::size_t j : it->second) {
            if (j <= i) continue;
            const double d = distance(points[i], points[j]);
            if (d < below_m) keep(best, d, i, j);
          }
        }
      }
    }
  }
  return best;
}

}  // namespace swarm::gs
