// offline_lane_grid over a simulated bag: one LaneGrid per scan, in agreement with the simulator's truth.

#include <cstdlib>
#include <filesystem>
#include <map>
#include <string>

#include <gtest/gtest.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>

#include "interaction_lane_grid/LaneGrid.h"
#include "interaction_lane_grid/ros/lane_grid_compare.hpp"

namespace fs = std::filesystem;
namespace ilg = interaction_lane_grid;

namespace {

struct Case {
  const char* scenario;
  const char* map;  // empty: the scenario's own (a path relative to it)
  long long goal;
};

// Simulates the scenario, runs offline_lane_grid over it and compares every LaneGrid with the truth.
void runCase(const Case& c) {
  const fs::path dir = fs::temp_directory_path() / ("ilg_offline_" + std::to_string(::getpid()) + "_" + c.scenario);
  fs::create_directories(dir);
  const std::string yaml = std::string(ILG_SOURCE_DIR) + "/scenarios/" + c.scenario + ".yaml";
  const std::string sim =
      std::string(ILG_TOOL_DIR) + "/simulate_scenario - " + yaml + " " + (dir / "in.bag").string() + " > /dev/null";
  ASSERT_EQ(std::system(sim.c_str()), 0) << sim;
  std::string map = c.map;
  if (map.empty()) map = std::string(ILG_SHARED_DATA_DIR) + "/maps/lanelet2_mapping_example_karlsruhe.osm";
  const std::string off = std::string(ILG_TOOL_DIR) + "/offline_lane_grid " + (dir / "in.bag").string() + " " +
                          (dir / "out.bag").string() + " --map " + map + " --goal " + std::to_string(c.goal);
  ASSERT_EQ(std::system(off.c_str()), 0) << off;
  EXPECT_FALSE(fs::exists(dir / "out.bag.partial"));
  std::map<uint64_t, ilg::LaneGrid::ConstPtr> truth, out;
  auto read = [](const fs::path& bag, const std::string& topic, std::map<uint64_t, ilg::LaneGrid::ConstPtr>& into) {
    rosbag::Bag b(bag.string());
    for (const auto& m : rosbag::View(b, rosbag::TopicQuery(topic))) {
      auto g = m.instantiate<ilg::LaneGrid>();
      into[g->header.stamp.toNSec()] = g;
    }
  };
  read(dir / "in.bag", "/ground_truth/lane_grid", truth);
  read(dir / "out.bag", "/lane_grid", out);
  EXPECT_EQ(out.size(), truth.size()) << "one LaneGrid per scan";
  ilg::ros_glue::GridAgreement total;
  for (const auto& [stamp, t] : truth) {
    auto it = out.find(stamp);
    if (it != out.end()) total.add(ilg::ros_glue::compare(*it->second, *t));
  }
  std::printf("[ report ] offline %s: %zu frames, %llu cells, agreement %.4f\n", c.scenario, out.size(),
              static_cast<unsigned long long>(total.compared), total.rate());
  EXPECT_GT(total.compared, 1000u);
  EXPECT_GE(total.rate(), 0.95) << c.scenario;
  fs::remove_all(dir);
}

}  // namespace

// The case studies run through the nodelets in the end-to-end rostests; these are the other shipped scenarios,
// through the same core pipeline.
TEST(OfflineLaneGrid, GroundScenariosMatchTheTruth) {
  runCase({"ground_slope", "builtin:overtaking", 2013});
  runCase({"ground_camber_kerbs", "builtin:overtaking", 2012});
}

TEST(OfflineLaneGrid, KarlsruheRealMapMatchesTheTruth) {
  const std::string map = std::string(ILG_SHARED_DATA_DIR) + "/maps/lanelet2_mapping_example_karlsruhe.osm";
  if (!fs::exists(map)) GTEST_SKIP() << "shared data not present: " << map;
  runCase({"karlsruhe", "", 45320});
}

TEST(OfflineLaneGrid, MatchesTheTruthOfASimulatedBag) {
  const fs::path dir = fs::temp_directory_path() / ("ilg_offline_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string sim = std::string(ILG_TOOL_DIR) + "/simulate_scenario - " + ILG_SOURCE_DIR +
                          "/scenarios/overtaking_moving.yaml " + (dir / "in.bag").string() + " > /dev/null";
  ASSERT_EQ(std::system(sim.c_str()), 0);
  const std::string off = std::string(ILG_TOOL_DIR) + "/offline_lane_grid " + (dir / "in.bag").string() + " " +
                          (dir / "out.bag").string() + " --map builtin:overtaking --goal 2015";
  ASSERT_EQ(std::system(off.c_str()), 0);
  EXPECT_FALSE(fs::exists(dir / "out.bag.partial"));
  std::map<uint64_t, ilg::LaneGrid::ConstPtr> truth, out;
  {
    rosbag::Bag b((dir / "in.bag").string());
    for (const auto& m : rosbag::View(b, rosbag::TopicQuery(std::string("/ground_truth/lane_grid")))) {
      auto g = m.instantiate<ilg::LaneGrid>();
      truth[g->header.stamp.toNSec()] = g;
    }
  }
  {
    rosbag::Bag b((dir / "out.bag").string());
    for (const auto& m : rosbag::View(b, rosbag::TopicQuery(std::string("/lane_grid")))) {
      auto g = m.instantiate<ilg::LaneGrid>();
      out[g->header.stamp.toNSec()] = g;
    }
  }
  EXPECT_EQ(out.size(), truth.size()) << "one LaneGrid per scan";
  ilg::ros_glue::GridAgreement total;
  for (const auto& [stamp, t] : truth) {
    auto it = out.find(stamp);
    if (it != out.end()) total.add(ilg::ros_glue::compare(*it->second, *t));
  }
  std::printf("[ report ] offline: %zu frames, agreement %.4f\n", out.size(), total.rate());
  EXPECT_GT(total.compared, 10000u);
  EXPECT_GE(total.rate(), 0.95);
  // A missing input bag fails cleanly.
  const std::string bad = std::string(ILG_TOOL_DIR) + "/offline_lane_grid /nonexistent.bag " +
                          (dir / "x.bag").string() + " --map builtin:overtaking --goal 2015 2> /dev/null";
  EXPECT_NE(std::system(bad.c_str()), 0);
  EXPECT_FALSE(fs::exists(dir / "x.bag"));
  fs::remove_all(dir);
}
