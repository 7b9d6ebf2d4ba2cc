#include "swarm/groundstation/closest_pair.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace swarm::gs {

std::optional<ClosestPair> closest_pair_below(const std::vector<Point3>& points, double below_m) {
  if (points.size() < 2 || !(below_m > 0)) return std::nullopt;
  // Sweep along x: a pair closer than the bound is less than the bound apart in x, so each point
  // is compared only with those after it in x order within the bound (and only those within it in
  // y and z are measured).
  std::vector<std::size_t> by_x(points.size());
  std::iota(by_x.begin(), by_x.end(), std::size_t{0});
  std::sort(by_x.begin(), by_x.end(),
            [&](std::size_t a, std::size_t b) { return points[a].x < points[b].x; });
  std::optional<ClosestPair> best;
  for (std::size_t k = 0; k < by_x.size(); ++k) {
    const Point3& p = points[by_x[k]];
    for (std::size_t l = k + 1; l < by_x.size(); ++l) {
      const Point3& q = points[by_x[l]];
      if (q.x - p.x >= below_m) break;
      if (std::fabs(q.y - p.y) >= below_m || std::fabs(q.z - p.z) >= below_m) continue;
      const std::size_t i = std::min(by_x[k], by_x[l]), j = std::max(by_x[k], by_x[l]);
      const double d = distance(points[i], points[j]);
      if (d >= below_m) continue;
      // The least distance, then the least i, then the least j: what a scan of every i < j in
      // order keeps first.
      if (!best || d < best->distance_m ||
          (d == best->distance_m && (i < best->i || (i == best->i && j < best->j)))) {
        best = ClosestPair{d, i, j};
      }
    }
  }
  return best;
}

}  // namespace swarm::gs
