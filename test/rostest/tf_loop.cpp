// rostest node for tf_loop.test: plays a generated scenario bag, cut right after a cloud, in a loop with no pause
// (rosbag play -l --clock) and checks that the last cloud of every loop, in flight when tf jumps back, gives an OK
// LaneGrid, that each loop's first scans give OK LaneGrids within 2 frames, and that the manager lives (scans lost
// elsewhere are reported). Before the fix 5 of 6 loops lost their last scan, and one loop had no AOI at all: the
// lane-map server waited in tf2's ROS-clock timeout until the clock came back to the old stamp.

#include <signal.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <set>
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
constexpr double kCutS = 3.0;  // bag time of the loop's last cloud (about), from the start [s]
constexpr int kLoops = 3;      // loops watched (the player is stopped in the fourth)

struct Grid {
  double t;  // stamp relative to the bag start [s]
  uint8_t status;
  std::string message;
};
}  // namespace

TEST(TfLoop, InFlightCloudsKeepTheirTransformsAndLoopsResume) {
  ros::NodeHandle nh, pnh("~");
  std::string scenario;
  ASSERT_TRUE(pnh.getParam("scenario", scenario));
  const fs::path dir = ilg_test::runFolder("ilg_tfloop_");
  const fs::path full = dir / "full.bag", cut = dir / "cut.bag";
  ASSERT_TRUE(ilg_test::simulateScenario(scenario, full));

  // ---- The loop: every message up to the first cloud at kCutS or later, that cloud the last message.
  std::vector<double> scans;  // cloud stamps, relative [s]
  ros::Time start;
  {
    rosbag::Bag in(full.string()), out(cut.string(), rosbag::bagmode::Write);
    rosbag::View view(in, rosbag::TopicQuery(std::vector<std::string>{"/velodyne_points", "/tf", "/tf_static"}));
    start = view.getBeginTime();
    for (const rosbag::MessageInstance& m : view) {
      auto header = boost::make_shared<ros::M_string>(*m.getConnectionHeader());
      out.write(m.getTopic(), m.getTime(), m, header);
      if (m.getTopic() == "/velodyne_points") {
        scans.push_back((m.instantiate<sensor_msgs::PointCloud2>()->header.stamp - start).toSec());
        if ((m.getTime() - start).toSec() >= kCutS) break;
      }
    }
  }
  ASSERT_GE(scans.size(), 20u);
  const double loop_s = scans.back();  // rough: a loop's stamps span [scans.front(), scans.back()]

  std::mutex mu;
  std::vector<Grid> grids;
  auto sub = nh.subscribe<ilg::LaneGrid>("/lane_grid", 200, [&](const ilg::LaneGrid::ConstPtr& g) {
    std::lock_guard<std::mutex> l(mu);
    grids.push_back({(g->header.stamp - start).toSec(), g->status, g->status_message});
  });
  ros::AsyncSpinner spinner(1);
  spinner.start();
  std::string missing;  // the stack wired up before the first scan (on a loaded machine the master takes seconds)
  ASSERT_TRUE(ilg_test::waitForStackConnections("/ilg_manager", ilg_test::stackInternalTopics(), 60.0, &missing))
      << "the stack's nodelets are not connected on: " << missing;

  const std::string log = (dir / "play.log").string();
  const pid_t player = ::fork();
  ASSERT_GE(player, 0);
  if (player == 0) {
    std::freopen(log.c_str(), "w", stdout);
    std::freopen(log.c_str(), "a", stderr);
    ::execlp("rosbag", "rosbag", "play", "-l", "--clock", "-q", cut.c_str(), static_cast<char*>(nullptr));
    std::_Exit(127);
  }
  // kLoops loops and half of the next one (wall time: the player plays at 1x; a loaded machine gets 2x the time).
  auto loopsSeen = [&] {
    std::lock_guard<std::mutex> l(mu);
    int jumps = 0;
    for (std::size_t i = 1; i < grids.size(); ++i) jumps += grids[i].t < grids[i - 1].t - 1.0 ? 1 : 0;
    return jumps;
  };
  const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(2.0 * (kLoops + 1) * loop_s + 20.0);
  while (loopsSeen() < kLoops && ros::WallTime::now() < deadline) ros::WallDuration(0.05).sleep();
  ros::WallDuration(0.5 * loop_s).sleep();
  ::kill(player, SIGINT);
  int status = 0;
  ::waitpid(player, &status, 0);
  ros::WallDuration(0.5).sleep();
  spinner.stop();

  std::lock_guard<std::mutex> l(mu);
  // Split the LaneGrids into loops at every jump back in time.
  std::vector<std::vector<Grid>> loops(1);
  for (std::size_t i = 0; i < grids.size(); ++i) {
    if (i > 0 && grids[i].t < grids[i - 1].t - 1.0) loops.emplace_back();
    loops.back().push_back(grids[i]);
  }
  ASSERT_GE(loops.size(), static_cast<std::size_t>(kLoops + 1)) << "the loops did not all come back";
  for (int k = 0; k < kLoops; ++k) {
    std::set<long> got;  // stamps in ms
    int ok = 0;
    for (const Grid& g : loops[k]) {
      got.insert(std::lround(g.t * 1e3));
      ok += g.status == ilg::LaneGrid::OK ? 1 : 0;
    }
    std::vector<double> lost;
    // Every scan of a loop the player played in full (the first loop from its first scan after the stack was up).
    const double from = k == 0 ? loops[0].front().t : scans.front();
    for (double s : scans) {
      if (s >= from - 1e-3 && !got.count(std::lround(s * 1e3))) lost.push_back(s);
    }
    std::printf("[ report ] loop %d: %zu LaneGrids (%d OK), %zu of %zu scans without a LaneGrid\n", k, loops[k].size(),
                ok, lost.size(), scans.size());
    for (const Grid& g : loops[k]) {
      if (g.status != ilg::LaneGrid::OK) {
        std::printf("[ report ]   loop %d: first status not OK at %.3f s: %s\n", k, g.t, g.message.c_str());
        break;
      }
    }
    for (double s : lost) std::printf("[ report ]   loop %d: no LaneGrid for the scan at %.3f s\n", k, s);
    // Not asserted for every scan: a machine-wide stall can drop one mid-loop (the soak's subject, not this test's).
    // The scan in flight at the jump must come through, and the loop's first ones (below).
    const Grid& last = loops[k].back();
    EXPECT_NEAR(last.t, scans.back(), 1e-3) << "loop " << k << ": the in-flight scan's LaneGrid";
    EXPECT_EQ(last.status, ilg::LaneGrid::OK) << "loop " << k << ": the in-flight scan's LaneGrid status";
    if (k == 0) continue;
    // Recovery after the jump: an OK LaneGrid within 2 frames (0.2 s at 10 Hz) of the loop's first scan.
    double first_ok = 1e9;
    for (const Grid& g : loops[k]) {
      if (g.status == ilg::LaneGrid::OK) {
        first_ok = g.t;
        break;
      }
    }
    std::printf("[ report ] loop %d: first scan at %.2f s, first OK LaneGrid at %.2f s\n", k, scans.front(), first_ok);
    EXPECT_LE(first_ok - scans.front(), 0.2 + 1e-3) << "loop " << k << ": LaneGrids resume within 2 frames";
  }
  EXPECT_TRUE(ilg_test::nodeAlive("/ilg_manager")) << "the manager died";
  fs::remove_all(dir);
}

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "tf_loop_test");
  return RUN_ALL_TESTS();
}
