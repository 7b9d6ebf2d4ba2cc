// The closest pair among points, the way min_separation needs it at every sample of a plan: only
// pairs closer than a bound count, so a sweep along x within the bound finds them with a few
// dozen distances per point (a thousand vehicles: tens of thousands per sample instead of half a
// million).
#pragma once

#include <cstddef>
#include <optional>
#include <vector>

#include "swarm/groundstation/geometry.hpp"

namespace swarm::gs {

struct ClosestPair {
  double distance_m = 0;
  std::size_t i = 0, j = 0;  // i < j
};

// The pair closer than below_m with the least distance, of those the one with the least i, then
// the least j (what a scan of every i < j in order finds first); nullopt if none is closer.
std::optional<ClosestPair> closest_pair_below(const std::vector<Point3>& points, double below_m);

}  // namespace swarm::gs
