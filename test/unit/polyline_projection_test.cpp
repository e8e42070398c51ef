// Polyline::project on long polylines (searched by chunks) against a plain scan of every segment written here.

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "interaction_lane_grid/core/common/geometry.hpp"

namespace core = interaction_lane_grid::core;

namespace {

// Closest segment by brute force: the first of the equally close ones, as the API documents.
std::size_t closestSegment(const std::vector<core::Point2>& pts, const core::Point2& p, double* dist) {
  std::size_t best = 0;
  double best_d2 = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i + 1 < pts.size(); ++i) {
    const core::Point2 d = pts[i + 1] - pts[i];
    const double len2 = d.squaredNorm();
    const double t = len2 > 0.0 ? std::clamp((p - pts[i]).dot(d) / len2, 0.0, 1.0) : 0.0;
    const double d2 = (p - (pts[i] + t * d)).squaredNorm();
    if (d2 < best_d2) {
      best_d2 = d2;
      best = i;
    }
  }
  *dist = std::sqrt(best_d2);
  return best;
}

}  // namespace

TEST(PolylineProjection, LongWindingPolylineMatchesAFullScan) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> turn(-0.6, 0.6), step(0.2, 3.0), where(-200.0, 600.0);
  for (int trial = 0; trial < 5; ++trial) {
    std::vector<core::Point2> pts{{0.0, 0.0}};
    double heading = 0.0;
    for (int i = 0; i < 1500; ++i) {
      heading += turn(rng);
      pts.push_back(pts.back() + step(rng) * core::Point2(std::cos(heading), std::sin(heading)));
    }
    pts.push_back(pts.back());  // a zero-length segment
    const core::Polyline line(pts);
    for (int q = 0; q < 400; ++q) {
      const core::Point2 p(where(rng), where(rng));
      double dist = 0.0;
      const std::size_t seg = closestSegment(pts, p, &dist);
      const core::PolylineProjection pr = line.project(p);
      EXPECT_EQ(pr.segment, seg) << "trial " << trial << " query " << q;
      EXPECT_NEAR(pr.distance, dist, 1e-9);
    }
  }
}

TEST(PolylineProjection, EqualDistancesTakeTheFirstSegment) {
  // A back-and-forth line: every point lies on three segments at once.
  std::vector<core::Point2> pts;
  for (int k = 0; k < 40; ++k) {
    pts.emplace_back(0.0, 0.0);
    pts.emplace_back(100.0, 0.0);
  }
  const core::Polyline line(pts);
  const core::PolylineProjection pr = line.project(core::Point2(50.0, 1.0));
  EXPECT_EQ(pr.segment, 0u);
  EXPECT_NEAR(pr.s, 50.0, 1e-9);
  EXPECT_NEAR(pr.lateral, 1.0, 1e-12);
}
