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
