// rostest node for faults.test. The scenario's bag is played with rosbag play --clock as a child process (so it
// can be killed like a crashed driver, /clock included). Two tests, in order, on one running stack:
//  1. bad messages on every input topic of every nodelet while the bag plays: each is dropped with an error on
//     /rosout naming its topic, the manager lives, and OK lane grids follow;
//  2. faults: the player killed and restarted, tf stopped for 2 s, the lane-map server unloaded and loaded again:
//     NO_OUTPUT or DEGRADED within 0.5 s, OK within two scans of recovery.
// Waits are on conditions with generous wall-time limits, never fixed sleeps standing in for them.

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fcntl.h>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <functional>
#include <limits>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <geometry_msgs/PolygonStamped.h>
#include <gtest/gtest.h>
#include <nav_msgs/OccupancyGrid.h>
#include <nodelet/NodeletLoad.h>
#include <nodelet/NodeletUnload.h>
#include <ros/ros.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <rosgraph_msgs/Log.h>
#include <sensor_msgs/PointCloud2.h>

#include "interaction_lane_grid/AreaOfInterest.h"
#include "interaction_lane_grid/LaneGrid.h"
#include "interaction_lane_grid/LaneMap.h"
#include "interaction_lane_grid/TrackedObjectArray.h"
#include "support/scenario_bag.hpp"
#include "support/stack_ready.hpp"

namespace fs = std::filesystem;
namespace ilg = interaction_lane_grid;

