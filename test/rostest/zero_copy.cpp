// rostest node for zero_copy.test: plays a generated scan bag into the stack and checks, from the nodelets' address
// logs, that every consumer in the manager received the very object its producer published.

#include <cstdlib>
#include <filesystem>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>
#include <ros/ros.h>
#include <std_msgs/String.h>
#include "support/scenario_bag.hpp"
#include "support/stack_ready.hpp"

namespace fs = std::filesystem;

TEST(ZeroCopy, ConsumersInTheManagerReceiveThePublishedObject) {
  ros::NodeHandle nh, pnh("~");
  std::string scenario;
  ASSERT_TRUE(pnh.getParam("scenario", scenario));
  const fs::path dir = ilg_test::runFolder("ilg_zc_");
  const fs::path bag = dir / "scenario.bag";
  ASSERT_TRUE(ilg_test::simulateScenario(scenario, bag));

  std::mutex m;
  std::map<std::pair<std::string, std::string>, std::string> published;                  // (topic, stamp) -> address
  std::vector<std::tuple<std::string, std::string, std::string, std::string>> received;  // node, topic, stamp, addr
  std::vector<ros::Subscriber> subs;
  for (const char* node : {"lane_map_server", "ground_segmentation", "free_space", "objects", "grid_characterizer"}) {
    const std::string n = node;
    subs.push_back(
        nh.subscribe<std_msgs::String>("/" + n + "/addresses", 500, [&, n](const std_msgs::String::ConstPtr& s) {
          std::stringstream ss(s->data);
          std::string what, topic, stamp, address;
          ss >> what >> topic >> stamp >> address;
          std::lock_guard<std::mutex> l(m);
          if (what == "published") published[{topic, stamp}] = address;
          if (what == "received") received.emplace_back(n, topic, stamp, address);
        }));
  }
  ros::AsyncSpinner spinner(1);
  spinner.start();
  std::string missing;  // the stack wired up before the first scan (on a loaded machine the master takes seconds)
  ASSERT_TRUE(ilg_test::waitForStackConnections("/ilg_manager", ilg_test::stackInternalTopics(), 60.0, &missing))
      << "the stack's nodelets are not connected on: " << missing;
  const std::string play = "rosbag play --clock -q -d 1 -u 4 " + bag.string() + " --topics /velodyne_points /tf " +
                           "/tf_static > " + (dir / "play.log").string() + " 2>&1";
  ASSERT_EQ(std::system(play.c_str()), 0) << play;
  ros::WallDuration(1.5).sleep();
  spinner.stop();

  std::lock_guard<std::mutex> l(m);
  std::map<std::string, int> matched, mismatched;
  // The cloud comes from rosbag (another process): deserialized once in the manager, shared by its consumers.
  std::map<std::string, std::set<std::string>> cloud_addresses;  // stamp -> addresses seen by consumers
  for (const auto& [node, topic, stamp, address] : received) {
    if (topic == "/velodyne_points") {
      cloud_addresses[stamp].insert(address);
      continue;
    }
    auto it = published.find({topic, stamp});
    if (it == published.end()) continue;  // produced before the log was connected
    (it->second == address ? matched : mismatched)[node + " " + topic]++;
  }
  int cloud_shared = 0, cloud_split = 0;
  for (const auto& [stamp, addresses] : cloud_addresses) (addresses.size() == 1 ? cloud_shared : cloud_split)++;
  for (const auto& [k, v] : matched)
    std::printf("[ report ] %s: %d messages received as the published object\n", k.c_str(), v);
  std::printf("[ report ] /velodyne_points: %d scans shared by every consumer, %d not\n", cloud_shared, cloud_split);
  for (const char* k : {"free_space /points_ground", "free_space /points_nonground_compensated",
                        "objects /points_nonground", "grid_characterizer /occupancy_grid"}) {
    EXPECT_GE(matched[k], 25) << k << ": 4 s of scans at 10 Hz";
    EXPECT_EQ(mismatched[k], 0) << k << ": received a different object than was published";
  }
  EXPECT_GE(cloud_shared, 25);
  EXPECT_EQ(cloud_split, 0) << "the lane-map server and the ground segmentation got different copies of a scan";
  fs::remove_all(dir);
}

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "zero_copy_test");
  return RUN_ALL_TESTS();
}
