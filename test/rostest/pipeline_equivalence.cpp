// rostest node for pipeline_equivalence.test: the stack's LaneGrids against offline_lane_grid's on the same bag.
// The stack runs the nodelets, which wrap core::Pipeline's stages one each; offline_lane_grid runs core::Pipeline
// with the nodelets' hand-over through messages. Both get the parameters the nodelets were started with (the
// parameter server's /ground_segmentation, /free_space, /objects, /lane_map_server, /grid_characterizer, written
// to a parameter file for offline_lane_grid --params). Every LaneGrid of a scan is compared byte for byte in its
// lanes (every cell's state, base state, fractions, polygon, objects, arrival, ...; every lane's summary) and in
// its status; only what describes the live transport (status_message, missing, ages, same-scan flags, input_wait)
// is not compared, and the grids must have been made from their own scan's inputs (else the stack paired other
// inputs and the test says so).

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <ros/ros.h>
#include <ros/serialization.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <xmlrpcpp/XmlRpcValue.h>

#include "interaction_lane_grid/LaneGrid.h"
#include "interaction_lane_grid/LaneMap.h"
#include "support/scenario_bag.hpp"
#include "support/stack_ready.hpp"

namespace fs = std::filesystem;
namespace ilg = interaction_lane_grid;

namespace {

template <typename M>
std::vector<uint8_t> bytes(const M& m) {
  std::vector<uint8_t> b(ros::serialization::serializationLength(m));
  ros::serialization::OStream s(b.data(), static_cast<uint32_t>(b.size()));
  ros::serialization::serialize(s, m);
  return b;
}

// A parameter tree as YAML that reads back to the same values (doubles with 17 digits and a '.', strings quoted).
void writeYaml(std::ostream& out, XmlRpc::XmlRpcValue& v, int indent) {
  const std::string pad(static_cast<std::size_t>(indent), ' ');
  switch (v.getType()) {
    case XmlRpc::XmlRpcValue::TypeStruct:
      out << "\n";
      for (auto& kv : v) {
        out << pad << "'" << kv.first << "':";
        const bool nested = kv.second.getType() == XmlRpc::XmlRpcValue::TypeStruct;
        if (!nested) out << " ";
        writeYaml(out, kv.second, indent + 2);
        if (!nested) out << "\n";
      }
      return;
    case XmlRpc::XmlRpcValue::TypeArray:
      out << "[";
      for (int i = 0; i < v.size(); ++i) {
        if (i > 0) out << ", ";
        writeYaml(out, v[i], indent + 2);
      }
      out << "]";
      break;
    case XmlRpc::XmlRpcValue::TypeBoolean:
      out << (static_cast<bool>(v) ? "true" : "false");
      break;
    case XmlRpc::XmlRpcValue::TypeInt:
      out << static_cast<int>(v);
      break;
    case XmlRpc::XmlRpcValue::TypeDouble: {
      const double d = static_cast<double>(v);
      char buf[64];
      std::snprintf(buf, sizeof(buf), "%.17g", d);
      std::string s = buf;
      if (std::isnan(d)) {
        s = ".nan";
      } else if (std::isinf(d)) {
        s = d > 0 ? ".inf" : "-.inf";
      } else if (s.find_first_of(".e") == std::string::npos) {
        s += ".0";
      }
      out << s;
      break;
    }
    case XmlRpc::XmlRpcValue::TypeString: {
      std::string s = static_cast<std::string>(v), q;
      for (char c : s) q += c == '\'' ? std::string("''") : std::string(1, c);
      out << "'" << q << "'";
      break;
    }
    default:
      ADD_FAILURE() << "parameter of unexpected XmlRpc type " << v.getType();
  }
}

// First difference between two lanes arrays, said in words.
std::string firstDifference(const ilg::LaneGrid& a, const ilg::LaneGrid& b) {
  std::ostringstream o;
  if (a.lanes.size() != b.lanes.size()) {
    o << a.lanes.size() << " vs " << b.lanes.size() << " lanes";
    return o.str();
  }
  for (std::size_t l = 0; l < a.lanes.size(); ++l) {
    const auto &la = a.lanes[l], &lb = b.lanes[l];
    if (bytes(la) == bytes(lb)) continue;
    o << "lane " << la.lane << " (" << lb.lane << ")";
    if (la.cells.size() != lb.cells.size()) {
      o << ": " << la.cells.size() << " vs " << lb.cells.size() << " cells";
      return o.str();
    }
    for (std::size_t c = 0; c < la.cells.size(); ++c) {
      const auto &ca = la.cells[c], &cb = lb.cells[c];
      if (bytes(ca) == bytes(cb)) continue;
      o << " cell " << c << ": state " << int{ca.state} << " vs " << int{cb.state} << ", base " << int{ca.base_state}
        << " vs " << int{cb.base_state} << ", free " << ca.free_fraction << " vs " << cb.free_fraction << ", occupied "
        << ca.occupied_fraction << " vs " << cb.occupied_fraction << ", hidden " << ca.hidden_fraction << " vs "
        << cb.hidden_fraction << ", unknown " << ca.unknown_fraction << " vs " << cb.unknown_fraction << ", arrival "
        << ca.earliest_arrival << " vs " << cb.earliest_arrival;
      return o.str();
    }
    o << ": the lane's summary fields";
    return o.str();
  }
  return "none in the lanes";
}

}  // namespace