namespace {

constexpr double kScan = 0.1;                   // scan period of the scenario [s]
constexpr double kFaultBound = 0.5;             // a fault shows within this [s]
constexpr double kRecovery = 2 * kScan;         // OK within two scans of recovery [s]
constexpr double kTfBegin = 5.0, kTfEnd = 7.0;  // no map -> base_link in the faults bag [s from its start]

double wallNow() { return ros::WallTime::now().toSec(); }

// Polls `done` every 10 ms up to `timeout_s` of wall time.
bool waitFor(const std::function<bool()>& done, double timeout_s) {
  const double end = wallNow() + timeout_s;
  while (wallNow() < end) {
    if (done()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return done();
}

// rosbag's player binary: the `rosbag play` command is a Python wrapper that runs it as a child, and killing the
// wrapper would leave the player running.
std::string playerBinary() {
  std::string path;
  if (FILE* p = popen("catkin_find --first-only --libexec rosbag play 2> /dev/null", "r")) {
    char buf[512];
    if (fgets(buf, sizeof(buf), p) != nullptr) path = buf;
    pclose(p);
  }
  while (!path.empty() && (path.back() == '\n' || path.back() == ' ')) path.pop_back();
  return path;
}

// rosbag play --clock as a child process.
class Player {
 public:
  Player(const fs::path& bag, double start_s, const fs::path& log) {
    static const std::string binary = playerBinary();
    if (binary.empty()) {
      ADD_FAILURE() << "rosbag's play binary not found (catkin_find --libexec rosbag play)";
      return;
    }
    pid_ = ::fork();
    if (pid_ == 0) {
      const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
      if (fd >= 0) {
        ::dup2(fd, 1);
        ::dup2(fd, 2);
      }
      const std::string s = std::to_string(start_s);
      // -d: after advertising, wait for the subscribers to connect (on a busy machine that takes a while) so that
      // the first scan is not lost to connection set-up, which is no part of the stack's recovery.
      ::execl(binary.c_str(), "play", "--clock", "-q", "-d", "2", "-s", s.c_str(), bag.c_str(),
              static_cast<char*>(nullptr));
      ::_exit(127);
    }
  }
  ~Player() { kill(); }
  /// SIGKILL, as a crash: no clean shutdown, no last /clock.
  void kill() {
    if (pid_ <= 0) return;
    ::kill(pid_, SIGKILL);
    ::waitpid(pid_, nullptr, 0);
    pid_ = -1;
  }
  /// Waits for the end of the bag; its exit status.
  int wait() {
    if (pid_ <= 0) return -1;
    int status = 0;
    ::waitpid(pid_, &status, 0);
    pid_ = -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }
  bool started() const { return pid_ > 0; }

 private:
  pid_t pid_ = -1;
};

struct Grid {
  double stamp;  // [s], absolute
  double wall;   // received [s]
  uint8_t status;
  std::string message;
};

struct Recorder {
  std::mutex m;
  std::vector<Grid> grids;
  std::vector<std::pair<double, double>> scans;  // (stamp, wall) of the clouds seen on /velodyne_points [s]
  std::vector<double> maps;                      // wall times a LaneMap arrived [s]
  std::vector<std::string> errors;               // ERROR and above on /rosout

  template <typename Pred>
  std::vector<Grid> gridsWhere(Pred p) {
    std::lock_guard<std::mutex> l(m);
    std::vector<Grid> out;
    for (const auto& g : grids)
      if (p(g)) out.push_back(g);
    return out;
  }
  bool errorNames(const std::string& a, const std::string& b) {
    std::lock_guard<std::mutex> l(m);
    for (const auto& e : errors)
      if (e.find(a) != std::string::npos && e.find(b) != std::string::npos) return true;
    return false;
  }
};

class Faults : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    ros::NodeHandle pnh("~");
    std::string scenario;
    ASSERT_TRUE(pnh.getParam("scenario", scenario));
    dir_ = ilg_test::runFolder("ilg_faults_");
    clean_ = dir_ / "clean.bag";
    no_tf_ = dir_ / "no_tf.bag";
    ASSERT_TRUE(ilg_test::simulateScenario(scenario, clean_));
    rosbag::Bag in(clean_.string()), out(no_tf_.string(), rosbag::bagmode::Write);
    rosbag::View view(in, rosbag::TopicQuery(std::vector<std::string>{"/velodyne_points", "/tf", "/tf_static"}));
    start_ = view.getBeginTime().toSec();
    for (const rosbag::MessageInstance& msg : view) {
      const double t = msg.getTime().toSec() - start_;
      if (msg.getTopic() == "/tf" && t >= kTfBegin && t < kTfEnd) continue;
      out.write(msg.getTopic(), msg.getTime(), msg, boost::make_shared<ros::M_string>(*msg.getConnectionHeader()));
    }
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }

  void SetUp() override {
    ros::NodeHandle nh;
    subs_.push_back(nh.subscribe<ilg::LaneGrid>("/lane_grid", 200, [this](const ilg::LaneGrid::ConstPtr& g) {
      std::lock_guard<std::mutex> l(rec_.m);
      rec_.grids.push_back({g->header.stamp.toSec(), wallNow(), g->status, g->status_message});
    }));
    subs_.push_back(nh.subscribe<sensor_msgs::PointCloud2>(
        "/velodyne_points", 50, [this](const sensor_msgs::PointCloud2::ConstPtr& c) {
          std::lock_guard<std::mutex> l(rec_.m);
          rec_.scans.emplace_back(c->header.stamp.toSec(), wallNow());
        }));
    subs_.push_back(nh.subscribe<ilg::LaneMap>("/lane_map", 5, [this](const ilg::LaneMap::ConstPtr&) {
      std::lock_guard<std::mutex> l(rec_.m);
      rec_.maps.push_back(wallNow());
    }));
    subs_.push_back(nh.subscribe<rosgraph_msgs::Log>("/rosout", 500, [this](const rosgraph_msgs::Log::ConstPtr& m) {
      if (m->level < rosgraph_msgs::Log::ERROR) return;
      std::lock_guard<std::mutex> l(rec_.m);
      rec_.errors.push_back(m->msg);
    }));
    spinner_ = std::make_unique<ros::AsyncSpinner>(2);
    spinner_->start();
    // The stack wired up before a bag plays (on a loaded machine the master takes seconds).
    std::string missing;
    ASSERT_TRUE(ilg_test::waitForStackConnections("/ilg_manager", ilg_test::stackInternalTopics(), 60.0, &missing))
        << "the stack's nodelets are not connected on: " << missing;
  }
  void TearDown() override {
    spinner_->stop();
    subs_.clear();
  }

  static bool managerAlive() { return ilg_test::nodeAlive("/ilg_manager"); }
  // The first OK lane grid stamped at or after `t` [s] and received after `wall` (this play), or +inf.
  double firstOkFrom(double t, double wall) {
    double best = std::numeric_limits<double>::infinity();
    for (const auto& g : rec_.gridsWhere([&](const Grid& g) { return g.status == ilg::LaneGrid::OK; })) {
      if (g.stamp >= t - 1e-3 && g.wall > wall) best = std::min(best, g.stamp);
    }
    return best;
  }
  // The first scan stamped at or after `t` and seen after `wall`, or +inf.
  double firstScanFrom(double t, double wall) {
    std::lock_guard<std::mutex> l(rec_.m);
    double best = std::numeric_limits<double>::infinity();
    for (const auto& [s, w] : rec_.scans)
      if (s >= t - 1e-3 && w > wall) best = std::min(best, s);
    return best;
  }
  bool okAfterWall(double wall) {
    return !rec_.gridsWhere([&](const Grid& g) { return g.wall > wall && g.status == ilg::LaneGrid::OK; }).empty();
  }

  static fs::path dir_, clean_, no_tf_;
  static double start_;  // the bags' first stamp [s]
  Recorder rec_;
  std::vector<ros::Subscriber> subs_;
  std::unique_ptr<ros::AsyncSpinner> spinner_;
};
fs::path Faults::dir_, Faults::clean_, Faults::no_tf_;
double Faults::start_ = 0.0;

// A good cloud's copy with something broken.
sensor_msgs::PointCloud2 brokenCloud(const sensor_msgs::PointCloud2& good, int how) {
  sensor_msgs::PointCloud2 c = good;
  switch (how) {
    case 0:  // 2096-01-01: ros::Duration arithmetic against it throws
      c.header.stamp = ros::Time(3976300800u, 0);
      break;
    case 1:  // 1970: far in the past
      c.header.stamp = ros::Time(1, 0);
      break;
    case 2:  // a field offset that wraps around in uint32 arithmetic
      c.fields[0].offset = 0xFFFFFFFEu;
      break;
    default:  // data shorter than width * point_step
      c.data.resize(c.data.size() / 2);
      break;
  }
  return c;
}

}  // namespace

