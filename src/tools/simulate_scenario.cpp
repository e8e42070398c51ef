// simulate_scenario MAP SCENARIO.yaml OUT.bag: runs a scenario (core::Simulator) and writes what the car would
// record, plus ground truth, to a rosbag. MAP "-" uses the scenario's own map. No roscore needed.
//
// Topics: /velodyne_points (sensor_msgs/PointCloud2, the ROS velodyne driver's x y z intensity ring time layout),
// /tf (map -> base_link at the scenario's tf rate), /tf_static (base_link -> velodyne), /ground_truth/objects
// (TrackedObjectArray), /ground_truth/labelled_points (the cloud plus uint8 label and int32 object_id),
// /ground_truth/lane_grid (LaneGrid of truth::LaneGridTruth: exact 2D visibility over the true world, the sensor's
// field of view and an ideal observer; docs/ground_truth.md. Only the cells and the lengths by state are filled:
// the per-lane planner summary stays 0 / -1).
// Exit codes: 0 bag written, 1 the scenario or map is unusable (the message names the field) or the bag cannot be
// written, 2 usage. Progress on stderr when it is a terminal.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include <geometry_msgs/TransformStamped.h>
#include <ros/time.h>
#include <rosbag/bag.h>
#include <sensor_msgs/PointCloud2.h>
#include <tf2_msgs/TFMessage.h>

#include "interaction_lane_grid/LaneGrid.h"
#include "interaction_lane_grid/TrackedObjectArray.h"
#include "interaction_lane_grid/core/aoi/area_of_interest.hpp"
#include "interaction_lane_grid/core/case_study/map_source.hpp"
#include "interaction_lane_grid/core/common/errors.hpp"
#include "interaction_lane_grid/core/sim/scenario.hpp"
#include "interaction_lane_grid/core/sim/simulator.hpp"
#include "interaction_lane_grid/ros/aoi_conversions.hpp"
#include "interaction_lane_grid/ros/object_conversions.hpp"
#include "interaction_lane_grid/ros/progress.hpp"
#include "interaction_lane_grid/truth/lane_grid_truth.hpp"

namespace core = interaction_lane_grid::core;
namespace ilg = interaction_lane_grid;

