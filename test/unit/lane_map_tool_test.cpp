// lane_map_tool fails clearly and non-zero on bad input, in bounded time (issue 18), and prints valid JSON.

#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <string>

#include <gtest/gtest.h>

#include "support/run_command.hpp"

namespace {

using Result = ilg_test::CommandResult;

// Runs the tool with a time limit (timeout(1) exits 124 when a command hangs).
Result tool(const std::string& args) {
  return ilg_test::runCommand("timeout 60 " + std::string(ILG_TOOL_DIR) + "/lane_map_tool " + args);
}

TEST(LaneMapTool, NegativeOrNanPenaltyIsRefused) {
  for (const std::string option : {"--lane-change-penalty", "--oncoming-penalty", "--priority-carry"}) {
    for (const char* v : {"-1", "nan", "inf", "1abc"}) {
      const Result r = tool("route builtin:overtaking --from 2011 --to 2015 --json " + option + " " + v);
      EXPECT_EQ(r.rc, 2) << option << " " << v << ": " << r.out;
      EXPECT_NE(r.out.find(option), std::string::npos) << r.out;
      EXPECT_EQ(r.out.find("\"cost\":nan"), std::string::npos) << r.out;
    }
    const Result ok = tool("route builtin:overtaking --from 2011 --to 2015 --json " + option + " 0");
    EXPECT_EQ(ok.rc, 0) << ok.out;
  }
}

TEST(LaneMapTool, DeviceDirectoryAndMissingFilesFailClearly) {
  const Result zero = tool("validate /dev/zero");
  EXPECT_NE(zero.rc, 0);
  EXPECT_NE(zero.rc, 124) << "read for ever";
  const Result dir = tool("validate /tmp");
  EXPECT_EQ(dir.rc, 1) << dir.out;
  EXPECT_NE(dir.out.find("directory"), std::string::npos) << dir.out;
  EXPECT_EQ(dir.out.find("malformed XML"), std::string::npos) << dir.out;
  const Result missing = tool("validate /nonexistent/map.osm");
  EXPECT_EQ(missing.rc, 1) << missing.out;
}

TEST(LaneMapTool, AoiOffTheMapExitsNonZero) {
  const Result r = tool("aoi builtin:t_intersection --pose 5000,5000,0 --goal 1013 --json");
  EXPECT_EQ(r.rc, 5) << r.out;
  EXPECT_NE(r.out.find("no vehicle lane"), std::string::npos) << r.out;
}

TEST(LaneMapTool, BadIdsAreRefused) {
  const Result r = tool("route builtin:overtaking --from 20x --to 2015");
  EXPECT_EQ(r.rc, 2) << r.out;
  EXPECT_NE(r.out.find("--from"), std::string::npos) << r.out;
}

// A long load shows progress with a rate on a terminal, and nothing when the output is not a terminal.
TEST(LaneMapTool, ProgressOnATerminalOnly) {
  if (std::system("command -v script > /dev/null 2>&1") != 0) GTEST_SKIP() << "script(1) not installed";
  const std::string cmd = std::string(ILG_TOOL_DIR) + "/lane_map_tool validate builtin:roundabout";
  // script(1) gives the tool a terminal, where it shows its progress line.
  const Result tty = ilg_test::runCommand("timeout 60 script -qec '" + cmd + "' /dev/null");
  EXPECT_NE(tty.out.find("lane_map_tool: graph"), std::string::npos) << tty.out;
  EXPECT_NE(tty.out.find("/s"), std::string::npos) << "a rate: " << tty.out;
  const Result pipe = tool("validate builtin:roundabout");
  EXPECT_EQ(pipe.out.find("lane_map_tool: graph"), std::string::npos) << pipe.out;
}

// JSON is escaped properly whatever the text (here the map's path, with a quote, a backslash and a tab), checked by
// Python's json module, not by the library that writes it.
TEST(LaneMapTool, JsonEscapesAnyText) {
  const std::string dir = ::testing::TempDir() + "/ilg map \"q\" \\ \t x";
  ASSERT_EQ(
      ilg_test::runCommand("mkdir -p '" + dir + "' && " + std::string(ILG_TOOL_DIR) + "/generate_maps '" + dir + "'")
          .rc,
      0);
  for (const std::string& cmd : {"graph '" + dir + "/t_intersection.osm' --json --bounds",
                                 "aoi '" + dir + "/t_intersection.osm' --pose 5000,5000,0 --goal 1013 --json"}) {
    const Result r = ilg_test::runCommand("timeout 60 " + std::string(ILG_TOOL_DIR) + "/lane_map_tool " + cmd +
                                          " | /usr/bin/python3 -c 'import json, sys; d = json.load(sys.stdin); "
                                          "print(d.get(\"map\", d.get(\"status\")))'");
    EXPECT_EQ(r.rc, 0) << cmd << ": " << r.out;
  }
  const Result graph = tool("graph '" + dir + "/t_intersection.osm' --json");
  EXPECT_EQ(graph.out.find('\t'), std::string::npos) << "a raw tab in the JSON";
  EXPECT_NE(graph.out.find("\\\"q\\\""), std::string::npos) << "the quote escaped";
  ilg_test::runCommand("rm -rf '" + dir + "'");
}

// VRU lanes in the JSON: the urban crossing's crosswalk (both directions) and the cycle lane the right turn crosses
// are AOI lanes for pedestrians / bicycles; --no-vru leaves them out; graph --json says who each lane is for.
TEST(LaneMapTool, AoiJsonCarriesVruLanes) {
  const std::string py =
      " | /usr/bin/python3 -c 'import json, sys; d = json.load(sys.stdin); "
      "print(sorted((l[\"lane\"], l[\"type\"], l[\"participants\"]) for l in d[\"lanes\"] "
      "if l[\"participants\"] != \"vehicle\"))'";
  const std::string aoi = "aoi builtin:urban_crossing --pose -60,-1.75,0 --goal 4022 --json --speed 10";
  const Result with = ilg_test::runCommand("timeout 60 " + std::string(ILG_TOOL_DIR) + "/lane_map_tool " + aoi + py);
  ASSERT_EQ(with.rc, 0) << with.out;
  EXPECT_NE(with.out.find("(-4041, 'crossing', 'pedestrian')"), std::string::npos) << with.out;
  EXPECT_NE(with.out.find("(4041, 'crossing', 'pedestrian')"), std::string::npos) << with.out;
  EXPECT_NE(with.out.find("(4033, 'crossing', 'bicycle')"), std::string::npos) << with.out;
  const Result without =
      ilg_test::runCommand("timeout 60 " + std::string(ILG_TOOL_DIR) + "/lane_map_tool " + aoi + " --no-vru" + py);
  ASSERT_EQ(without.rc, 0) << without.out;
  EXPECT_EQ(without.out, "[]\n");
  const Result graph = tool("graph builtin:urban_crossing --json");
  ASSERT_EQ(graph.rc, 0);
  EXPECT_NE(graph.out.find("\"id\":-4041,\"lanelet\":4041,\"subtype\":\"crosswalk\",\"vehicle\":false,"
                           "\"participants\":\"pedestrian\""),
            std::string::npos);
  const Result validate = tool("validate builtin:urban_crossing");
  EXPECT_EQ(validate.rc, 0) << validate.out;
  EXPECT_NE(validate.out.find("VRU lanes (directed): 6 pedestrian, 4 bicycle, 0 both"), std::string::npos)
      << validate.out;
  EXPECT_NE(tool("aoi builtin:urban_crossing --pose -60,-1.75,0 --goal 4022 --speed -1").rc, 0);
}

}  // namespace
