#pragma once

// The fuzz targets' bodies, one function per target so that the libFuzzer binaries (each file's
// LLVMFuzzerTestOneInput) and the replay test (test/unit/fuzz_regressions_ros_test.cpp, ILG_FUZZ_REPLAY defined)
// run the same code. Each returns 0; it lets through only exceptions that are no core::Error (a crash for the
// fuzzer, a failure for the replay) and throws InvariantViolation when a documented property of a result fails.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "fuzz_input.hpp"

namespace ilg_fuzz {

/// OSM XML bytes -> loadLaneMapFromString -> the lane graph, pose matching, routing and an AOI on it.
int osmLoader(const uint8_t* data, std::size_t size);
/// A PointCloud2 message (fields, steps, sizes, bytes) -> ros_glue::makeView -> ground segmentation, clustering and
/// free space; or a raw core PointCloudView layout -> ground segmentation (which checks layouts itself).
int pointCloud(const uint8_t* data, std::size_t size);
/// Scenario YAML text -> parseScenario -> validateScenario against the built-in map it names.
int scenarioParser(const uint8_t* data, std::size_t size);
/// Occupancy grid (origin, resolution, size, data), FOV polygon, objects and characterizer parameters ->
/// LaneGridCharacterizer::characterize on an AOI of a built-in case-study map.
int characterizer(const uint8_t* data, std::size_t size);
/// A built-in map or OSM XML bytes -> extractLocalMap / LocalMapWindow around a fuzzed ego and radius, checked
/// against the cut's documented contents; then the characterizer on the cut and on the whole map, which must agree
/// bit for bit (hidden space tracked over frames, a re-cut of the same load between them).
int localMap(const uint8_t* data, std::size_t size);

/// How far inputs got, counted per process: the replay test checks that the generated seeds reach the code behind
/// the parsers (a seed that stops at the first check fuzzes nothing).
struct Reach {
  std::size_t maps_loaded = 0;           ///< osmLoader: a map loaded
  std::size_t routes_planned = 0;        ///< osmLoader: a route and an AOI on the loaded graph
  std::size_t views_made = 0;            ///< pointCloud: makeView accepted the message
  std::size_t clouds_segmented = 0;      ///< pointCloud: GroundSegmenter::segment returned
  std::size_t clouds_clustered = 0;      ///< pointCloud: the clusterer ran
  std::size_t scenarios_parsed = 0;      ///< scenarioParser: parseScenario returned
  std::size_t simulators_built = 0;      ///< scenarioParser: the scenario fits its built-in map
  std::size_t grids_characterized = 0;   ///< characterizer: characterize returned
  std::size_t local_maps_cut = 0;        ///< localMap: extractLocalMap returned
  std::size_t local_grids_compared = 0;  ///< localMap: a frame characterized on the cut and on the whole map
};
inline Reach& reach() {
  static Reach r;
  return r;
}

/// Seeds in the targets' binary encodings (the text targets take their seeds from maps and scenario files).
std::vector<Seed> pointCloudSeeds();
std::vector<Seed> characterizerSeeds();
std::vector<Seed> localMapSeeds();
/// A local-map input whose map is the OSM text `xml` (scripts/fuzz.sh wraps the OSM seeds in it).
std::vector<uint8_t> localMapSeedFromXml(const std::string& xml, uint32_t variant);

}  // namespace ilg_fuzz

#ifdef ILG_FUZZ_REPLAY
#define ILG_FUZZ_ENTRY(fn)
#else
#define ILG_FUZZ_ENTRY(fn) \
  extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) { return fn(data, size); }
#endif
