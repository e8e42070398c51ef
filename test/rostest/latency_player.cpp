// rostest node for latency_player.test: loads the LatencyPlayer nodelet into the running stack's manager (as
// latency.launch mode:=in_manager does) with a generated bag and more scans than the bag holds (so it loops), and
// checks its report; then once more with a bag that does not exist.

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <regex>
#include <string>

#include <gtest/gtest.h>
#include <ros/ros.h>
#include <std_msgs/String.h>
#include "support/stack_ready.hpp"

namespace fs = std::filesystem;

namespace {

/// Loads a LatencyPlayer named @p name into /ilg_manager (a `nodelet load` process in the background) and returns
/// its report, or "" after @p timeout_s. The load process is ended by its pid.
std::string runPlayer(const std::string& name, const std::string& bag, int scans, const fs::path& dir,
                      double timeout_s) {
  ros::NodeHandle nh;
  std::mutex m;
  std::string report;
  auto sub = nh.subscribe<std_msgs::String>("/" + name + "/report", 1, [&](const std_msgs::String::ConstPtr& s) {
    std::lock_guard<std::mutex> l(m);
    report = s->data;
  });
  const fs::path pid_file = dir / (name + ".pid");
  const std::string load =
      "rosrun nodelet nodelet load interaction_lane_grid/LatencyPlayer /ilg_manager __name:=" + name + " _bag:=" + bag +
      " _scans:=" + std::to_string(scans) + " _start_delay:=1 > " + (dir / (name + ".log")).string() +
      " 2>&1 & echo $! > " + pid_file.string();
  EXPECT_EQ(std::system(load.c_str()), 0) << load;
  const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(timeout_s);
  std::string out;
  while (ros::ok() && ros::WallTime::now() < deadline) {
    {
      std::lock_guard<std::mutex> l(m);
      out = report;
    }
    if (!out.empty()) break;
    ros::WallDuration(0.1).sleep();
  }
  std::ifstream pid_in(pid_file);
  int pid = 0;
  if (pid_in >> pid && pid > 0) {
    const std::string unload = "rosrun nodelet nodelet unload " + name + " /ilg_manager > /dev/null 2>&1";
    (void)std::system(unload.c_str());
    (void)std::system(("kill " + std::to_string(pid) + " 2>/dev/null").c_str());
  }
  return out;
}

}  // namespace

TEST(LatencyPlayer, ReportsEveryCloudOfALoopedBagAndFailsOnAMissingBag) {
  ros::NodeHandle pnh("~");
  std::string scenario;
  ASSERT_TRUE(pnh.getParam("scenario", scenario));
  const fs::path dir = fs::temp_directory_path() / ("ilg_lp_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path bag = dir / "scenario.bag";
  const std::string gen =
      std::string(ILG_TOOL_DIR) + "/simulate_scenario - " + scenario + " " + bag.string() + " --no-truth-grid";
  ASSERT_EQ(std::system(gen.c_str()), 0) << gen;
  ros::AsyncSpinner spinner(1);
  spinner.start();
  std::string missing;
  ASSERT_TRUE(ilg_test::waitForStackConnections("/ilg_manager", ilg_test::stackInternalTopics(), 60.0, &missing))
      << "the stack's nodelets are not connected on: " << missing;

  // The T-intersection bag holds 80 clouds: 100 play it once and then 20 of it again, stamps moved on.
  const std::string report = runPlayer("latency_player", bag.string(), 100, dir, 150.0);
  std::printf("[ report ] %s\n", report.c_str());
  ASSERT_FALSE(report.empty()) << "no report from the player";
  EXPECT_EQ(report.rfind("ok: ", 0), 0u) << report;
  std::smatch counts;
  ASSERT_TRUE(std::regex_search(report, counts, std::regex(R"((\d+) clouds .*, (\d+) lane grids)"))) << report;
  EXPECT_EQ(std::stoi(counts[1]), 100);
  // Every cloud's LaneGrid comes back (in the second loop too: the ego's jump back to the start is handled).
  EXPECT_GE(std::stoi(counts[2]), 95) << report;
  EXPECT_LE(std::stoi(counts[2]), 100) << report;
  std::smatch lat;
  ASSERT_TRUE(
      std::regex_search(report, lat, std::regex(R"(p50 ([0-9.]+)  p99 ([0-9.]+)  p99.9 ([0-9.]+)  max ([0-9.]+))")))
      << report;
  EXPECT_GT(std::stod(lat[1]), 0.0);
  EXPECT_LE(std::stod(lat[1]), std::stod(lat[2]));
  EXPECT_LE(std::stod(lat[2]), std::stod(lat[3]));
  EXPECT_LE(std::stod(lat[3]), std::stod(lat[4]));
  EXPECT_NE(report.find("manager process CPU"), std::string::npos) << report;

  const std::string bad = runPlayer("latency_player_bad", (dir / "absent.bag").string(), 10, dir, 60.0);
  std::printf("[ report ] %s\n", bad.c_str());
  EXPECT_EQ(bad.rfind("error: ", 0), 0u) << bad;
  EXPECT_NE(bad.find("absent.bag"), std::string::npos) << "the error names the bag: " << bad;
  spinner.stop();
  fs::remove_all(dir);
}

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "latency_player_test");
  return RUN_ALL_TESTS();
}
