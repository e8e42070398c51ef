// simulate_scenario end to end: the bag it writes is readable by rosbag and holds what it should; bad scenarios
// fail with a message naming the field and leave no partial bag.

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>

#include <gtest/gtest.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/PointCloud2.h>
#include <tf2_msgs/TFMessage.h>

#include "interaction_lane_grid/LaneGrid.h"
#include "interaction_lane_grid/TrackedObjectArray.h"

namespace fs = std::filesystem;
namespace ilg = interaction_lane_grid;

namespace {

struct ToolRun {
  int status = 0;
  std::string output;
};

ToolRun runTool(const std::string& args) {
  const std::string cmd = std::string(ILG_TOOL_DIR) + "/simulate_scenario " + args + " 2>&1";
  ToolRun r;
  FILE* p = popen(cmd.c_str(), "r");
  if (p == nullptr) return {-1, "popen failed"};
  char buf[512];
  while (fgets(buf, sizeof(buf), p) != nullptr) r.output += buf;
  r.status = pclose(p);
  return r;
}

fs::path tempDir() {
  fs::path d = fs::temp_directory_path() / ("ilg_sim_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

}  // namespace

TEST(SimulateScenario, WritesAReadableBagWithEveryTopic) {
  const fs::path dir = tempDir();
  const fs::path bag_path = dir / "overtaking.bag";
  const ToolRun r =
      runTool("- " + std::string(ILG_SOURCE_DIR) + "/scenarios/overtaking_moving.yaml " + bag_path.string());
  ASSERT_EQ(r.status, 0) << r.output;
  ASSERT_TRUE(fs::exists(bag_path));
  EXPECT_FALSE(fs::exists(bag_path.string() + ".partial"));

  rosbag::Bag bag(bag_path.string(), rosbag::bagmode::Read);
  std::map<std::string, int> count;
  rosbag::View all(bag);
  for (const auto& c : all.getConnections()) EXPECT_FALSE(c->datatype.empty()) << c->topic;
  ros::Time last_cloud;
  std::size_t min_points = 1u << 30;
  int grids_with_safety = 0;
  for (const rosbag::MessageInstance& m : all) {
    ++count[m.getTopic()];
    if (auto c = m.instantiate<sensor_msgs::PointCloud2>(); c && m.getTopic() == "/velodyne_points") {
      EXPECT_EQ(c->header.frame_id, "velodyne");
      EXPECT_EQ(c->point_step, 22u);
      ASSERT_EQ(c->fields.size(), 6u);
      EXPECT_EQ(c->fields[4].name, "ring");
      EXPECT_EQ(c->fields[5].name, "time");
      EXPECT_EQ(c->data.size(), static_cast<std::size_t>(c->width) * c->point_step);
      EXPECT_GT(c->header.stamp, last_cloud);
      last_cloud = c->header.stamp;
      min_points = std::min<std::size_t>(min_points, c->width);
    }
    if (auto g = m.instantiate<ilg::LaneGrid>()) {
      EXPECT_FALSE(g->lanes.empty());
      for (const auto& l : g->lanes)
        for (const auto& cell : l.cells) grids_with_safety += cell.state == ilg::LaneGridCell::SAFETY ? 1 : 0;
    }
    if (auto o = m.instantiate<ilg::TrackedObjectArray>()) {
      EXPECT_EQ(o->header.frame_id, "map");
      EXPECT_EQ(o->objects.size(), 2u);
    }
    if (auto tf = m.instantiate<tf2_msgs::TFMessage>(); tf && m.getTopic() == "/tf_static") {
      ASSERT_EQ(tf->transforms.size(), 1u);
      EXPECT_EQ(tf->transforms[0].child_frame_id, "velodyne");
      EXPECT_NEAR(tf->transforms[0].transform.translation.z, 1.85, 1e-9);
    }
  }
  EXPECT_EQ(count["/velodyne_points"], 60);  // 6 s at 10 Hz
  EXPECT_EQ(count["/ground_truth/labelled_points"], 60);
  EXPECT_EQ(count["/ground_truth/objects"], 60);
  EXPECT_EQ(count["/ground_truth/lane_grid"], 60);
  EXPECT_EQ(count["/tf_static"], 1);
  EXPECT_GE(count["/tf"], 300) << "at least 50 Hz";
  EXPECT_GT(min_points, 10000u);
  EXPECT_GT(grids_with_safety, 0) << "the moving car on the right has a safety area in its shadow";
  bag.close();
  fs::remove_all(dir);
}

TEST(SimulateScenario, BadScenariosFailNamingTheFieldAndLeaveNoBag) {
  const fs::path dir = tempDir();
  struct Case {
    const char* yaml;
    const char* expect;
  };
  const Case cases[] = {
      {"map: builtin:t_intersection\nduration: 1\nego: {route: [1004, 9999], speed: {profile: stopped}}\n", "9999"},
      {"map: builtin:t_intersection\nduration: 1\nego: {route: [1004], speed: {profile: constant, v: -3}}\n", "speed"},
      {"map: /nonexistent/map.osm\nduration: 1\nego: {route: [1], speed: {profile: stopped}}\n",
       "/nonexistent/map.osm"},
      {"map: builtin:t_intersection\nduration: 1\nego: {route: [1004], start_station: 500, speed: {profile: "
       "stopped}}\n",
       "start_station"},
      // Numbers out of their documented range (these segfaulted or wrote gigabytes): named, nothing written.
      {"map: builtin:t_intersection\nduration: 1\nsensor: {max_range: 4e8}\nego: {route: [1004], speed: {profile: "
       "stopped}}\n",
       "sensor.max_range: must be <= 1000"},
      {"map: builtin:t_intersection\nduration: 1e9\nego: {route: [1004], speed: {profile: stopped}}\n",
       "duration: must be <= 600"},
      {"map: builtin:t_intersection\nduration: 1\nsensor: {rotation_rate: 1e5}\nego: {route: [1004], speed: "
       "{profile: stopped}}\n",
       "sensor.rotation_rate: must be in [1, 20]"},
      {"map: builtin:t_intersection\nduration: 1\ntf_rate: 1e7\nego: {route: [1004], speed: {profile: stopped}}\n",
       "tf_rate: must be in [50, 1000]"},
      {"map: builtin:t_intersection\nduration: 0.05\nego: {route: [1004], speed: {profile: stopped}}\n",
       "shorter than one scan"},
  };
  int i = 0;
  for (const Case& c : cases) {
    const fs::path yaml = dir / ("bad" + std::to_string(i) + ".yaml");
    std::ofstream(yaml) << c.yaml;
    const fs::path bag = dir / ("bad" + std::to_string(i++) + ".bag");
    const ToolRun r = runTool("- " + yaml.string() + " " + bag.string());
    EXPECT_NE(r.status, 0) << c.yaml;
    EXPECT_NE(r.output.find(c.expect), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(bag)) << c.yaml;
    EXPECT_FALSE(fs::exists(bag.string() + ".partial")) << c.yaml;
  }
  fs::remove_all(dir);
}
