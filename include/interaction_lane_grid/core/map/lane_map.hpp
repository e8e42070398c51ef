#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "interaction_lane_grid/core/common/geometry.hpp"

namespace interaction_lane_grid {
namespace core {

/// Lane identifier. A lane is one lanelet driven in one direction: the lanelet id for its own direction, the
/// negated id for a two-way (`one_way=no`) lanelet driven against the direction of its bounds.
using LaneId = int64_t;

/// Lanelet subtype, as tagged in the map.
enum class LaneSubtype : uint8_t {
  Road,
  Highway,
  PlayStreet,
  Exit,
  BusLane,
  BicycleLane,
  Crosswalk,
  Walkway,
  Stairs,
  SharedWalkway,  ///< Lanelet2 `shared_walkway`: pedestrians and bicycles
  Other
};

/// Road users, as a bit mask (Lane::participants): Lanelet2's participants `vehicle`, `pedestrian`, `bicycle`.
constexpr uint8_t kParticipantVehicle = 1;
constexpr uint8_t kParticipantPedestrian = 2;
constexpr uint8_t kParticipantBicycle = 4;
/// The vulnerable road users' bits of a mask.
constexpr uint8_t kParticipantsVru = kParticipantPedestrian | kParticipantBicycle;
/// "vehicle", "pedestrian", "bicycle", "pedestrian+bicycle", "" (none): the bits of a mask joined by '+'.
std::string participantsName(uint8_t participants);

/// How two overlapping lanes share space (section III-A: merging and crossing are interactions, diverging is not).
enum class ConflictType : uint8_t { Merging = 0, Diverging = 1, Crossing = 2 };

/// Which lane changes a boundary permits, relative to the lane that owns it (Lanelet2's vehicle rules).
enum class LaneChangeType : uint8_t { None, ToLeft, ToRight, Both };

/// Who has the right of way at a conflict, seen from the lane that owns it (regulatory elements of the map).
enum class ConflictPriority : uint8_t {
  Unknown = 0,     ///< no element decides
  ThisLane = 1,    ///< right_of_way element: this lane has the right of way, the other yields
  OtherLane = 2,   ///< right_of_way element: this lane yields to the other
  Equal = 3,       ///< all_way_stop: first come, first served
  Signalized = 4,  ///< traffic lights decide (their state is not in the map); see Conflict::priority
};

const char* toString(LaneSubtype s);
const char* toString(ConflictType t);
const char* toString(ConflictPriority p);

/// A lanelet's part in a regulatory element.
struct RegulatoryRole {
  enum class Kind : uint8_t { RightOfWay, Yield, AllWayStop, TrafficLight };
  int64_t element = 0;  ///< the regulatory element's id
  Kind kind = Kind::RightOfWay;
};

/// A lane boundary oriented in the lane's driving direction, with the tags that decide lane changes.
struct LaneBound {
  int64_t way_id = 0;
  bool inverted = false;                            ///< the way's node order runs against the lane's direction
  std::string type;                                 ///< e.g. line_thin, curbstone, virtual
  std::string subtype;                              ///< e.g. dashed, solid, dashed_solid
  std::string lane_change;                          ///< the way's `lane_change` tag ("yes"/"no"/"")
  std::string lane_change_left, lane_change_right;  ///< `lane_change:left` / `lane_change:right` tags
  Polyline line;                                    ///< 2D geometry in the lane's direction [m]
  std::vector<double> z;  ///< elevation of every vertex of `line` [m] (0 where the map has none)
};

/// One lane: geometry and attributes of a lanelet in one driving direction.
struct Lane {
  LaneId id = 0;
  int64_t lanelet_id = 0;
  bool reversed = false;  ///< driven against the bounds' direction (a two-way lanelet's second lane)
  LaneSubtype subtype = LaneSubtype::Road;
  std::string subtype_name;
  std::string location;  ///< urban / nonurban / ""
  bool vehicle = true;   ///< vehicles may drive it (the vehicle lane graph)
  /// Road users whose graph the lane is in (Participant bits). Vehicle lanes: kParticipantVehicle (cyclists that
  /// Lanelet2 lets ride on roads are road traffic here). A VRU lane (vehicle false): the pedestrian and/or bicycle
  /// bits Lanelet2's German rules give it in this direction (participant:* tags, else the subtype; a lane against
  /// the bounds only for the participants that may use it that way: pedestrians unless one_way says otherwise,
  /// bicycles only with one_way=no / one_way:bicycle=no). 0: nobody (an unknown subtype, a bus lane): no graph.
  uint8_t participants = kParticipantVehicle;
  bool one_way = true;
  LaneBound left, right;
  Polyline centerline;           ///< resampled at centerline_step [m]
  double centerline_step = 0.5;  ///< the step the centerline was resampled at by makeLane() [m]
  std::vector<double> width;     ///< lane width at every centerline vertex [m]
  Ring2 polygon;                 ///< right bound forward then left bound backward (counter-clockwise)
  Box2 bbox;
  /// Speed limit [m/s]: a speed_limit regulatory element, else the lanelet's speed_limit tag (km/h), else the
  /// default for its location and subtype. Unset only for lanes made in code.
  std::optional<double> speed_limit_mps;
  std::string speed_limit_source;
  std::vector<RegulatoryRole>
      regulatory;  ///< right_of_way / yield / all_way_stop / traffic_light parts  ///< "regulatory_element ID",
                   ///< "lanelet tag speed_limit", "default for urban road"

