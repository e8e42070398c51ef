// lane_map_tool: check Lanelet2 maps without a roscore.
//   lane_map_tool validate MAP [options]
//   lane_map_tool graph MAP --json [options]
//   lane_map_tool route MAP --from ID --to ID [--json] [options]
//   lane_map_tool aoi MAP --pose X,Y,YAW --goal ID [--json] [--horizon M] [--cell M] [options]
// Options: --origin LAT,LON   --projection auto|latlon|local_xy   --lane-change-penalty M

#include <unistd.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "interaction_lane_grid/core/aoi/area_of_interest.hpp"
#include "interaction_lane_grid/core/case_study/map_source.hpp"
#include "interaction_lane_grid/core/common/errors.hpp"
#include "interaction_lane_grid/core/common/parse_number.hpp"
#include "interaction_lane_grid/core/map/lane_map.hpp"
#include "interaction_lane_grid/core/map/routing.hpp"

namespace core = interaction_lane_grid::core;

namespace {

// Strict option numbers: the whole value is one finite number ("1abc", "nan", "inf" are refused).
double parseNumber(const std::string& v, const std::string& name) {
  std::size_t used = 0;
  double x = 0.0;
  try {
    x = std::stod(v, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != v.size() || !std::isfinite(x)) {
    throw std::invalid_argument(name + " takes a finite number, got '" + v + "'");
  }
  return x;
}

long long parseLaneId(const std::string& v, const std::string& name) {
  const auto x = core::parseInt64(v);
  if (!x) throw std::invalid_argument(name + " takes a lane id (64-bit integer), got '" + v + "'");
  return *x;
}

void usage(std::ostream& os) {
  os << "usage: lane_map_tool validate MAP [options]\n"
        "       lane_map_tool graph MAP --json [options]\n"
        "       lane_map_tool route MAP --from LANE_ID --to LANE_ID [--json] [options]\n"
        "       lane_map_tool route MAP --pairs FROM:TO[,FROM:TO...] [options]   (one JSON line per pair)\n"
        "       lane_map_tool aoi MAP --pose X,Y,YAW --goal LANE_ID [--json] [--horizon M] [--cell M] [options]\n"
        "options:\n"
        "  --origin LAT,LON          origin of the local metric frame [deg] (default: the map's geoReference,\n"
        "                            else its first node rounded to 0.01 deg)\n"
        "  --projection MODE         auto | latlon | local_xy (default auto: lat/lon unless missing or zero)\n"
        "  --frame F                 local | utm | mgrs: metric frame of lat/lon maps (default local tangent plane)\n"
        "  --utm-zone N              UTM/MGRS zone 1..60 (default: the origin's)\n"
        "  --lane-change-penalty M   routing cost of a lane change [m] (default 30)\n"
        "  --oncoming-penalty M      routes may overtake through the oncoming lane at this added cost [m]\n"
        "                            (default: never)\n"
        "  --priority-carry M        carry right of way from named lanes to successors up to M (default 40, 0 off)\n"
        "  --bounds                  graph: every lane's bounds (way, inverted, vertices) too\n"
        "  --pose X,Y,YAW            ego pose in the map frame [m, m, rad] (aoi)\n"
        "  --goal LANE_ID            goal lane of the intended path (aoi)\n"
        "  --horizon M, --cell M     AOI horizon ahead and cell length [m] (defaults 100, 1)\n"
        "  --speed MPS               ego speed for the AOI's VRU horizons [m/s] (default 0: the floor speed)\n"
        "  --no-vru                  AOI without VRU lanes (crosswalks, walkways, cycle lanes)\n"
        "MAP is a Lanelet2 OSM file or builtin:t_intersection|overtaking|roundabout|urban_crossing.\n"
        "Lane ids are lanelet ids; a two-way lanelet driven backwards is the negated id.\n";
}

// JSON through nlohmann-json (escaping, nesting); ordered_json keeps the documented key order.
using Json = nlohmann::ordered_json;

// A number rounded to `decimals` (lengths and stations: mm); a non-finite value has no JSON spelling: null.
Json num(double v, int decimals = 3) {
  if (!std::isfinite(v)) return nullptr;
  const double f = std::pow(10.0, decimals);
  return std::round(v * f) / f;
}

// The same for text output.
std::string text(double v) {
  if (!std::isfinite(v)) return "nan";
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.3f", v);
  return buf;
}

const char* projectionName(core::Projection p) {
  return p == core::Projection::LocalXY ? "local_xy" : p == core::Projection::LatLon ? "latlon" : "auto";
}

void printReport(const core::LaneMap& map) {
  const core::LoadReport& r = map.report();
  std::printf("map: %s\n", r.source.c_str());
  std::printf("projection: %s, origin: lat %.6f lon %.6f (%s), frame: %s\n", projectionName(r.projection_used),
              r.origin.lat, r.origin.lon, r.origin_source.c_str(),
              r.projection_used == core::Projection::LocalXY ? "local_x/local_y" : r.frame_name.c_str());
  if (r.origin_fallback) {
    std::printf(
        "WARNING: the origin is a fallback (first node rounded): give --origin or a geoReference so the map "
        "frame matches the vehicle's\n");
  }
  std::printf("lanelets: %zu in the file, %zu loaded, %zu skipped; lanes (directed): %zu\n", r.lanelets_total,
              r.lanelets_loaded, r.lanelets_skipped.size(), map.size());
  std::size_t succ = 0, nb = 0, lc = 0, conf[3] = {0, 0, 0};
  std::size_t vru[3] = {0, 0, 0}, vru_succ = 0, vru_conf[3] = {0, 0, 0};  // pedestrian, bicycle, both
  for (const core::Lane& l : map.lanes()) {
    const core::LaneRelations& rel = map.relations(l.id);
    if (l.vru()) {
      const bool p = l.participants & core::kParticipantPedestrian, b = l.participants & core::kParticipantBicycle;
      ++vru[p && b ? 2 : p ? 0 : 1];
      vru_succ += rel.successors.size();
      for (const core::Conflict& c : rel.conflicts) ++vru_conf[static_cast<int>(c.type)];
      continue;  // the vehicle graph's figures below are the vehicle lanes'
    }
    succ += rel.successors.size();
    for (const auto* n : {&rel.left, &rel.right}) {
      if (*n) {
        ++nb;
        lc += (*n)->lane_change_allowed ? 1 : 0;
      }
    }
    for (const core::Conflict& c : rel.conflicts) ++conf[static_cast<int>(c.type)];
  }
  std::printf(
      "graph: %zu successor links, %zu neighbour links (%zu allow a lane change), conflicts: %zu merging, "
      "%zu diverging, %zu crossing (each counted from both lanes)\n",
      succ, nb, lc, conf[0], conf[1], conf[2]);
  std::printf(
      "VRU lanes (directed): %zu pedestrian, %zu bicycle, %zu both; %zu successor links; conflicts with vehicle "
      "lanes: %zu merging, %zu diverging, %zu crossing\n",
      vru[0], vru[1], vru[2], vru_succ, vru_conf[0], vru_conf[1], vru_conf[2]);
  // Right of way at the merging/crossing conflicts (diverging ones need none), and how much of it was carried.
  std::size_t prio[5] = {0, 0, 0, 0, 0}, carried = 0, decided = 0;
  for (const core::Lane& l : map.lanes()) {
    if (l.vru()) continue;
    for (const core::Conflict& c : map.relations(l.id).conflicts) {
      if (c.type == core::ConflictType::Diverging) continue;
      ++prio[static_cast<int>(c.priority)];
      carried += c.priority_carried ? 1 : 0;
      decided += c.priority != core::ConflictPriority::Unknown ? 1 : 0;
    }
  }
  std::printf(
      "right of way at merging/crossing conflicts: %zu unknown, %zu by right_of_way, %zu all-way stop, "
      "%zu signalized (%zu of the %zu decided carried from approach lanes)\n",
      prio[0], prio[1] + prio[2], prio[3], prio[4], carried, decided);
  // Where the lanes' speed limits come from (per lane: graph --json, speed_limit_source).
  std::map<std::string, std::pair<std::size_t, std::set<long long>>> sources;
  for (const core::Lane& l : map.lanes()) {
    if (!l.vehicle) continue;
    std::string src = l.speed_limit_source.empty() ? "none" : l.speed_limit_source;
    if (src.rfind("regulatory_element", 0) == 0) src = "regulatory_element";
    auto& e = sources[src];
    ++e.first;
    if (l.speed_limit_mps) e.second.insert(std::llround(*l.speed_limit_mps * 3.6));
  }
  std::printf("speed limits (vehicle lanes):");
  for (const auto& kv : sources) {
    std::printf(" %zu from %s (", kv.second.first, kv.first.c_str());
    bool first = true;
    for (long long v : kv.second.second) {
      std::printf("%s%lld", first ? "" : "/", v);
      first = false;
    }
    std::printf(" km/h);");
  }
  std::printf("\n");
  std::printf("issues: %zu error(s), %zu warning(s)\n", r.count(core::LoadIssue::Severity::Error),
              r.count(core::LoadIssue::Severity::Warning));
  for (const core::LoadIssue& i : r.issues) {
    std::printf("  %s %s %lld: %s\n", i.severity == core::LoadIssue::Severity::Error ? "ERROR" : "warning",
                i.element.c_str(), static_cast<long long>(i.id), i.message.c_str());
  }
}

// A bound as JSON: its way, whether it runs against the way, and its vertices [m] (0.1 mm, for frame checks).
Json boundJson(const core::LaneBound& b) {
  Json pts = Json::array();
  for (const core::Point2& p : b.line.points()) pts.push_back({num(p.x(), 4), num(p.y(), 4)});
  return {{"way", b.way_id}, {"inverted", b.inverted}, {"points", std::move(pts)}};
}

Json neighbourJson(const std::optional<core::Neighbour>& n) {
  if (!n) return nullptr;
  return {{"id", n->id}, {"lane_change", n->lane_change_allowed}};
}

void printGraphJson(const core::LaneMap& map, const core::LaneMapOptions& opt, bool bounds) {
  const core::LoadReport& r = map.report();
  Json out;
  out["map"] = r.source;
  out["origin"] = {
      {"lat", r.origin.lat}, {"lon", r.origin.lon}, {"source", r.origin_source}, {"fallback", r.origin_fallback}};
  out["projection"] = projectionName(r.projection_used);
  out["frame"] = core::toString(r.frame);
  out["frame_name"] = r.frame_name;
  out["graph_options"] = {{"connect_tolerance", opt.graph.connect_tolerance},
                          {"conflict_min_area", opt.graph.conflict_min_area},
                          {"conflict_max_height_difference", opt.graph.conflict_max_height_difference},
                          {"priority_carry_distance", opt.graph.priority_carry_distance}};
  out["skipped_lanelets"] = r.lanelets_skipped;
  Json lanes = Json::array();
  for (const core::Lane& l : map.lanes()) {
    const core::LaneRelations& rel = map.relations(l.id);
    Json j;
    j["id"] = l.id;
    j["lanelet"] = l.lanelet_id;
    j["subtype"] = l.subtype_name;
    j["vehicle"] = l.vehicle;
    j["participants"] = core::participantsName(l.participants);
    j["length"] = num(l.length());
    if (l.speed_limit_mps) {
      j["speed_limit"] = num(*l.speed_limit_mps);
      j["speed_limit_source"] = l.speed_limit_source;
    }
    if (bounds) j["bounds"] = {{"left", boundJson(l.left)}, {"right", boundJson(l.right)}};
    j["successors"] = rel.successors;
    j["predecessors"] = rel.predecessors;
    j["left"] = neighbourJson(rel.left);
    j["right"] = neighbourJson(rel.right);
    j["oncoming_left"] = neighbourJson(rel.oncoming_left);
    j["reverse"] = rel.reverse ? Json(*rel.reverse) : Json(nullptr);
    Json conflicts = Json::array();
    for (const core::Conflict& c : rel.conflicts) {
      conflicts.push_back({{"id", c.other},
                           {"type", core::toString(c.type)},
                           {"area", num(c.area)},
                           {"s", {num(c.s_begin), num(c.s_end)}},
                           {"other_s", {num(c.other_s_begin), num(c.other_s_end)}},
                           {"priority", core::toString(c.priority)},
                           {"signalized", c.signalized},
                           {"priority_carried", c.priority_carried}});
    }
    j["conflicts"] = std::move(conflicts);
    lanes.push_back(std::move(j));
  }
  out["lanes"] = std::move(lanes);
  std::cout << out.dump() << "\n";
}

// The ego off the map is a failure (exit 5): there is no AOI to report.
int aoiExit(const core::AreaOfInterest& aoi) {
  if (aoi.status != core::AoiStatus::EgoOffMap) return 0;
  std::cerr << "lane_map_tool: the ego pose is on no vehicle lane of the map: " << aoi.message << "\n";
  return 5;
}

}  // namespace

int run(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty() || args[0] == "--help" || args[0] == "-h") {
    usage(args.empty() ? std::cerr : std::cout);
    return args.empty() ? 2 : 0;
  }
  const std::string cmd = args[0];
  if (args.size() < 2) {
    usage(std::cerr);
    return 2;
  }
  const std::string path = args[1];
  core::LaneMapOptions opt;
  core::RoutingOptions ropt;
  bool json = false, bounds = false;
  long long from = 0, to = 0, goal = 0;
  bool has_from = false, has_to = false, has_pose = false, has_goal = false;
  std::vector<std::pair<long long, long long>> pairs;
  double pose[3] = {0.0, 0.0, 0.0};
  core::AoiParams aoi_params;
  double ego_speed = 0.0;
  for (std::size_t i = 2; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto value = [&](const char* name) -> std::string {
      if (i + 1 >= args.size()) {
        std::cerr << "lane_map_tool: " << name << " needs a value\n";
        std::exit(2);
      }
      return args[++i];
    };
    try {
      if (a == "--json") {
        json = true;
      } else if (a == "--priority-carry") {
        opt.graph.priority_carry_distance = parseNumber(value("--priority-carry"), "--priority-carry");
        if (!(opt.graph.priority_carry_distance >= 0.0)) throw std::invalid_argument("--priority-carry must be >= 0 m");
      } else if (a == "--bounds") {
        bounds = true;
      } else if (a == "--origin") {
        const std::string v = value("--origin");
        const auto comma = v.find(',');
        if (comma == std::string::npos) throw std::invalid_argument("--origin takes LAT,LON");
        opt.origin = core::GeoOrigin{parseNumber(v.substr(0, comma), "--origin latitude"),
                                     parseNumber(v.substr(comma + 1), "--origin longitude")};
        if (std::abs(opt.origin->lat) > 90.0 || std::abs(opt.origin->lon) > 180.0)
          throw std::invalid_argument("--origin is outside -90..90, -180..180 deg");
      } else if (a == "--frame") {
        const std::string v = value("--frame");
        if (v == "local")
          opt.frame = core::MapFrame::LocalTangent;
        else if (v == "utm")
          opt.frame = core::MapFrame::Utm;
        else if (v == "mgrs")
          opt.frame = core::MapFrame::Mgrs;
        else
          throw std::invalid_argument("--frame takes local, utm or mgrs");
      } else if (a == "--utm-zone") {
        const long long z = parseLaneId(value("--utm-zone"), "--utm-zone");
        if (z < 1 || z > 60) throw std::invalid_argument("--utm-zone takes 1..60");
        opt.utm_zone = static_cast<int>(z);
      } else if (a == "--projection") {
        const std::string v = value("--projection");
        if (v == "auto")
          opt.projection = core::Projection::Auto;
        else if (v == "latlon")
          opt.projection = core::Projection::LatLon;
        else if (v == "local_xy")
          opt.projection = core::Projection::LocalXY;
        else
          throw std::invalid_argument("--projection takes auto, latlon or local_xy");
      } else if (a == "--lane-change-penalty") {
        ropt.lane_change_penalty = parseNumber(value("--lane-change-penalty"), "--lane-change-penalty");
        if (ropt.lane_change_penalty < 0.0) throw std::invalid_argument("--lane-change-penalty must be >= 0 m");
      } else if (a == "--oncoming-penalty") {
        const double v = parseNumber(value("--oncoming-penalty"), "--oncoming-penalty");
        if (!(v >= 0.0)) throw std::invalid_argument("--oncoming-penalty must be >= 0 m");
        ropt.oncoming_lane_change_penalty = v;
      } else if (a == "--from") {
        from = parseLaneId(value("--from"), "--from");
        has_from = true;
      } else if (a == "--pose") {
        std::stringstream ss(value("--pose"));
        std::string item;
        int k = 0;
        while (std::getline(ss, item, ',') && k < 4) {
          if (k < 3) pose[k] = parseNumber(item, "--pose");
          ++k;
        }
        if (k != 3) throw std::invalid_argument("--pose takes X,Y,YAW");
        has_pose = true;
      } else if (a == "--goal") {
        goal = parseLaneId(value("--goal"), "--goal");
        has_goal = true;
      } else if (a == "--horizon") {
        aoi_params.horizon = parseNumber(value("--horizon"), "--horizon");
      } else if (a == "--cell") {
        aoi_params.cell_length = parseNumber(value("--cell"), "--cell");
      } else if (a == "--speed") {
        ego_speed = parseNumber(value("--speed"), "--speed");
        if (!(ego_speed >= 0.0)) throw std::invalid_argument("--speed must be >= 0 m/s");
      } else if (a == "--no-vru") {
        aoi_params.vru = false;
      } else if (a == "--pairs") {
        // FROM:TO[,FROM:TO...]
        std::stringstream ss(value("--pairs"));
        std::string item;
        while (std::getline(ss, item, ',')) {
          const auto colon = item.find(':');
          if (colon == std::string::npos) throw std::invalid_argument("--pairs takes FROM:TO[,FROM:TO...]");
          pairs.emplace_back(parseLaneId(item.substr(0, colon), "--pairs"),
                             parseLaneId(item.substr(colon + 1), "--pairs"));
        }
      } else if (a == "--to") {
        to = parseLaneId(value("--to"), "--to");
        has_to = true;
      } else {
        throw std::invalid_argument("unknown option " + a);
      }
    } catch (const std::exception& e) {
      std::cerr << "lane_map_tool: " << e.what() << "\n";
      return 2;
    }
  }

