// rostest node for lane_map_server.test.

#include <string>
#include <vector>

#include <geometry_msgs/PoseStamped.h>
#include <gtest/gtest.h>
#include <nav_msgs/Path.h>
#include <ros/ros.h>
#include <rosgraph_msgs/Log.h>
#include <std_msgs/Int64MultiArray.h>
#include <visualization_msgs/MarkerArray.h>

#include "interaction_lane_grid/AreaOfInterest.h"
#include "interaction_lane_grid/IntendedPath.h"
#include "interaction_lane_grid/LaneMap.h"

namespace ilg = interaction_lane_grid;

namespace {

template <typename Msg>
class Latest {
 public:
  Latest(ros::NodeHandle& nh, const std::string& topic)
      : sub_(nh.subscribe<Msg>(topic, 10, [this](const typename Msg::ConstPtr& m) {
          msg_ = m;
          ++count_;
        })) {}
  // Spins until pred(latest) holds or the timeout [s] expires.
  template <typename Pred>
  typename Msg::ConstPtr waitFor(Pred pred, double timeout = 15.0) {
    const ros::WallTime end = ros::WallTime::now() + ros::WallDuration(timeout);
    while (ros::ok() && ros::WallTime::now() < end) {
      ros::spinOnce();
      if (msg_ && pred(*msg_)) return msg_;
      ros::WallDuration(0.02).sleep();
    }
    return nullptr;
  }
  typename Msg::ConstPtr waitAny(double timeout = 15.0) {
    return waitFor([](const Msg&) { return true; }, timeout);
  }
  int count() const { return count_; }

 private:
  ros::Subscriber sub_;
  typename Msg::ConstPtr msg_;
  int count_ = 0;
};

const ilg::Lane* findLane(const ilg::LaneMap& m, int64_t id) {
  for (const auto& l : m.lanes)
    if (l.id == id) return &l;
  return nullptr;
}

geometry_msgs::PoseStamped pose(double x, double y, double yaw) {
  geometry_msgs::PoseStamped p;
  p.header.frame_id = "map";
  p.header.stamp = ros::Time::now();
  p.pose.position.x = x;
  p.pose.position.y = y;
  p.pose.orientation.z = std::sin(yaw / 2);
  p.pose.orientation.w = std::cos(yaw / 2);
  return p;
}

}  // namespace

TEST(LaneMapServer, PublishesMapMarkersAndPath) {
  ros::NodeHandle nh;
  Latest<ilg::LaneMap> map(nh, "/lane_map");
  Latest<visualization_msgs::MarkerArray> markers(nh, "/lane_map_markers");
  Latest<ilg::IntendedPath> path(nh, "/intended_path");
  Latest<nav_msgs::Path> centerline(nh, "/intended_path_centerline");

  const auto m = map.waitAny();
  ASSERT_TRUE(m) << "no LaneMap";
  EXPECT_EQ(m->status, ilg::LaneMap::OK) << m->status_message;
  EXPECT_EQ(m->lanes.size(), 16u);
  EXPECT_EQ(m->header.frame_id, "map");
  const ilg::Lane* connector = findLane(*m, 1031);
  ASSERT_NE(connector, nullptr);
  ASSERT_EQ(connector->successors.size(), 1u);
  EXPECT_EQ(connector->successors[0], 1013);
  bool merge = false;
  for (const auto& c : connector->conflicts) merge |= c.other == 1012 && c.type == ilg::LaneConflict::MERGING;
  EXPECT_TRUE(merge);
  const ilg::Lane* rtl = findLane(*m, 1004);
  ASSERT_NE(rtl, nullptr);
  EXPECT_EQ(rtl->left_neighbour, 1005);
  EXPECT_FALSE(rtl->lane_change_left);
  EXPECT_GT(rtl->centerline.size(), 10u);
  EXPECT_EQ(rtl->width.size(), rtl->centerline.size());

  const auto mk = markers.waitAny();
  ASSERT_TRUE(mk) << "no map markers";
  EXPECT_GE(mk->markers.size(), 2u);

  const auto p = path.waitFor([](const ilg::IntendedPath& x) { return x.status == ilg::IntendedPath::OK; });
  ASSERT_TRUE(p) << "no OK intended path";
  EXPECT_EQ(p->lanes, (std::vector<int64_t>{1004, 1031, 1013}));
  EXPECT_NEAR(p->ego_s, 3.0, 0.2);
  EXPECT_NEAR(p->ego_pose.position.y, -22.0, 1e-6);
  const auto c = centerline.waitAny();
  ASSERT_TRUE(c);
  EXPECT_GT(c->poses.size(), 100u);

  // The intended path is published at the route update rate (10 Hz): about 20 messages in 2 s.
  const int before = path.count();
  const ros::WallTime end = ros::WallTime::now() + ros::WallDuration(2.0);
  while (ros::WallTime::now() < end) {
    ros::spinOnce();
    ros::WallDuration(0.01).sleep();
  }
  EXPECT_GE(path.count() - before, 12);
}