TEST(PipelineEquivalence, StackAndOfflineGiveTheSameLaneGrids) {
  ros::NodeHandle nh, pnh("~");
  std::string scenario;
  ASSERT_TRUE(pnh.getParam("scenario", scenario));
  // The scenario's map path is relative to its real folder, not to the workspace's link to it.
  if (fs::exists(scenario)) scenario = fs::canonical(scenario).string();
  // With the characterizer on lane_map_local (the map around the ego, re-cut as it drives: issue 20), at least this
  // many cuts must have been published, so that the comparison covers a re-cut.
  const int min_local_maps = pnh.param("min_local_maps", 0);
  std::string needs_file;
  if (pnh.getParam("skip_without", needs_file) && !fs::exists(needs_file)) {
    GTEST_SKIP() << "shared data not present: " << needs_file;
  }
  const fs::path dir = ilg_test::runFolder("ilg_pipeline_eq_");
  const fs::path bag = dir / "scenario.bag";
  // No truth LaneGrid: this test compares the stack with the offline tool.
  ASSERT_TRUE(ilg_test::simulateScenario(scenario, bag, /*truth_grid=*/false, dir / "simulate.log"));
  std::size_t clouds = 0;
  {
    rosbag::Bag b(bag.string());
    clouds = rosbag::View(b, rosbag::TopicQuery("/velodyne_points")).size();
  }
  ASSERT_GT(clouds, 10u);

  // ---- The stack.
  std::mutex m;
  std::map<uint64_t, ilg::LaneGrid::ConstPtr> stack;
  auto sub = nh.subscribe<ilg::LaneGrid>("/lane_grid", 100, [&](const ilg::LaneGrid::ConstPtr& g) {
    std::lock_guard<std::mutex> l(m);
    // The watchdog's NO_OUTPUT grids (no grid for a while) are stamped with the clock, not a scan.
    if (g->status == ilg::LaneGrid::NO_OUTPUT && g->missing == std::vector<std::string>{"occupancy_grid"}) return;
    stack[g->header.stamp.toNSec()] = g;
  });
  std::vector<ilg::LaneMap::ConstPtr> local_maps;
  std::size_t whole_map_lanes = 0;
  auto map_sub = nh.subscribe<ilg::LaneMap>("/lane_map", 1, [&](const ilg::LaneMap::ConstPtr& lm) {
    std::lock_guard<std::mutex> l(m);
    whole_map_lanes = lm->lanes.size();
  });
  auto local_sub = nh.subscribe<ilg::LaneMap>("/lane_map_local", 10, [&](const ilg::LaneMap::ConstPtr& lm) {
    std::lock_guard<std::mutex> l(m);
    local_maps.push_back(lm);
  });
  ros::AsyncSpinner spinner(2);
  spinner.start();
  std::string missing;
  ASSERT_TRUE(ilg_test::waitForStackConnections("/ilg_manager", ilg_test::stackInternalTopics(), 60.0, &missing))
      << "the stack's nodelets are not connected on: " << missing;
  // The stack's inputs only (the truth topics have no subscriber here, and the player would wait for one).
  const std::string play = "rosbag play --clock -q -d 1 --wait-for-subscribers " + bag.string() +
                           " --topics /velodyne_points /tf /tf_static > " + (dir / "play.log").string() + " 2>&1";
  ASSERT_EQ(std::system(play.c_str()), 0) << play;
  ros::WallDuration(2.0).sleep();
  spinner.stop();

  // ---- offline_lane_grid with the nodelets' parameters as they were started.
  const fs::path params = dir / "params.yaml";
  {
    std::ofstream out(params);
    for (const std::string node :
         {"ground_segmentation", "free_space", "objects", "lane_map_server", "grid_characterizer"}) {
      XmlRpc::XmlRpcValue v;
      ASSERT_TRUE(nh.getParam("/" + node, v)) << "no parameters of /" << node;
      out << "'" << node << "':";
      writeYaml(out, v, 2);
    }
  }
  const fs::path offline_bag = dir / "offline.bag";
  const std::string offline = std::string(ILG_TOOL_DIR) + "/offline_lane_grid " + bag.string() + " " +
                              offline_bag.string() + " --params " + params.string() + " > " +
                              (dir / "offline.log").string() + " 2>&1";
  ASSERT_EQ(std::system(offline.c_str()), 0) << offline << "\n(parameters in " << params << ")";
  {
    std::ifstream log(dir / "offline.log");
    for (std::string line; std::getline(log, line);)
      if (line.rfind("offline_lane_grid:", 0) == 0) std::printf("[ report ] %s\n", line.c_str());
  }
  std::map<uint64_t, ilg::LaneGrid::ConstPtr> off;
  {
    rosbag::Bag b(offline_bag.string());
    for (const rosbag::MessageInstance& mi : rosbag::View(b, rosbag::TopicQuery("/lane_grid"))) {
      if (auto g = mi.instantiate<ilg::LaneGrid>()) off[g->header.stamp.toNSec()] = g;
    }
  }

  // ---- Scan by scan.
  std::lock_guard<std::mutex> l(m);
  int compared = 0, identical = 0, other_inputs = 0, not_offline = 0, status_differs = 0;
  std::size_t cells = 0;
  for (const auto& [stamp, g] : stack) {
    auto it = off.find(stamp);
    if (it == off.end()) {
      ++not_offline;
      ADD_FAILURE() << "the stack's LaneGrid at " << stamp << " ns has no offline LaneGrid";
      continue;
    }
    const bool own_scan = g->aoi_same_scan && g->objects_same_scan && g->fov_same_scan && g->missing.empty();
    if (!own_scan) {
      ++other_inputs;
      ADD_FAILURE() << "the stack's LaneGrid at " << stamp << " ns was not made from its own scan's inputs ("
                    << g->status_message << "; aoi/objects/fov same scan " << g->aoi_same_scan << g->objects_same_scan
                    << g->fov_same_scan << ")";
      continue;
    }
    ++compared;
    for (const auto& lane : g->lanes) cells += lane.cells.size();
    if (g->status != it->second->status) {
      ++status_differs;
      ADD_FAILURE() << "status at " << stamp << " ns: stack " << int{g->status} << " (" << g->status_message
                    << "), offline " << int{it->second->status} << " (" << it->second->status_message << ")";
    }
    ilg::LaneGrid a, b;
    a.lanes = g->lanes;
    b.lanes = it->second->lanes;
    if (bytes(a) == bytes(b)) {
      ++identical;
    } else {
      ADD_FAILURE() << "LaneGrid at " << stamp << " ns differs: " << firstDifference(a, b);
    }
  }
  std::printf(
      "[ report ] %zu scans in the bag; stack %zu LaneGrids, offline %zu; %d compared (%zu cells), %d identical, "
      "%d with other scans' inputs, %d without an offline grid, %d statuses differ\n",
      clouds, stack.size(), off.size(), compared, cells, identical, other_inputs, not_offline, status_differs);
  EXPECT_EQ(off.size(), clouds) << "offline_lane_grid characterizes every scan";
  EXPECT_EQ(stack.size(), clouds) << "the stack characterized every scan of the bag (else it dropped inputs)";
  EXPECT_EQ(identical, compared);
  EXPECT_GT(cells, 1000u);
  if (min_local_maps > 0) {
    std::size_t smaller = 0;
    for (const auto& lm : local_maps) {
      std::printf("[ report ] lane_map_local around (%.1f, %.1f), radius %.0f m: %s\n", lm->local_centre.x,
                  lm->local_centre.y, lm->local_radius, lm->status_message.c_str());
      if (whole_map_lanes > 0 && lm->lanes.size() < whole_map_lanes) ++smaller;
    }
    EXPECT_GE(static_cast<int>(local_maps.size()), min_local_maps) << "lane_map_local was not re-cut as the ego drove";
    if (pnh.param("local_maps_partial", false)) {
      EXPECT_EQ(smaller, local_maps.size())
          << "every local map leaves lanes of the " << whole_map_lanes << "-lane map out";
    }
  }

  // The comparison can see a difference: with the stages handing core types over as they are (no float32 rounding
  // of the messages), offline_lane_grid's grids differ from the stack's in the last bits.
  const fs::path core_bag = dir / "offline_core.bag";
  const std::string core_run = std::string(ILG_TOOL_DIR) + "/offline_lane_grid " + bag.string() + " " +
                               core_bag.string() + " --params " + params.string() + " --hand-off core > " +
                               (dir / "offline_core.log").string() + " 2>&1";
  ASSERT_EQ(std::system(core_run.c_str()), 0) << core_run;
  int core_differs = 0;
  {
    rosbag::Bag b(core_bag.string());
    for (const rosbag::MessageInstance& mi : rosbag::View(b, rosbag::TopicQuery("/lane_grid"))) {
      auto g = mi.instantiate<ilg::LaneGrid>();
      auto it = g ? stack.find(g->header.stamp.toNSec()) : stack.end();
      if (it == stack.end()) continue;
      ilg::LaneGrid a, c;
      a.lanes = it->second->lanes;
      c.lanes = g->lanes;
      core_differs += bytes(a) != bytes(c) ? 1 : 0;
    }
  }
  std::printf("[ report ] with --hand-off core: %d of %zu LaneGrids differ from the stack's\n", core_differs,
              stack.size());
  EXPECT_GT(core_differs, 0) << "the comparison does not see the messages' float32 rounding";
  if (!HasFailure()) fs::remove_all(dir);
}

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "pipeline_equivalence_test");
  return RUN_ALL_TESTS();
}
