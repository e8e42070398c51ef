// The AOI display's path transitions (src/rviz/path_transitions.cpp, issue 16): where the intended path changes
// lanes (AreaOfInterest.path_via), as the arrow the display draws from the cell left to the cell entered.

#include <utility>

#include <gtest/gtest.h>

#include "interaction_lane_grid/AreaOfInterest.h"
#include "path_transitions.h"

namespace ilg = interaction_lane_grid;
using ilg::rviz_plugin::pathTransitions;

namespace {

// A lane of 1 m cells along y = `y` from x = 0 to 30; `against`: its stations run from x = 30 to 0 (oncoming).
ilg::AoiLane lane(int64_t id, double y, bool against = false) {
  ilg::AoiLane l;
  l.lane = id;
  l.order = 1;
  for (int k = 0; k < 30; ++k) {
    ilg::AoiCell c;
    c.index = static_cast<uint32_t>(k);
    c.s_begin = k;
    c.s_end = k + 1;
    const double x0 = against ? 30.0 - k - 1.0 : k, x1 = x0 + 1.0;
    c.center.x = 0.5 * (x0 + x1);
    c.center.y = y;
    for (auto [x, dy] : {std::pair<double, double>{x0, -1.75}, {x1, -1.75}, {x1, 1.75}, {x0, 1.75}}) {
      geometry_msgs::Point32 p;
      p.x = static_cast<float>(x);
      p.y = static_cast<float>(y + dy);
      c.polygon.push_back(p);
    }
    l.cells.push_back(c);
  }
  return l;
}

void piece(ilg::AreaOfInterest& m, int64_t id, double s0, double s1, uint8_t via, bool behind = false) {
  m.path_lanes.push_back(id);
  m.path_s_begin.push_back(s0);
  m.path_s_end.push_back(s1);
  m.path_via.push_back(via);
  m.path_behind.push_back(behind);
}

}  // namespace

TEST(PathTransitions, ALaneChangeIsAnArrowFromTheCellLeftToTheCellEnteredAtItsStation) {
  ilg::AreaOfInterest m;
  m.lanes = {lane(1, 0.0), lane(2, 3.5)};
  piece(m, 1, 0.0, 12.0, 0);   // start
  piece(m, 2, 12.0, 30.0, 2);  // change left at 12 m
  const auto t = pathTransitions(m);
  ASSERT_EQ(t.size(), 1u);
  EXPECT_EQ(t[0].via, 2);
  EXPECT_EQ(t[0].lane, 2);
  // Entered: lane 2's cell [12, 13] (centre x 12.5); left: the cell of the piece on lane 1 (0-12 m) nearest it,
  // [11, 12] (centre x 11.5).
  EXPECT_DOUBLE_EQ(t[0].to.x, 12.5);
  EXPECT_DOUBLE_EQ(t[0].to.y, 3.5);
  EXPECT_DOUBLE_EQ(t[0].from.x, 11.5);
  EXPECT_DOUBLE_EQ(t[0].from.y, 0.0);
  ASSERT_EQ(t[0].cells.size(), 1u);
  EXPECT_DOUBLE_EQ(t[0].cells[0]->s_begin, 12.0);
  EXPECT_FALSE(t[0].behind);
  // Only followed pieces: nothing to draw.
  m.path_via = {0, 1};
  EXPECT_TRUE(pathTransitions(m).empty());
  // A sender that predates path_via (empty), or a mis-sized one: nothing.
  m.path_via.clear();
  EXPECT_TRUE(pathTransitions(m).empty());
  m.path_via = {0};
  EXPECT_TRUE(pathTransitions(m).empty());
}

TEST(PathTransitions, AnOvertakingThroughTheOncomingLaneEntersItAtTheEndNearerThePieceLeft) {
  ilg::AreaOfInterest m;
  m.lanes = {lane(1, 0.0), lane(3, -3.5, true), lane(4, 0.0)};
  m.lanes[2].lane = 4;
  piece(m, 1, 0.0, 10.0, 0);   // start, x 0-10
  piece(m, 3, 5.0, 20.0, 4);   // into the oncoming lane: its stations 20 -> 5 are x 10 -> 25
  piece(m, 3, 5.0, 20.0, 5);   // along it against its direction (the same piece again, as the AOI splits it)
  piece(m, 4, 25.0, 30.0, 6);  // back at x 25
  const auto t = pathTransitions(m);
  ASSERT_EQ(t.size(), 3u);
  // Into it: at its station-20 end (cell [19, 20], centre x 10.5), from lane 1's cell [9, 10] (centre x 9.5).
  EXPECT_EQ(t[0].via, 4);
  EXPECT_DOUBLE_EQ(t[0].to.x, 10.5);
  EXPECT_DOUBLE_EQ(t[0].to.y, -3.5);
  EXPECT_DOUBLE_EQ(t[0].from.x, 9.5);
  // Along it: its 15 cells outlined.
  EXPECT_EQ(t[1].via, 5);
  EXPECT_EQ(t[1].cells.size(), 15u);
  // Back: lane 4's cell [25, 26] (centre x 25.5), from the oncoming piece's cell nearest it, [5, 6] (centre x 24.5).
  EXPECT_EQ(t[2].via, 6);
  EXPECT_DOUBLE_EQ(t[2].to.x, 25.5);
  EXPECT_DOUBLE_EQ(t[2].from.x, 24.5);
  EXPECT_DOUBLE_EQ(t[2].from.y, -3.5);
  // A piece whose lane is not in the message is skipped; a piece behind the ego is marked so.
  m.path_lanes[3] = 99;
  m.path_behind[1] = true;
  const auto u = pathTransitions(m);
  ASSERT_EQ(u.size(), 2u);
  EXPECT_TRUE(u[0].behind);
}
