// offline_lane_grid IN.bag OUT.bag --map MAP (--goal LANE | --route L1,L2,...) [--cloud-topic T] [--deskew]: runs the
// whole pipeline (ground segmentation, free space, objects, AOI, characterizer) in one process over a recorded bag as
// fast as the CPU allows, with the same core code and default parameters as the nodelets, and writes /lane_grid
// (LaneGrid) and /objects (TrackedObjectArray) to OUT.bag, for long recordings. tf comes from the bag's /tf and
// /tf_static.
// --route hands the route over as a mission planner does on the lane-map server's ~route (lane ids in driving
// order, checked for connectivity; its goal is its last lane); the route is re-planned to that goal if the ego
// leaves it.
// --deskew: clouds with a per-point time field are deskewed to their stamp first (map -> sensor from the bag's tf
// over the sweep, as the ground-segmentation nodelet does with ~deskew); off by default, as there (docs/deskew.md).
// Exit codes: 0 done, 1 nothing usable (map, goal lane not in the map or never reachable, a broken route, cloud
// topic not in the bag, no scan characterized), 2 usage. Progress on stderr when it is a terminal.

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/PointCloud2.h>
#include <tf2/buffer_core.h>
#include <tf2/utils.h>
#include <tf2_eigen/tf2_eigen.h>
#include <tf2_msgs/TFMessage.h>

#include "interaction_lane_grid/LaneGrid.h"
#include "interaction_lane_grid/TrackedObjectArray.h"
#include "interaction_lane_grid/core/aoi/area_of_interest.hpp"
#include "interaction_lane_grid/core/perception/clustering.hpp"
#include "interaction_lane_grid/core/perception/deskew.hpp"
#include "interaction_lane_grid/core/common/errors.hpp"
#include "interaction_lane_grid/core/perception/free_space.hpp"
#include "interaction_lane_grid/core/perception/ground_segmentation.hpp"
#include "interaction_lane_grid/core/grid/lane_grid.hpp"
#include "interaction_lane_grid/core/case_study/map_source.hpp"
#include "interaction_lane_grid/core/common/parse_number.hpp"
#include "interaction_lane_grid/core/map/route_follower.hpp"
#include "interaction_lane_grid/core/perception/tracking.hpp"
#include "interaction_lane_grid/ros/deskew_cloud.hpp"
#include "interaction_lane_grid/ros/lane_grid_conversions.hpp"
#include "interaction_lane_grid/ros/object_conversions.hpp"
#include "interaction_lane_grid/ros/point_cloud.hpp"
#include "interaction_lane_grid/ros/progress.hpp"

namespace core = interaction_lane_grid::core;
namespace ilg = interaction_lane_grid;

