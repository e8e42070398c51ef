#include "interaction_lane_grid/core/sim/scenario.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <set>
#include <sstream>
#include <utility>

#include "interaction_lane_grid/core/case_study/map_source.hpp"
#include "interaction_lane_grid/core/common/errors.hpp"

namespace interaction_lane_grid {
namespace core {

namespace {

constexpr double kDegToRad = 3.14159265358979323846 / 180.0;
// The documented range of every number (scenarios/README.md): beyond them a scenario is a typo, and the simulator
// would write gigabytes or compute indices that overflow.
constexpr double kMinTfRateHz = 50.0, kMaxTfRateHz = 1000.0;
constexpr double kMaxDurationS = 600.0;
constexpr double kMaxStartStampS = 4.0e9;  // ros::Time holds uint32 seconds (2106)
constexpr double kMinRotationRateHz = 1.0, kMaxRotationRateHz = 20.0;
constexpr double kMaxSensorRangeM = 1000.0, kMaxRangeNoiseM = 10.0;
constexpr double kMaxMountOffsetM = 20.0;
constexpr double kMaxCoordinateM = 1e7;  // positions, as core::kMaxCoordinateM
constexpr double kMaxStationM = 1e6, kMaxLateralOffsetM = 50.0, kMaxLaneChangeLengthM = 1000.0;
constexpr double kMaxSpeedMps = 100.0, kMaxDecelerationMps2 = 20.0, kMaxStartTimeS = kMaxDurationS;
constexpr double kMaxSizeM = 1000.0, kMaxHeightM = 1e4;  // object sizes; heights (z) either way
constexpr double kMaxAngleDeg = 360.0, kMaxSlope = 1.0, kMaxKerbM = 2.0, kMaxRoadWidthM = 100.0;
constexpr std::size_t kMaxPoints = 10000;
constexpr std::int32_t kFirstStaticObstacleId = 1001;

std::string formatNumber(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

/// A YAML node with its field path, so every error names where it happened.
class Field {
 public:
  Field(YAML::Node node, std::string path, const std::string* source)
      : node_(std::move(node)), path_(std::move(path)), source_(source) {}

  const std::string& path() const { return path_; }
  bool defined() const { return node_.IsDefined() && !node_.IsNull(); }

  [[noreturn]] void fail(const std::string& message) const {
    throw ConfigError(*source_ + ": " + (path_.empty() ? std::string("(top level)") : path_) + ": " + message);
  }

  bool has(const char* key) const { return node_.IsMap() && node_[key].IsDefined() && !node_[key].IsNull(); }

  Field child(const char* key) const {
    return Field(node_.IsMap() ? node_[key] : YAML::Node(), path_.empty() ? key : path_ + "." + key, source_);
  }
  /// A child that must be present.
  Field required(const char* key) const {
    Field f = child(key);
    if (!f.defined()) fail(std::string("missing required field '") + key + "'");
    return f;
  }
  Field item(std::size_t i) const { return Field(node_[i], path_ + "[" + std::to_string(i) + "]", source_); }

  void requireMap() const {
    if (!node_.IsMap()) fail("expected a mapping (key: value pairs)");
  }
  std::size_t sequenceSize() const {
    if (!node_.IsSequence()) fail("expected a list");
    return node_.size();
  }

  /// Unknown keys are errors: a misspelt optional field would otherwise be silently ignored.
  void allowOnly(std::initializer_list<const char*> keys) const {
    requireMap();
    for (const auto& kv : node_) {
      // A key may be any YAML node (`? [a, b]`, `{{}}`): only a scalar names a field.
      if (!kv.first.IsScalar()) fail("a field name must be a plain word, not a list or a mapping");
      const std::string key = kv.first.Scalar();
      if (std::none_of(keys.begin(), keys.end(), [&](const char* k) { return key == k; })) {
        std::string list;
        for (const char* k : keys) list += std::string(list.empty() ? "" : ", ") + k;
        const Field unknown(kv.second, path_.empty() ? key : path_ + "." + key, source_);
        unknown.fail("unknown field (allowed: " + list + ")");
      }
    }
  }

  double number() const {
    if (!node_.IsScalar()) fail("expected a number");
    double v = 0.0;
    try {
      v = node_.as<double>();
    } catch (const YAML::Exception&) {
      fail("expected a number, got '" + node_.Scalar() + "'");
    }
    if (!std::isfinite(v)) fail("must be finite");
    return v;
  }
  double number(double fallback) const { return defined() ? number() : fallback; }

  /// A number in [lo, hi] (its documented range).
  double inRange(double lo, double hi) const {
    const double v = number();
    if (!(v >= lo && v <= hi)) {
      fail("must be in [" + formatNumber(lo) + ", " + formatNumber(hi) + "] (got " + formatNumber(v) + ")");
    }
    return v;
  }
  double inRange(double lo, double hi, double fallback) const { return defined() ? inRange(lo, hi) : fallback; }
  /// A number in (0, hi].
  double positiveUpTo(double hi) const {
    const double v = positive();
    if (v > hi) fail("must be <= " + formatNumber(hi) + " (got " + formatNumber(v) + ")");
    return v;
  }
  double positiveUpTo(double hi, double fallback) const { return defined() ? positiveUpTo(hi) : fallback; }

  double nonNegative(double fallback) const {
    const double v = number(fallback);
    if (v < 0.0) fail("must be >= 0 (got " + formatNumber(v) + ")");
    return v;
  }
  double positive() const {
    const double v = number();
    if (v <= 0.0) fail("must be > 0 (got " + formatNumber(v) + ")");
    return v;
  }
  double positive(double fallback) const { return defined() ? positive() : fallback; }

  std::int64_t integer() const {
    if (!node_.IsScalar()) fail("expected an integer");
    const std::string& s = node_.Scalar();
    std::size_t i = (!s.empty() && (s[0] == '-' || s[0] == '+')) ? 1 : 0;
    if (i == s.size() || !std::all_of(s.begin() + static_cast<std::ptrdiff_t>(i), s.end(),
                                      [](unsigned char c) { return std::isdigit(c) != 0; })) {
      fail("expected an integer, got '" + s + "'");
    }
    try {
      return std::stoll(s);
    } catch (const std::exception&) {
      fail("integer out of range: '" + s + "'");
    }
  }

  std::uint64_t unsignedInteger() const {
    if (!node_.IsScalar()) fail("expected a non-negative integer");
    const std::string& s = node_.Scalar();
    if (s.empty() || !std::all_of(s.begin(), s.end(), [](unsigned char c) { return std::isdigit(c) != 0; })) {
      fail("expected a non-negative integer, got '" + s + "'");
    }
    try {
      return std::stoull(s);
    } catch (const std::exception&) {
      fail("integer out of range: '" + s + "'");
    }
  }

  std::string string() const {
    if (!node_.IsScalar()) fail("expected a string");
    return node_.Scalar();
  }
  std::string string(const std::string& fallback) const { return defined() ? string() : fallback; }

  Eigen::Vector2d point() const {
    if (!node_.IsSequence() || node_.size() != 2) fail("expected a point [x, y]");
    return Eigen::Vector2d(item(0).inRange(-kMaxCoordinateM, kMaxCoordinateM),
                           item(1).inRange(-kMaxCoordinateM, kMaxCoordinateM));
  }

  std::vector<Eigen::Vector2d> points() const {
    std::vector<Eigen::Vector2d> out;
    const std::size_t n = sequenceSize();
    if (n > kMaxPoints) fail("more than " + std::to_string(kMaxPoints) + " points");
    for (std::size_t i = 0; i < n; ++i) out.push_back(item(i).point());
    return out;
  }

  std::vector<LaneId> laneIds() const {
    std::vector<LaneId> out;
    const std::size_t n = sequenceSize();
    for (std::size_t i = 0; i < n; ++i) out.push_back(item(i).integer());
    return out;
  }

 private:
  YAML::Node node_;
  std::string path_;
  const std::string* source_;
};

SpeedProfile parseSpeed(const Field& f) {
  f.requireMap();
  const std::string profile = f.required("profile").string();
  SpeedProfile sp;
  if (profile == "stopped") {
    f.allowOnly({"profile"});
    sp = SpeedProfile::stopped();
  } else if (profile == "constant") {
    f.allowOnly({"profile", "v"});
    sp = SpeedProfile::constant(f.required("v").inRange(0.0, kMaxSpeedMps));
  } else if (profile == "braking") {
    f.allowOnly({"profile", "v0", "deceleration", "start_time"});
    sp = SpeedProfile::braking(f.required("v0").inRange(0.0, kMaxSpeedMps),
                               f.required("deceleration").positiveUpTo(kMaxDecelerationMps2),
                               f.child("start_time").inRange(0.0, kMaxStartTimeS, 0.0));
  } else if (profile == "accelerating") {
    f.allowOnly({"profile", "v0", "acceleration", "start_time", "v_max"});
    sp = SpeedProfile::accelerating(
        f.child("v0").inRange(0.0, kMaxSpeedMps, 0.0), f.required("acceleration").positiveUpTo(kMaxDecelerationMps2),
        f.child("start_time").inRange(0.0, kMaxStartTimeS, 0.0), f.required("v_max").inRange(0.0, kMaxSpeedMps));
  } else {
    f.child("profile").fail("unknown speed profile '" + profile +
                            "' (allowed: stopped, constant, braking, accelerating)");
  }
  sp.validate(f.path());
  return sp;
}

ObjectClass parseClass(const Field& f) {
  const std::string s = f.string();
  if (s == "car") return ObjectClass::Car;
  if (s == "truck") return ObjectClass::Truck;
  if (s == "two_wheeler") return ObjectClass::TwoWheeler;
  if (s == "pedestrian") return ObjectClass::Pedestrian;
  f.fail("unknown road-user type '" + s + "' (allowed: car, truck, two_wheeler, pedestrian, cyclist)");
}

/// Fills length/width/height from an optional `size: {length, width, height}` over @p defaults.
void parseSize(const Field& f, const Eigen::Vector3d& defaults, double* length, double* width, double* height) {
  *length = defaults.x();
  *width = defaults.y();
  *height = defaults.z();
  if (!f.defined()) return;
  f.allowOnly({"length", "width", "height"});
  *length = f.child("length").positiveUpTo(kMaxSizeM, *length);
  *width = f.child("width").positiveUpTo(kMaxSizeM, *width);
  *height = f.child("height").positiveUpTo(kMaxSizeM, *height);
}

std::int32_t parseId(const Field& f, std::int32_t fallback) {
  if (!f.defined()) return fallback;
  const std::int64_t id = f.integer();
  if (id <= 0 || id > 2147483647LL) f.fail("object id must be in [1, 2^31 - 1] (got " + std::to_string(id) + ")");
  return static_cast<std::int32_t>(id);
}

EgoSpec parseEgo(const Field& f) {
  f.allowOnly({"route", "start_station", "lateral_offset", "lane_change_length", "speed"});
  EgoSpec ego;
  ego.route = f.required("route").laneIds();
  if (ego.route.empty()) f.child("route").fail("the route needs at least one lane");
  ego.start_station_m = f.child("start_station").inRange(-kMaxStationM, kMaxStationM, 0.0);
  ego.lateral_offset_m = f.child("lateral_offset").inRange(-kMaxLateralOffsetM, kMaxLateralOffsetM, 0.0);
  ego.lane_change_length_m =
      f.child("lane_change_length").positiveUpTo(kMaxLaneChangeLengthM, ego.lane_change_length_m);
  ego.speed = parseSpeed(f.required("speed"));
  return ego;
}

/// Default envelope of a cyclist (bicycle and rider) [m]: a city bicycle is 1.7-1.9 m long, its bar 0.6 m wide.
const Eigen::Vector3d kCyclistSize(1.8, 0.6, 1.8);

ActorSpec parseActor(const Field& f, std::size_t index) {
  f.allowOnly({"id", "type", "shape", "lanes", "waypoints", "reverse", "start_station", "lateral_offset",
               "lane_change_length", "size", "speed", "start_delay", "stops"});
  ActorSpec a;
  a.id = parseId(f.child("id"), static_cast<std::int32_t>(index + 1));
  Eigen::Vector3d size_default;
  if (f.required("type").string() == "cyclist") {
    a.cls = ObjectClass::TwoWheeler;
    a.shape = RoadUserShape::kCyclist;
    size_default = kCyclistSize;
  } else {
    a.cls = parseClass(f.child("type"));
    a.shape = a.cls == ObjectClass::Pedestrian ? RoadUserShape::kPedestrian : RoadUserShape::kBox;
    size_default = defaultSize(a.cls);
  }
  if (f.has("shape")) {
    const std::string shape = f.child("shape").string();
    if (shape == "box") {
      a.shape = RoadUserShape::kBox;
    } else if (shape == "person") {
      a.shape = RoadUserShape::kPedestrian;
    } else if (shape == "bicycle") {
      a.shape = RoadUserShape::kCyclist;
    } else {
      f.child("shape").fail("unknown shape '" + shape + "' (allowed: box, person, bicycle)");
    }
  }
  if (!f.has("waypoints")) f.required("lanes");  // the usual case: lanes are required
  if (f.has("lanes") && f.has("waypoints")) f.child("waypoints").fail("give either 'lanes' or 'waypoints', not both");
  if (f.has("lanes")) {
    a.lanes = f.child("lanes").laneIds();
    if (a.lanes.empty()) f.child("lanes").fail("needs at least one lane");
  } else {
    a.waypoints = f.child("waypoints").points();
    double length = 0.0;
    for (std::size_t i = 1; i < a.waypoints.size(); ++i) length += (a.waypoints[i] - a.waypoints[i - 1]).norm();
    if (a.waypoints.size() < 2 || length < 1e-3) f.child("waypoints").fail("needs at least two distinct points");
  }
  if (f.has("reverse")) {
    const Field r = f.child("reverse");
    const std::string v = r.string();
    if (v != "true" && v != "false") r.fail("expected true or false, got '" + v + "'");
    a.reverse = v == "true";
    if (a.reverse && a.lanes.size() != 1) r.fail("reverse needs exactly one lane in 'lanes'");
  }
  a.start_station_m = f.child("start_station").inRange(-kMaxStationM, kMaxStationM, 0.0);
  a.lateral_offset_m = f.child("lateral_offset").inRange(-kMaxLateralOffsetM, kMaxLateralOffsetM, 0.0);
  a.lane_change_length_m = f.child("lane_change_length").positiveUpTo(kMaxLaneChangeLengthM, a.lane_change_length_m);
  parseSize(f.child("size"), size_default, &a.length_m, &a.width_m, &a.height_m);
  a.speed = parseSpeed(f.required("speed"));
  a.start_delay_s = f.child("start_delay").inRange(0.0, kMaxStartTimeS, 0.0);
  if (f.has("stops")) {
    const Field stops = f.child("stops");
    const std::size_t n = stops.sequenceSize();
    double last = a.start_station_m;
    for (std::size_t i = 0; i < n; ++i) {
      const Field st = stops.item(i);
      st.allowOnly({"station", "wait"});
      ActorStop stop;
      stop.station_m = st.required("station").inRange(-kMaxStationM, kMaxStationM);
      stop.wait_s = st.required("wait").positiveUpTo(kMaxDurationS);
      if (!(stop.station_m > last)) {
        st.child("station").fail("must be after the start station and the previous stop (got " +
                                 formatNumber(stop.station_m) + " m, after " + formatNumber(last) + " m)");
      }
      last = stop.station_m;
      a.stops.push_back(stop);
    }
  }
  return a;
}

void parseBoxPlacement(const Field& f, StaticObstacleSpec* o) {
  if (f.has("lane")) {
    if (f.has("position")) f.child("position").fail("give either 'position' or 'lane' + 'station', not both");
    o->lane = f.child("lane").integer();
    o->station_m = f.required("station").inRange(-kMaxStationM, kMaxStationM);
    o->lateral_offset_m = f.child("lateral_offset").inRange(-kMaxLateralOffsetM, kMaxLateralOffsetM, 0.0);
  } else {
    if (f.has("station") || f.has("lateral_offset")) {
      f.child(f.has("station") ? "station" : "lateral_offset").fail("only with 'lane'");
    }
    o->position = f.required("position").point();
  }
  o->yaw_rad = f.child("yaw_deg").inRange(-kMaxAngleDeg, kMaxAngleDeg, 0.0) * kDegToRad;
}

StaticObstacleSpec parseStatic(const Field& f, std::size_t index) {
  f.requireMap();
  StaticObstacleSpec o;
  o.id = parseId(f.child("id"), kFirstStaticObstacleId + static_cast<std::int32_t>(index));
  const std::string type = f.required("type").string();
  if (type == "parked_car") {
    f.allowOnly({"type", "id", "position", "lane", "station", "lateral_offset", "yaw_deg", "size", "z_bottom"});
    o.type = StaticObstacleSpec::Type::kParkedCar;
    parseBoxPlacement(f, &o);
    parseSize(f.child("size"), defaultSize(ObjectClass::Car), &o.length_m, &o.width_m, &o.height_m);
  } else if (type == "box") {
    f.allowOnly({"type", "id", "position", "lane", "station", "lateral_offset", "yaw_deg", "size", "z_bottom"});
    o.type = StaticObstacleSpec::Type::kBox;
    parseBoxPlacement(f, &o);
    const Field size = f.required("size");
    size.allowOnly({"length", "width", "height"});
    o.length_m = size.required("length").positiveUpTo(kMaxSizeM);
    o.width_m = size.required("width").positiveUpTo(kMaxSizeM);
    o.height_m = size.required("height").positiveUpTo(kMaxSizeM);
  } else if (type == "wall") {
    f.allowOnly({"type", "id", "from", "to", "thickness", "height", "z_bottom"});
    o.type = StaticObstacleSpec::Type::kWall;
    o.from = f.required("from").point();
    o.to = f.required("to").point();
    if ((o.to - o.from).norm() < 1e-6) f.child("to").fail("a wall needs two distinct end points");
    o.thickness_m = f.child("thickness").positiveUpTo(kMaxSizeM, o.thickness_m);
    o.height_m = f.required("height").positiveUpTo(kMaxSizeM);
  } else if (type == "polygon") {
    f.allowOnly({"type", "id", "points", "height", "z_bottom"});
    o.type = StaticObstacleSpec::Type::kPolygon;
    o.points = f.required("points").points();
    if (o.points.size() < 3) f.child("points").fail("a polygon needs at least 3 points");
    if (std::abs(signedArea(o.points)) < 1e-6) f.child("points").fail("the polygon has no area");
    o.height_m = f.required("height").positiveUpTo(kMaxSizeM);
  } else {
    f.child("type").fail("unknown static obstacle type '" + type + "' (allowed: parked_car, box, wall, polygon)");
  }
  if (f.has("z_bottom")) o.z_bottom_m = f.child("z_bottom").inRange(-kMaxHeightM, kMaxHeightM);
  return o;
}

RoadProfile parseRoad(const Field& f) {
  f.allowOnly({"centre_line", "half_width", "cross_slope", "kerb_height"});
  RoadProfile road;
  road.centre_line = f.required("centre_line").points();
  road.half_width_m = f.child("half_width").positiveUpTo(kMaxRoadWidthM, road.half_width_m);
  road.cross_slope = f.child("cross_slope").inRange(-kMaxSlope, kMaxSlope, road.cross_slope);
  road.kerb_height_m = f.child("kerb_height").inRange(-kMaxKerbM, kMaxKerbM, road.kerb_height_m);
  try {
    GroundModel().addRoad(road);  // same checks as the simulator will apply, reported with the field
  } catch (const InvalidArgument& e) {
    f.fail(e.what());
  }
  return road;
}

GroundSpec parseGround(const Field& f) {
  GroundSpec g;
  if (!f.defined()) return g;
  f.requireMap();
  const std::string type = f.child("type").string("flat");
  if (type == "flat") {
    f.allowOnly({"type", "z", "road_profile", "roads"});
    g.type = GroundSpec::Type::kFlat;
  } else if (type == "slope") {
    f.allowOnly({"type", "z", "grade", "uphill_heading_deg", "origin", "road_profile", "roads"});
    g.type = GroundSpec::Type::kSlope;
    g.grade = f.required("grade").number();
    if (std::abs(g.grade) > kMaxSlope) f.child("grade").fail("a grade above 100 % is not a road");
    g.uphill_heading_rad = f.child("uphill_heading_deg").inRange(-kMaxAngleDeg, kMaxAngleDeg, 0.0) * kDegToRad;
    if (f.has("origin")) g.origin = f.child("origin").point();
  } else {
    f.child("type").fail("unknown ground type '" + type + "' (allowed: flat, slope)");
  }
  g.z_m = f.child("z").inRange(-kMaxHeightM, kMaxHeightM, 0.0);
  if (f.has("road_profile")) {
    const Field rp = f.child("road_profile");
    rp.allowOnly({"cross_slope", "kerb_height", "extra_width", "lanes"});
    GroundSpec::LaneRoadProfile p;
    p.cross_slope = rp.child("cross_slope").inRange(-kMaxSlope, kMaxSlope, p.cross_slope);
    p.kerb_height_m = rp.child("kerb_height").inRange(-kMaxKerbM, kMaxKerbM, p.kerb_height_m);
    p.extra_width_m = rp.child("extra_width").inRange(0.0, kMaxRoadWidthM, p.extra_width_m);
    if (rp.has("lanes")) p.lanes = rp.child("lanes").laneIds();
    g.road_profile = p;
  }
  if (f.has("roads")) {
    const Field roads = f.child("roads");
    const std::size_t n = roads.sequenceSize();
    for (std::size_t i = 0; i < n; ++i) g.roads.push_back(parseRoad(roads.item(i)));
  }
  return g;
}

SensorSpec parseSensor(const Field& f) {
  SensorSpec s;
  if (!f.defined()) return s;
  f.allowOnly(
      {"model", "range_noise_sigma", "dropout_probability", "min_range", "max_range", "rotation_rate", "mount"});
  s.model = f.child("model").string(s.model);
  if (s.model == "vlp32c") {
    s.spec = LidarSpec::vlp32c();
  } else if (s.model == "vlp16") {
    s.spec = LidarSpec::vlp16();
  } else if (s.model == "hdl64e") {
    s.spec = LidarSpec::hdl64e();
  } else {
    f.child("model").fail("unknown sensor model '" + s.model + "' (allowed: vlp32c, vlp16, hdl64e)");
  }
  s.spec.range_noise_sigma_m = f.child("range_noise_sigma").inRange(0.0, kMaxRangeNoiseM, s.spec.range_noise_sigma_m);
  const Field dropout = f.child("dropout_probability");
  s.spec.dropout_probability = dropout.nonNegative(s.spec.dropout_probability);
  if (s.spec.dropout_probability > 1.0) dropout.fail("must be in [0, 1]");
  s.spec.min_range_m = f.child("min_range").inRange(0.0, kMaxSensorRangeM, s.spec.min_range_m);
  s.spec.max_range_m = f.child("max_range").positiveUpTo(kMaxSensorRangeM, s.spec.max_range_m);
  s.spec.rotation_rate_hz =
      f.child("rotation_rate").inRange(kMinRotationRateHz, kMaxRotationRateHz, s.spec.rotation_rate_hz);
  try {
    s.spec.validate();
  } catch (const InvalidArgument& e) {
    f.fail(e.what());
  }
  const Field m = f.child("mount");
  if (m.defined()) {
    m.allowOnly({"x", "y", "z", "roll_deg", "pitch_deg", "yaw_deg"});
    s.mount.x_m = m.child("x").inRange(-kMaxMountOffsetM, kMaxMountOffsetM, s.mount.x_m);
    s.mount.y_m = m.child("y").inRange(-kMaxMountOffsetM, kMaxMountOffsetM, s.mount.y_m);
    s.mount.z_m = m.child("z").inRange(-kMaxMountOffsetM, kMaxMountOffsetM, s.mount.z_m);
    s.mount.roll_rad = m.child("roll_deg").inRange(-kMaxAngleDeg, kMaxAngleDeg, 0.0) * kDegToRad;
    s.mount.pitch_rad = m.child("pitch_deg").inRange(-kMaxAngleDeg, kMaxAngleDeg, 0.0) * kDegToRad;
    s.mount.yaw_rad = m.child("yaw_deg").inRange(-kMaxAngleDeg, kMaxAngleDeg, 0.0) * kDegToRad;
  }
  return s;
}

std::string resolveMap(const std::string& map, const std::string& base_dir) {
  if (map.rfind("builtin:", 0) == 0) return map;
  const std::filesystem::path p(map);
  if (p.is_absolute()) return p.lexically_normal().string();
  return (std::filesystem::path(base_dir.empty() ? "." : base_dir) / p).lexically_normal().string();
}

[[noreturn]] void failAt(const Scenario& s, const std::string& path, const std::string& message) {
  throw ConfigError(s.source + ": " + path + ": " + message);
}

/// Checks one lane sequence against the map (see validateScenario()).
/// start_station must lie in [-lead_in, length of the first lane].
void checkLaneSequence(const Scenario& s, const LaneMap& map, const std::vector<LaneId>& lanes, const std::string& path,
                       double start_station, const std::string& station_path, double lead_in = 0.0) {
  for (std::size_t i = 0; i < lanes.size(); ++i) {
    const std::string field = path + "[" + std::to_string(i) + "]";
    if (map.find(lanes[i]) == nullptr) {
      failAt(s, field, "lane " + std::to_string(lanes[i]) + " does not exist in map " + s.map);
    }
    if (i == 0) continue;
    const LaneRelations& rel = map.relations(lanes[i - 1]);
    const bool successor = std::find(rel.successors.begin(), rel.successors.end(), lanes[i]) != rel.successors.end();
    const bool neighbour = (rel.left && rel.left->id == lanes[i]) || (rel.right && rel.right->id == lanes[i]);
    if (!successor && !neighbour) {
      failAt(s, field,
             "lane " + std::to_string(lanes[i]) + " is neither a successor nor a left/right neighbour of lane " +
                 std::to_string(lanes[i - 1]));
    }
  }
  const double length = map.lane(lanes.front()).length();
  if (start_station < -lead_in || start_station > length) {
    failAt(s, station_path,
           "station " + formatNumber(start_station) + " m is off lane " + std::to_string(lanes.front()) + " (length " +
               formatNumber(length) + " m" +
               (lead_in > 0.0 ? ", or at most " + formatNumber(lead_in) + " m before its start" : std::string()) + ")");
  }
}

}  // namespace

// ---------------------------------------------------------------- speed profile

const char* toString(SpeedProfile::Type type) {
  switch (type) {
    case SpeedProfile::Type::kStopped:
      return "stopped";
    case SpeedProfile::Type::kConstant:
      return "constant";
    case SpeedProfile::Type::kBraking:
      return "braking";
    case SpeedProfile::Type::kAccelerating:
      return "accelerating";
  }
  return "?";
}

double SpeedProfile::speedAt(double t_s) const {
  const double t = std::max(0.0, t_s);
  switch (type) {
    case Type::kStopped:
      return 0.0;
    case Type::kConstant:
      return speed_mps;
    case Type::kBraking:
      return t <= start_time_s ? speed_mps : std::max(0.0, speed_mps - deceleration_mps2 * (t - start_time_s));
    case Type::kAccelerating:
      return t <= start_time_s ? speed_mps
                               : std::min(max_speed_mps, speed_mps + acceleration_mps2 * (t - start_time_s));
  }
  return 0.0;
}

double SpeedProfile::distanceAt(double t_s) const {
  const double t = std::max(0.0, t_s);
  switch (type) {
    case Type::kStopped:
      return 0.0;
    case Type::kConstant:
      return speed_mps * t;
    case Type::kBraking: {
      if (t <= start_time_s) return speed_mps * t;
      // Integrate the ramp only until the stop: the speed is clamped at 0, never negative.
      const double stop_after = deceleration_mps2 > 0.0 ? speed_mps / deceleration_mps2 : 0.0;
      const double tb = std::min(t - start_time_s, stop_after);
      return speed_mps * start_time_s + speed_mps * tb - 0.5 * deceleration_mps2 * tb * tb;
    }
    case Type::kAccelerating: {
      if (t <= start_time_s) return speed_mps * t;
      // The ramp until v_max, then constant.
      const double ramp = acceleration_mps2 > 0.0 ? (max_speed_mps - speed_mps) / acceleration_mps2 : 0.0;
      const double ta = std::min(t - start_time_s, ramp);
      return speed_mps * start_time_s + speed_mps * ta + 0.5 * acceleration_mps2 * ta * ta +
             max_speed_mps * std::max(0.0, t - start_time_s - ramp);
    }
  }
  return 0.0;
}

void SpeedProfile::validate(const std::string& field) const {
  const auto fail = [&](const std::string& key, const std::string& message) {
    throw ConfigError(field + "." + key + ": " + message);
  };
  if (!std::isfinite(speed_mps) || speed_mps < 0.0) {
    fail(type == Type::kConstant ? "v" : "v0", "speed must be >= 0 m/s (got " + formatNumber(speed_mps) + ")");
  }
  if (type == Type::kBraking) {
    if (!std::isfinite(deceleration_mps2) || deceleration_mps2 <= 0.0) {
      fail("deceleration", "must be > 0 m/s^2 (got " + formatNumber(deceleration_mps2) + ")");
    }
    if (!std::isfinite(start_time_s) || start_time_s < 0.0) {
      fail("start_time", "must be >= 0 s (got " + formatNumber(start_time_s) + ")");
    }
  }
  if (type == Type::kAccelerating) {
    if (!std::isfinite(acceleration_mps2) || acceleration_mps2 <= 0.0) {
      fail("acceleration", "must be > 0 m/s^2 (got " + formatNumber(acceleration_mps2) + ")");
    }
    if (!std::isfinite(start_time_s) || start_time_s < 0.0) {
      fail("start_time", "must be >= 0 s (got " + formatNumber(start_time_s) + ")");
    }
    if (!std::isfinite(max_speed_mps) || max_speed_mps < speed_mps) {
      fail("v_max", "must be >= v0 (got " + formatNumber(max_speed_mps) + ")");
    }
  }
}

// ---------------------------------------------------------------- loading

Scenario parseScenario(const std::string& yaml_text, const std::string& base_dir, const std::string& source) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw ConfigError(source + ": YAML syntax error at line " + std::to_string(e.mark.line + 1) + ", column " +
                      std::to_string(e.mark.column + 1) + ": " + e.msg);
  }
  Scenario s;
  s.source = source;
  const Field top(root, "", &s.source);
  if (!root.IsMap()) top.fail("a scenario file is a mapping (key: value pairs)");
  try {
    top.allowOnly({"name", "description", "map", "duration", "seed", "tf_rate", "start_stamp", "ego", "actors",
                   "static_obstacles", "ground", "sensor"});
    s.name = top.child("name").string(std::filesystem::path(source).stem().string());
    s.description = top.child("description").string("");
    s.map = top.required("map").string();
    if (s.map.empty()) top.child("map").fail("must not be empty");
    s.map_source = resolveMap(s.map, base_dir);
    s.duration_s = top.required("duration").positiveUpTo(kMaxDurationS);
    if (top.has("seed")) s.seed = top.child("seed").unsignedInteger();
    s.tf_rate_hz = top.child("tf_rate").inRange(kMinTfRateHz, kMaxTfRateHz, s.tf_rate_hz);
    if (top.has("start_stamp")) {
      const double stamp_s = top.child("start_stamp").inRange(0.0, kMaxStartStampS - kMaxDurationS);
      s.start_stamp_ns = static_cast<std::int64_t>(std::llround(stamp_s * 1e9));
    }
    s.ego = parseEgo(top.required("ego"));
    if (top.has("actors")) {
      const Field actors = top.child("actors");
      const std::size_t n = actors.sequenceSize();
      for (std::size_t i = 0; i < n; ++i) s.actors.push_back(parseActor(actors.item(i), i));
    }
    if (top.has("static_obstacles")) {
      const Field obstacles = top.child("static_obstacles");
      const std::size_t n = obstacles.sequenceSize();
      for (std::size_t i = 0; i < n; ++i) s.static_obstacles.push_back(parseStatic(obstacles.item(i), i));
    }
    s.ground = parseGround(top.child("ground"));
    s.sensor = parseSensor(top.child("sensor"));
  } catch (const ConfigError& e) {
    // SpeedProfile::validate() does not know the file: add it once here.
    const std::string what = e.what();
    if (what.rfind(source + ": ", 0) == 0) throw;
    throw ConfigError(source + ": " + what);
  } catch (const YAML::Exception& e) {
    // Whatever node shape a check above did not foresee: a typed error, never a yaml-cpp exception to the caller.
    throw ConfigError(source + ": unexpected YAML structure at line " + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
  // Ids are shared by the truth and the LiDAR returns of actors and static obstacles: they must be unique.
  std::set<std::int32_t> ids;
  for (std::size_t i = 0; i < s.actors.size(); ++i) {
    if (!ids.insert(s.actors[i].id).second) {
      failAt(s, "actors[" + std::to_string(i) + "].id", "duplicate object id " + std::to_string(s.actors[i].id));
    }
  }
  for (std::size_t i = 0; i < s.static_obstacles.size(); ++i) {
    if (!ids.insert(s.static_obstacles[i].id).second) {
      failAt(s, "static_obstacles[" + std::to_string(i) + "].id",
             "duplicate object id " + std::to_string(s.static_obstacles[i].id));
    }
  }
  return s;
}

Scenario loadScenario(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(path + ": cannot open the scenario file (missing or unreadable)");
  std::stringstream buffer;
  buffer << in.rdbuf();
  if (in.bad()) throw ConfigError(path + ": cannot read the scenario file");
  const std::string dir = std::filesystem::path(path).parent_path().string();
  return parseScenario(buffer.str(), dir.empty() ? "." : dir, path);
}

void validateScenario(const Scenario& s, const LaneMap& map) {
  checkLaneSequence(s, map, s.ego.route, "ego.route", s.ego.start_station_m, "ego.start_station");
  for (std::size_t i = 0; i < s.actors.size(); ++i) {
    const std::string base = "actors[" + std::to_string(i) + "]";
    const ActorSpec& a = s.actors[i];
    if (a.lanes.empty()) continue;  // waypoints: checked by the parser, nothing to check against the map
    // A road user may start before its first lane (off the map) and drive onto it.
    checkLaneSequence(s, map, a.lanes, base + ".lanes", a.start_station_m, base + ".start_station", kMaxActorLeadInM);
  }
  for (std::size_t i = 0; i < s.static_obstacles.size(); ++i) {
    const StaticObstacleSpec& o = s.static_obstacles[i];
    if (!o.lane) continue;
    const std::string base = "static_obstacles[" + std::to_string(i) + "]";
    if (map.find(*o.lane) == nullptr) {
      failAt(s, base + ".lane", "lane " + std::to_string(*o.lane) + " does not exist in map " + s.map);
    }
    checkLaneSequence(s, map, {*o.lane}, base + ".lane", o.station_m, base + ".station");
  }
  if (s.ground.road_profile) {
    const std::vector<LaneId>& lanes = s.ground.road_profile->lanes;
    for (std::size_t i = 0; i < lanes.size(); ++i) {
      if (map.find(lanes[i]) == nullptr) {
        failAt(s, "ground.road_profile.lanes[" + std::to_string(i) + "]",
               "lane " + std::to_string(lanes[i]) + " does not exist in map " + s.map);
      }
    }
  }
}

LoadedScenario loadScenarioWithMap(const std::string& path) {
  LoadedScenario out;
  out.scenario = loadScenario(path);
  out.map = loadMapSource(out.scenario.map_source);
  validateScenario(out.scenario, out.map);
  return out;
}

}  // namespace core
}  // namespace interaction_lane_grid