  double length() const { return centerline.length(); }
  /// The two bound points paired with centerline station s [m] (same normalised arc length on each bound).
  std::pair<Point2, Point2> boundsAt(double s) const;
  /// Polygon of the lane between stations s0 < s1 [m], bounded by the real bounds: consecutive slices tile the lane.
  Ring2 slicePolygon(double s0, double s1) const;

  // Normalised bound parameter t in [0,1] at every centerline vertex (built with the centerline).
  std::vector<double> t_at_vertex;

  /// A vulnerable road users' lane: not a vehicle lane, and pedestrians or bicycles may use it.
  bool vru() const { return !vehicle && (participants & kParticipantsVru) != 0; }
};

/// A same-direction neighbour sharing a bound.
struct Neighbour {
  LaneId id = 0;
  bool lane_change_allowed = false;  ///< from this lane into the neighbour
};

/// Overlap of two lanes' polygons. Between vehicle lanes it is stored on both lanes. A VRU lane's conflict with a
/// vehicle lane (a crosswalk over a road lane, a cycle lane the road crosses or merges with) is stored on the VRU
/// lane only (other = the vehicle lane; s_* = the overlap's station interval on the VRU lane, other_s_* on the
/// vehicle lane), so that the vehicle lanes' relations are those of the vehicle graph alone;
/// LaneMap::vruConflicts(vehicle lane) finds them from the vehicle side. Type: Merging / Diverging when the two lanes
/// share a successor / predecessor through their bounds' ends (whoever may use them), else Crossing.
struct Conflict {
  LaneId other = 0;
  ConflictType type = ConflictType::Crossing;
  double area = 0.0;                              ///< overlap area [m^2]
  double s_begin = 0.0, s_end = 0.0;              ///< station range of the overlap on this lane [m]
  double other_s_begin = 0.0, other_s_end = 0.0;  ///< the same on the other lane [m]
  /// From the regulatory elements of the two lanes, or carried to them from their approach lanes (see
  /// LaneGraphOptions::priority_carry_distance). Traffic lights go before signs: Signalized when both lanes are
  /// controlled by lights (then signalized is true too).
  ConflictPriority priority = ConflictPriority::Unknown;
  bool signalized = false;  ///< both lanes are controlled by traffic lights (priority follows the signal)
  /// The priority comes from an element of an approach lane carried along its successors, not from an element
  /// naming this lane or the other one.
  bool priority_carried = false;
};

struct LaneRelations {
  std::vector<LaneId> successors;
  std::vector<LaneId> predecessors;
  std::optional<Neighbour> left, right;  ///< same-direction neighbours (Lanelet2's left/right and adjacent*)
  /// Opposite-direction neighbour beyond the left bound (the two lanes share that way, driven the other way);
  /// lane_change_allowed: the bound lets this lane cross into it (overtaking against traffic).
  std::optional<Neighbour> oncoming_left;
  /// The same two-way lanelet driven the other way (same space, opposite direction): id -this.
  std::optional<LaneId> reverse;
  std::vector<Conflict> conflicts;
};

/// Where the map loader found a problem. Warnings keep the element; errors skip it.
struct LoadIssue {
  enum class Severity : uint8_t { Warning, Error };
  Severity severity = Severity::Warning;
  std::string element;  ///< "node", "way", "lanelet", "relation", "regulatory_element", "map"
  int64_t id = 0;
  std::string message;
};

/// Geographic origin of the local metric frame [deg].
struct GeoOrigin {
  double lat = 0.0;
  double lon = 0.0;
};

enum class Projection : uint8_t { Auto, LatLon, LocalXY };

/// Metric frame lat/lon are projected into: a local tangent plane (east-north) at the origin, UTM (absolute
/// easting/northing of the zone, from utm_zone or the origin), or MGRS (UTM relative to the south-west corner of the
/// origin's 100 km grid square: Autoware's map frame).
enum class MapFrame : uint8_t { LocalTangent, Utm, Mgrs };
const char* toString(MapFrame f);

/// What loading a map did.
struct LoadReport {
  std::string source;
  GeoOrigin origin;
  std::string origin_source;  ///< "parameter", "map geoReference", "first node (rounded)", "none (local_x/local_y)"
  Projection projection_used = Projection::LatLon;
  bool origin_fallback = false;  ///< the origin is the rounded first node (no parameter, no geoReference)
  MapFrame frame = MapFrame::LocalTangent;
  std::string frame_name;  ///< e.g. "local tangent plane", "UTM 32N", "MGRS 32UMV" (lat/lon maps)
  std::size_t lanelets_total = 0;
  std::size_t lanelets_loaded = 0;
  std::vector<int64_t> lanelets_skipped;
  std::vector<LoadIssue> issues;