namespace {

int usage(const std::string& why) {
  std::fprintf(stderr,
               "offline_lane_grid: %s\nusage: offline_lane_grid IN.bag OUT.bag --map MAP (--goal LANE_ID | "
               "--route ID,ID,...) [--cloud-topic T] [--deskew]\n",
               why.c_str());
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  std::string in_path, out_path, map_source, cloud_topic = "/velodyne_points";
  std::string map_frame = "map", base_frame = "base_link";
  core::LaneId goal = 0;
  std::vector<core::LaneId> route_lanes;  // --route
  bool deskew = false;
  for (std::size_t i = 0; i < args.size(); ++i) {
    if (args[i] == "--deskew" || args[i] == "--no-deskew") {
      deskew = args[i] == "--deskew";
      continue;
    }
    const bool option = args[i].rfind("--", 0) == 0;
    if (option && i + 1 >= args.size()) return usage(args[i] + " needs a value");
    if (args[i] == "--map") {
      map_source = args[++i];
    } else if (args[i] == "--goal") {
      const auto v = core::parseInt64(args[++i]);
      if (!v || *v == 0) return usage("--goal '" + args[i] + "' is not a lane id (a non-zero integer)");
      goal = *v;
    } else if (args[i] == "--route") {
      const std::string list = args[++i];
      for (std::size_t a = 0; a <= list.size();) {
        const std::size_t b = std::min(list.find(',', a), list.size());
        const auto v = core::parseInt64(list.substr(a, b - a));
        if (!v || *v == 0) return usage("--route '" + list + "': '" + list.substr(a, b - a) + "' is not a lane id");
        route_lanes.push_back(*v);
        a = b + 1;
      }
    } else if (args[i] == "--cloud-topic") {
      cloud_topic = args[++i];
    } else if (option) {
      return usage("unknown option " + args[i]);
    } else if (in_path.empty()) {
      in_path = args[i];
    } else if (out_path.empty()) {
      out_path = args[i];
    } else {
      return usage("unexpected argument " + args[i]);
    }
  }
  if (in_path.empty() || out_path.empty()) return usage("IN.bag and OUT.bag are required");
  if (map_source.empty()) return usage("--map is required");
  if (goal == 0 && route_lanes.empty()) return usage("--goal or --route is required");
  if (goal != 0 && !route_lanes.empty()) return usage("--goal and --route exclude each other");
  if (goal == 0) goal = route_lanes.back();
  const std::string partial = out_path + ".partial";
  try {
    const core::LaneMap map = core::loadMapSource(map_source);
    if (map.find(goal) == nullptr) {
      std::fprintf(stderr, "offline_lane_grid: goal lane %lld is not in map %s (%zu lanes)\n",
                   static_cast<long long>(goal), map_source.c_str(), map.size());
      return 1;
    }
    rosbag::Bag in(in_path);
    {
      // A cloud topic the bag does not have: say which topics it has.
      std::map<std::string, std::string> topics;
      for (const rosbag::ConnectionInfo* c : rosbag::View(in).getConnections()) topics[c->topic] = c->datatype;
      if (topics.count(cloud_topic) == 0 || topics[cloud_topic] != "sensor_msgs/PointCloud2") {
        std::string list;
        for (const auto& [t, type] : topics) list += "\n  " + t + " (" + type + ")";
        std::fprintf(stderr,
                     "offline_lane_grid: %s has no sensor_msgs/PointCloud2 topic %s (use --cloud-topic); "
                     "its topics:%s\n",
                     in_path.c_str(), cloud_topic.c_str(), list.empty() ? " none" : list.c_str());
        return 1;
      }
    }
    // tf of the whole recording (the INS's map -> base_link and the mounting).
    tf2::BufferCore tf(ros::Duration(1e6));
    for (const rosbag::MessageInstance& m :
         rosbag::View(in, rosbag::TopicQuery(std::vector<std::string>{"/tf", "/tf_static"}))) {
      if (auto t = m.instantiate<tf2_msgs::TFMessage>()) {
        for (const auto& x : t->transforms) tf.setTransform(x, "bag", m.getTopic() == "/tf_static");
      }
    }
    core::Deskewer deskewer;
    constexpr double kPoseStepS = 0.01;  // the nodelet's default ~deskew_pose_step
    sensor_msgs::PointCloud2 deskewed;
    std::size_t deskewed_clouds = 0;
    std::string time_field;
    core::GroundSegmenter segmenter;
    core::FreeSpaceEstimator free_space;
    core::Clusterer clusterer;
    core::Tracker tracker;
    core::LaneGridCharacterizer characterizer;
    // Route following as the lane-map server does it (default parameters: config/lane_map_server.yaml).
    core::RouteFollower follower;
    if (route_lanes.empty()) {
      follower.setGoal(goal);
    } else {
      core::RouteFailure why;
      auto given = core::routeFromLanes(map, route_lanes, {}, 0.0, &why);
      if (!given) {
        std::fprintf(stderr, "offline_lane_grid: --route refused: %s\n", why.reason.c_str());
        return 1;
      }
      follower.setRoute(std::move(*given));
    }
    std::vector<uint8_t> labels;
    ros::Time::init();
    rosbag::Bag out(partial, rosbag::bagmode::Write);
    out.setCompression(rosbag::compression::LZ4);
    int clouds = 0, grids = 0, dropped = 0, routed = 0;
    std::size_t hidden_cells = 0, hidden_proven = 0;  // the hidden space over time (issue 16)
    int hidden_restarts = 0;
    std::map<std::string, int> drop_reasons;  // first word of the reason -> count, for the summary
    std::string first_drop;
    auto drop = [&](const std::string& kind, const std::string& why) {
      ++dropped;
      if (drop_reasons[kind]++ == 0 && first_drop.empty()) first_drop = why;
    };
    const auto t0 = std::chrono::steady_clock::now();
    rosbag::View clouds_view(in, rosbag::TopicQuery(cloud_topic));
    ilg::ros_glue::Progress progress("offline_lane_grid", clouds_view.size(), "scans");
    for (const rosbag::MessageInstance& m : clouds_view) {
      progress.update(static_cast<std::size_t>(clouds));
      auto cloud = m.instantiate<sensor_msgs::PointCloud2>();
      if (!cloud) continue;
      ++clouds;
      std::string why;
      if (deskew) {
        // Once, for every consumer below (as the ground-segmentation nodelet does it).
        using Status = ilg::ros_glue::DeskewOutcome::Status;
        const ilg::ros_glue::DeskewOutcome d =
            ilg::ros_glue::deskewCloud(*cloud, tf, map_frame, kPoseStepS, deskewer, deskewed);
        time_field = d.time_field;
        if (d.status == Status::kBadTimes) {
          drop("bad point times", "scan " + std::to_string(clouds) + ": " + d.message);
          continue;
        }
        if (d.status == Status::kNoTransform) {
          drop("no transform", "scan " + std::to_string(clouds) + ": " + d.message);
          continue;
        }
        if (d.status == Status::kDeskewed) {
          std::swap(*cloud, deskewed);  // our own copy from the bag, not a received message
          ++deskewed_clouds;
        }
      }
      const auto view = ilg::ros_glue::makeView(*cloud, &why);
      Eigen::Isometry3d sensor_in_base, sensor_in_map, base_in_map;
      try {
        const ros::Time st = cloud->header.stamp;
        sensor_in_base = tf2::transformToEigen(tf.lookupTransform(base_frame, cloud->header.frame_id, st));
        sensor_in_map = tf2::transformToEigen(tf.lookupTransform(map_frame, cloud->header.frame_id, st));
        base_in_map = tf2::transformToEigen(tf.lookupTransform(map_frame, base_frame, st));
      } catch (const std::exception& e) {  // tf2's, and ros::Time's on an out-of-range stamp
        drop("no transform", "scan " + std::to_string(clouds) + ": " + e.what());
        continue;
      }
      if (!view) {
        drop("bad layout", "scan " + std::to_string(clouds) + ": " + why);
        continue;
      }
      try {
        // LiDAR front end, as the ground-segmentation and free-space nodelets do it.
        segmenter.segment(*view, sensor_in_base, labels);
        sensor_msgs::PointCloud2 ground, nonground;
        ilg::ros_glue::selectPoints(*cloud, labels, static_cast<uint8_t>(core::GroundLabel::kGround), ground);
        ilg::ros_glue::selectPoints(*cloud, labels, static_cast<uint8_t>(core::GroundLabel::kNonGround), nonground);
        const auto gv = ilg::ros_glue::makeView(ground, &why), ov = ilg::ros_glue::makeView(nonground, &why);
        free_space.update(*ov, *gv, sensor_in_map, static_cast<int64_t>(cloud->header.stamp.toNSec()));
        // Objects, on the non-ground points.
        core::SweepPose pose;
        pose.sensor_in_base = sensor_in_base;
        pose.sensor_in_fixed = sensor_in_map;
        const core::ClusteringResult& clusters = clusterer.cluster(*ov, pose);
        tracker.update(static_cast<int64_t>(cloud->header.stamp.toNSec()), clusters.objects);
        // Intended path and AOI at the scan's ego pose, as the lane-map server does with ~sync_topic.
        const core::Point2 ego(base_in_map.translation().x(), base_in_map.translation().y());
        const double yaw = std::atan2(base_in_map.rotation()(1, 0), base_in_map.rotation()(0, 0));
        const bool on_route = follower.update(map, ego, yaw).status == core::RouteFollower::Status::Ok;
        routed += on_route ? 1 : 0;
        static const core::Route kNoRoute;
        const auto& route = follower.route();
        const auto& lane = follower.egoLane();
        const core::AreaOfInterest aoi =
            core::computeAreaOfInterest(map, route ? *route : kNoRoute, ego, yaw, 0.0, {}, lane ? &*lane : nullptr);
        const core::LocalOccupancyGrid& g = free_space.grid();
        core::GridView gview;
        gview.data = g.cells.data();
        gview.width = static_cast<int>(g.width);
        gview.height = static_cast<int>(g.height);
        gview.resolution = g.resolution_m;
        gview.origin = core::Point2(g.origin_x_m, g.origin_y_m);
        const core::LaneGridResult r =
            characterizer.characterize(map, aoi, gview, free_space.fieldOfView(), tracker.objects(),
                                       static_cast<int64_t>(cloud->header.stamp.toNSec()));
        for (const auto& gl : r.lanes) {
          for (const auto& c : gl.cells) {
            if (c.state != core::CellState::Hidden) continue;
            ++hidden_cells;
            hidden_proven += c.provably_empty ? 1 : 0;
          }
        }
        const std::string& restart = characterizer.hiddenSpace().lastReset();
        hidden_restarts += !restart.empty() && restart != "first frame" ? 1 : 0;
        ilg::LaneGrid lg;
        lg.header.stamp = cloud->header.stamp;
        lg.header.frame_id = map_frame;
        lg.status = aoi.ok() ? ilg::LaneGrid::OK : ilg::LaneGrid::DEGRADED;
        lg.status_message = "offline; AOI: " + aoi.message;
        ilg::ros_glue::toMsg(r, aoi, lg);
        out.write("/lane_grid", m.getTime(), lg);
        ilg::TrackedObjectArray objects;
        objects.header = lg.header;
        objects.source = "lidar_tracker";
        for (const auto& o : tracker.objects()) {
          ilg::TrackedObject om;
          ilg::ros_glue::toMsg(o, om);
          objects.objects.push_back(om);
        }
        out.write("/objects", m.getTime(), objects);
        ++grids;
      } catch (const core::Error& e) {  // a bad scan is dropped; the next one is processed
        drop("bad input", "scan " + std::to_string(clouds) + ": " + e.what());
      }
    }
    progress.finish();
    out.close();
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::string reasons;
    for (const auto& [kind, n] : drop_reasons)
      reasons += (reasons.empty() ? "" : ", ") + std::to_string(n) + " " + kind;
    if (!first_drop.empty()) std::fprintf(stderr, "offline_lane_grid: first dropped %s\n", first_drop.c_str());
    if (grids == 0 || routed == 0) {
      std::error_code ec;
      std::filesystem::remove(partial, ec);
      if (grids == 0) {
        std::fprintf(stderr, "offline_lane_grid: no scan of %d on %s could be characterized (%s)\n", clouds,
                     cloud_topic.c_str(), reasons.empty() ? "no scans" : reasons.c_str());
      } else {
        std::fprintf(stderr,
                     "offline_lane_grid: goal lane %lld cannot be reached from the ego's lanes in any of %d "
                     "scans: no intended path, every lane grid would be degraded\n",
                     static_cast<long long>(goal), grids);
      }
      return 1;
    }
    std::filesystem::rename(partial, out_path);
    if (!deskew) {
      std::printf("offline_lane_grid: deskew off (the default; --deskew turns it on)\n");
    } else {
      std::printf("offline_lane_grid: %zu of %d clouds deskewed (time field %s)\n", deskewed_clouds, clouds,
                  time_field.c_str());
    }
    std::printf("offline_lane_grid: hidden space: %zu of %zu Hidden cells provably empty (%.1f %%), %d restarts\n",
                hidden_proven, hidden_cells, hidden_cells > 0 ? 100.0 * hidden_proven / hidden_cells : 0.0,
                hidden_restarts);
    std::printf(
        "offline_lane_grid: %d clouds, %d lane grids (%d dropped%s%s%s), %d with a route to goal lane %lld, in %.2f s "
        "(%.1f scans/s) -> %s\n",
        clouds, grids, dropped, reasons.empty() ? "" : ": ", reasons.c_str(), "", routed, static_cast<long long>(goal),
        s, clouds / std::max(s, 1e-9), out_path.c_str());
    return 0;
  } catch (const std::exception& e) {
    std::error_code ec;
    std::filesystem::remove(partial, ec);
    std::fprintf(stderr, "offline_lane_grid: %s\n", e.what());
    return 1;
  }
}
