// Packaging: a package that depends on interaction_lane_grid (test/downstream/) configures, compiles every public
// header and links the core and the ROS glue against the devel space, using only what catkin_package() exports;
// and the core stays free of ROS by construction: no ROS or message include anywhere in it, no ROS library linked.

#include <dirent.h>
#include <stdlib.h>

#include <algorithm>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "support/run_command.hpp"

namespace {

const std::string kSource = ILG_SOURCE_DIR;
const std::string kDevel = std::string(ILG_TOOL_DIR) + "/../..";

std::vector<std::string> listFiles(const std::string& dir, const std::vector<std::string>& suffixes) {
  std::vector<std::string> out;
  DIR* d = ::opendir(dir.c_str());
  if (d == nullptr) return out;
  while (const dirent* e = ::readdir(d)) {
    const std::string name = e->d_name;
    if (name == "." || name == "..") continue;
    const std::string path = dir + "/" + name;
    if (e->d_type == DT_DIR) {
      const auto sub = listFiles(path, suffixes);
      out.insert(out.end(), sub.begin(), sub.end());
      continue;
    }
    for (const auto& s : suffixes) {
      if (name.size() > s.size() && name.compare(name.size() - s.size(), s.size(), s) == 0) out.push_back(path);
    }
  }
  ::closedir(d);
  std::sort(out.begin(), out.end());
  return out;
}

std::string shellQuote(const std::string& s) { return "'" + s + "'"; }

TEST(DownstreamPackage, BuildsAndRunsAgainstTheDevelSpace) {
  char tmpl[] = "/tmp/ilg_downstream_XXXXXX";
  ASSERT_NE(::mkdtemp(tmpl), nullptr);
  const std::string dir = tmpl;
  const std::string src = dir + "/src";
  ASSERT_EQ(ilg_test::runCommand("mkdir -p " + src + " && cp " + kSource + "/test/downstream/* " + src).rc, 0);

  std::ofstream every(src + "/every_header.cpp");
  const auto headers = listFiles(kSource + "/include/interaction_lane_grid", {".hpp"});
  ASSERT_GT(headers.size(), 20u);
  for (const auto& h : headers) {
    every << "#include \"" << h.substr(kSource.size() + std::string("/include/").size()) << "\"\n";
  }
  every.close();

  const std::string cmd = "cd " + shellQuote(dir) + " && export PATH=/usr/bin:$PATH && . " + shellQuote(kDevel) +
                          "/setup.sh && cmake -S src -B build -DCMAKE_BUILD_TYPE=Release > configure.log 2>&1 " +
                          "|| { cat configure.log; exit 1; }; cmake --build build -j1 2>&1 | tail -40 && " +
                          "test -x build/core_user && ./build/core_user";
  const ilg_test::CommandResult r = ilg_test::runCommand(cmd);
  EXPECT_EQ(r.rc, 0) << r.out;
  EXPECT_NE(r.out.find("downstream: "), std::string::npos) << r.out;
  if (r.rc == 0) ilg_test::runCommand("rm -rf " + shellQuote(dir));
}

// What the core may not include: ROS client libraries, message packages (ours are generated into
// interaction_lane_grid/<Name>.h, capitalised), tf2, nodelets, the ROS glue.
const std::regex kRosInclude(
    R"re(^\s*#\s*include\s*[<"]\s*(ros/|rosbag/|nodelet/|pluginlib/|tf2|tf/|dynamic_reconfigure/|diagnostic_updater/|message_filters/|rviz/|[a-z_]+_msgs/|interaction_lane_grid/ros/|interaction_lane_grid/[A-Z]))re");

TEST(CoreWithoutRos, NoRosIncludeInTheCoreOrTheTruth) {
  std::vector<std::string> files;
  for (const char* d :
       {"/include/interaction_lane_grid/core", "/src/core", "/src/truth", "/include/interaction_lane_grid/truth"}) {
    const auto f = listFiles(kSource + d, {".hpp", ".h", ".cpp"});
    files.insert(files.end(), f.begin(), f.end());
  }
  ASSERT_GT(files.size(), 30u) << "the core's sources were not found under " << kSource;
  std::vector<std::string> offending;
  for (const auto& path : files) {
    std::ifstream in(path);
    std::string line;
    for (int n = 1; std::getline(in, line); ++n) {
      if (std::regex_search(line, kRosInclude)) offending.push_back(path + ":" + std::to_string(n) + ": " + line);
    }
  }
  std::ostringstream all;
  for (const auto& o : offending) all << o << "\n";
  EXPECT_TRUE(offending.empty()) << all.str();
}