TEST(LaneMapServer, PublishesTheAreaOfInterest) {
  ros::NodeHandle nh;
  Latest<ilg::AreaOfInterest> aoi(nh, "/area_of_interest");
  const auto a = aoi.waitFor([](const ilg::AreaOfInterest& x) { return x.status == ilg::AreaOfInterest::OK; });
  ASSERT_TRUE(a) << "no OK AreaOfInterest";
  EXPECT_EQ(a->ego_lane, 1004);
  auto lane = [&a](int64_t id) -> const ilg::AoiLane* {
    for (const auto& l : a->lanes)
      if (l.lane == id) return &l;
    return nullptr;
  };
  // The paper's T-intersection: keeping on the right turn, merging from the left, the left-turn lane secondary.
  ASSERT_NE(lane(1031), nullptr);
  EXPECT_EQ(lane(1031)->type, ilg::AoiLane::KEEPING);
  ASSERT_NE(lane(1012), nullptr);
  EXPECT_EQ(lane(1012)->type, ilg::AoiLane::MERGING);
  EXPECT_EQ(lane(1012)->order, 1);
  ASSERT_NE(lane(1032), nullptr);
  EXPECT_EQ(lane(1032)->type, ilg::AoiLane::CROSSING);
  EXPECT_EQ(lane(1032)->order, 2);
  for (const auto& l : a->lanes) {
    EXPECT_FALSE(l.cells.empty()) << l.lane;
    for (const auto& c : l.cells) EXPECT_GE(c.polygon.size(), 4u);
  }
  // At least 10 Hz while the ego is there.
  const int before = aoi.count();
  const ros::WallTime end = ros::WallTime::now() + ros::WallDuration(2.0);
  while (ros::WallTime::now() < end) {
    ros::spinOnce();
    ros::WallDuration(0.01).sleep();
  }
  EXPECT_GE(aoi.count() - before, 15);
}

TEST(LaneMapServer, NewGoalsReplanOrSayWhy) {
  ros::NodeHandle nh;
  Latest<ilg::IntendedPath> path(nh, "/intended_path");
  ros::Publisher goal = nh.advertise<geometry_msgs::PoseStamped>("/move_base_simple/goal", 1, true);
  ASSERT_TRUE(path.waitFor([](const ilg::IntendedPath& x) { return x.status == ilg::IntendedPath::OK; }));
  // Westbound, behind the ego's right turn: unreachable.
  goal.publish(pose(-60.0, 1.75, M_PI));
  const auto none = path.waitFor([](const ilg::IntendedPath& x) { return x.goal_lane == 1023; });
  ASSERT_TRUE(none) << "goal on lane 1023 not taken";
  EXPECT_EQ(none->status, ilg::IntendedPath::NO_ROUTE);
  EXPECT_NE(none->status_message.find("1023"), std::string::npos) << none->status_message;
  // Back to a reachable goal far down the eastbound road.
  goal.publish(pose(100.0, -1.75, 0.0));
  const auto ok =
      path.waitFor([](const ilg::IntendedPath& x) { return x.goal_lane == 1013 && x.status == ilg::IntendedPath::OK; });
  ASSERT_TRUE(ok);
  EXPECT_EQ(ok->lanes.back(), 1013);
}

