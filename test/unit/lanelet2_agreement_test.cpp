// The lane graph against Lanelet2 itself: test/lanelet2/compare_with_lanelet2.py loads each map with the PyPI
// wheel lanelet2 1.2.3 (installed by scripts/lanelet2_venv.sh into build/lanelet2_venv, a test-only dependency)
// and compares `lane_map_tool graph --json` relation by relation. Successors, neighbours and lane-change
// permissions must agree completely; every conflict difference must fall under a documented reason.

#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "support/run_command.hpp"

namespace {

using Result = ilg_test::CommandResult;

Result run(const std::string& cmd) { return ilg_test::runCommand(cmd); }

std::string tool(const std::string& name) { return std::string(ILG_TOOL_DIR) + "/" + name; }

// The venv's python, or empty with the reason in *skip / a failure.
std::string lanelet2Python(std::string* skip) {
  const Result r = run(std::string(ILG_SOURCE_DIR) + "/scripts/lanelet2_venv.sh");
  if (r.rc == 77) {
    *skip = "Lanelet2 cannot be installed: PyPI is not reachable (" + r.out + ")";
    return "";
  }
  if (r.rc != 0) {
    ADD_FAILURE() << "scripts/lanelet2_venv.sh failed (exit " << r.rc << "):\n" << r.out;
    return "";
  }
  std::string py = r.out;
  py = py.substr(py.rfind('\n', py.size() - 2) == std::string::npos ? 0 : py.rfind('\n', py.size() - 2) + 1);
  while (!py.empty() && (py.back() == '\n' || py.back() == ' ')) py.pop_back();
  return py;
}

Result compare(const std::string& py, const std::vector<std::string>& maps, int route_pairs) {
  std::string cmd = py + " " + ILG_SOURCE_DIR + "/test/lanelet2/compare_with_lanelet2.py --tool " +
                    tool("lane_map_tool") + " --route-pairs " + std::to_string(route_pairs);
  for (const auto& m : maps) cmd += " '" + m + "'";
  return run(cmd);
}

TEST(Lanelet2Agreement, GeneratedCaseStudyMaps) {
  std::string skip;
  const std::string py = lanelet2Python(&skip);
  if (!skip.empty()) GTEST_SKIP() << skip;
  ASSERT_FALSE(py.empty());
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("ilg_lanelet2_maps_" + std::to_string(::getpid()));
  const Result gen = run(tool("generate_maps") + " " + dir.string());
  ASSERT_EQ(gen.rc, 0) << gen.out;
  std::vector<std::string> maps;
  for (const auto& e : std::filesystem::directory_iterator(dir))
    if (e.path().extension() == ".osm") maps.push_back(e.path().string());
  ASSERT_EQ(maps.size(), 4u) << gen.out;  // t_intersection, overtaking, roundabout, urban_crossing
  const Result r = compare(py, maps, 100);
  std::printf("%s", r.out.c_str());
  std::filesystem::remove_all(dir);
  EXPECT_EQ(r.rc, 0) << r.out;
  EXPECT_NE(r.out.find("lanelet2 comparison: all agree"), std::string::npos);
}

TEST(Lanelet2Agreement, SharedDataMaps) {
  const std::filesystem::path dir = std::string(ILG_SHARED_DATA_DIR) + "/maps";
  if (!std::filesystem::is_directory(dir)) GTEST_SKIP() << "shared data not present: " << dir;
  std::vector<std::string> maps;
  for (const auto& e : std::filesystem::directory_iterator(dir))
    if (e.path().extension() == ".osm") maps.push_back(e.path().string());
  if (maps.empty()) GTEST_SKIP() << "no .osm map in " << dir;
  std::string skip;
  const std::string py = lanelet2Python(&skip);
  if (!skip.empty()) GTEST_SKIP() << skip;
  ASSERT_FALSE(py.empty());
  // Routing: 300 seeded random lane pairs per map, connected or not for both alike (the Karlsruhe extract's share
  // of connected pairs is whatever Lanelet2's own graph says it is).
  const Result r = compare(py, maps, 300);
  std::printf("%s", r.out.c_str());
  EXPECT_EQ(r.rc, 0) << r.out;
  EXPECT_NE(r.out.find("lanelet2 comparison: all agree"), std::string::npos);
}

}  // namespace
