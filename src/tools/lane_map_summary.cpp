// lane_map_summary: waits for the lane-map server's LaneMap and IntendedPath, prints a readable summary
// (lanes, graph, route with lengths) and exits. Used by `make demo`.

#include <cstdio>
#include <map>
#include <string>

#include <ros/ros.h>

#include "interaction_lane_grid/IntendedPath.h"
#include "interaction_lane_grid/LaneMap.h"

namespace ilg = interaction_lane_grid;

namespace {
const char* transitionName(uint8_t t) {
  switch (t) {
    case ilg::IntendedPath::START:
      return "start on";
    case ilg::IntendedPath::FOLLOW:
      return "follow into";
    case ilg::IntendedPath::CHANGE_LEFT:
      return "change left into";
    case ilg::IntendedPath::CHANGE_RIGHT:
      return "change right into";
    case ilg::IntendedPath::CHANGE_ONCOMING:
      return "oncoming into";
    case ilg::IntendedPath::FOLLOW_ONCOMING:
      return "oncoming along";
    case ilg::IntendedPath::RETURN_FROM_ONCOMING:
      return "return into";
  }
  return "?";
}
}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "lane_map_summary");
  ros::NodeHandle nh;
  ros::NodeHandle pnh("~");
  const double timeout = pnh.param("timeout", 20.0);
  ilg::LaneMap::ConstPtr map;
  ilg::IntendedPath::ConstPtr path;
  auto map_sub = nh.subscribe<ilg::LaneMap>("lane_map", 1, [&](const ilg::LaneMap::ConstPtr& m) { map = m; });
  auto path_sub = nh.subscribe<ilg::IntendedPath>("intended_path", 1, [&](const ilg::IntendedPath::ConstPtr& p) {
    if (!path || path->status != ilg::IntendedPath::OK) path = p;
  });
  const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(timeout);
  while (ros::ok() && ros::WallTime::now() < deadline &&
         !(map && path && (path->status == ilg::IntendedPath::OK || map->status == ilg::LaneMap::FAILED))) {
    ros::spinOnce();
    ros::WallDuration(0.05).sleep();
  }
  if (!map) {
    std::printf("no LaneMap received within %.0f s on %s\n", timeout, map_sub.getTopic().c_str());
    return 1;
  }
  std::map<long long, const ilg::Lane*> lanes;
  std::size_t vehicle = 0, succ = 0, lc = 0, conflicts[3] = {0, 0, 0};
  double total = 0.0;
  for (const auto& l : map->lanes) {
    lanes[l.id] = &l;
    if (!l.vehicle) continue;
    ++vehicle;
    total += l.length;
    succ += l.successors.size();
    lc += (l.lane_change_left ? 1 : 0) + (l.lane_change_right ? 1 : 0);
    for (const auto& c : l.conflicts) ++conflicts[c.type < 3 ? c.type : 2];
  }
  std::printf("=== lane map: %s\n", map->source.c_str());
  std::printf("status: %s (%s)\n",
              map->status == ilg::LaneMap::OK        ? "OK"
              : map->status == ilg::LaneMap::PARTIAL ? "PARTIAL"
                                                     : "FAILED",
              map->status_message.c_str());
  std::printf("origin: lat %.6f lon %.6f (%s), projection %s\n", map->origin_lat, map->origin_lon,
              map->origin_source.c_str(), map->projection.c_str());
  std::printf("lanes: %zu (%zu for vehicles, %.0f m of vehicle lanes)\n", map->lanes.size(), vehicle, total);
  std::printf(
      "graph: %zu successor links, %zu permitted lane changes, conflicts %zu merging / %zu diverging / "
      "%zu crossing (counted from both lanes)\n",
      succ, lc, conflicts[0], conflicts[1], conflicts[2]);
  for (const auto& i : map->issues) std::printf("  %s\n", i.c_str());
  if (!path) {
    std::printf("no IntendedPath received within %.0f s\n", timeout);
    return 1;
  }
  std::printf("=== intended path (ego at x %.1f y %.1f): %s\n", path->ego_pose.position.x, path->ego_pose.position.y,
              path->status_message.c_str());
  if (path->status != ilg::IntendedPath::OK) return 1;
  for (std::size_t i = 0; i < path->lanes.size(); ++i) {
    auto it = lanes.find(path->lanes[i]);
    const double len = it == lanes.end() ? 0.0 : it->second->length;
    std::printf("  %-18s lane %6lld  %6.1f m%s\n", transitionName(path->transitions[i]),
                static_cast<long long>(path->lanes[i]), len,
                i == 0 ? (" (ego at s = " + std::to_string(path->ego_s).substr(0, 5) + " m)").c_str() : "");
  }
  std::printf("route length %.1f m, %d lane change(s), goal lane %lld\n", path->length, path->lane_changes,
              static_cast<long long>(path->goal_lane));
  return 0;
}