TEST(LaneMapServer, MissingMapKeepsServerAndManagerAlive) {
  ros::NodeHandle nh;
  Latest<ilg::LaneMap> broken(nh, "/broken/lane_map");
  Latest<ilg::IntendedPath> broken_path(nh, "/broken/intended_path");
  const auto m = broken.waitAny();
  ASSERT_TRUE(m) << "the server with a missing map must still publish its status";
  EXPECT_EQ(m->status, ilg::LaneMap::FAILED);
  EXPECT_NE(m->status_message.find("/nonexistent/missing_map.osm"), std::string::npos) << m->status_message;
  EXPECT_TRUE(m->lanes.empty());
  const auto p = broken_path.waitAny();
  ASSERT_TRUE(p);
  EXPECT_EQ(p->status, ilg::IntendedPath::NO_MAP);
  // The good server in the same manager still answers.
  Latest<ilg::IntendedPath> path(nh, "/intended_path");
  EXPECT_TRUE(path.waitFor([](const ilg::IntendedPath& x) { return x.status == ilg::IntendedPath::OK; }));
  // The server with an invalid parameter did not start (no publisher), and did not take the manager down.
  ros::master::V_TopicInfo topics;
  ros::master::getTopics(topics);
  for (const auto& t : topics) {
    EXPECT_NE(t.name, "/badparam/lane_map");
    EXPECT_NE(t.name, "/badhysteresis/lane_map") << "ego_lane_hysteresis 7.5 m is out of [0, 5]";
  }
  // Hysteresis 0 is a valid setting: that server follows its route like the default one.
  Latest<ilg::IntendedPath> unhysteretic(nh, "/nohysteresis/intended_path");
  EXPECT_TRUE(unhysteretic.waitFor([](const ilg::IntendedPath& x) { return x.status == ilg::IntendedPath::OK; }));
}

// A route from a mission planner as lane ids on ~route: a route with a gap is refused with the break named and the
// current route kept; a connected one replaces it.
TEST(LaneMapServer, RoutesAsLaneListsAreCheckedForGaps) {
  ros::NodeHandle nh;
  Latest<ilg::IntendedPath> path(nh, "/intended_path");
  std::vector<std::string> log;
  ros::Subscriber rosout = nh.subscribe<rosgraph_msgs::Log>(
      "/rosout", 100, [&log](const rosgraph_msgs::Log::ConstPtr& m) { log.push_back(m->msg); });
  ros::Publisher route = nh.advertise<std_msgs::Int64MultiArray>("/route", 1, true);
  const auto before = path.waitFor([](const ilg::IntendedPath& x) { return x.status == ilg::IntendedPath::OK; });
  ASSERT_TRUE(before);
  const ros::WallTime connect_end = ros::WallTime::now() + ros::WallDuration(5.0);
  while (route.getNumSubscribers() == 0 && ros::WallTime::now() < connect_end) ros::WallDuration(0.05).sleep();
  std_msgs::Int64MultiArray gap;
  gap.data = {1004, 1013};  // 1013 follows 1031, not 1004
  route.publish(gap);
  bool refused = false;
  const ros::WallTime end = ros::WallTime::now() + ros::WallDuration(10.0);
  while (!refused && ros::WallTime::now() < end) {
    ros::spinOnce();
    for (const auto& m : log)
      refused |= m.find("refused") != std::string::npos && m.find("1004") != std::string::npos &&
                 m.find("1013") != std::string::npos;
    ros::WallDuration(0.02).sleep();
  }
  EXPECT_TRUE(refused) << "no error naming the break between 1004 and 1013";
  const auto kept = path.waitAny();
  ASSERT_TRUE(kept);
  EXPECT_EQ(kept->goal_lane, before->goal_lane) << "the broken route must not replace the current one";
  std_msgs::Int64MultiArray ok;
  ok.data = {1004, 1031};
  route.publish(ok);
  const auto taken =
      path.waitFor([](const ilg::IntendedPath& x) { return x.goal_lane == 1031 && x.status == ilg::IntendedPath::OK; });
  ASSERT_TRUE(taken) << "a connected route replaces the current one";
  EXPECT_EQ(taken->lanes.back(), 1031);
}

TEST(LaneMapServer, GoalLaneletIsRead64Bit) {
  ros::NodeHandle nh;
  Latest<ilg::IntendedPath> path(nh, "/bigid/intended_path");
  const auto p = path.waitAny();
  ASSERT_TRUE(p) << "the server with a 64-bit goal_lanelet must start";
  EXPECT_EQ(p->goal_lane, 8230290393821926464LL);
}

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "lane_map_server_test");
  ros::NodeHandle nh;
  return RUN_ALL_TESTS();
}
