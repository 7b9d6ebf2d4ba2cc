// The grid's closest pair is the scan of every pair's: the same pair, ties included, on scattered
// and on lattice points (where many pairs tie), for bounds from below the closest to past all.
#include "swarm/groundstation/closest_pair.hpp"

#include <gtest/gtest.h>

#include <random>

namespace swarm::gs {
namespace {

std::optional<ClosestPair> every_pair(const std::vector<Point3>& points, double below_m) {
  std::optional<ClosestPair> best;
  for (std::size_t i = 0; i < points.size(); ++i) {
    for (std::size_t j = i + 1; j < points.size(); ++j) {
      const double d = distance(points[i], points[j]);
      if (d < below_m && (!best || d < best->distance_m)) best = ClosestPair{d, i, j};
    }
  }
  return best;
}

void expect_same(const std::vector<Point3>& points, double below_m) {
  const auto want = every_pair(points, below_m);
  const auto got = closest_pair_below(points, below_m);
  ASSERT_EQ(got.has_value(), want.has_value()) << "bound " << below_m;
  if (!want) return;
  EXPECT_EQ(got->distance_m, want->distance_m) << "bound " << below_m;
  EXPECT_EQ(got->i, want->i) << "bound " << below_m;
  EXPECT_EQ(got->j, want->j) << "bound " << below_m;
}

TEST(ClosestPair, TheGridFindsWhatEveryPairFinds) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> where(-40.0, 40.0);
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<Point3> points(200 + 37 * trial);
    for (Point3& p : points) p = {where(rng), where(rng), 0.5 * where(rng)};
    for (double bound : {1e-3, 0.3, 1.0, 2.5, 10.0, 1e9}) expect_same(points, bound);
  }
}

TEST(ClosestPair, TiesGoToTheFirstPairInScanOrder) {
  std::vector<Point3> lattice;
  for (int y = 0; y < 30; ++y) {
    for (int x = 0; x < 30; ++x)
      lattice.push_back({1.25 * x - 17.0, 1.25 * y - 3.0, 1.0});  // exact in binary
  }
  std::shuffle(lattice.begin(), lattice.end(), std::mt19937(3));
  for (double bound : {1.25, 1.2500001, 1.8, 5.0, 1e9}) expect_same(lattice, bound);
  EXPECT_FALSE(closest_pair_below(lattice, 1.25).has_value());  // not closer than 1.25
  EXPECT_FALSE(closest_pair_below({{0, 0, 0}}, 1.0).has_value());
  EXPECT_FALSE(closest_pair_below({{0, 0, 0}, {0, 0, 0.5}}, 0.0).has_value());
}

}  // namespace
}  // namespace swarm::gs
