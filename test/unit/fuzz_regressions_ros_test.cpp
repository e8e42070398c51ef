// Replays the fuzz targets' inputs in the normal (gcc, catkin) build: every file in test/fuzz/seeds/<target>/ and
// test/fuzz/regressions/<target>/ (inputs `make fuzz` found) runs through the same target code the libFuzzer
// binaries run (test/fuzz/*_fuzz.cpp, compiled here with ILG_FUZZ_REPLAY). An input passes when the code neither
// crashes nor throws anything but a core::Error (the targets catch those) nor breaks a documented property of its
// result (ilg_fuzz::InvariantViolation) nor passes libFuzzer's time and memory limits. Undefined behaviour without
// a visible effect needs the sanitizers: make fuzz replays the same files through the sanitized targets. Inputs in
// test/fuzz/pending/ (known crashes whose fixes are not merged) are not replayed. Named *_ros_test: the
// point-cloud target goes through ros_glue::makeView.

#include <gtest/gtest.h>
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "fuzz/targets.hpp"
#include "interaction_lane_grid/core/case_study/case_study_maps.hpp"

namespace {

namespace fs = std::filesystem;
namespace core = interaction_lane_grid::core;
using Body = int (*)(const uint8_t*, std::size_t);

const fs::path kFuzzDir = fs::path(ILG_SOURCE_DIR) / "test" / "fuzz";

// Inputs of one target: its seeds and regressions (notes *.txt / *.md and .gitkeep are not inputs).
std::vector<fs::path> inputs(const std::string& target) {
  std::vector<fs::path> out;
  for (const char* kind : {"seeds", "regressions"}) {
    const fs::path dir = kFuzzDir / kind / target;
    if (!fs::is_directory(dir)) continue;
    for (const auto& e : fs::directory_iterator(dir)) {
      const std::string ext = e.path().extension().string();
      if (!e.is_regular_file() || ext == ".txt" || ext == ".md" || e.path().filename() == ".gitkeep") continue;
      out.push_back(e.path());
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<uint8_t> readFile(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::vector<uint8_t>(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// Peak resident memory of this process so far [MiB].
double peakRssMiB() {
  struct rusage u {};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) / 1024.0;
}

// The limits scripts/fuzz.sh gives libFuzzer, so that the timeout and out-of-memory classes fail here too. Not speed
// targets (bench/ has those): every good input takes milliseconds, 10 s is a hang; the whole replay stays far
// below 2 GiB unless one input blows up (the peak is process-wide: the first input past it is the one named).
constexpr double kInputSeconds = 10.0;
constexpr double kPeakRssMiB = 2048.0;

void run(Body body, const std::vector<uint8_t>& data, const std::string& name) {
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_NO_THROW(body(data.data(), data.size())) << name;
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_LT(s, kInputSeconds) << name << " took " << s << " s";
  EXPECT_LT(peakRssMiB(), kPeakRssMiB) << name << " took the process's memory to " << peakRssMiB() << " MiB";
}

// Replays a target's committed files and `extra` (inputs generated in code, shipped files); there must be at least
// one input (an empty folder would pass without testing anything).
void replay(const std::string& target, Body body, const std::vector<ilg_fuzz::Seed>& extra = {}) {
  const std::vector<fs::path> files = inputs(target);
  ASSERT_FALSE(files.empty() && extra.empty()) << "no inputs in " << (kFuzzDir / "seeds" / target);
  for (const fs::path& f : files) run(body, readFile(f), f.string());
  for (const ilg_fuzz::Seed& s : extra) run(body, s.data, s.name);
}

std::vector<ilg_fuzz::Seed> builtinMaps() {
  std::vector<ilg_fuzz::Seed> out;
  for (core::CaseStudy which : core::allCaseStudies()) {
    const std::string xml = core::caseStudyMapXml(which);
    out.push_back({core::caseStudyName(which), std::vector<uint8_t>(xml.begin(), xml.end())});
  }
  return out;
}

std::vector<ilg_fuzz::Seed> shippedScenarios() {
  std::vector<ilg_fuzz::Seed> out;
  for (const auto& e : fs::directory_iterator(fs::path(ILG_SOURCE_DIR) / "scenarios")) {
    if (e.path().extension() == ".yaml") out.push_back({e.path().string(), readFile(e.path())});
  }
  return out;
}

TEST(FuzzRegressions, OsmLoader) {
  const ilg_fuzz::Reach before = ilg_fuzz::reach();
  replay("osm_loader", ilg_fuzz::osmLoader, builtinMaps());
  EXPECT_GT(ilg_fuzz::reach().maps_loaded - before.maps_loaded, 3u) << "no committed OSM seed loads";
  EXPECT_GT(ilg_fuzz::reach().routes_planned - before.routes_planned, 3u) << "no committed OSM seed gets an AOI";
}

TEST(FuzzRegressions, PointCloud) { replay("point_cloud", ilg_fuzz::pointCloud, ilg_fuzz::pointCloudSeeds()); }

TEST(FuzzRegressions, Scenario) {
  const std::size_t before = ilg_fuzz::reach().simulators_built;
  replay("scenario", ilg_fuzz::scenarioParser, shippedScenarios());
  EXPECT_GT(ilg_fuzz::reach().simulators_built, before) << "no scenario seed fits its built-in map";
}

TEST(FuzzRegressions, Characterizer) {
  replay("characterizer", ilg_fuzz::characterizer, ilg_fuzz::characterizerSeeds());
}

TEST(FuzzRegressions, LocalMap) {
  // The built-in maps through the loader too (as scripts/fuzz.sh wraps the OSM seeds).
  std::vector<ilg_fuzz::Seed> extra = ilg_fuzz::localMapSeeds();
  for (const ilg_fuzz::Seed& m : builtinMaps()) {
    extra.push_back({"wrapped " + m.name, ilg_fuzz::localMapSeedFromXml(std::string(m.data.begin(), m.data.end()), 2)});
  }
  replay("local_map", ilg_fuzz::localMap, extra);
}

// The generated seeds (what scripts/fuzz.sh starts from) decode into inputs that reach the code behind the
// decoders: a seed stopped by the first check would leave the deep code unfuzzed.
TEST(FuzzSeeds, PointCloudSeedsReachTheConsumers) {
  const ilg_fuzz::Reach before = ilg_fuzz::reach();
  std::size_t message_seeds = 0;
  for (const ilg_fuzz::Seed& s : ilg_fuzz::pointCloudSeeds()) {
    run(ilg_fuzz::pointCloud, s.data, s.name);
    message_seeds += s.data.size() >= 4 && s.data[0] == 0 ? 1 : 0;  // mode 0: a PointCloud2 message
  }
  ASSERT_GT(message_seeds, 0u);
  const ilg_fuzz::Reach& after = ilg_fuzz::reach();
  EXPECT_EQ(after.views_made - before.views_made, message_seeds) << "makeView refused a seed message";
  EXPECT_EQ(after.clouds_clustered - before.clouds_clustered, message_seeds);
  EXPECT_GT(after.clouds_segmented - before.clouds_segmented, message_seeds) << "no raw-view seed was segmented";
}

TEST(FuzzSeeds, CharacterizerSeedsAreCharacterized) {
  const std::size_t before = ilg_fuzz::reach().grids_characterized;
  const std::vector<ilg_fuzz::Seed> seeds = ilg_fuzz::characterizerSeeds();
  ASSERT_FALSE(seeds.empty());
  for (const ilg_fuzz::Seed& s : seeds) run(ilg_fuzz::characterizer, s.data, s.name);
  EXPECT_EQ(ilg_fuzz::reach().grids_characterized - before, seeds.size());
}

TEST(FuzzSeeds, LocalMapSeedsAreCutAndCompared) {
  const ilg_fuzz::Reach before = ilg_fuzz::reach();
  const std::vector<ilg_fuzz::Seed> seeds = ilg_fuzz::localMapSeeds();
  ASSERT_FALSE(seeds.empty());
  for (const ilg_fuzz::Seed& s : seeds) run(ilg_fuzz::localMap, s.data, s.name);
  EXPECT_EQ(ilg_fuzz::reach().local_maps_cut - before.local_maps_cut, seeds.size()) << "a seed's cut was refused";
  // Each seed whose AOI lies within its disc compares three frames; the small radii (30 m) may not hold the AOI.
  EXPECT_GE(ilg_fuzz::reach().local_grids_compared - before.local_grids_compared, 3u * seeds.size() / 2)
      << "too few seeds reach the comparison of the cut's grids with the whole map's";
}

}  // namespace
