#include "interaction_lane_grid/core/case_study/map_source.hpp"

#include "interaction_lane_grid/core/case_study/case_study_maps.hpp"
#include "interaction_lane_grid/core/common/errors.hpp"

namespace interaction_lane_grid {
namespace core {

LaneMap loadMapSource(const std::string& source, const LaneMapOptions& options) {
  const std::string prefix = "builtin:";
  if (source.compare(0, prefix.size(), prefix) != 0) return loadLaneMap(source, options);
  const std::string name = source.substr(prefix.size());
  for (CaseStudy c : allCaseStudies()) {
    const std::string file = caseStudyFileName(c);
    if (name == file || name + ".osm" == file) return loadLaneMapFromString(caseStudyMapXml(c), options, source);
  }
  throw MapLoadError("unknown builtin map '" + name +
                     "' (known: t_intersection, overtaking, roundabout, urban_crossing)");
}

}  // namespace core
}  // namespace interaction_lane_grid