  std::size_t count(LoadIssue::Severity s) const;
};

/// Lane-graph construction parameters.
struct LaneGraphOptions {
  double connect_tolerance = 0.25;  ///< bound end/start points closer than this connect lanes [m]
  double conflict_min_area = 0.5;   ///< overlaps smaller than this are slivers of touching lanes, not conflicts [m^2]
  /// Overlapping lanes farther apart in height than this everywhere in the overlap (an overpass) do not conflict [m].
  double conflict_max_height_difference = 3.0;
  /// Right of way carried along: a lane no right_of_way / all_way_stop / traffic_light element names inherits the
  /// roles of its predecessor when that predecessor (or the lane it inherited from) is named and the named lane's
  /// end is at most this far upstream of the lane's start [m] (the junction's extent; 0 = off). A lane with
  /// several predecessors whose roles disagree inherits nothing.
  double priority_carry_distance = 40.0;
};

struct GraphScratch;  // GEOS state shared by the vehicle and VRU graph passes (lane_map.cpp)

/// The HD map's lanes and their graph (successors, neighbours, conflicts), built once per map.
class LaneMap {
 public:
  LaneMap() = default;
  /// Builds the graph. Lane ids must be unique. @throws InvalidArgument on a duplicate id.
  LaneMap(std::vector<Lane> lanes, LoadReport report, const LaneGraphOptions& options = {});
  /// Restores a map whose graph was built elsewhere (e.g. received as a LaneMap message): relations[i] belongs
  /// to lanes[i]. @throws InvalidArgument on a duplicate id or a size mismatch.
  LaneMap(std::vector<Lane> lanes, std::vector<LaneRelations> relations, LoadReport report);

  const std::vector<Lane>& lanes() const { return lanes_; }
  std::size_t size() const { return lanes_.size(); }
  bool empty() const { return lanes_.empty(); }
  /// nullptr when the id is unknown.
  const Lane* find(LaneId id) const;
  /// @throws InvalidArgument when the id is unknown.
  const Lane& lane(LaneId id) const;
  /// @throws InvalidArgument when the id is unknown.
  const LaneRelations& relations(LaneId id) const;
  const LoadReport& report() const { return report_; }
  LoadReport& mutableReport() { return report_; }

  /// Can a vehicle change from `from` into its neighbour `to` (same direction, shared bound, bound permits it)?
  bool laneChangeAllowed(LaneId from, LaneId to) const;

  /// A VRU lane's conflict with a vehicle lane, seen from the vehicle lane.
  struct VruConflictRef {
    LaneId vru_lane = 0;       ///< the VRU lane
    std::size_t conflict = 0;  ///< index into relations(vru_lane).conflicts (whose `other` is the vehicle lane)
  };
  /// The VRU lanes' conflicts with vehicle lane `vehicle_lane`, by VRU lane id (empty for an unknown id).
  const std::vector<VruConflictRef>& vruConflicts(LaneId vehicle_lane) const;

