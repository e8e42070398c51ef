// rostest node for end_to_end.test: generates the scenario's bag with simulate_scenario, plays it with
// rosbag play --clock into the running stack, and compares what the stack publishes with the ground truth.

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <unordered_set>
#include <vector>

#include <gtest/gtest.h>
#include <ros/ros.h>
#include <sensor_msgs/PointCloud2.h>

#include "interaction_lane_grid/LaneGrid.h"
#include "interaction_lane_grid/TrackedObjectArray.h"
#include "interaction_lane_grid/eval/lane_grid_compare.hpp"
#include "support/scenario_bag.hpp"
#include "support/stack_ready.hpp"

namespace fs = std::filesystem;
namespace ilg = interaction_lane_grid;

namespace {

struct Key {
  float x, y, z;
  bool operator==(const Key& o) const { return x == o.x && y == o.y && z == o.z; }
};
float ringOf(const sensor_msgs::PointCloud2& c, std::size_t i) {
  uint16_t r;
  std::memcpy(&r, c.data.data() + i * c.point_step + 16, 2);
  return static_cast<float>(r);
}
struct KeyHash {
  std::size_t operator()(const Key& k) const {
    uint32_t a, b, c;
    std::memcpy(&a, &k.x, 4);
    std::memcpy(&b, &k.y, 4);
    std::memcpy(&c, &k.z, 4);
    return (static_cast<std::size_t>(a) * 73856093u) ^ (static_cast<std::size_t>(b) * 19349663u) ^ (c * 83492791u);
  }
};

struct Collector {
  std::mutex m;
  std::map<uint64_t, ilg::LaneGrid::ConstPtr> grids, truth_grids;
  std::map<uint64_t, ilg::TrackedObjectArray::ConstPtr> objects, truth_objects;
  std::map<uint64_t, sensor_msgs::PointCloud2::ConstPtr> ground, labelled;
};

float readF(const sensor_msgs::PointCloud2& c, std::size_t i, uint32_t off) {
  float v;
  std::memcpy(&v, c.data.data() + i * c.point_step + off, 4);
  return v;
}

}  // namespace

