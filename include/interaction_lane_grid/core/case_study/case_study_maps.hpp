#pragma once

/// @file
/// Generator of the Lanelet2 maps of the paper's case studies (T-intersection, overtaking) plus a roundabout and an
/// urban crossing with vulnerable road users' lanes (crosswalk, walkways, cycle lane; issue 17).
///
/// All geometry is built in a local metric frame (x east, y north, metres) whose origin is georeferenced at
/// (kCaseStudyOriginLat, kCaseStudyOriginLon) in Compiègne. The maps follow the Lanelet2 OSM conventions: both bounds
/// of a lanelet run in its driving direction, adjacent same-direction lanelets share one way for their common bound,
/// and consecutive lanelets share the end/start nodes of their bounds (right-hand traffic).

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace interaction_lane_grid {
namespace core {

/// Latitude of the local frame origin written as `<geoReference>` (degrees, WGS84).
constexpr double kCaseStudyOriginLat = 49.4179;
/// Longitude of the local frame origin written as `<geoReference>` (degrees, WGS84).
constexpr double kCaseStudyOriginLon = 2.8261;
/// First node id; node, way and lanelet ids are disjoint ranges.
constexpr int64_t kCaseStudyFirstNodeId = 100000;
/// First way (line string) id.
constexpr int64_t kCaseStudyFirstWayId = 200000;
/// Nominal lane width everywhere in the case-study maps (metres).
constexpr double kCaseStudyLaneWidth = 3.5;

/// The case-study maps the generator knows.
enum class CaseStudy { TIntersection, Overtaking, Roundabout, UrbanCrossing };

/// Suggested ego start pose and goal for demos, in the map's local frame.
struct CaseStudyDemo {
  double x;                  ///< Start position east (metres).
  double y;                  ///< Start position north (metres).
  double yaw;                ///< Start heading, counter-clockwise from east (radians).
  int64_t start_lanelet_id;  ///< Lanelet containing the start pose.
  int64_t goal_lanelet_id;   ///< Lanelet the demo route should end on.
};

namespace case_study {

/// Lanelet ids of the T-intersection (paper fig. 4). Main road east-west on y in [-3.5, 3.5], stem from the south.
namespace t_intersection {
constexpr int64_t kApproach = 1001;            ///< Stem northbound approach, x in [1.75, 5.25], y -120 -> -40.
constexpr int64_t kRightTurnLaneEntry = 1002;  ///< Right-turn lane beside the left-turn taper, y -40 -> -25.
constexpr int64_t kLeftTurnTaper = 1003;       ///< Left-turn lane opening: shifts 3.5 m west, y -40 -> -25.
constexpr int64_t kRightTurnLane = 1004;       ///< Right-turn lane, x in [1.75, 5.25], y -25 -> -10 (ego lane).
constexpr int64_t kLeftTurnLane = 1005;        ///< Left-turn lane, x in [-1.75, 1.75], y -25 -> -10.
constexpr int64_t kStemExit = 1006;            ///< Stem southbound exit lane, x in [-5.25, -1.75], y -10 -> -120.
constexpr int64_t kEastboundWest = 1011;       ///< Eastbound, y in [-3.5, 0], x -150 -> -12.
constexpr int64_t kEastboundJunction = 1012;   ///< Eastbound through the junction, x -12 -> 12.
constexpr int64_t kEastboundEast = 1013;       ///< Eastbound, x 12 -> 150 (ego goal; merge target).
constexpr int64_t kWestboundEast = 1021;       ///< Westbound, y in [0, 3.5], x 150 -> 12.
constexpr int64_t kWestboundJunction = 1022;   ///< Westbound through the junction, x 12 -> -12.
constexpr int64_t kWestboundWest = 1023;       ///< Westbound, x -12 -> -150.
constexpr int64_t kRightTurnConnector = 1031;  ///< Stem right-turn lane -> kEastboundEast (merges with 1012).
constexpr int64_t kLeftTurnConnector = 1032;   ///< Stem left-turn lane -> kWestboundWest (crosses 1012, merges 1022).
constexpr int64_t kEastboundToStem = 1033;     ///< kEastboundWest -> kStemExit, right turn (diverges from 1012).
constexpr int64_t kWestboundToStem = 1034;     ///< kWestboundEast -> kStemExit, left turn (crosses 1012).
}  // namespace t_intersection

/// Lanelet ids of the overtaking road: 3 eastbound lanes, x -100 -> 400, 5 lanelets of 100 m per lane.
namespace overtaking {
constexpr int kSegmentCount = 5;          ///< Lanelets per lane.
constexpr double kSegmentLength = 100.0;  ///< Length of one lanelet (metres).
constexpr double kStartX = -100.0;        ///< x of the road start (metres); segment i spans kStartX + 100 i.
/// Right lane, y in [-5.25, -1.75], west to east.
constexpr std::array<int64_t, kSegmentCount> kRightLane = {2001, 2002, 2003, 2004, 2005};
/// Middle lane (ego lane), y in [-1.75, 1.75], west to east.
constexpr std::array<int64_t, kSegmentCount> kMiddleLane = {2011, 2012, 2013, 2014, 2015};
/// Left lane, y in [1.75, 5.25], west to east.
constexpr std::array<int64_t, kSegmentCount> kLeftLane = {2021, 2022, 2023, 2024, 2025};
}  // namespace overtaking

/// Lanelet ids of the two-lane counter-clockwise roundabout centred on (0, 0).
///
/// Arms are indexed East=0, North=1, West=2, South=3 (arm i points at angle i * pi/2). The ring is split at
/// angles arm_angle -/+ kSplitHalfAngle; ring segment 2i spans arm i (from its exit to its entry point), ring segment
/// 2i+1 runs from the entry of arm i to the exit of arm i+1.
namespace roundabout {
constexpr int kArmCount = 4;                        ///< East, north, west, south.
constexpr int kRingSegmentCount = 8;                ///< Ring lanelets per circulating lane.
constexpr double kInnerRadius = 13.0;               ///< Central island kerb (metres).
constexpr double kMiddleRadius = 16.5;              ///< Dashed line between the two circulating lanes (metres).
constexpr double kOuterRadius = 20.0;               ///< Outer kerb of the ring (metres).
constexpr double kArmStartRadius = 30.0;            ///< Distance from the centre where the arms meet the connectors.
constexpr double kArmLength = 100.0;                ///< Length of every arm lanelet (metres).
constexpr double kSplitHalfAngle = 0.523598775598;  ///< pi/6: ring split offset either side of an arm (radians).
/// Outer circulating lane, segment k from angle a_k to a_{k+1}, a = (-30, 30, 60, 120, 150, 210, 240, 300, 330) deg.
constexpr std::array<int64_t, kRingSegmentCount> kOuterRing = {3001, 3002, 3003, 3004, 3005, 3006, 3007, 3008};
/// Inner circulating lane, same split angles as kOuterRing (pairs share the dashed way).
constexpr std::array<int64_t, kRingSegmentCount> kInnerRing = {3011, 3012, 3013, 3014, 3015, 3016, 3017, 3018};
/// Arm entry lanes (towards the ring), r 130 -> 30, on the right of the arm centre line.
constexpr std::array<int64_t, kArmCount> kArmEntry = {3021, 3022, 3023, 3024};
/// Arm exit lanes (away from the ring), r 30 -> 130.
constexpr std::array<int64_t, kArmCount> kArmExit = {3031, 3032, 3033, 3034};
/// Entry connectors: arm entry lane -> kOuterRing[2i+1]; they merge with kOuterRing[2i].
constexpr std::array<int64_t, kArmCount> kEntryConnector = {3041, 3042, 3043, 3044};
/// Exit connectors: kOuterRing[2i-1] -> arm exit lane; they diverge from kOuterRing[2i].
constexpr std::array<int64_t, kArmCount> kExitConnector = {3051, 3052, 3053, 3054};
}  // namespace roundabout

/// Lanelet ids of the urban crossing (issue 17; scenarios depend on them: keep them stable). A street east-west,
/// eastbound y in [-3.5, 0], westbound y in [0, 3.5], x -100 -> 150; a one-way cycle lane (eastbound) along its south
/// side, y in [-5, -3.5]; a zebra crosswalk over street and cycle lane at x in [0, 4], y -5 -> 5.5, with a walkway
/// ramp at each end; a parking lay-by (a Lanelet2 parking area) on the south side just before the crosswalk,
/// x in [-22, -2], y in [-7.5, -5] (a parked van there hides the south ramp); a side street to the south at x in
/// [40, 47] into which the eastbound street turns right, across the cycle lane (the right hook). Right-hand traffic.
namespace urban_crossing {
constexpr int64_t kEastboundWest = 4001;            ///< Eastbound, x -100 -> 20; the crosswalk crosses it (ego start).
constexpr int64_t kEastboundBeforeJunction = 4002;  ///< Eastbound, x 20 -> 36.
constexpr int64_t kEastboundJunction = 4003;        ///< Eastbound straight past the side street, x 36 -> 51.
constexpr int64_t kEastboundEast = 4004;            ///< Eastbound, x 51 -> 150.
constexpr int64_t kWestboundEast = 4011;            ///< Westbound, x 150 -> 51.
constexpr int64_t kWestboundJunction = 4012;        ///< Westbound past the side street, x 51 -> 36.
constexpr int64_t kWestboundBeforeCrossing = 4013;  ///< Westbound, x 36 -> 20.
constexpr int64_t kWestboundWest = 4014;            ///< Westbound, x 20 -> -100; the crosswalk crosses it.
constexpr int64_t kRightTurn = 4021;                ///< kEastboundBeforeJunction -> kSideStreetSouthbound, across 4033.
constexpr int64_t kSideStreetSouthbound = 4022;     ///< Side street southbound, x in [40, 43.5], y -12 -> -80 (goal).
constexpr int64_t kSideStreetNorthbound = 4023;     ///< Side street northbound, x in [43.5, 47], y -80 -> -12.
constexpr int64_t kSideStreetRightTurn = 4024;      ///< kSideStreetNorthbound -> kEastboundEast, across 4033.
constexpr int64_t kCycleWest = 4031;                ///< Cycle lane (bicycle_lane, eastbound), x -100 -> 20.
constexpr int64_t kCycleBeforeJunction = 4032;      ///< Cycle lane, x 20 -> 36.
constexpr int64_t kCycleJunction = 4033;            ///< Cycle lane across the side street's mouth, x 36 -> 51.
constexpr int64_t kCycleEast = 4034;                ///< Cycle lane, x 51 -> 150.
/// Crosswalk (subtype crosswalk), x in [0, 4], y -5 -> 5.5 (over the cycle lane and both street lanes); walked
/// north as lane 4041, south as lane -4041.
constexpr int64_t kCrosswalk = 4041;
constexpr int64_t kWalkwaySouth = 4042;  ///< Walkway ramp onto the crosswalk from the south, x in [0, 4], y -9 -> -5.
constexpr int64_t kWalkwayNorth = 4043;  ///< Walkway ramp off the crosswalk to the north, x in [0, 4], y 5.5 -> 9.5.
constexpr int64_t kLayBy = 4051;         ///< Parking lay-by: a multipolygon area (subtype parking), not a lanelet.
}  // namespace urban_crossing

}  // namespace case_study

/// All case studies, in enum order.
std::vector<CaseStudy> allCaseStudies();

/// Short name of a case study ("t_intersection", "overtaking", "roundabout", "urban_crossing").
std::string caseStudyName(CaseStudy which);

/// File name the map is written to by writeCaseStudyMaps ("t_intersection.osm", ...).
std::string caseStudyFileName(CaseStudy which);

/// Builds the Lanelet2 OSM XML document of a case study. Deterministic: the same bytes on every call.
/// @throws core::InvalidArgument for an unknown enum value.
std::string caseStudyMapXml(CaseStudy which);

/// Suggested ego start pose and goal lanelet of a case study.
/// @throws core::InvalidArgument for an unknown enum value.
CaseStudyDemo caseStudyDemo(CaseStudy which);

/// Writes every case-study map as `directory/<caseStudyFileName>`, creating the directory (and its parents) if needed.
/// @throws core::Error naming the path when the directory cannot be created or a file cannot be written.
void writeCaseStudyMaps(const std::string& directory);

}  // namespace core
}  // namespace interaction_lane_grid