  /// Vehicle lanes whose polygon contains p.
  std::vector<LaneId> lanesContaining(const Point2& p) const;

  /// Result of matching a pose to a lane.
  struct Match {
    LaneId lane = 0;
    double s = 0.0;              ///< station of the pose on the lane's centerline [m]
    double lateral = 0.0;        ///< signed offset from the centerline, left positive [m]
    double heading_error = 0.0;  ///< pose yaw minus lane heading [rad]
  };
  /// The vehicle lane containing p whose direction agrees with yaw within max_heading_error [rad] (best heading
  /// agreement first, then smallest lateral offset). std::nullopt when the pose is on no lane.
  std::optional<Match> matchPose(const Point2& p, double yaw, double max_heading_error = M_PI / 3) const;

 private:
  void buildGraph(const LaneGraphOptions& options, GraphScratch& scratch);
  /// Every lane's regulatory roles after carrying them to unnamed successors (LaneGraphOptions).
  std::vector<std::vector<RegulatoryRole>> carriedRoles(double carry_distance) const;
  /// The VRU lanes' graph: successors among VRU lanes sharing a participant, reverse lanes, conflicts with vehicle
  /// lanes. Leaves every vehicle lane's relations untouched.
  void buildVruGraph(const LaneGraphOptions& options, GraphScratch& scratch);
  void indexVruConflicts();
  std::unordered_map<LaneId, std::vector<VruConflictRef>> vru_by_vehicle_;
  std::vector<Lane> lanes_;
  std::vector<LaneRelations> relations_;
  std::unordered_map<LaneId, std::size_t> index_;
  LoadReport report_;
};

/// Map loading options.
struct LaneMapOptions {
  std::optional<GeoOrigin> origin;           ///< else the map's geoReference, else its first node rounded to 0.01 deg
  Projection projection = Projection::Auto;  ///< Auto: lat/lon unless missing or zero, then local_x/local_y
  MapFrame frame = MapFrame::LocalTangent;   ///< frame for lat/lon maps
  int utm_zone = 0;                          ///< UTM/MGRS zone 1..60; 0: the origin's standard zone
  double centerline_step = 0.5;              ///< centerline resampling step [m]
  /// Nodes farther than this from the map's median position are reported and skipped (a mistyped coordinate) [m].
  double max_node_distance = 200e3;
  /// Consecutive nodes of a way farther apart than this make the way unusable, reported with both node ids, and so
  /// is every lanelet using it [m]: one node mistyped by a digit stays within max_node_distance yet makes a lanelet
  /// a hundred kilometres long (the shared maps' longest step between two nodes is 217 m).
  double max_way_segment = 1000.0;
  /// Map files larger than this are refused (and devices are not read past it) [bytes].
  std::size_t max_file_bytes = std::size_t{512} << 20;
  LaneGraphOptions graph;
  /// Called while loading (e.g. a terminal progress line): stage ("read", "parse", "lanelets", "graph"), work done
  /// and total in that stage's unit (bytes, lanelets; graph: 0 then 1). Empty: quiet.
  std::function<void(const char* stage, std::size_t done, std::size_t total)> progress;
};

/// Loads a Lanelet2 OSM map. Bad elements are skipped and listed in the report.
/// @throws MapLoadError if the file is missing, unreadable, not XML, or has no usable coordinates.
LaneMap loadLaneMap(const std::string& path, const LaneMapOptions& options = {});
/// Same from an XML string (source names it in messages).
LaneMap loadLaneMapFromString(const std::string& xml, const LaneMapOptions& options = {},
                              const std::string& source = "<string>");

/// Builds a lane from two bounds given in its driving direction (for maps made in code and for the loader).
/// @throws InvalidArgument when a bound has < 2 points or the lane is degenerate.
Lane makeLane(LaneId id, LaneBound left, LaneBound right, double centerline_step = 0.5);

/// Lanelet2's lane-change permission of a bound, seen from the lane that owns it.
LaneChangeType laneChangeType(const LaneBound& bound);

}  // namespace core
}  // namespace interaction_lane_grid