TEST(EndToEnd, StackAgreesWithGroundTruth) {
  ros::NodeHandle nh, pnh("~");
  std::string scenario;
  ASSERT_TRUE(pnh.getParam("scenario", scenario));
  const fs::path dir = ilg_test::runFolder("ilg_e2e_");
  const fs::path bag = dir / "scenario.bag";
  ASSERT_TRUE(ilg_test::simulateScenario(scenario, bag, /*truth_grid=*/true));

  Collector col;
  auto keep = [&col](auto& where) {
    return [&col, &where](const auto& msg) {
      std::lock_guard<std::mutex> l(col.m);
      where[msg->header.stamp.toNSec()] = msg;
    };
  };
  auto s1 = nh.subscribe<ilg::LaneGrid>("/lane_grid", 50, keep(col.grids));
  auto s2 = nh.subscribe<ilg::LaneGrid>("/ground_truth/lane_grid", 50, keep(col.truth_grids));
  auto s3 = nh.subscribe<ilg::TrackedObjectArray>("/objects", 50, keep(col.objects));
  auto s4 = nh.subscribe<ilg::TrackedObjectArray>("/ground_truth/objects", 50, keep(col.truth_objects));
  auto s5 = nh.subscribe<sensor_msgs::PointCloud2>("/points_ground", 50, keep(col.ground));
  auto s6 = nh.subscribe<sensor_msgs::PointCloud2>("/ground_truth/labelled_points", 50, keep(col.labelled));
  ros::AsyncSpinner spinner(2);
  spinner.start();
  // The stack wired up before the first scan (on a loaded machine the master takes seconds), and the player
  // waits for a subscriber on each of its topics (all are the stack's or this test's).
  std::string missing;
  ASSERT_TRUE(ilg_test::waitForStackConnections("/ilg_manager", ilg_test::stackInternalTopics(), 60.0, &missing))
      << "the stack's nodelets are not connected on: " << missing;
  const std::string play = "rosbag play --clock -q -d 1 --wait-for-subscribers " + bag.string() + " > " +
                           (dir / "play.log").string() + " 2>&1";
  ASSERT_EQ(std::system(play.c_str()), 0) << play;
  ros::WallDuration(2.0).sleep();
  spinner.stop();

  std::lock_guard<std::mutex> l(col.m);
  // ---- Lane grid against the truth, frame by frame.
  // Key cells (~key_cells: "state:lane" items): in every frame after the warm-up, the output has that state on
  // that lane exactly when the truth does (e.g. Protected behind the blockers; Safety in front of a moving car and
  // none in front of a stopped one).
  std::vector<std::string> key_cells;
  pnh.param("key_cells", key_cells, key_cells);
  std::vector<std::pair<uint8_t, int64_t>> keys;
  const std::map<std::string, uint8_t> state_of{{"protected", ilg::LaneGridCell::PROTECTED},
                                                {"safety", ilg::LaneGridCell::SAFETY},
                                                {"hidden", ilg::LaneGridCell::HIDDEN},
                                                {"occupied", ilg::LaneGridCell::OCCUPIED}};
  for (const auto& k : key_cells) {
    const auto colon = k.find(':');
    ASSERT_NE(colon, std::string::npos) << k;
    ASSERT_TRUE(state_of.count(k.substr(0, colon))) << k;
    keys.emplace_back(state_of.at(k.substr(0, colon)), std::stoll(k.substr(colon + 1)));
  }
  // A track is reported after birth_hits processed scans: before that no detector output can protect anything
  // (~warm_up_frames overrides).
  int birth_hits = 3;
  nh.param("/objects/birth_hits", birth_hits, birth_hits);
  int warm_up = birth_hits - 1;
  pnh.param("warm_up_frames", warm_up, warm_up);
  ilg::eval::GridAgreement total;
  int frames = 0, index = 0, key_frames = 0, key_frames_ok = 0, key_present = 0;
  auto has = [](const ilg::LaneGrid& g, uint8_t state, int64_t lane) {
    for (const auto& l : g.lanes)
      if (l.lane == lane)
        for (const auto& c : l.cells)
          if (c.state == state) return true;
    return false;
  };
  for (const auto& [stamp, truth] : col.truth_grids) {
    auto it = col.grids.find(stamp);
    if (it == col.grids.end()) continue;
    // The warm-up counts scans the stack processed (the first may arrive before its transforms and be dropped).
    const bool warming = index++ < warm_up;
    ++frames;
    total.add(ilg::eval::compare(*it->second, *truth));
    if (warming || keys.empty()) continue;
    ++key_frames;
    bool ok = true;
    for (const auto& [state, lane] : keys) {
      const bool t = has(*truth, state, lane), o = has(*it->second, state, lane);
      key_present += t ? 1 : 0;
      if (t != o) {
        ok = false;
        ADD_FAILURE() << "frame " << index - 1 << ": state " << int{state} << " on lane " << lane
                      << (t ? " in the truth but not in the output" : " in the output but not in the truth");
      }
    }
    key_frames_ok += ok ? 1 : 0;
  }
  std::printf("[ report ] lane grid: %d frames, %llu cells compared, agreement %.4f\n%s%s", frames,
              static_cast<unsigned long long>(total.compared), total.rate(), total.table().c_str(),
              total.classes().c_str());
  std::printf("[ report ] key cells right in %d of %d frames after a %d-frame warm-up (%d key states present)\n",
              key_frames_ok, key_frames, warm_up, key_present);
  EXPECT_GE(frames - static_cast<int>(total.no_output_frames), static_cast<int>(0.75 * col.truth_grids.size()))
      << "LaneGrid published (and not NO_OUTPUT) for most scans";
  // Judged by class against the truth (docs/ground_truth.md), with the bounds the .test file states: ~bounds/
  // agreement, ~bounds/recall/CLASS, ~bounds/precision/CLASS, ~bounds/max_unsafe_fraction (every one required;
  // -1 = not judged, the .test says why). A lane on one side only fails; unsafe cells are listed when over the bound.
  ilg::eval::ClassBounds bounds;
  ASSERT_TRUE(pnh.getParam("bounds/agreement", bounds.agreement)) << "~bounds/agreement not stated";
  ASSERT_TRUE(pnh.getParam("bounds/max_unsafe_fraction", bounds.max_unsafe_fraction))
      << "~bounds/max_unsafe_fraction not stated";
  for (int c = 0; c < 6; ++c) {
    const std::string name = ilg::eval::stateName(c);
    ASSERT_TRUE(pnh.getParam("bounds/recall/" + name, bounds.recall[c])) << "~bounds/recall/" << name;
    ASSERT_TRUE(pnh.getParam("bounds/precision/" + name, bounds.precision[c])) << "~bounds/precision/" << name;
  }
  const uint64_t t0 = col.truth_grids.empty() ? 0 : col.truth_grids.begin()->first;
  for (const std::string& v : total.violations(bounds, t0)) ADD_FAILURE() << v;
  EXPECT_EQ(key_frames_ok, key_frames);

  // ---- Ground segmentation precision / recall against the labelled truth. Points are matched by intensity, ring and
  // firing time (the Velodyne layout's bytes 12..21), not by coordinates: the published clouds are deskewed.
  uint64_t tp = 0, fp = 0, fn = 0;
  for (const auto& [stamp, truth] : col.labelled) {
    auto g = col.ground.find(stamp);
    if (g == col.ground.end()) continue;
    std::unordered_set<Key, KeyHash> ground;
    for (std::size_t i = 0; i < g->second->width; ++i) {
      ground.insert({readF(*g->second, i, 12), readF(*g->second, i, 18), ringOf(*g->second, i)});
    }
    for (std::size_t i = 0; i < truth->width; ++i) {
      const bool is_ground = truth->data[i * truth->point_step + 22] == 1;
      const bool said = ground.count({readF(*truth, i, 12), readF(*truth, i, 18), ringOf(*truth, i)}) > 0;
      tp += is_ground && said;
      fp += !is_ground && said;
      fn += is_ground && !said;
    }
  }
  const double precision = tp + fp > 0 ? static_cast<double>(tp) / (tp + fp) : 0.0;
  const double recall = tp + fn > 0 ? static_cast<double>(tp) / (tp + fn) : 0.0;
  std::printf("[ report ] ground segmentation: precision %.4f recall %.4f\n", precision, recall);
  EXPECT_GE(precision, 0.97);
  EXPECT_GE(recall, 0.97);

  // ---- Object speeds against the truth (nearest truth object within 2 m).
  double se = 0.0;
  int matched = 0;
  for (const auto& [stamp, truth] : col.truth_objects) {
    auto o = col.objects.find(stamp);
    if (o == col.objects.end()) continue;
    for (const auto& t : truth->objects) {
      const ilg::TrackedObject* best = nullptr;
      double bd = 2.0;
      for (const auto& d : o->second->objects) {
        const double dist = std::hypot(d.pose.position.x - t.pose.position.x, d.pose.position.y - t.pose.position.y);
        if (dist < bd) {
          bd = dist;
          best = &d;
        }
      }
      if (best == nullptr) continue;
      se += std::pow(best->speed - t.speed, 2);
      ++matched;
    }
  }
  const double speed_rms = matched > 0 ? std::sqrt(se / matched) : 0.0;
  std::printf("[ report ] objects: %d matches, speed error RMS %.3f m/s\n", matched, speed_rms);
  EXPECT_GT(matched, 0);
  // The bound the .test file states (~max_speed_rms [m/s]).
  double max_speed_rms = -1.0;
  ASSERT_TRUE(pnh.getParam("max_speed_rms", max_speed_rms)) << "~max_speed_rms not stated";
  EXPECT_LE(speed_rms, max_speed_rms) << "speed error RMS of the tracked objects against the truth";
  fs::remove_all(dir);
}

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "end_to_end_test");
  return RUN_ALL_TESTS();
}
