// Writes the fuzz targets' generated seeds into DIR/<target>/: the binary encodings of the point-cloud,
// characterizer and local-map targets, and the built-in case-study maps for the OSM target. Used by scripts/fuzz.sh.
// `fuzz_write_seeds --wrap-local-map IN OUT`: every OSM file in IN as a local-map input (the map through the
// loader) in OUT.

#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <string>

#include "interaction_lane_grid/core/case_study/case_study_maps.hpp"
#include "targets.hpp"

namespace {

void write(const std::filesystem::path& dir, const std::string& name, const void* data, std::size_t size) {
  std::filesystem::create_directories(dir);
  std::ofstream out(dir / name, std::ios::binary);
  out.write(static_cast<const char*>(data), static_cast<std::streamsize>(size));
  if (!out) throw std::runtime_error("cannot write " + (dir / name).string());
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 4 && std::string(argv[1]) == "--wrap-local-map") {
    try {
      uint32_t variant = 0;
      for (const auto& e : std::filesystem::directory_iterator(argv[2])) {
        if (!e.is_regular_file()) continue;
        std::ifstream in(e.path(), std::ios::binary);
        const std::string xml((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
        const std::vector<uint8_t> seed = ilg_fuzz::localMapSeedFromXml(xml, variant++ % 4);
        write(argv[3], e.path().filename().string(), seed.data(), seed.size());
      }
    } catch (const std::exception& e) {
      std::cerr << "fuzz_write_seeds: " << e.what() << "\n";
      return 1;
    }
    return 0;
  }
  if (argc != 2) {
    std::cerr << "usage: fuzz_write_seeds DIR | fuzz_write_seeds --wrap-local-map IN OUT\n";
    return 2;
  }
  const std::filesystem::path root = argv[1];
  try {
    for (const ilg_fuzz::Seed& s : ilg_fuzz::pointCloudSeeds())
      write(root / "point_cloud", s.name, s.data.data(), s.data.size());
    for (const ilg_fuzz::Seed& s : ilg_fuzz::characterizerSeeds())
      write(root / "characterizer", s.name, s.data.data(), s.data.size());
    for (const ilg_fuzz::Seed& s : ilg_fuzz::localMapSeeds())
      write(root / "local_map", s.name, s.data.data(), s.data.size());
    namespace core = interaction_lane_grid::core;
    for (core::CaseStudy which : core::allCaseStudies()) {
      const std::string xml = core::caseStudyMapXml(which);
      write(root / "osm_loader", "builtin_" + core::caseStudyFileName(which), xml.data(), xml.size());
    }
  } catch (const std::exception& e) {
    std::cerr << "fuzz_write_seeds: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