  // Progress with a rate on a terminal (big maps take seconds); nothing when stderr is a file or a pipe.
  if (::isatty(STDERR_FILENO)) {
    const auto t0 = std::chrono::steady_clock::now();
    auto last = t0 - std::chrono::seconds(1);
    std::size_t lanelets = 0;
    opt.progress = [t0, last, lanelets](const char* stage, std::size_t done, std::size_t total) mutable {
      const std::string st(stage);
      if (st == "lanelets") lanelets = done;
      const auto now = std::chrono::steady_clock::now();
      const bool end = st == "graph" && done == 1;
      if (!end && now - last < std::chrono::milliseconds(200)) return;
      last = now;
      const double secs = std::max(1e-3, std::chrono::duration<double>(now - t0).count());
      if (st == "read" || st == "parse") {
        std::fprintf(stderr, "\r\033[Klane_map_tool: %s %zu/%zu bytes (%.1f s, %.1f MB/s)", stage, done, total, secs,
                     static_cast<double>(done) / secs / 1e6);
      } else {
        std::fprintf(stderr, "\r\033[Klane_map_tool: %s %zu/%zu (%.1f s, %.0f relations/s)%s", stage, done, total, secs,
                     static_cast<double>(lanelets) / secs, end ? "\n" : "");
      }
      std::fflush(stderr);
    };
  }
  core::LaneMap map;
  try {
    map = core::loadMapSource(path, opt);
  } catch (const core::Error& e) {
    std::cerr << "lane_map_tool: " << e.what() << "\n";
    return 1;
  }