TEST(CoreWithoutRos, ThePatternCatchesRosIncludes) {  // the check above must be able to fail
  for (const char* bad : {"#include <ros/ros.h>", "#include <sensor_msgs/PointCloud2.h>",
                          "# include <tf2_ros/buffer.h>", "#include \"interaction_lane_grid/LaneGrid.h\"",
                          "#include \"interaction_lane_grid/ros/params.hpp\"", "#include <nodelet/nodelet.h>"}) {
    EXPECT_TRUE(std::regex_search(std::string(bad), kRosInclude)) << bad;
  }
  for (const char* ok : {"#include <Eigen/Core>", "#include \"interaction_lane_grid/core/map/lane_map.hpp\"",
                         "#include <geos_c.h>", "#include <yaml-cpp/yaml.h>", "// see ros/ros.h"}) {
    EXPECT_FALSE(std::regex_search(std::string(ok), kRosInclude)) << ok;
  }
}

TEST(CoreWithoutRos, TheCoreLibraryLinksNoRosLibrary) {
  for (const char* lib : {"libinteraction_lane_grid_core.so", "libinteraction_lane_grid_case_study.so",
                          "libinteraction_lane_grid_sim.so", "libinteraction_lane_grid_truth.so"}) {
    const ilg_test::CommandResult r = ilg_test::runCommand("objdump -p " + kDevel + "/lib/" + lib + " | grep NEEDED");
    ASSERT_EQ(r.rc, 0) << r.out;
    ASSERT_NE(r.out.find("libstdc++"), std::string::npos) << r.out;  // the listing is real
    for (const char* ros : {"libroscpp", "librosconsole", "libtf2", "libnodelet", "librosbag", "libcpp_common",
                            "libroslib", "libclass_loader", "libxmlrpcpp"}) {
      EXPECT_EQ(r.out.find(ros), std::string::npos) << lib << " needs " << ros << ":\n" << r.out;
    }
  }
}

// The layers (docs/architecture.md): what runs on the car does not reach the simulator, the truth or the evaluation,
// in its sources or in what its libraries need at run time.
const std::regex kSimInclude(
    R"re(^\s*#\s*include\s*[<"]interaction_lane_grid/(core/sim/|core/case_study/|truth/|eval/))re");

TEST(Layers, TheProductCoreIncludesNoSimulatorTruthOrCaseStudy) {
  std::vector<std::string> files;
  for (const char* layer : {"common", "map", "aoi", "perception", "grid", "pipeline"}) {
    for (const char* root : {"/include/interaction_lane_grid/core/", "/src/core/"}) {
      const auto f = listFiles(kSource + root + layer, {".hpp", ".cpp"});
      files.insert(files.end(), f.begin(), f.end());
    }
  }
  ASSERT_GT(files.size(), 30u) << "the core's layer folders were not found under " << kSource;
  std::vector<std::string> offending;
  for (const auto& path : files) {
    std::ifstream in(path);
    std::string line;
    for (int n = 1; std::getline(in, line); ++n) {
      if (std::regex_search(line, kSimInclude)) offending.push_back(path + ":" + std::to_string(n) + ": " + line);
    }
  }
  std::ostringstream all;
  for (const auto& o : offending) all << o << "\n";
  EXPECT_TRUE(offending.empty()) << all.str();
  EXPECT_TRUE(std::regex_search(std::string("#include \"interaction_lane_grid/core/sim/scenario.hpp\""), kSimInclude));
  EXPECT_FALSE(std::regex_search(std::string("#include \"interaction_lane_grid/core/map/lane_map.hpp\""), kSimInclude));
}

std::string neededLibraries(const std::string& lib) {
  const ilg_test::CommandResult r = ilg_test::runCommand("objdump -p " + kDevel + "/lib/" + lib + " | grep NEEDED");
  EXPECT_EQ(r.rc, 0) << r.out;
  return r.out;
}

TEST(Layers, TheCarsLibrariesNeedNoSimulatorYamlOrTruth) {
  for (const char* lib : {"libinteraction_lane_grid_core.so", "libinteraction_lane_grid_ros.so",
                          "libinteraction_lane_grid_nodelets.so"}) {
    const std::string needed = neededLibraries(lib);
    ASSERT_NE(needed.find("libstdc++"), std::string::npos) << lib << ": " << needed;  // the listing is real
    for (const char* banned : {"libinteraction_lane_grid_sim", "libinteraction_lane_grid_truth",
                               "libinteraction_lane_grid_eval", "libyaml-cpp"}) {
      EXPECT_EQ(needed.find(banned), std::string::npos) << lib << " needs " << banned << ":\n" << needed;
    }
  }
  // The listing can show a dependency: the simulator does need YAML and the core.
  const std::string sim = neededLibraries("libinteraction_lane_grid_sim.so");
  EXPECT_NE(sim.find("libyaml-cpp"), std::string::npos) << sim;
  EXPECT_NE(sim.find("libinteraction_lane_grid_core"), std::string::npos) << sim;
}

}  // namespace
