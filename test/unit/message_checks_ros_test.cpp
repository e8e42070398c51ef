// The message checks every nodelet runs before its core sees a message: each bad field is named, good messages
// pass, stamps far from the clock are refused without ros::Duration (which throws past 2^31 s).

#include <cmath>
#include <limits>
#include <string>

#include <gtest/gtest.h>

#include "interaction_lane_grid/ros/message_checks.hpp"

namespace ilg = interaction_lane_grid;
namespace rg = interaction_lane_grid::ros_glue;

namespace {
const double kNaN = std::numeric_limits<double>::quiet_NaN();

void expectNames(const std::optional<std::string>& problem, const std::string& needle) {
  ASSERT_TRUE(problem.has_value()) << "no problem found, expected one naming " << needle;
  EXPECT_NE(problem->find(needle), std::string::npos) << *problem;
}

nav_msgs::OccupancyGrid goodGrid() {
  nav_msgs::OccupancyGrid g;
  g.info.width = 4;
  g.info.height = 3;
  g.info.resolution = 0.2f;
  g.info.origin.orientation.w = 1.0;
  g.data.assign(12, 0);
  return g;
}
}  // namespace

TEST(MessageChecks, StampsFarFromTheClockAreRefusedBothWays) {
  const ros::Time now(1609459200, 0);
  EXPECT_FALSE(rg::checkStamp(ros::Time(1609459230, 0), now, 60.0));
  expectNames(rg::checkStamp(ros::Time(3976300800u, 0), now, 60.0), "in the future");  // 2096
  expectNames(rg::checkStamp(ros::Time(1, 0), now, 60.0), "in the past");
  EXPECT_FALSE(rg::checkStamp(ros::Time(3976300800u, 0), now, 0.0)) << "0 turns the check off";
  EXPECT_FALSE(rg::checkStamp(ros::Time(3976300800u, 0), ros::Time(), 60.0)) << "no clock yet";
  EXPECT_NEAR(rg::secondsBetween(ros::Time(3976300800u, 0), ros::Time(1, 0)), 3976300799.0, 1e-6);
}

TEST(MessageChecks, OccupancyGridFieldsAreNamed) {
  EXPECT_FALSE(rg::checkOccupancyGrid(goodGrid()));
  auto g = goodGrid();
  g.info.origin.position.x = kNaN;
  expectNames(rg::checkOccupancyGrid(g), "info.origin.position.x");
  g = goodGrid();
  g.info.resolution = 1e-30f;
  expectNames(rg::checkOccupancyGrid(g), "info.resolution");
  g = goodGrid();
  g.info.width = 5;
  expectNames(rg::checkOccupancyGrid(g), "data has 12 cells");
  g = goodGrid();
  g.info.width = 4000000000u;
  expectNames(rg::checkOccupancyGrid(g), "info.width x info.height");
  g = goodGrid();
  g.info.origin.orientation.z = 0.7071;
  g.info.origin.orientation.w = 0.7071;
  expectNames(rg::checkOccupancyGrid(g), "rotated");
  g = goodGrid();
  g.info.origin.orientation.w = 3.0;
  expectNames(rg::checkOccupancyGrid(g), "not a unit quaternion");
}

