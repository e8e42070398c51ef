// Two lanelets overlapping along 40 km (distinct ways, 4,000 nodes each): the graph's conflict projects every vertex
// of the overlap (~8,000) onto both 80,000-point centerlines. With a plain scan of every segment per projection that
// was ~1.3e9 segment tests (minutes; found by the OSM loader's fuzz target); Polyline::project now skips chunks of
// segments by their bounding boxes. This test checks the result; its time limit catches a return of the quadratic
// cost (bench/lane_map_bench.cpp measures it).

#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "interaction_lane_grid/core/map/lane_map.hpp"

namespace core = interaction_lane_grid::core;

namespace {

std::string longOverlapMap(int nodes, double length_m) {
  std::ostringstream o;
  o << "<?xml version=\"1.0\"?>\n<osm version=\"0.6\">\n";
  const struct {
    long first;
    double y;
  } lines[] = {{1, 0.0}, {100001, 3.5}, {200001, 1.0}, {300001, 4.5}};
  for (int i = 0; i < nodes; ++i) {
    const double x = length_m * i / (nodes - 1);
    for (const auto& l : lines) {
      o << "<node id=\"" << l.first + i << "\" lat=\"0\" lon=\"0\"><tag k=\"local_x\" v=\"" << x
        << "\"/><tag k=\"local_y\" v=\"" << l.y << "\"/></node>\n";
    }
  }
  for (int w = 0; w < 4; ++w) {
    o << "<way id=\"" << 900001 + w << "\">";
    for (int i = 0; i < nodes; ++i) o << "<nd ref=\"" << lines[w].first + i << "\"/>";
    o << "<tag k=\"type\" v=\"line_thin\"/></way>\n";
  }
  const int members[2][3] = {{1, 900002, 900001}, {2, 900004, 900003}};
  for (const auto& m : members) {
    o << "<relation id=\"" << m[0] << "\"><member type=\"way\" ref=\"" << m[1]
      << "\" role=\"left\"/><member type=\"way\" ref=\"" << m[2]
      << "\" role=\"right\"/><tag k=\"type\" v=\"lanelet\"/><tag k=\"subtype\" v=\"road\"/></relation>\n";
  }
  o << "</osm>\n";
  return o.str();
}

}  // namespace

TEST(LaneMapLongOverlap, FortyKilometreOverlapIsOneConflictOverItsWholeLength) {
  const core::LaneMap map = core::loadLaneMapFromString(longOverlapMap(4000, 40000.0), {}, "long_overlap");
  ASSERT_EQ(map.size(), 2u);
  const auto& conflicts = map.relations(1).conflicts;
  ASSERT_EQ(conflicts.size(), 1u);
  EXPECT_EQ(conflicts[0].other, 2);
  // 2.5 m of lateral overlap (y 1.0 .. 3.5) along 40 km.
  EXPECT_NEAR(conflicts[0].area, 2.5 * 40000.0, 1.0);
  EXPECT_NEAR(conflicts[0].s_begin, 0.0, 0.5);
  EXPECT_NEAR(conflicts[0].s_end, 40000.0, 0.5);
  EXPECT_NEAR(conflicts[0].other_s_end, 40000.0, 0.5);
}
