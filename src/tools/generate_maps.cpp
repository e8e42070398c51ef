// generate_maps: writes the case-study Lanelet2 maps (T-intersection, overtaking, roundabout, urban crossing) into a
// directory.
// Plain C++ on top of the core library; used by the build to produce share/interaction_lane_grid/maps.

#include <cstring>
#include <exception>
#include <filesystem>
#include <iostream>
#include <string>

#include "interaction_lane_grid/core/case_study/case_study_maps.hpp"
#include "interaction_lane_grid/core/common/errors.hpp"

namespace {

void printUsage(std::ostream& out) {
  namespace core = interaction_lane_grid::core;
  out << "Usage: generate_maps OUTDIR\n"
         "Writes the Lanelet2 maps of the case studies into OUTDIR (created if needed):\n";
  for (const core::CaseStudy which : core::allCaseStudies()) {
    out << "  OUTDIR/" << core::caseStudyFileName(which) << "\n";
  }
  out << "Options:\n"
         "  -h, --help   show this message\n";
}

}  // namespace

int main(int argc, char** argv) {
  namespace core = interaction_lane_grid::core;
  if (argc == 2 && (std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0)) {
    printUsage(std::cout);
    return 0;
  }
  if (argc != 2 || argv[1][0] == '-') {
    std::cerr << "generate_maps: expected exactly one output directory\n";
    printUsage(std::cerr);
    return 2;
  }
  const std::string directory = argv[1];
  try {
    core::writeCaseStudyMaps(directory);
  } catch (const std::exception& e) {
    // core::Error carries the failing path; anything else (bad_alloc, filesystem) is reported the same way.
    std::cerr << "generate_maps: " << e.what() << "\n";
    return 1;
  }
  for (const core::CaseStudy which : core::allCaseStudies()) {
    std::cout << (std::filesystem::path(directory) / core::caseStudyFileName(which)).string() << "\n";
  }
  return 0;
}
