// Issue 15, motion compensation at scenario level: the ego at 20 m/s passes a truck (scenarios/deskew_truck_pass.yaml);
// offline_lane_grid runs the whole pipeline three ways: the raw cloud (--no-deskew), the ego's motion deskewed only
// (objects/road_user_motion: false) and both the ego's and the road users' own motion compensated (the default), all
// judged against the independent truth (truth::LaneGridTruth in the simulated bag). The simulator fires every point at
// its own time in the sweep (LidarSpec::firingTime, the sensor moving between columns), as a real Velodyne does.

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <string>
#include <tuple>

#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <boost/make_shared.hpp>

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

// Only the lanes whose ids are in [lo, hi] (builtin:overtaking: 2011.. the middle lane, the ego's).
Grids lanesOnly(const Grids& in, int64_t lo, int64_t hi) {
  Grids out;
  for (const auto& [stamp, g] : in) {
    auto c = boost::make_shared<ilg::LaneGrid>(*g);
    c->lanes.clear();
    for (const auto& l : g->lanes)
      if (l.lane >= lo && l.lane <= hi) c->lanes.push_back(l);
    out[stamp] = c;
  }
  return out;
}

}  // namespace

TEST(DeskewScenario, PassingATruckAt20MetresPerSecond) {
  const fs::path dir = fs::temp_directory_path() / ("ilg_deskew_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string tools = ILG_TOOL_DIR;
  const std::string sim = tools + "/simulate_scenario - " + ILG_SOURCE_DIR + "/scenarios/deskew_truck_pass.yaml " +
                          (dir / "in.bag").string() + " > /dev/null";
  ASSERT_EQ(std::system(sim.c_str()), 0) << sim;
  {
    std::FILE* f = std::fopen((dir / "ego_only.yaml").c_str(), "w");
    ASSERT_NE(f, nullptr);
    std::fputs("objects: {road_user_motion: false}\n", f);
    std::fclose(f);
  }
  const std::string off = tools + "/offline_lane_grid " + (dir / "in.bag").string() + " ";
  const std::string args = " --map builtin:overtaking --goal 2015 > /dev/null";
  ASSERT_EQ(std::system((off + (dir / "on.bag").string() + args).c_str()), 0) << "the default: both compensated";
  ASSERT_EQ(
      std::system(
          (off + (dir / "ego.bag").string() + " --deskew --params " + (dir / "ego_only.yaml").string() + args).c_str()),
      0);
  ASSERT_EQ(std::system((off + (dir / "off.bag").string() + " --no-deskew" + args).c_str()), 0);
  const Grids truth = readGrids(dir / "in.bag", "/ground_truth/lane_grid");
  const Grids on_g = readGrids(dir / "on.bag", "/lane_grid"), ego_g = readGrids(dir / "ego.bag", "/lane_grid"),
              off_g = readGrids(dir / "off.bag", "/lane_grid");
  fs::remove_all(dir);
  const auto on = judge(on_g, truth), ego = judge(ego_g, truth), off_ = judge(off_g, truth);
  // The ego's lane, between the truck (right) and the car (left): no road user of its own.
  const Grids mid_truth = lanesOnly(truth, 2011, 2019);
  const auto on_mid = judge(lanesOnly(on_g, 2011, 2019), mid_truth),
             ego_mid = judge(lanesOnly(ego_g, 2011, 2019), mid_truth),
             off_mid = judge(lanesOnly(off_g, 2011, 2019), mid_truth);
  const int occ = ilg::LaneGridCell::OCCUPIED;
  for (const auto& [name, a, mid] :
       {std::make_tuple("deskew + road users", &on, &on_mid), std::make_tuple("deskew ego only", &ego, &ego_mid),
        std::make_tuple("deskew off", &off_, &off_mid)}) {
    std::printf(
        "[ report ] %s: %llu cells, agreement %.4f, occupied recall %.3f precision %.3f, false occupied %llu (ego's "
        "lane: %llu of %llu cells), unsafe %.4f\n%s",
        name, static_cast<unsigned long long>(a->compared), a->rate(), a->recall(occ), a->precision(occ),
        static_cast<unsigned long long>(falseOccupied(*a)), static_cast<unsigned long long>(falseOccupied(*mid)),
        static_cast<unsigned long long>(mid->compared), a->unsafeFraction(), a->table().c_str());
  }
  ASSERT_GT(on.compared, 1000u);
  ASSERT_EQ(on.compared, off_.compared) << "the same frames and cells judged";
  ASSERT_EQ(on.compared, ego.compared) << "the same frames and cells judged";
  ASSERT_GT(on_mid.compared, 100u);
  // Deskewed, the truck's cells are where the truth has them: more of its cells Occupied and about half as many cells
  // wrongly Occupied as with the raw cloud. Measured (docs/deskew.md): see the table there.
  EXPECT_GT(on.recall(occ), off_.recall(occ) + 0.02);
  EXPECT_GT(on.precision(occ), off_.precision(occ) + 0.03);
  EXPECT_LE(falseOccupied(on), falseOccupied(off_) * 7 / 10);
  // The road users' own motion compensated on top: no worse than the ego's alone anywhere, and fewer wrongly
  // Occupied cells (the truck's and the car's points at their place at the stamp, not v t further along).
  EXPECT_GE(on.recall(occ), ego.recall(occ));
  EXPECT_GE(on.precision(occ), ego.precision(occ));
  EXPECT_LT(falseOccupied(on), falseOccupied(ego));
  EXPECT_LE(falseOccupied(on_mid), falseOccupied(ego_mid));
  EXPECT_LE(falseOccupied(on_mid), falseOccupied(off_mid));
  EXPECT_GE(on.recall(occ), 0.96);
  EXPECT_GE(on.precision(occ), 0.92);
  EXPECT_GE(on.rate(), 0.975);
  EXPECT_LE(on.unsafeFraction(), 0.015);
}
