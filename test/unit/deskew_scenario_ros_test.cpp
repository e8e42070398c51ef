// Issue 15, motion compensation at scenario level: the ego at 20 m/s passes a truck (scenarios/deskew_truck_pass.yaml);
// offline_lane_grid runs the whole pipeline with --deskew and without (the default), and both are judged
// against the independent truth (truth::LaneGridTruth in the simulated bag). The simulator fires every point at its
// own time in the sweep (LidarSpec::firingTime, the sensor moving between columns), as a real Velodyne does.

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <string>

#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>

#include "interaction_lane_grid/LaneGrid.h"
#include "interaction_lane_grid/eval/lane_grid_compare.hpp"

namespace fs = std::filesystem;
namespace ilg = interaction_lane_grid;
using Grids = std::map<uint64_t, ilg::LaneGrid::ConstPtr>;

namespace {

Grids readGrids(const fs::path& bag, const std::string& topic) {
  Grids out;
  rosbag::Bag b(bag.string());
  for (const auto& m : rosbag::View(b, rosbag::TopicQuery(topic))) {
    auto g = m.instantiate<ilg::LaneGrid>();
    out[g->header.stamp.toNSec()] = g;
  }
  return out;
}

ilg::eval::GridAgreement judge(const Grids& out, const Grids& truth) {
  ilg::eval::GridAgreement total;
  for (const auto& [stamp, t] : truth) {
    const auto it = out.find(stamp);
    if (it != out.end()) total.add(ilg::eval::compare(*it->second, *t));
  }
  return total;
}

// Truth cells of another state that the output calls Occupied [cells].
uint64_t falseOccupied(const ilg::eval::GridAgreement& a) {
  const int occupied = ilg::LaneGridCell::OCCUPIED;
  uint64_t n = 0;
  for (int t = 0; t < 6; ++t) n += t == occupied ? 0 : a.confusion[static_cast<std::size_t>(t)][occupied];
  return n;
}

}  // namespace

TEST(DeskewScenario, PassingATruckAt20MetresPerSecond) {
  const fs::path dir = fs::temp_directory_path() / ("ilg_deskew_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string tools = ILG_TOOL_DIR;
  const std::string sim = tools + "/simulate_scenario - " + ILG_SOURCE_DIR + "/scenarios/deskew_truck_pass.yaml " +
                          (dir / "in.bag").string() + " > /dev/null";
  ASSERT_EQ(std::system(sim.c_str()), 0) << sim;
  const std::string off = tools + "/offline_lane_grid " + (dir / "in.bag").string() + " ";
  const std::string args = " --map builtin:overtaking --goal 2015 > /dev/null";
  ASSERT_EQ(std::system((off + (dir / "on.bag").string() + " --deskew" + args).c_str()), 0);
  ASSERT_EQ(std::system((off + (dir / "off.bag").string() + " --no-deskew" + args).c_str()), 0);
  const Grids truth = readGrids(dir / "in.bag", "/ground_truth/lane_grid");
  const auto on = judge(readGrids(dir / "on.bag", "/lane_grid"), truth);
  const auto off_ = judge(readGrids(dir / "off.bag", "/lane_grid"), truth);
  fs::remove_all(dir);
  const int occ = ilg::LaneGridCell::OCCUPIED;
  for (const auto& [name, a] : {std::make_pair("deskew on", &on), std::make_pair("deskew off", &off_)}) {
    std::printf(
        "[ report ] %s: %llu cells, agreement %.4f, occupied recall %.3f precision %.3f, false occupied %llu, "
        "unsafe %.4f\n%s",
        name, static_cast<unsigned long long>(a->compared), a->rate(), a->recall(occ), a->precision(occ),
        static_cast<unsigned long long>(falseOccupied(*a)), a->unsafeFraction(), a->table().c_str());
  }
  ASSERT_GT(on.compared, 1000u);
  ASSERT_EQ(on.compared, off_.compared) << "the same frames and cells judged";
  // Deskewed, the truck's cells are where the truth has them: more of its cells Occupied and about half as many cells
  // wrongly Occupied as with the raw cloud. Measured (docs/deskew.md): on: agreement 98.43 %, occupied recall 97.9 %,
  // precision 93.9 %, 52 false Occupied, unsafe 0.77 %; off: 98.45 %, 93.8 %, 87.9 %, 106, 0.41 %. The overall
  // agreement does not move: the deskewed cloud also holds ground the sensor saw from up to 2 m further along its path
  // than the truth's ideal observer at the stamp (truth Unknown, output Free: 150 cells vs 0), docs/deskew.md.
  EXPECT_GT(on.recall(occ), off_.recall(occ) + 0.02);
  EXPECT_GT(on.precision(occ), off_.precision(occ) + 0.03);
  EXPECT_LE(falseOccupied(on), falseOccupied(off_) * 7 / 10);
  EXPECT_GE(on.recall(occ), 0.96);
  EXPECT_GE(on.precision(occ), 0.92);
  EXPECT_GE(on.rate(), 0.975);
  EXPECT_LE(on.unsafeFraction(), 0.015);
}