TEST_F(Faults, BadMessagesOnEveryInputAreDroppedNamingTheTopic) {
  ros::NodeHandle nh;
  ASSERT_TRUE(waitFor([] { return managerAlive(); }, 30.0)) << "no manager";
  auto cloud_pub = nh.advertise<sensor_msgs::PointCloud2>("/velodyne_points", 5);
  auto ground_pub = nh.advertise<sensor_msgs::PointCloud2>("/points_ground", 5);
  auto nonground_pub = nh.advertise<sensor_msgs::PointCloud2>("/points_nonground", 5);
  auto grid_pub = nh.advertise<nav_msgs::OccupancyGrid>("/occupancy_grid", 5);
  auto fov_pub = nh.advertise<geometry_msgs::PolygonStamped>("/field_of_view", 5);
  auto objects_pub = nh.advertise<ilg::TrackedObjectArray>("/objects", 5);
  auto aoi_pub = nh.advertise<ilg::AreaOfInterest>("/area_of_interest", 5);
  // Templates: one good message of each kind from the running stack.
  sensor_msgs::PointCloud2::ConstPtr cloud;
  nav_msgs::OccupancyGrid::ConstPtr grid;
  geometry_msgs::PolygonStamped::ConstPtr fov;
  ilg::TrackedObjectArray::ConstPtr objects;
  ilg::AreaOfInterest::ConstPtr aoi;
  std::mutex tm;
  auto s1 = nh.subscribe<sensor_msgs::PointCloud2>("/velodyne_points", 1, [&](const auto& m) {
    std::lock_guard<std::mutex> l(tm);
    if (!cloud) cloud = m;
  });
  auto s2 = nh.subscribe<nav_msgs::OccupancyGrid>("/occupancy_grid", 1, [&](const auto& m) {
    std::lock_guard<std::mutex> l(tm);
    if (!grid) grid = m;
  });
  auto s3 = nh.subscribe<geometry_msgs::PolygonStamped>("/field_of_view", 1, [&](const auto& m) {
    std::lock_guard<std::mutex> l(tm);
    if (!fov) fov = m;
  });
  auto s4 = nh.subscribe<ilg::TrackedObjectArray>("/objects", 1, [&](const auto& m) {
    std::lock_guard<std::mutex> l(tm);
    if (!objects || objects->objects.empty()) objects = m;
  });
  auto s5 = nh.subscribe<ilg::AreaOfInterest>("/area_of_interest", 1, [&](const auto& m) {
    std::lock_guard<std::mutex> l(tm);
    if (!aoi) aoi = m;
  });

  Player player(clean_, 0.0, dir_ / "play_bad.log");
  ASSERT_TRUE(waitFor(
      [&] {
        std::lock_guard<std::mutex> l(tm);
        return cloud && grid && fov && objects && aoi && !objects->objects.empty() && okAfterWall(0.0);
      },
      30.0))
      << "the stack gave no OK lane grid and templates";
  {
    std::lock_guard<std::mutex> l(tm);
    // Copies: the templates' subscribers stop here.
    cloud = boost::make_shared<sensor_msgs::PointCloud2>(*cloud);
  }
  for (auto* s : {&s1, &s2, &s3, &s4, &s5}) s->shutdown();
  const double NaN = std::numeric_limits<double>::quiet_NaN();
  // Each kind published a few times (the stack's own good messages interleave): none may take the manager down.
  // Paced: the nodelets' subscriber queues hold two messages, and a burst would lose bad ones before any check.
  auto pace = [] { std::this_thread::sleep_for(std::chrono::milliseconds(40)); };
  for (int round = 0; round < 2; ++round) {
    const ros::Time now = ros::Time::now();
    for (int how = 0; how < 4; ++how) {
      auto c = brokenCloud(*cloud, how);
      if (how >= 2) c.header.stamp = now;
      cloud_pub.publish(c);
      pace();
      // The pair of one scan, back to back as ground segmentation publishes it (free space pairs by stamp).
      ground_pub.publish(c);
      nonground_pub.publish(c);
      pace();
    }
    for (int how = 0; how < 6; ++how) {
      nav_msgs::OccupancyGrid g = *grid;
      g.header.stamp = now;
      if (how == 0) g.info.origin.position.x = NaN;
      if (how == 1) g.info.resolution = 1e-30f;
      if (how == 2) g.info.width += 1;  // data no longer width * height
      if (how == 3) g.info.origin.position.y = 1e12;
      if (how == 4) g.header.stamp = ros::Time(3976300800u, 0);
      if (how == 5) g.info.origin.orientation.w = NaN;
      grid_pub.publish(g);
      pace();
    }
    for (int how = 0; how < 3; ++how) {
      geometry_msgs::PolygonStamped f = *fov;
      f.header.stamp = how == 2 ? ros::Time(3976300800u, 0) : now;
      if (how == 0) f.polygon.points[3].y = std::numeric_limits<float>::quiet_NaN();
      if (how == 1)
        for (auto& p : f.polygon.points) p.x *= 1e9f;
      fov_pub.publish(f);
      pace();
    }
    for (int how = 0; how < 3; ++how) {
      ilg::TrackedObjectArray o = *objects;
      o.header.stamp = how == 2 ? ros::Time(3976300800u, 0) : now;
      if (how == 0) o.objects[0].pose.position.x = NaN;
      if (how == 1) o.objects[0].dimensions.x = 1e9;
      objects_pub.publish(o);
      pace();
    }
    for (int how = 0; how < 3; ++how) {
      ilg::AreaOfInterest a = *aoi;
      a.header.stamp = how == 2 ? ros::Time(3976300800u, 0) : now;
      if (how == 0) {
        for (auto& lane : a.lanes) {
          if (lane.cells.empty() || lane.cells[0].polygon.empty()) continue;
          lane.cells[0].polygon[0].x = NaN;
          break;
        }
      }
      if (how == 1) a.ego_pose.orientation.w = NaN;
      aoi_pub.publish(a);
      pace();
    }
  }
  const double injected = wallNow();
  // Named errors, each with its topic and the field.
  ASSERT_TRUE(waitFor([&] { return rec_.errorNames("/occupancy_grid", "info.origin.position.x"); }, 10.0));
  EXPECT_TRUE(waitFor([&] { return rec_.errorNames("/occupancy_grid", "info.resolution"); }, 5.0));
  EXPECT_TRUE(waitFor([&] { return rec_.errorNames("/occupancy_grid", "data has"); }, 5.0));
  EXPECT_TRUE(waitFor([&] { return rec_.errorNames("/field_of_view", "polygon.points[3].y"); }, 5.0));
  EXPECT_TRUE(waitFor([&] { return rec_.errorNames("/field_of_view", "is not finite or beyond"); }, 5.0));
  EXPECT_TRUE(waitFor([&] { return rec_.errorNames("/objects", "objects[0]"); }, 5.0));
  EXPECT_TRUE(waitFor([&] { return rec_.errorNames("/area_of_interest", ".cells[0].polygon[0].x = nan"); }, 5.0));
  EXPECT_TRUE(waitFor([&] { return rec_.errorNames("/velodyne_points", "in the future"); }, 5.0));
  EXPECT_TRUE(waitFor([&] { return rec_.errorNames("/velodyne_points", "in the past"); }, 5.0));
  EXPECT_TRUE(waitFor([&] { return rec_.errorNames("/velodyne_points", "point_step"); }, 5.0));
  EXPECT_TRUE(waitFor([&] { return rec_.errorNames("/points_ground", "in the future"); }, 5.0));
  // The stack goes on: OK lane grids after the last bad message, and the manager is there.
  EXPECT_TRUE(waitFor([&] { return okAfterWall(injected); }, 10.0)) << "no OK lane grid after the bad messages";
  EXPECT_TRUE(managerAlive()) << "the manager died";
  EXPECT_EQ(player.wait(), 0);
}

