// The offline judge (eval::compare): the neighbour-lane check of issue 15 on grids built by hand.

#include <gtest/gtest.h>

#include "interaction_lane_grid/eval/lane_grid_compare.hpp"

namespace ilg = interaction_lane_grid;

namespace {

// Two straight lanes along x, 3.5 m wide: lane 1 at y in [0, 3.5], lane 2 (its left neighbour) at [3.5, 7]; 1 m
// cells from x = 0 to 20, all Free.
ilg::LaneGridLane lane(int64_t id, double y0) {
  ilg::LaneGridLane l;
  l.lane = id;
  for (int i = 0; i < 20; ++i) {
    ilg::LaneGridCell c;
    c.index = static_cast<uint32_t>(i);
    c.s_begin = i;
    c.s_end = i + 1;
    c.state = c.base_state = ilg::LaneGridCell::FREE;
    c.occupying_object = c.cause_object = -1;
    for (const auto& [x, y] : {std::pair<double, double>{i, y0}, {i + 1.0, y0}, {i + 1.0, y0 + 3.5}, {i, y0 + 3.5}}) {
      geometry_msgs::Point32 p;
      p.x = static_cast<float>(x);
      p.y = static_cast<float>(y);
      c.polygon.push_back(p);
    }
    l.cells.push_back(c);
  }
  return l;
}

ilg::LaneGrid twoLanes() {
  ilg::LaneGrid g;
  g.header.stamp.fromNSec(1'000'000'000);
  g.lanes = {lane(1, 0.0), lane(2, 3.5)};
  return g;
}

void occupy(ilg::LaneGrid& g, int lane_index, int from, int to, int32_t id) {
  for (int i = from; i <= to; ++i) {
    auto& c = g.lanes[lane_index].cells[i];
    c.state = c.base_state = ilg::LaneGridCell::OCCUPIED;
    c.occupying_object = id;
  }
}

ilg::TrackedObjectArray roadUser(int32_t id, double x, double y) {
  ilg::TrackedObjectArray a;
  ilg::TrackedObject o;
  o.id = id;
  o.pose.position.x = x;
  o.pose.position.y = y;
  o.pose.orientation.w = 1.0;
  o.dimensions.x = 4.5;
  o.dimensions.y = 1.8;
  a.objects.push_back(o);
  return a;
}

}  // namespace

TEST(LaneGridCompare, CountsOccupiedCellsANeighbouringLanesRoadUserPutOnALane) {
  // A car on lane 2 (x 8..12.5, y 4.35..6.15), truly occupying lane 2's cells 8..12 only.
  ilg::LaneGrid truth = twoLanes();
  occupy(truth, 1, 8, 12, 7);
  const ilg::TrackedObjectArray car = roadUser(7, 10.25, 5.25);
  ilg::LaneGrid out = truth;
  // The output also calls lane 1's cells 9..11 Occupied (the car's side returns, its box too wide): 3 cells from a
  // neighbouring lane's road user. Lane 2's cell 13, behind the car on its own lane, is an extent error, not a
  // neighbour's; lane 1's cell 19, 6.5 m from the car, is nobody's.
  occupy(out, 0, 9, 11, 3);
  occupy(out, 1, 13, 13, 3);
  occupy(out, 0, 19, 19, 4);
  const ilg::eval::GridAgreement g = ilg::eval::compare(out, truth, car);
  EXPECT_TRUE(g.neighbour_checked);
  ASSERT_EQ(g.neighbour_occupied.size(), 3u);
  for (const auto& n : g.neighbour_occupied) {
    EXPECT_EQ(n.lane, 1);
    EXPECT_GE(n.index, 9u);
    EXPECT_LE(n.index, 11u);
    EXPECT_EQ(n.road_user, 7);
    EXPECT_NEAR(n.gap, 0.85, 1e-6);  // lane 1's cells end at y = 3.5, the car starts at 4.35
  }
  // A bound of 0 rejects them and lists them; without the road users the count is not made, and a bound on it says so.
  ilg::eval::ClassBounds b;
  b.max_neighbour_occupied = 0;
  const auto v = g.violations(b);
  ASSERT_FALSE(v.empty());
  EXPECT_NE(v[0].find("neighbour-lane Occupied cells 3 > 0"), std::string::npos) << v[0];
  b.max_neighbour_occupied = 3;
  EXPECT_TRUE(g.violations(b).empty());
  const ilg::eval::GridAgreement plain = ilg::eval::compare(out, truth);
  EXPECT_FALSE(plain.neighbour_checked);
  EXPECT_TRUE(plain.neighbour_occupied.empty());
  ASSERT_FALSE(plain.violations(b).empty());
  EXPECT_NE(plain.violations(b)[0].find("not counted"), std::string::npos);
  EXPECT_EQ(plain.confusion, g.confusion) << "the check changes no other figure";
}

TEST(LaneGridCompare, ACarAcrossTheLaneLineIsBothLanesOccupantNotANeighbour) {
  // A car straddling the line (y 2.6..4.4) truly occupies cells 8..12 of both lanes: the output's extra Occupied
  // cell 13 on lane 1 is its extent error on a lane it stands on, not a neighbour's spill; and a cell the truth calls
  // Occupied is never counted, whoever's it is.
  ilg::LaneGrid truth = twoLanes();
  occupy(truth, 0, 8, 12, 7);
  occupy(truth, 1, 8, 12, 7);
  ilg::LaneGrid out = truth;
  occupy(out, 0, 13, 13, 3);
  const ilg::eval::GridAgreement g = ilg::eval::compare(out, truth, roadUser(7, 10.25, 3.5));
  EXPECT_TRUE(g.neighbour_occupied.empty());
  // Added up over frames.
  ilg::eval::GridAgreement total;
  total.add(g);
  ilg::LaneGrid spill = twoLanes();
  occupy(spill, 0, 10, 10, 3);
  total.add(ilg::eval::compare(spill, twoLanes(), roadUser(9, 10.25, 5.25)));
  EXPECT_TRUE(total.neighbour_checked);
  EXPECT_EQ(total.neighbour_occupied.size(), 1u);
  EXPECT_NE(total.classes().find("neighbour-lane Occupied"), std::string::npos);
}
