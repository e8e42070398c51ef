// The nodelets' parameter loaders (ros/stage_params.hpp) on a parameter tree, as offline_lane_grid reads a parameter
// file, and offline_lane_grid's --config / --params (no roscore: the NodeHandle side is the pipeline_equivalence
// rostest's, which starts the nodelets with the same loaders and runs the tool with their parameters).

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <xmlrpcpp/XmlRpcValue.h>

#include "interaction_lane_grid/ros/stage_params.hpp"
#include "support/run_command.hpp"

namespace fs = std::filesystem;
namespace rg = interaction_lane_grid::ros_glue;

namespace {

XmlRpc::XmlRpcValue tree() {
  XmlRpc::XmlRpcValue t;
  t["max_range"] = 80;    // an int where a double is read: roscpp's conversion
  t["birth_hits"] = 4.0;  // a double where an int is read: rounded
  t["car_length"] = 4.25;
  t["fixed_frame"] = std::string("odom");
  t["aoi"]["horizon"] = 120.5;  // nested: aoi/horizon
  t["aoi"]["cell_length"] = 2.0;
  t["max_heading_error_deg"] = 45;
  t["deskew"] = false;  // not the default (true)
  t["use_tf"] = 1;      // not a bool: the default stays, as with roscpp
  return t;
}

std::string tool() { return std::string(ILG_TOOL_DIR) + "/offline_lane_grid"; }

}  // namespace

TEST(StageParams, LoadersReadATreeWithRoscppsConversions) {
  const rg::ParamSource src(tree(), "/objects");
  const rg::ObjectsNodeletParams o = rg::loadObjectsParams(src);
  EXPECT_EQ(o.stage.clustering.max_range, 80.0);
  EXPECT_EQ(o.stage.tracking.birth_hits, 4u);
  EXPECT_EQ(o.stage.tracking.car_length, 4.25);
  EXPECT_EQ(o.fixed_frame, "odom");
  EXPECT_EQ(o.base_frame, "base_link");  // absent: the default
  const rg::LaneMapServerNodeletParams l = rg::loadLaneMapServerParams(rg::ParamSource(tree(), "/lms"), false);
  EXPECT_EQ(l.stage.aoi.horizon, 120.5);
  EXPECT_EQ(l.stage.aoi.cell_length, 2.0);
  EXPECT_DOUBLE_EQ(l.stage.follower.ego.max_heading_error, M_PI / 4);
  EXPECT_EQ(l.stage.aoi.max_heading_error, l.stage.follower.ego.max_heading_error);
  EXPECT_EQ(l.stage.goal_lane, 0);
  const rg::GroundSegmentationNodeletParams g = rg::loadGroundSegmentationParams(rg::ParamSource(tree(), "/gs"));
  EXPECT_FALSE(g.stage.deskew);
  EXPECT_TRUE(g.stage.use_tf);  // 1 is not a bool
}

TEST(StageParams, DefaultsWithoutParametersAreTheStagesDefaults) {
  const rg::ParamSource empty(XmlRpc::XmlRpcValue(), "/none");
  const interaction_lane_grid::core::ObjectsStageParams core_defaults;
  const rg::ObjectsNodeletParams o = rg::loadObjectsParams(empty);
  EXPECT_EQ(o.stage.tracking.birth_hits, core_defaults.tracking.birth_hits);
  EXPECT_EQ(o.stage.clustering.cell_size, core_defaults.clustering.cell_size);
  const rg::LaneMapServerNodeletParams l = rg::loadLaneMapServerParams(empty, false);
  const interaction_lane_grid::core::RouteStageParams route_defaults;
  EXPECT_EQ(l.stage.follower.ego.max_heading_error, route_defaults.follower.ego.max_heading_error);
  EXPECT_EQ(l.stage.follower.routing.lane_change_penalty, route_defaults.follower.routing.lane_change_penalty);
  EXPECT_FALSE(l.stage.follower.routing.oncoming_lane_change_penalty.has_value());
  EXPECT_EQ(l.stage.aoi.horizon, route_defaults.aoi.horizon);
  EXPECT_THROW(rg::loadLaneMapServerParams(empty, true), rg::ParamError);  // the nodelet needs ~map_path
}

TEST(StageParams, AWrongValueIsNamedWithItsNamespace) {
  XmlRpc::XmlRpcValue t;
  t["car_length"] = 99.0;
  try {
    rg::loadObjectsParams(rg::ParamSource(t, "/objects"));
    FAIL() << "car_length 99 accepted";
  } catch (const rg::ParamError& e) {
    EXPECT_NE(std::string(e.what()).find("/objects/car_length"), std::string::npos) << e.what();
  }
  XmlRpc::XmlRpcValue lane;
  lane["goal_lanelet"] = std::string("8230290393821926464");  // a 64-bit id as a string
  EXPECT_EQ(rg::loadLaneMapServerParams(rg::ParamSource(lane, "/lms"), false).stage.goal_lane, 8230290393821926464);
  lane["goal_lanelet"] = std::string("12x");
  EXPECT_THROW(rg::loadLaneMapServerParams(rg::ParamSource(lane, "/lms"), false), rg::ParamError);
}

TEST(OfflineParams, BadParameterFilesFailNamingWhatIsWrong) {
  const fs::path dir = fs::temp_directory_path() / ("ilg_stage_params_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir / name) << text;
    return (dir / name).string();
  };
  // The parameters are read before the bag is opened: a missing bag is never reached.
  const std::string run = tool() + " " + (dir / "none.bag").string() + " " + (dir / "out.bag").string() +
                          " --map builtin:t_intersection --goal 1013 ";
  const std::string range = write("range.yaml", "objects:\n  car_length: 99.0\n");
  auto r = ilg_test::runCommand(run + "--params " + range + " 2>&1");
  EXPECT_EQ(r.rc, 1) << r.out;
  EXPECT_NE(r.out.find("/objects/car_length"), std::string::npos) << r.out;
  const std::string unknown = write("unknown.yaml", "objekts:\n  car_length: 4.0\n");
  r = ilg_test::runCommand(run + "--params " + unknown + " 2>&1");
  EXPECT_EQ(r.rc, 1) << r.out;
  EXPECT_NE(r.out.find("'objekts' is not one of the nodelets"), std::string::npos) << r.out;
  const std::string frames = write("frames.yaml", "free_space:\n  fixed_frame: odom\n");
  r = ilg_test::runCommand(run + "--params " + frames + " 2>&1");
  EXPECT_EQ(r.rc, 1) << r.out;
  EXPECT_NE(r.out.find("free_space/fixed_frame = 'odom'"), std::string::npos) << r.out;
  // The shipped config/ reads cleanly (then the missing bag is what fails, after the parameters).
  r = ilg_test::runCommand(run + "--config " + std::string(ILG_SOURCE_DIR) + "/config 2>&1");
  EXPECT_EQ(r.rc, 1) << r.out;
  EXPECT_EQ(r.out.find("parameters:"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("none.bag"), std::string::npos) << r.out;
  r = ilg_test::runCommand(run + "--config " + (dir / "nowhere").string() + " 2>&1");
  EXPECT_EQ(r.rc, 1) << r.out;
  EXPECT_NE(r.out.find("not a folder"), std::string::npos) << r.out;
  fs::remove_all(dir);
}