TEST_F(Faults, KilledPlayerTfOutageAndMapReloadShowAndRecover) {
  ASSERT_TRUE(managerAlive());
  // ---- 1. The player killed mid-bag (its /clock stops with it), then restarted further on.
  double killed = 0.0, restart_sim = 0.0;
  {
    Player player(clean_, 0.0, dir_ / "play_kill.log");
    ASSERT_TRUE(waitFor(
        [&] {
          return !rec_.gridsWhere(
                          [&](const Grid& g) { return g.status == ilg::LaneGrid::OK && g.stamp >= start_ + 2.0; })
                      .empty();
        },
        30.0))
        << "no OK lane grid 2 s into the bag";
    player.kill();
    killed = wallNow();
  }
  ASSERT_TRUE(waitFor(
      [&] {
        return !rec_.gridsWhere([&](const Grid& g) { return g.wall > killed && g.status != ilg::LaneGrid::OK; })
                    .empty();
      },
      5.0))
      << "no NO_OUTPUT / DEGRADED lane grid after the player died (a watchdog on /clock never fires)";
  const auto after_kill =
      rec_.gridsWhere([&](const Grid& g) { return g.wall > killed && g.status != ilg::LaneGrid::OK; });
  const double shown = after_kill.front().wall - killed;
  std::printf("[ report ] player killed: '%s' after %.3f s\n", after_kill.front().message.c_str(), shown);
  EXPECT_LE(shown, kFaultBound) << after_kill.front().message;
  EXPECT_EQ(after_kill.front().status, ilg::LaneGrid::NO_OUTPUT);
  {
    // Restarted 3.5 s into the bag; then tf stops at 5 s for 2 s (the same bag without those /tf messages).
    restart_sim = start_ + 3.5;
    Player player(no_tf_, 3.5, dir_ / "play_restart.log");
    ASSERT_TRUE(waitFor([&] { return firstOkFrom(start_ + kTfEnd, killed) < 1e18; }, 30.0)) << "no OK after the tf gap";
    EXPECT_EQ(player.wait(), 0);
  }
  const double restart_end = wallNow();
  const double scan = firstScanFrom(restart_sim, killed);
  const double ok = firstOkFrom(scan, killed);
  std::printf("[ report ] restart: first scan %.2f s, first OK %.2f s into the bag\n", scan - start_, ok - start_);
  if (ok - scan > kRecovery + 1e-3) {  // what came instead, to see why
    for (const auto& g : rec_.gridsWhere([&](const Grid& g) { return g.wall > killed && g.stamp < ok; })) {
      std::printf("[ report ]   before it: %.2f s '%s'\n", g.stamp - start_, g.message.c_str());
    }
  }
  EXPECT_LE(ok - scan, kRecovery + 1e-3) << "OK within two scans of the restart";

  // ---- 2. tf stopped for 2 s.
  auto restartPlay = [&](const Grid& g) { return g.wall > killed && g.wall <= restart_end; };
  auto in_gap = rec_.gridsWhere([&](const Grid& g) {
    return restartPlay(g) && g.stamp >= start_ + kTfBegin - 1e-3 && g.stamp < start_ + kTfEnd &&
           g.status != ilg::LaneGrid::OK;
  });
  ASSERT_FALSE(in_gap.empty()) << "no status while tf was missing";
  std::sort(in_gap.begin(), in_gap.end(), [](const Grid& a, const Grid& b) { return a.stamp < b.stamp; });
  std::printf("[ report ] tf stopped at %.2f s: '%s' at %.2f s\n", kTfBegin, in_gap.front().message.c_str(),
              in_gap.front().stamp - start_);
  EXPECT_LE(in_gap.front().stamp - (start_ + kTfBegin), kFaultBound);
  const auto ok_in_gap = rec_.gridsWhere([&](const Grid& g) {
    return restartPlay(g) && g.stamp >= start_ + kTfBegin + kFaultBound && g.stamp < start_ + kTfEnd &&
           g.status == ilg::LaneGrid::OK;
  });
  for (const Grid& g : ok_in_gap) std::printf("[ report ]   OK without tf at %.2f s\n", g.stamp - start_);
  EXPECT_TRUE(ok_in_gap.empty()) << "OK without tf";
  const double tf_scan = firstScanFrom(start_ + kTfEnd, killed);
  const double tf_ok = firstOkFrom(tf_scan, killed);
  std::printf("[ report ] tf back: first scan %.2f s, first OK %.2f s\n", tf_scan - start_, tf_ok - start_);
  EXPECT_LE(tf_ok - tf_scan, kRecovery + 1e-3) << "OK within two scans of tf coming back";

  // ---- 3. The lane-map server unloaded and loaded again (a map reload) while the bag plays.
  ros::NodeHandle nh;
  ros::ServiceClient unload = nh.serviceClient<nodelet::NodeletUnload>("/ilg_manager/unload_nodelet");
  ros::ServiceClient load = nh.serviceClient<nodelet::NodeletLoad>("/ilg_manager/load_nodelet");
  ASSERT_TRUE(unload.waitForExistence(ros::Duration(10.0)));
  ASSERT_TRUE(load.waitForExistence(ros::Duration(10.0)));
  const double reload_play = wallNow();
  Player player(clean_, 0.0, dir_ / "play_reload.log");
  ASSERT_TRUE(waitFor(
      [&] {
        const double now = ros::Time::now().toSec();  // this play's clock, once it has started
        return now >= start_ + 2.0 && now < start_ + 4.0 && okAfterWall(reload_play);
      },
      30.0));
  nodelet::NodeletUnload u;
  u.request.name = "/lane_map_server";
  const double unloaded_sim = ros::Time::now().toSec();
  ASSERT_TRUE(unload.call(u) && u.response.success) << "unload";
  const double unloaded = wallNow();
  ASSERT_TRUE(waitFor(
      [&] {
        return !rec_.gridsWhere([&](const Grid& g) { return g.wall > unloaded && g.status != ilg::LaneGrid::OK; })
                    .empty();
      },
      5.0))
      << "no NO_OUTPUT / DEGRADED without the lane-map server";
  // Measured on the data's clock: the lane grid of the first scan taken that long after the server went.
  const auto gone = rec_.gridsWhere([&](const Grid& g) { return g.wall > unloaded && g.status != ilg::LaneGrid::OK; });
  std::printf("[ report ] map server unloaded at %.2f s: '%s' at %.2f s\n", unloaded_sim - start_,
              gone.front().message.c_str(), gone.front().stamp - start_);
  EXPECT_LE(gone.front().stamp - unloaded_sim, kFaultBound);
  // The launched loader of the old server exits with its broken bond: let it go before loading the new one.
  ASSERT_TRUE(waitFor(
      [] {
        ros::V_string nodes;
        return ros::master::getNodes(nodes) && std::find(nodes.begin(), nodes.end(), "/lane_map_server") == nodes.end();
      },
      15.0))
      << "the old loader is still there";
  const std::size_t maps_before = [&] {
    std::lock_guard<std::mutex> l(rec_.m);
    return rec_.maps.size();
  }();
  // Scans stamped after the reload but received before it was noticed still count (a cloud can come before the
  // /clock that reaches its stamp); seen after the load request keeps them to this run of the player.
  const double load_requested = wallNow();
  nodelet::NodeletLoad ld;
  ld.request.name = "/lane_map_server";
  ld.request.type = "interaction_lane_grid/LaneMapServer";
  ASSERT_TRUE(load.call(ld) && ld.response.success) << "load";
  ASSERT_TRUE(waitFor(
      [&] {
        std::lock_guard<std::mutex> l(rec_.m);
        return rec_.maps.size() > maps_before;
      },
      20.0))
      << "the reloaded server published no map";
  const double reloaded_sim = ros::Time::now().toSec(), reloaded = wallNow();
  ASSERT_TRUE(waitFor([&] { return firstOkFrom(reloaded_sim, reloaded) < 1e18; }, 10.0)) << "no OK after the reload";
  const double r_scan = firstScanFrom(reloaded_sim, load_requested);
  const double r_ok = firstOkFrom(r_scan, load_requested);
  std::printf("[ report ] map reloaded at %.2f s: first scan %.2f s, first OK %.2f s\n", reloaded_sim - start_,
              r_scan - start_, r_ok - start_);
  EXPECT_LE(r_ok - r_scan, kRecovery + 1e-3) << "OK within two scans of the reload";
  EXPECT_EQ(player.wait(), 0);
  EXPECT_TRUE(managerAlive()) << "the manager died";
}

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "faults_test");
  ros::NodeHandle nh;  // keeps the node up between the tests
  return RUN_ALL_TESTS();
}
