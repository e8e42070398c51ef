// The ego body footprint of the Objects nodelet and the characterizer's moving_source from parameters (see
// objects_params.test).

#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <ros/master.h>
#include <ros/ros.h>

#include "interaction_lane_grid/ros/ego_footprint.hpp"
#include "interaction_lane_grid/ros/params.hpp"

namespace ilg = interaction_lane_grid;

namespace {

ilg::core::ClusteringParams load(const std::string& ns) {
  ilg::core::ClusteringParams c;
  ilg::ros_glue::loadEgoFootprint(ros::NodeHandle("~" + ns), c);
  return c;
}

// The error of loading namespace @p ns ("" when none).
std::string errorOf(const std::string& ns) {
  try {
    load(ns);
  } catch (const ilg::ros_glue::ParamError& e) {
    return e.what();
  }
  return "";
}

bool advertised(const std::string& topic) {
  ros::master::V_TopicInfo topics;
  ros::master::getTopics(topics);
  for (const auto& t : topics)
    if (t.name == topic) return true;
  return false;
}

}  // namespace

TEST(EgoFootprint, ConfigFileValuesLoad) {
  ilg::core::ClusteringParams c;
  c.ego_min_x = c.ego_max_x = c.ego_half_width = 7.0;  // not the file's: the file's must replace them
  ilg::ros_glue::loadEgoFootprint(ros::NodeHandle("~config"), c);
  EXPECT_DOUBLE_EQ(c.ego_min_x, -0.8);
  EXPECT_DOUBLE_EQ(c.ego_max_x, 3.5);
  EXPECT_DOUBLE_EQ(c.ego_half_width, 1.0);
  EXPECT_NO_THROW(c.validate());
}

TEST(EgoFootprint, AnotherCarsFootprintLoadsAndAbsentKeepsTheDefaults) {
  const ilg::core::ClusteringParams truck = load("truck");
  EXPECT_DOUBLE_EQ(truck.ego_min_x, -1.2);
  EXPECT_DOUBLE_EQ(truck.ego_max_x, 9.5);
  EXPECT_DOUBLE_EQ(truck.ego_half_width, 1.4);
  const ilg::core::ClusteringParams none = load("nothing_set_here");
  const ilg::core::ClusteringParams defaults;
  EXPECT_EQ(none.ego_min_x, defaults.ego_min_x);
  EXPECT_EQ(none.ego_max_x, defaults.ego_max_x);
  EXPECT_EQ(none.ego_half_width, defaults.ego_half_width);
}

TEST(EgoFootprint, BadValuesAreRefusedNamingTheParameter) {
  const std::vector<std::pair<std::string, std::string>> cases{
      {"reversed", "ego_max_x"}, {"negative_width", "ego_half_width"}, {"too_wide", "ego_half_width"},
      {"too_long", "ego_max_x"}, {"too_far_back", "ego_min_x"},        {"not_a_number", "ego_min_x"}};
  for (const auto& [ns, name] : cases) {
    const std::string e = errorOf(ns);
    EXPECT_NE(e.find(ns + "/" + name), std::string::npos) << ns << ": '" << e << "'";
  }
}

TEST(EgoFootprint, TheNodeletStartsWithAGoodFootprintOnly) {
  // onInit advertises objects only after its parameters passed; the bad one logs "objects not started".
  const ros::WallTime until = ros::WallTime::now() + ros::WallDuration(30.0);
  while (!advertised("/good/objects") && ros::WallTime::now() < until) ros::WallDuration(0.1).sleep();
  ASSERT_TRUE(advertised("/good/objects"));
  ros::WallDuration(1.0).sleep();  // both were loaded at once; give the bad one the same chance
  EXPECT_FALSE(advertised("/bad/objects")) << "a negative ego_half_width must stop the nodelet";
}

TEST(MovingSource, TheCharacterizerStartsWithSpeedAndRefusesAnUnknownRule) {
  const ros::WallTime until = ros::WallTime::now() + ros::WallDuration(30.0);
  while (!advertised("/speed_rule/lane_grid") && ros::WallTime::now() < until) ros::WallDuration(0.1).sleep();
  ASSERT_TRUE(advertised("/speed_rule/lane_grid"));
  ros::WallDuration(1.0).sleep();
  EXPECT_FALSE(advertised("/bad_rule/lane_grid")) << "moving_source 'sometimes' must stop the nodelet";
}

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "objects_params_test");
  ros::NodeHandle nh;
  return RUN_ALL_TESTS();
}
