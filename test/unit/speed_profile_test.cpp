// The simulator's speed profiles (core/sim/scenario.hpp), the accelerating one of issue 16 (a waiting car, a blocker
// driving off): hand-computed speeds and distances, the YAML form, and values out of range refused by name.

#include <string>

#include <gtest/gtest.h>

#include "interaction_lane_grid/core/common/errors.hpp"
#include "interaction_lane_grid/core/sim/scenario.hpp"

namespace core = interaction_lane_grid::core;

namespace {

TEST(SpeedProfile, AcceleratingRampsFromV0AtStartTimeUpToVmax) {
  const core::SpeedProfile p = core::SpeedProfile::accelerating(2.0, 2.0, 1.0, 6.0);
  EXPECT_DOUBLE_EQ(p.speedAt(0.5), 2.0);
  EXPECT_DOUBLE_EQ(p.speedAt(2.0), 4.0);
  EXPECT_DOUBLE_EQ(p.speedAt(5.0), 6.0);
  EXPECT_DOUBLE_EQ(p.distanceAt(1.0), 2.0);
  EXPECT_DOUBLE_EQ(p.distanceAt(3.0), 10.0);  // 2 m, then 2 s from 2 to 6 m/s: 8 m
  EXPECT_DOUBLE_EQ(p.distanceAt(5.0), 22.0);  // then 2 s at 6 m/s
  EXPECT_DOUBLE_EQ(p.distanceAt(-1.0), 0.0);
  EXPECT_STREQ(core::toString(p.type), "accelerating");
}

std::string scenario(const std::string& speed) {
  return "map: builtin:t_intersection\nduration: 2\nego: {route: [1004], speed: {profile: stopped}}\n"
         "actors:\n  - {type: car, lanes: [1011], start_station: 10, speed: " +
         speed + "}\n";
}

TEST(SpeedProfile, AcceleratingFromYaml) {
  const core::Scenario s =
      core::parseScenario(scenario("{profile: accelerating, acceleration: 2.5, start_time: 1, v_max: 10}"));
  ASSERT_EQ(s.actors.size(), 1u);
  const core::SpeedProfile& p = s.actors[0].speed;
  EXPECT_EQ(p.type, core::SpeedProfile::Type::kAccelerating);
  EXPECT_DOUBLE_EQ(p.speed_mps, 0.0);  // v0 defaults to 0: a stopped road user driving off
  EXPECT_DOUBLE_EQ(p.speedAt(3.0), 5.0);
  EXPECT_THROW(core::parseScenario(scenario("{profile: accelerating, v_max: 10}")), core::ConfigError);
  EXPECT_THROW(core::parseScenario(scenario("{profile: accelerating, acceleration: 0, v_max: 10}")), core::ConfigError);
  try {
    core::parseScenario(scenario("{profile: accelerating, v0: 5, acceleration: 1, v_max: 3}"));
    ADD_FAILURE() << "v_max below v0 accepted";
  } catch (const core::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("v_max"), std::string::npos) << e.what();
  }
  EXPECT_THROW(core::parseScenario(scenario("{profile: accelerating, acceleration: 1, v_max: 3, deceleration: 1}")),
               core::ConfigError);
}

}  // namespace