namespace {

ros::Time rosTime(int64_t ns) {
  ros::Time t;
  t.fromNSec(static_cast<uint64_t>(ns));
  return t;
}

geometry_msgs::TransformStamped transform(const Eigen::Isometry3d& T, const std::string& parent,
                                          const std::string& child, const ros::Time& stamp) {
  geometry_msgs::TransformStamped m;
  m.header.stamp = stamp;
  m.header.frame_id = parent;
  m.child_frame_id = child;
  m.transform.translation.x = T.translation().x();
  m.transform.translation.y = T.translation().y();
  m.transform.translation.z = T.translation().z();
  const Eigen::Quaterniond q(T.rotation());
  m.transform.rotation.x = q.x();
  m.transform.rotation.y = q.y();
  m.transform.rotation.z = q.z();
  m.transform.rotation.w = q.w();
  return m;
}

void addField(sensor_msgs::PointCloud2& c, const std::string& name, uint32_t offset, uint8_t type) {
  sensor_msgs::PointField f;
  f.name = name;
  f.offset = offset;
  f.datatype = type;
  f.count = 1;
  c.fields.push_back(f);
}

// The velodyne driver's layout (x y z intensity float32, ring uint16, time float32: 22 bytes), optionally with
// the truth appended (label uint8, object_id int32).
void toCloud(const std::vector<core::LidarPoint>& pts, bool truth, sensor_msgs::PointCloud2& c) {
  using PF = sensor_msgs::PointField;
  addField(c, "x", 0, PF::FLOAT32);
  addField(c, "y", 4, PF::FLOAT32);
  addField(c, "z", 8, PF::FLOAT32);
  addField(c, "intensity", 12, PF::FLOAT32);
  addField(c, "ring", 16, PF::UINT16);
  addField(c, "time", 18, PF::FLOAT32);
  c.point_step = 22;
  if (truth) {
    addField(c, "label", 22, PF::UINT8);
    addField(c, "object_id", 23, PF::INT32);
    c.point_step = 27;
  }
  c.height = 1;
  c.width = static_cast<uint32_t>(pts.size());
  c.row_step = c.width * c.point_step;
  c.is_bigendian = false;
  c.is_dense = true;
  c.data.resize(static_cast<std::size_t>(c.row_step));
  uint8_t* d = c.data.data();
  for (const auto& p : pts) {
    std::memcpy(d + 0, &p.x, 4);
    std::memcpy(d + 4, &p.y, 4);
    std::memcpy(d + 8, &p.z, 4);
    std::memcpy(d + 12, &p.intensity, 4);
    std::memcpy(d + 16, &p.ring, 2);
    std::memcpy(d + 18, &p.time, 4);
    if (truth) {
      d[22] = static_cast<uint8_t>(p.label);
      std::memcpy(d + 23, &p.object_id, 4);
    }
    d += c.point_step;
  }
}

// The ego's lane list as a route: each lane follows the previous one or is a lane change into it.
core::Route routeOf(const core::LaneMap& map, const std::vector<core::LaneId>& lanes, double start_s) {
  core::Route r;
  r.start_s = start_s;
  for (std::size_t i = 0; i < lanes.size(); ++i) {
    core::Transition via = core::Transition::Start;
    if (i > 0) {
      const auto& rel = map.relations(lanes[i - 1]);
      via = rel.left && rel.left->id == lanes[i]     ? core::Transition::ChangeLeft
            : rel.right && rel.right->id == lanes[i] ? core::Transition::ChangeRight
                                                     : core::Transition::Follow;
    }
    r.steps.push_back({lanes[i], via});
  }
  return r;
}

// The truth as a LaneGrid message (cells in the AOI's order, polygons from the AOI).
void truthToMsg(const ilg::truth::TruthGrid& t, const core::AreaOfInterest& aoi, ilg::LaneGrid& msg) {
  for (std::size_t li = 0; li < t.lanes.size(); ++li) {
    const ilg::truth::TruthLane& tl = t.lanes[li];
    const core::AoiLane& al = aoi.lanes[li];
    ilg::LaneGridLane m;
    m.lane = tl.lane;
    m.order = static_cast<uint8_t>(tl.order);
    m.type = static_cast<uint8_t>(tl.type);
    m.interaction_distance = al.interaction.distance;
    m.first_occupied_index = -1;
    m.first_occupied_object = -1;
    m.worst_case_arrival = -1.0;
    double* length[6] = {&m.free_length,   &m.occupied_length, &m.protected_length,
                         &m.safety_length, &m.hidden_length,   &m.unknown_length};
    for (std::size_t ci = 0; ci < tl.cells.size(); ++ci) {
      const ilg::truth::TruthCell& c = tl.cells[ci];
      ilg::LaneGridCell cm;
      cm.index = static_cast<uint32_t>(c.index);
      cm.state = static_cast<uint8_t>(c.state);
      cm.base_state = static_cast<uint8_t>(c.base);
      cm.free_fraction = static_cast<float>(c.free);
      cm.occupied_fraction = static_cast<float>(c.occupied);
      cm.hidden_fraction = static_cast<float>(c.hidden);
      cm.unknown_fraction = static_cast<float>(c.out_of_view);
      cm.s_begin = c.s_begin;
      cm.s_end = c.s_end;
      cm.distance = c.distance;
      cm.occupying_object = c.occupying_object;
      cm.cause_object = c.cause_object;
      cm.polygon = ilg::ros_glue::toPoint32(al.cells[ci].polygon);
      *length[static_cast<int>(c.state)] += c.s_end - c.s_begin;
      m.cells.push_back(std::move(cm));
    }
    msg.lanes.push_back(std::move(m));
  }
}

int usage() {
  std::fprintf(stderr,
               "usage: simulate_scenario MAP SCENARIO.yaml OUT.bag [--no-truth-grid] [--stamp-observer]\n"
               "  MAP  Lanelet2 file, builtin:NAME, or - for the scenario's own map\n"
               "  --stamp-observer  the truth's observer at the scan-start pose (default: along the sweep)\n");
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 4) return usage();
  const std::string map_arg = argv[1], scenario_path = argv[2], out_path = argv[3];
  bool truth_grid = true, sweep_observer = true;
  for (int i = 4; i < argc; ++i) {
    if (std::string(argv[i]) == "--no-truth-grid") {
      truth_grid = false;
    } else if (std::string(argv[i]) == "--stamp-observer") {
      sweep_observer = false;
    } else if (std::string(argv[i]) == "--sweep-observer") {  // the default; kept for older scripts
      sweep_observer = true;
    } else {
      std::fprintf(stderr, "simulate_scenario: unknown option %s\n", argv[i]);
      return usage();
    }
  }
  const std::string partial = out_path + ".partial";
  try {
    core::Scenario scenario = core::loadScenario(scenario_path);
    const core::LaneMap map = core::loadMapSource(map_arg == "-" ? scenario.map_source : map_arg);
    const core::Simulator sim(scenario, map);  // validates the scenario against the map
    const core::Route route = routeOf(map, scenario.ego.route, scenario.ego.start_station_m);
    // The truth's thresholds: the characterizer's default numbers (config/grid_characterizer.yaml), passed as
    // numbers; occupied_min_area = 0.25 grid cells of 0.2 m.
    ilg::truth::TruthParams tp;
    tp.occupied_min_area = 0.25 * 0.2 * 0.2;
    ilg::truth::LaneGridTruth truth(tp);

    ros::Time::init();
    rosbag::Bag bag(partial, rosbag::bagmode::Write);
    bag.setCompression(rosbag::compression::LZ4);
    const ros::Time t0 = rosTime(sim.stampAt(0.0));
    {
      tf2_msgs::TFMessage st;
      st.transforms.push_back(transform(sim.mount().baseToSensor(), "base_link", "velodyne", t0));
      // Latched, as tf2's static broadcaster publishes it, so a player's late subscribers still get it.
      auto header = boost::make_shared<ros::M_string>();
      // A custom connection header replaces rosbag's: it must carry the type fields too.
      (*header)["type"] = ros::message_traits::datatype<tf2_msgs::TFMessage>();
      (*header)["md5sum"] = ros::message_traits::md5sum<tf2_msgs::TFMessage>();
      (*header)["message_definition"] = ros::message_traits::definition<tf2_msgs::TFMessage>();
      (*header)["latching"] = "1";
      (*header)["callerid"] = "/simulate_scenario";
      bag.write("/tf_static", t0, st, header);
    }
    const int64_t scans = sim.scanCount(), tfs = sim.tfCount();
    if (scans <= 0) {
      throw core::ConfigError(scenario_path + ": duration: " + std::to_string(scenario.duration_s) +
                              " s is shorter than one scan (" + std::to_string(1.0 / sim.lidarSpec().rotation_rate_hz) +
                              " s)");
    }
    ilg::ros_glue::Progress progress("simulate_scenario", static_cast<std::size_t>(scans), "scans");
    int64_t next_tf = 0;
    // A driver publishes a cloud when its sweep is complete: a cloud stamped at its sweep's start is recorded one
    // sweep later, after the poses of its sweep (as a car's tf has them by then), so that a player hands the stack
    // what a car would.
    const int64_t sweep_ns = std::llround(sim.lidarSpec().sweepPeriod() * 1e9);
    core::Frame frame;
    std::size_t points = 0;
    for (int64_t k = 0; k < scans; ++k) {
      progress.update(static_cast<std::size_t>(k));
      sim.frame(k, &frame);
      const ros::Time stamp = rosTime(frame.stamp_ns);
      // tf up to and including this scan's end, before the cloud.
      for (; next_tf < tfs && sim.stampAt(sim.tfTime(next_tf)) <= frame.stamp_ns + sweep_ns; ++next_tf) {
        const core::EgoPose e = sim.egoAt(sim.tfTime(next_tf));
        tf2_msgs::TFMessage tf;
        tf.transforms.push_back(transform(e.base_in_world, "map", "base_link", rosTime(e.stamp_ns)));
        bag.write("/tf", rosTime(e.stamp_ns), tf);
      }
      sensor_msgs::PointCloud2 cloud, labelled;
      cloud.header.stamp = labelled.header.stamp = stamp;
      cloud.header.frame_id = labelled.header.frame_id = "velodyne";
      cloud.header.seq = labelled.header.seq = static_cast<uint32_t>(k);
      toCloud(frame.points, false, cloud);
      toCloud(frame.points, true, labelled);
      bag.write("/velodyne_points", rosTime(frame.stamp_ns + sweep_ns), cloud);
      bag.write("/ground_truth/labelled_points", stamp, labelled);
      points += frame.points.size();

      ilg::TrackedObjectArray objects;
      objects.header.stamp = stamp;
      objects.header.frame_id = "map";
      objects.source = "ground_truth";
      for (const auto& o : frame.truth) {
        ilg::TrackedObject m;
        ilg::ros_glue::toMsg(o, m);
        objects.objects.push_back(m);
      }
      bag.write("/ground_truth/objects", stamp, objects);

      if (truth_grid) {
        const core::AreaOfInterest aoi =
            core::computeAreaOfInterest(map, route, frame.ego.position, frame.ego.yaw, frame.ego.speed);
        const Eigen::Vector3d s = frame.sensor_start.translation();
        ilg::truth::TruthSensor sensor;
        sensor.position = core::Point2(s.x(), s.y());
        const Eigen::Vector3d x_axis = frame.sensor_start.rotation().col(0);
        sensor.yaw = std::atan2(x_axis.y(), x_axis.x());
        sensor.height = s.z() - frame.world.groundHeight(s.x(), s.y());
        sensor.elevations_rad = sim.lidarSpec().elevations_rad;
        sensor.max_range = sim.lidarSpec().max_range_m;
        sensor.min_range = sim.lidarSpec().min_range_m;
        // The observer follows the sweep (docs/ground_truth.md; the default since the stack's field of view follows
        // it too, issue 15): the sensor's exact poses every 10 ms. --stamp-observer: the scan-start pose only.
        if (sweep_observer) {
          const core::LidarSpec& spec = sim.lidarSpec();
          sensor.sweep_period_s = spec.sweepPeriod();
          sensor.start_azimuth_rad = spec.start_azimuth_rad;
          sensor.clockwise = spec.clockwise;
          const int poses = std::max(2, static_cast<int>(std::ceil(spec.sweepPeriod() / 0.01)) + 1);
          for (int j = 0; j < poses; ++j) {
            const double dt = spec.sweepPeriod() * j / (poses - 1);
            const Eigen::Isometry3d p = sim.sensorAt(frame.t_s + dt);
            const Eigen::Vector3d x = p.rotation().col(0);
            sensor.sweep.push_back(
                {dt, core::Point2(p.translation().x(), p.translation().y()), std::atan2(x.y(), x.x())});
          }
        }
        const ilg::truth::TruthGrid g =
            truth.compute(map, aoi, sensor, frame.world, frame.truth, static_cast<int64_t>(stamp.toNSec()));
        ilg::LaneGrid grid;
        grid.header.stamp = stamp;
        grid.header.frame_id = "map";
        grid.status = aoi.ok() ? ilg::LaneGrid::OK : ilg::LaneGrid::DEGRADED;
        char fov[96];
        std::snprintf(fov, sizeof(fov), "field of view %.1f..%.1f m; ", g.r_near, g.r_far);
        grid.status_message = std::string("ground truth (ideal observer); ") + fov + "AOI: " + aoi.message;
        truthToMsg(g, aoi, grid);
        bag.write("/ground_truth/lane_grid", stamp, grid);
      }
    }
    for (; next_tf < tfs; ++next_tf) {
      const core::EgoPose e = sim.egoAt(sim.tfTime(next_tf));
      tf2_msgs::TFMessage tf;
      tf.transforms.push_back(transform(e.base_in_world, "map", "base_link", rosTime(e.stamp_ns)));
      bag.write("/tf", rosTime(e.stamp_ns), tf);
    }
    progress.finish();
    bag.close();
    std::filesystem::rename(partial, out_path);
    std::printf("simulate_scenario: %s: %lld scans (%zu points), %lld tf poses, %.1f s -> %s\n", scenario.name.c_str(),
                static_cast<long long>(scans), points, static_cast<long long>(tfs), scenario.duration_s,
                out_path.c_str());
    return 0;
  } catch (const std::exception& e) {
    // No partial bag is left behind.
    std::error_code ec;
    std::filesystem::remove(partial, ec);
    std::fprintf(stderr, "simulate_scenario: %s\n", e.what());
    return 1;
  }
}