TEST(MessageChecks, PolygonsObjectsAoiAndLaneMapsNameTheElement) {
  geometry_msgs::Polygon p;
  p.points.resize(4);
  EXPECT_FALSE(rg::checkPolygon(p, "polygon"));
  p.points[2].y = std::numeric_limits<float>::infinity();
  expectNames(rg::checkPolygon(p, "polygon"), "polygon.points[2].y");
  p.points[2].y = 2e7f;
  expectNames(rg::checkPolygon(p, "polygon"), "polygon.points[2].y");

  ilg::TrackedObjectArray objects;
  objects.objects.resize(2);
  for (auto& o : objects.objects) o.pose.orientation.w = 1.0;
  EXPECT_FALSE(rg::checkObjects(objects));
  objects.objects[1].id = 7;
  objects.objects[1].velocity.x = kNaN;
  expectNames(rg::checkObjects(objects), "objects[1] (id 7).velocity.x");
  objects.objects[1].velocity.x = 0.0;
  objects.objects[1].dimensions.y = -1.0;
  expectNames(rg::checkObjects(objects), "objects[1] (id 7).dimensions.y");
  objects.objects[1].dimensions.y = 1.0;
  objects.objects[1].covariance[5] = std::numeric_limits<float>::quiet_NaN();
  expectNames(rg::checkObjects(objects), "covariance[5]");
  objects.objects[1].covariance[5] = 0.0f;
  // The seen part (issue 15): sizes >= 0, every field finite.
  objects.objects[1].seen_length = -0.5f;
  expectNames(rg::checkObjects(objects), "objects[1] (id 7).seen_length");
  objects.objects[1].seen_length = 3.0f;
  objects.objects[1].seen_offset_y = std::numeric_limits<float>::quiet_NaN();
  expectNames(rg::checkObjects(objects), "objects[1] (id 7).seen_offset_y");
  objects.objects[1].seen_offset_y = 0.0f;
  objects.objects[1].seen_width = std::numeric_limits<float>::infinity();
  expectNames(rg::checkObjects(objects), "objects[1] (id 7).seen_width");
  objects.objects[1].seen_width = 0.0f;
  EXPECT_FALSE(rg::checkObjects(objects));

  ilg::AreaOfInterest aoi;
  aoi.ego_pose.orientation.w = 1.0;
  aoi.lanes.resize(1);
  aoi.lanes[0].lane = 1013;
  aoi.lanes[0].cells.resize(2);
  aoi.lanes[0].cells[1].polygon.resize(3);
  EXPECT_FALSE(rg::checkAreaOfInterest(aoi));
  aoi.lanes[0].cells[1].polygon[0].x = std::numeric_limits<float>::quiet_NaN();
  expectNames(rg::checkAreaOfInterest(aoi), "lanes[0] (lane 1013).cells[1].polygon[0].x");
  aoi.lanes[0].cells[1].polygon[0].x = 0.0f;
  aoi.path_lanes = {1, 2};
  expectNames(rg::checkAreaOfInterest(aoi), "path_s_begin / path_s_end");
  aoi.path_s_begin = {0.0, 0.0};
  aoi.path_s_end = {1.0, 1.0};
  EXPECT_FALSE(rg::checkAreaOfInterest(aoi));  // no transitions: an older sender
  aoi.path_via = {1};
  expectNames(rg::checkAreaOfInterest(aoi), "path_via has 1 entries for 2 path_lanes");
  aoi.path_via = {1, 9};
  expectNames(rg::checkAreaOfInterest(aoi), "path_via[1] is 9");
  aoi.path_via = {0, 6};
  aoi.path_behind = {1, 0, 0};
  expectNames(rg::checkAreaOfInterest(aoi), "path_behind has 3 entries");
  aoi.path_behind = {};
  EXPECT_FALSE(rg::checkAreaOfInterest(aoi));
  aoi.path_lanes.clear();
  aoi.path_s_begin.clear();
  aoi.path_s_end.clear();
  aoi.path_via.clear();

  ilg::LaneMap map;
  map.lanes.resize(1);
  map.lanes[0].id = 42;
  map.lanes[0].centerline.resize(2);
  expectNames(rg::checkLaneMap(map), "lanes[0] (lane 42).centerline_step");  // 0: a sender that did not set it
  map.lanes[0].centerline_step = 0.5;
  EXPECT_FALSE(rg::checkLaneMap(map));
  map.lanes[0].centerline[1].z = kNaN;
  expectNames(rg::checkLaneMap(map), "lanes[0] (lane 42).centerline[1].z");
  map.lanes[0].centerline[1].z = 0.0;
  // The local map's disc (issue 20's new fields): NaN or negative is refused, naming the field.
  map.local_radius = kNaN;
  expectNames(rg::checkLaneMap(map), "local_radius");
  map.local_radius = -1.0;
  expectNames(rg::checkLaneMap(map), "local_radius");
  map.local_radius = 1000.0;
  map.local_centre.y = std::numeric_limits<double>::infinity();
  expectNames(rg::checkLaneMap(map), "local_centre.y");
  map.local_centre.y = 12.0;
  EXPECT_FALSE(rg::checkLaneMap(map));
}

TEST(MessageChecks, LogThrottleReportsEachKindOfProblemOncePerPeriod) {
  rg::LogThrottle t(60.0);
  EXPECT_TRUE(t.allow("/grid", "info.resolution = 1e-30 is not in [0.001, 100]"));
  EXPECT_FALSE(t.allow("/grid", "info.resolution = 2e-30 is not in [0.001, 100]")) << "same kind, other number";
  EXPECT_TRUE(t.allow("/grid", "info.origin.position.x = nan is not finite")) << "another kind";
  EXPECT_TRUE(t.allow("/fov", "info.resolution = 1e-30 is not in [0.001, 100]")) << "another topic";
}