  if (cmd == "validate") {
    printReport(map);
    // Fatal: nothing usable. Skipped lanelets are reported errors but the rest of the map is usable.
    if (map.empty()) {
      std::cerr << "lane_map_tool: no lane could be loaded\n";
      return 1;
    }
    return map.report().count(core::LoadIssue::Severity::Error) > 0 ? 3 : 0;
  }
  if (cmd == "graph") {
    if (json) {
      printGraphJson(map, opt, bounds);
    } else {
      printReport(map);
    }
    return 0;
  }
  if (cmd == "route" && !pairs.empty()) {
    // Batch: one JSON line per pair, {"from", "to", "found", "length"|"reason"}; exit 0 when all were answered.
    for (const auto& pr : pairs) {
      core::RouteFailure why;
      const auto route = core::planRoute(map, pr.first, pr.second, ropt, 0.0, &why);
      Json j = {{"from", pr.first}, {"to", pr.second}, {"found", route.has_value()}};
      if (route) {
        j["length"] = num(route->length);
        j["lane_changes"] = route->lane_changes;
      } else {
        j["reason"] = why.reason;
      }
      std::cout << j.dump() << "\n";
    }
    return 0;
  }
  if (cmd == "route") {
    if (!has_from || !has_to) {
      std::cerr << "lane_map_tool: route needs --from and --to\n";
      return 2;
    }
    core::RouteFailure why;
    const auto route = core::planRoute(map, from, to, ropt, 0.0, &why);
    if (!route) {
      if (json) {
        std::cout << Json{{"found", false}, {"reason", why.reason}}.dump() << "\n";
      } else {
        std::cout << "no route: " << why.reason << "\n";
      }
      return 4;
    }
    if (json) {
      Json steps = Json::array();
      for (const auto& st : route->steps) steps.push_back({{"lane", st.lane}, {"via", core::toString(st.via)}});
      std::cout << Json{{"found", true},
                        {"length", num(route->length)},
                        {"cost", num(route->cost)},
                        {"lane_changes", route->lane_changes},
                        {"steps", std::move(steps)}}
                       .dump()
                << "\n";
    } else {
      std::cout << "route: " << route->steps.size() << " lanes, " << text(route->length) << " m, "
                << route->lane_changes << " lane change(s)\n";
      for (const auto& s : route->steps) {
        std::cout << "  " << core::toString(s.via) << " -> lane " << s.lane << " (" << text(map.lane(s.lane).length())
                  << " m)\n";
      }
    }
    return 0;
  }
  if (cmd == "aoi") {
    if (!has_pose || !has_goal) {
      std::cerr << "lane_map_tool: aoi needs --pose and --goal\n";
      return 2;
    }
    try {
      aoi_params.validate();
    } catch (const core::Error& e) {
      std::cerr << "lane_map_tool: " << e.what() << "\n";
      return 2;
    }
    const core::Point2 ego(pose[0], pose[1]);
    std::optional<core::Route> route;
    core::RouteFailure why;
    if (const auto m = map.matchPose(ego, pose[2])) route = core::planRoute(map, m->lane, goal, ropt, m->s, &why);
    const core::Route no_route;
    const core::AreaOfInterest aoi =
        core::computeAreaOfInterest(map, route ? *route : no_route, ego, pose[2], ego_speed, aoi_params);
    if (!json) {
      std::cout << "status: " << core::toString(aoi.status) << " (" << aoi.message << ")\n";
      std::cout << "ego lane " << aoi.ego_lane << " at s = " << text(aoi.ego_s) << " m; path:";
      for (const auto& p : aoi.path)
        std::cout << " " << p.lane << " [" << text(p.s_begin) << ", " << text(p.s_end) << "]";
      std::cout << "\n";
      for (const auto& l : aoi.lanes) {
        std::cout << "  lane " << l.lane << ": order " << l.order << ", " << core::toString(l.type) << ", s ["
                  << text(l.s_begin) << ", " << text(l.s_end) << "], " << l.cells.size() << " cells, interaction at s "
                  << text(l.interaction.s) << " (ego distance " << text(l.interaction.distance) << " m)"
                  << (l.participants & core::kParticipantVehicle ? ""
                                                                 : ", for " + core::participantsName(l.participants))
                  << "\n";
      }
      return aoiExit(aoi);
    }
    Json path = Json::array();
    for (const auto& p : aoi.path) {
      path.push_back(
          {{"lane", p.lane}, {"s", {num(p.s_begin), num(p.s_end)}}, {"distance_begin", num(p.distance_begin)}});
    }
    Json lanes = Json::array();
    for (const auto& l : aoi.lanes) {
      Json cells = Json::array();
      for (const auto& c : l.cells) {
        Json poly = Json::array();
        for (const auto& q : c.polygon) poly.push_back({num(q.x()), num(q.y())});
        cells.push_back({{"s", {num(c.s_begin), num(c.s_end)}}, {"distance", num(c.distance)}, {"polygon", poly}});
      }
      lanes.push_back({{"lane", l.lane},
                       {"order", l.order},
                       {"type", core::toString(l.type)},
                       {"interacts_with", l.interacts_with},
                       {"interaction",
                        {{"s", num(l.interaction.s)},
                         {"other", l.interaction.other},
                         {"other_s", num(l.interaction.other_s)},
                         {"distance", num(l.interaction.distance)}}},
                       {"priority", core::toString(l.priority)},
                       {"signalized", l.signalized},
                       {"participants", core::participantsName(l.participants)},
                       {"s", {num(l.s_begin), num(l.s_end)}},
                       {"cells", std::move(cells)}});
    }
    std::cout << Json{{"status", core::toString(aoi.status)},
                      {"message", aoi.message},
                      {"ego_lane", aoi.ego_lane},
                      {"ego_s", num(aoi.ego_s)},
                      {"horizon", num(aoi.horizon)},
                      {"path", std::move(path)},
                      {"lanes", std::move(lanes)}}
                     .dump()
              << "\n";
    return aoiExit(aoi);
  }
  std::cerr << "lane_map_tool: unknown command '" << cmd << "'\n";
  usage(std::cerr);
  return 2;
}

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const core::Error& e) {
    std::cerr << "lane_map_tool: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "lane_map_tool: " << e.what() << "\n";
    return 1;
  }
}
