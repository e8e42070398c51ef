// offline_lane_grid IN.bag OUT.bag --map MAP --goal LANE [--cloud-topic T]: runs the whole pipeline (ground
// segmentation, free space, objects, AOI, characterizer) in one process over a recorded bag as fast as the CPU
// allows, with the same core code and default parameters as the nodelets, and writes /lane_grid (LaneGrid) and
// /objects (TrackedObjectArray) to OUT.bag, for long recordings. tf comes from the bag's /tf and /tf_static.

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <optional>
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
#include "interaction_lane_grid/core/area_of_interest.hpp"
#include "interaction_lane_grid/core/clustering.hpp"
#include "interaction_lane_grid/core/errors.hpp"
#include "interaction_lane_grid/core/free_space.hpp"
#include "interaction_lane_grid/core/ground_segmentation.hpp"
#include "interaction_lane_grid/core/lane_grid.hpp"
#include "interaction_lane_grid/core/map_source.hpp"
#include "interaction_lane_grid/core/routing.hpp"
#include "interaction_lane_grid/core/tracking.hpp"
#include "interaction_lane_grid/ros/lane_grid_conversions.hpp"
#include "interaction_lane_grid/ros/object_conversions.hpp"
#include "interaction_lane_grid/ros/point_cloud.hpp"

namespace core = interaction_lane_grid::core;
namespace ilg = interaction_lane_grid;

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  std::string in_path, out_path, map_source, cloud_topic = "/velodyne_points";
  std::string map_frame = "map", base_frame = "base_link";
  core::LaneId goal = 0;
  for (std::size_t i = 0; i < args.size(); ++i) {
    auto value = [&]() { return i + 1 < args.size() ? args[++i] : std::string(); };
    if (args[i] == "--map")
      map_source = value();
    else if (args[i] == "--goal")
      goal = std::stoll(value());
    else if (args[i] == "--cloud-topic")
      cloud_topic = value();
    else if (in_path.empty())
      in_path = args[i];
    else if (out_path.empty())
      out_path = args[i];
  }
  if (in_path.empty() || out_path.empty() || map_source.empty() || goal == 0) {
    std::fprintf(stderr, "usage: offline_lane_grid IN.bag OUT.bag --map MAP --goal LANE_ID [--cloud-topic T]\n");
    return 2;
  }
  const std::string partial = out_path + ".partial";
  try {
    const core::LaneMap map = core::loadMapSource(map_source);
    rosbag::Bag in(in_path);
    // tf of the whole recording (the INS's map -> base_link and the mounting).
    tf2::BufferCore tf(ros::Duration(1e6));
    for (const rosbag::MessageInstance& m :
         rosbag::View(in, rosbag::TopicQuery(std::vector<std::string>{"/tf", "/tf_static"}))) {
      if (auto t = m.instantiate<tf2_msgs::TFMessage>()) {
        for (const auto& x : t->transforms) tf.setTransform(x, "bag", m.getTopic() == "/tf_static");
      }
    }
    core::GroundSegmenter segmenter;
    core::FreeSpaceEstimator free_space;
    core::Clusterer clusterer;
    core::Tracker tracker;
    core::LaneGridCharacterizer characterizer;
    std::optional<core::Route> route;
    std::vector<uint8_t> labels;
    ros::Time::init();
    rosbag::Bag out(partial, rosbag::bagmode::Write);
    out.setCompression(rosbag::compression::LZ4);
    int clouds = 0, grids = 0, dropped = 0;
    const auto t0 = std::chrono::steady_clock::now();
    for (const rosbag::MessageInstance& m : rosbag::View(in, rosbag::TopicQuery(cloud_topic))) {
      auto cloud = m.instantiate<sensor_msgs::PointCloud2>();
      if (!cloud) continue;
      ++clouds;
      std::string why;
      const auto view = ilg::ros_glue::makeView(*cloud, &why);
      Eigen::Isometry3d sensor_in_base, sensor_in_map, base_in_map;
      try {
        const ros::Time st = cloud->header.stamp;
        sensor_in_base = tf2::transformToEigen(tf.lookupTransform(base_frame, cloud->header.frame_id, st));
        sensor_in_map = tf2::transformToEigen(tf.lookupTransform(map_frame, cloud->header.frame_id, st));
        base_in_map = tf2::transformToEigen(tf.lookupTransform(map_frame, base_frame, st));
      } catch (const tf2::TransformException& e) {
        ++dropped;
        continue;
      }
      if (!view) {
        ++dropped;
        continue;
      }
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
      if (route && !core::advanceRoute(map, *route, ego, yaw)) route.reset();
      if (!route) {
        if (const auto mp = map.matchPose(ego, yaw)) route = core::planRoute(map, mp->lane, goal, {}, mp->s);
      }
      static const core::Route kNoRoute;
      const core::AreaOfInterest aoi = core::computeAreaOfInterest(map, route ? *route : kNoRoute, ego, yaw, 0.0);
      const core::LocalOccupancyGrid& g = free_space.grid();
      core::GridView gview;
      gview.data = g.cells.data();
      gview.width = static_cast<int>(g.width);
      gview.height = static_cast<int>(g.height);
      gview.resolution = g.resolution_m;
      gview.origin = core::Point2(g.origin_x_m, g.origin_y_m);
      const core::LaneGridResult r =
          characterizer.characterize(map, aoi, gview, free_space.fieldOfView(), tracker.objects());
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
    }
    out.close();
    std::filesystem::rename(partial, out_path);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf(
        "offline_lane_grid: %d clouds, %d lane grids (%d dropped: no transform or bad layout) in %.2f s "
        "(%.1f scans/s) -> %s\n",
        clouds, grids, dropped, s, clouds / std::max(s, 1e-9), out_path.c_str());
    return grids > 0 ? 0 : 1;
  } catch (const std::exception& e) {
    std::error_code ec;
    std::filesystem::remove(partial, ec);
    std::fprintf(stderr, "offline_lane_grid: %s\n", e.what());
    return 1;
  }
}
