// The characterizer's first grids and inputs that come after them (see first_scan_inputs.test).

#include <chrono>
#include <map>
#include <mutex>
#include <thread>

#include <geometry_msgs/PolygonStamped.h>
#include <gtest/gtest.h>
#include <nav_msgs/OccupancyGrid.h>
#include <ros/ros.h>

#include "interaction_lane_grid/LaneGrid.h"
#include "interaction_lane_grid/TrackedObjectArray.h"

namespace ilg = interaction_lane_grid;

namespace {

template <typename F>
bool eventually(F ok, double seconds = 10.0) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < until) {
    if (ok()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return ok();
}

nav_msgs::OccupancyGrid::Ptr grid(const ros::Time& stamp) {
  auto g = boost::make_shared<nav_msgs::OccupancyGrid>();
  g->header.stamp = stamp;
  g->header.frame_id = "map";
  g->info.resolution = 0.2f;
  g->info.width = 50;
  g->info.height = 50;
  g->info.origin.position.x = -5.0;
  g->info.origin.position.y = -5.0;
  g->info.origin.orientation.w = 1.0;
  g->data.assign(50 * 50, 0);
  return g;
}

geometry_msgs::PolygonStamped::Ptr fov(const ros::Time& stamp) {
  auto p = boost::make_shared<geometry_msgs::PolygonStamped>();
  p->header.stamp = stamp;
  p->header.frame_id = "map";
  for (const auto& [x, y] : {std::pair<float, float>{-5, -5}, {5, -5}, {5, 5}, {-5, 5}}) {
    geometry_msgs::Point32 q;
    q.x = x;
    q.y = y;
    p->polygon.points.push_back(q);
  }
  return p;
}

ilg::TrackedObjectArray::Ptr objects(const ros::Time& stamp) {
  auto o = boost::make_shared<ilg::TrackedObjectArray>();
  o->header.stamp = stamp;
  o->header.frame_id = "map";
  o->source = "first_scan_inputs_test";
  return o;
}

}  // namespace

TEST(FirstScanInputs, TheFirstGridWaitsForInputsThatComeAfterItButNotForever) {
  ros::NodeHandle nh;
  std::mutex m;
  std::map<uint64_t, ilg::LaneGrid::ConstPtr> out;
  auto sub = nh.subscribe<ilg::LaneGrid>("/lane_grid", 50, [&](const ilg::LaneGrid::ConstPtr& g) {
    std::lock_guard<std::mutex> l(m);
    out[g->header.stamp.toNSec()] = g;
  });
  auto grid_pub = nh.advertise<nav_msgs::OccupancyGrid>("/occupancy_grid", 5);
  auto fov_pub = nh.advertise<geometry_msgs::PolygonStamped>("/field_of_view", 5);
  auto objects_pub = nh.advertise<ilg::TrackedObjectArray>("/objects", 5);
  ros::AsyncSpinner spinner(2);
  spinner.start();
  ASSERT_TRUE(eventually([&] {
    return grid_pub.getNumSubscribers() > 0 && fov_pub.getNumSubscribers() > 0 && objects_pub.getNumSubscribers() > 0 &&
           sub.getNumPublishers() > 0;
  })) << "the characterizer did not connect";
  // The characterizer learns of our publishers when it gets the master's update; give it that.
  std::this_thread::sleep_for(std::chrono::milliseconds(500));

  // The first scan: its grid first, its objects and field of view 50 ms later (max_input_wait is 1 s here).
  const ros::Time t1 = ros::Time::now();
  grid_pub.publish(grid(t1));
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  objects_pub.publish(objects(t1));
  fov_pub.publish(fov(t1));
  ASSERT_TRUE(eventually([&] {
    std::lock_guard<std::mutex> l(m);
    return out.count(t1.toNSec()) > 0;
  })) << "no LaneGrid for the first grid";
  {
    std::lock_guard<std::mutex> l(m);
    const auto& g = out.at(t1.toNSec());
    EXPECT_TRUE(g->objects_same_scan) << "the first grid did not wait for its scan's objects";
    EXPECT_TRUE(g->fov_same_scan) << "the first grid did not wait for its scan's field of view";
    for (const auto& miss : g->missing) {
      EXPECT_NE(miss, "objects");
      EXPECT_NE(miss, "field_of_view");
    }
  }

  // Objects and FOV stop; once the start-up window has passed, a grid does not wait for them (input_wait near 0).
  std::this_thread::sleep_for(std::chrono::milliseconds(2500));
  const ros::Time t2 = ros::Time::now();
  grid_pub.publish(grid(t2));
  ASSERT_TRUE(eventually([&] {
    std::lock_guard<std::mutex> l(m);
    return out.count(t2.toNSec()) > 0;
  })) << "no LaneGrid for a grid whose inputs stopped";
  {
    std::lock_guard<std::mutex> l(m);
    // The inputs were alive 2.5 s ago (< 2 s is alive): not waited for any more.
    EXPECT_LT(out.at(t2.toNSec())->input_wait, 0.05) << "a grid waited for inputs that stopped sending";
  }
  spinner.stop();
}

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "first_scan_inputs_test");
  ros::NodeHandle nh;
  return RUN_ALL_TESTS();
}
