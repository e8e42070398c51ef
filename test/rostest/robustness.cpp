// rostest node for robustness.test: perturbs a generated scenario bag (NaN points, a 2 s cloud gap, 1 s without
// tf), plays it twice into the stack and checks statuses, recovery and that the manager lives.

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <limits>
#include <mutex>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <ros/ros.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/PointCloud2.h>

#include "interaction_lane_grid/LaneGrid.h"
#include "support/scenario_bag.hpp"
#include "support/stack_ready.hpp"

namespace fs = std::filesystem;
namespace ilg = interaction_lane_grid;

namespace {
constexpr double kGapBegin = 3.0, kGapEnd = 5.0;  // no cloud [s from the start]
constexpr double kTfBegin = 6.0, kTfEnd = 7.0;    // no map -> base_link
constexpr int kNanScan = 10;                      // every 10th point NaN

struct Grid {
  double t;  // stamp relative to the bag start [s]
  uint8_t status;
  std::vector<std::string> missing;
  int play;  // 0 or 1
  std::string message;
};
}  // namespace

TEST(Robustness, StackSurvivesAndRecovers) {
  ros::NodeHandle nh, pnh("~");
  std::string scenario;
  ASSERT_TRUE(pnh.getParam("scenario", scenario));
  const fs::path dir = ilg_test::runFolder("ilg_rb_");
  const fs::path clean = dir / "clean.bag", bad = dir / "perturbed.bag";
  ASSERT_TRUE(ilg_test::simulateScenario(scenario, clean));

  // ---- The perturbed bag.
  std::vector<double> scans;  // cloud stamps kept, relative [s]
  ros::Time start;
  int nan_points = 0;
  {
    rosbag::Bag in(clean.string()), out(bad.string(), rosbag::bagmode::Write);
    rosbag::View view(in, rosbag::TopicQuery(std::vector<std::string>{"/velodyne_points", "/tf", "/tf_static"}));
    start = view.getBeginTime();
    int scan = 0;
    for (const rosbag::MessageInstance& m : view) {
      const double t = (m.getTime() - start).toSec();
      auto header = boost::make_shared<ros::M_string>(*m.getConnectionHeader());
      if (m.getTopic() == "/velodyne_points") {
        auto c = m.instantiate<sensor_msgs::PointCloud2>();
        const int k = scan++;
        if (t >= kGapBegin && t < kGapEnd) continue;
        if (k == kNanScan) {
          auto copy = boost::make_shared<sensor_msgs::PointCloud2>(*c);
          const float nan = std::numeric_limits<float>::quiet_NaN();
          for (std::size_t i = 0; i < copy->width; i += 10, ++nan_points) {
            std::memcpy(copy->data.data() + i * copy->point_step, &nan, 4);
          }
          c = copy;
        }
        scans.push_back((c->header.stamp - start).toSec());
        out.write(m.getTopic(), m.getTime(), *c, header);
        continue;
      }
      if (m.getTopic() == "/tf" && t >= kTfBegin && t < kTfEnd) continue;
      out.write(m.getTopic(), m.getTime(), m, header);
    }
  }
  ASSERT_GT(nan_points, 1000);

  std::mutex mu;
  std::vector<Grid> grids;
  int play = 0;
  auto sub = nh.subscribe<ilg::LaneGrid>("/lane_grid", 100, [&](const ilg::LaneGrid::ConstPtr& g) {
    std::lock_guard<std::mutex> l(mu);
    grids.push_back({(g->header.stamp - start).toSec(), g->status, g->missing, play, g->status_message});
  });
  ros::AsyncSpinner spinner(1);
  spinner.start();
  std::string missing;  // the stack wired up before the first scan (on a loaded machine the master takes seconds)
  ASSERT_TRUE(ilg_test::waitForStackConnections("/ilg_manager", ilg_test::stackInternalTopics(), 60.0, &missing))
      << "the stack's nodelets are not connected on: " << missing;
  // Each play is a new player node: without a wait the stack's subscribers (on a loaded machine) connect to it
  // seconds late, and the lost first scans (up to 0.9 s of the second play, 1 run in 6 at load 6) read as a slow
  // recovery from the jump back in time.
  const std::string cmd = "rosbag play --clock -q -d 2 --wait-for-subscribers " + bad.string() + " >> " +
                          (dir / "play.log").string() + " 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  {
    std::lock_guard<std::mutex> l(mu);
    play = 1;  // the second play: time jumps back to the start
  }
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  ros::WallDuration(1.0).sleep();
  spinner.stop();

  std::lock_guard<std::mutex> l(mu);
  auto firstOkAfter = [&](int p, double t) {
    for (const auto& g : grids)
      if (g.play == p && g.t >= t - 1e-3 && g.status == ilg::LaneGrid::OK) return g.t;
    return 1e9;
  };
  auto firstScanAfter = [&](double t) {
    for (double s : scans)
      if (s >= t - 1e-3) return s;
    return 1e9;
  };
  for (int p = 0; p < 2; ++p) {
    int missing_grid = 0, ok = 0, tf_window_status = 0;
    bool nan_frame_ok = false;
    for (const auto& g : grids) {
      if (g.play != p) continue;
      ok += g.status == ilg::LaneGrid::OK ? 1 : 0;
      if (std::abs(g.t - 0.1 * kNanScan) < 0.02 && g.status == ilg::LaneGrid::OK) nan_frame_ok = true;
      const bool in_gap = g.t > kGapBegin + 0.4 && g.t < kGapEnd;
      if (in_gap && g.status == ilg::LaneGrid::NO_OUTPUT) {
        for (const auto& m : g.missing) missing_grid += m == "occupancy_grid" ? 1 : 0;
      }
      // Without tf the front end drops its scans: the status must still come, naming what is missing.
      if (g.t > kTfBegin + 0.4 && g.t < kTfEnd && g.status != ilg::LaneGrid::OK && !g.missing.empty()) {
        ++tf_window_status;
      }
    }
    std::printf("[ report ] play %d: %d OK lane grids, %d 'occupancy_grid missing' statuses in the gap\n", p, ok,
                missing_grid);
    // The play's first second, where a time jump or the stack's start-up may cost frames.
    for (const auto& g : grids) {
      if (g.play == p && g.t < 1.0 && g.status != ilg::LaneGrid::OK) {
        std::printf("[ report ]   play %d start: %.2f s status %d: %s\n", p, g.t, g.status, g.message.c_str());
      }
    }
    EXPECT_TRUE(nan_frame_ok) << "play " << p << ": the scan with NaN points is characterized";
    EXPECT_GE(missing_grid, 5) << "play " << p << ": during the cloud gap the status says the grid is missing";
    EXPECT_GE(tf_window_status, 2) << "play " << p << ": while tf is missing a status says what is missing";
    // Recovery within 2 frames (0.2 s at 10 Hz) of the first scan after each disturbance.
    for (double from : {kGapEnd, kTfEnd, 0.0}) {
      if (from == 0.0 && p == 0) continue;  // the first play's start is not a disturbance
      const double scan = firstScanAfter(from);
      const double okt = firstOkAfter(p, scan);
      std::printf("[ report ] play %d: first scan after %.1f s at %.2f s, first OK lane grid at %.2f s\n", p, from,
                  scan, okt);
      // What came instead, so that a slow recovery names its input.
      for (const auto& g : grids) {
        if (g.play == p && g.t >= scan - 1e-3 && g.t < okt && g.status != ilg::LaneGrid::OK) {
          std::printf("[ report ]   play %d: %.2f s status %d: %s\n", p, g.t, g.status, g.message.c_str());
        }
      }
      EXPECT_LE(okt - scan, 0.2 + 1e-3) << "play " << p << ": recovery after the disturbance ending at " << from;
    }
  }
  EXPECT_TRUE(ilg_test::nodeAlive("/ilg_manager")) << "the manager died";
  fs::remove_all(dir);
}

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "robustness_test");
  return RUN_ALL_TESTS();
}
