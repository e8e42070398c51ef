// Fuzz target: scenario YAML text -> parseScenario; a scenario naming a built-in map is then checked against it
// (validateScenario) and a Simulator is built from it, whose ego pose and truth at a few instants are what the
// simulate_scenario tool publishes. Input: the YAML text itself (seeds: scenarios/*.yaml).

#include <cmath>
#include <map>
#include <string>

#include "interaction_lane_grid/core/common/errors.hpp"
#include "interaction_lane_grid/core/case_study/map_source.hpp"
#include "interaction_lane_grid/core/sim/scenario.hpp"
#include "interaction_lane_grid/core/sim/simulator.hpp"
#include "targets.hpp"

namespace ilg_fuzz {
namespace {

namespace core = interaction_lane_grid::core;

// Built-in maps, loaded once (a load per input would dominate the run).
const core::LaneMap* builtinMap(const std::string& source) {
  static std::map<std::string, core::LaneMap> maps;
  if (source != "builtin:t_intersection" && source != "builtin:overtaking" && source != "builtin:roundabout") {
    return nullptr;
  }
  auto it = maps.find(source);
  if (it == maps.end()) it = maps.emplace(source, core::loadMapSource(source)).first;
  return &it->second;
}

// Documented by SpeedProfile: speeds are never negative, the distance never decreases.
void checkProfile(const core::SpeedProfile& p, double duration_s) {
  double last = p.distanceAt(0.0);
  for (int k = 0; k <= 8; ++k) {
    const double t = duration_s * k / 8.0;
    const double v = p.speedAt(t), d = p.distanceAt(t);
    ILG_FUZZ_CHECK(v >= 0.0, "negative speed");
    ILG_FUZZ_CHECK(d >= last, "distance decreases in time");
    last = d;
  }
}

bool finite(const Eigen::Isometry3d& t) { return t.matrix().allFinite(); }

}  // namespace

int scenarioParser(const uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const core::Scenario s = core::parseScenario(text, ".", "<fuzz>");
    ++reach().scenarios_parsed;
    ILG_FUZZ_CHECK(s.duration_s > 0.0, "duration must be > 0");
    checkProfile(s.ego.speed, s.duration_s);
    for (const core::ActorSpec& a : s.actors) checkProfile(a.speed, s.duration_s);
    const core::LaneMap* map = builtinMap(s.map_source);
    if (map == nullptr) return 0;
    core::validateScenario(s, *map);
    const core::Simulator sim(s, *map);
    ++reach().simulators_built;
    for (double t : {0.0, 0.5 * s.duration_s, s.duration_s}) {
      const core::EgoPose ego = sim.egoAt(t);
      ILG_FUZZ_CHECK(finite(ego.base_in_world) && std::isfinite(ego.speed) && ego.speed >= 0.0,
                     "ego pose not finite or negative speed at t = " + std::to_string(t));
      for (const core::TrackedObject& o : sim.truthAt(t)) {
        ILG_FUZZ_CHECK(o.box.centre.allFinite() && std::isfinite(o.box.yaw) && o.velocity.allFinite(),
                       "non-finite truth object " + std::to_string(o.id));
      }
    }
  } catch (const core::Error&) {
    // ConfigError naming the field: documented for every malformed scenario.
  }
  return 0;
}

}  // namespace ilg_fuzz

ILG_FUZZ_ENTRY(ilg_fuzz::scenarioParser)
