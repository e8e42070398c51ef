// offline_lane_grid IN.bag OUT.bag --map MAP (--goal LANE | --route L1,L2,...) [--cloud-topic T] [--deskew]
//     [--config DIR] [--params FILE] [--hand-off messages|core]: runs the whole pipeline (ground segmentation, free
//     space, objects, route and AOI,
// characterizer: core::Pipeline, the stages the nodelets wrap one each) in one process over a recorded bag as fast as
// the CPU allows, and writes /lane_grid (LaneGrid) and /objects (TrackedObjectArray) to OUT.bag, for long recordings.
// The stages hand over through the nodelets' messages (ros_glue::MessageHandOff), so the LaneGrids are the stack's.
// tf comes from the bag's /tf and /tf_static.
// Parameters: the nodelets' own, read by the nodelets' loaders (ros/stage_params.hpp); their defaults without any.
// --config DIR reads DIR/ground_segmentation.yaml, free_space.yaml, objects.yaml, lane_map_server.yaml and
// grid_characterizer.yaml (those present; the layout of config/); --params FILE a YAML whose top-level keys are those
// five nodelet names, each holding that nodelet's private parameters (as `rosparam dump` gives them). Given several
// times, later ones override earlier ones per parameter; --map, --goal / --route and --deskew / --no-deskew override
// the files' map_path, goal_lanelet and deskew.
// --hand-off core: the stages hand core types over as they are, without the messages' float32 rounding (faster;
// LaneGrids that differ from the stack's in the last bits, as this tool's did before issue 19); messages (default).
// --route hands the route over as a mission planner does on the lane-map server's ~route (lane ids in driving
// order, checked for connectivity; its goal is its last lane); the route is re-planned to that goal if the ego
// leaves it.
// --deskew (the default, as the ground-segmentation nodelet's ~deskew): clouds with a per-point time field are
// deskewed to their stamp first (map -> sensor from the bag's tf over the sweep); --no-deskew: used as they are
// (docs/deskew.md).
// Exit codes: 0 done, 1 nothing usable (map, parameters, goal lane not in the map or never reachable, a broken route,
// cloud topic not in the bag, no scan characterized), 2 usage. Progress on stderr when it is a terminal.

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/PointCloud2.h>
#include <tf2/buffer_core.h>
#include <tf2_eigen/tf2_eigen.h>
#include <tf2_msgs/TFMessage.h>
#include <xmlrpcpp/XmlRpcValue.h>
#include <yaml-cpp/yaml.h>

#include "interaction_lane_grid/LaneGrid.h"
#include "interaction_lane_grid/TrackedObjectArray.h"
#include "interaction_lane_grid/core/case_study/map_source.hpp"
#include "interaction_lane_grid/core/common/errors.hpp"
#include "interaction_lane_grid/core/common/parse_number.hpp"
#include "interaction_lane_grid/core/pipeline/pipeline.hpp"
#include "interaction_lane_grid/ros/deskew_cloud.hpp"
#include "interaction_lane_grid/ros/lane_grid_conversions.hpp"
#include "interaction_lane_grid/ros/object_conversions.hpp"
#include "interaction_lane_grid/ros/pipeline_hand_off.hpp"
#include "interaction_lane_grid/ros/point_cloud.hpp"
#include "interaction_lane_grid/ros/progress.hpp"
#include "interaction_lane_grid/ros/stage_params.hpp"

namespace core = interaction_lane_grid::core;
namespace ilg = interaction_lane_grid;
namespace rg = interaction_lane_grid::ros_glue;

namespace {

int usage(const std::string& why) {
  std::fprintf(stderr,
               "offline_lane_grid: %s\nusage: offline_lane_grid IN.bag OUT.bag [--map MAP] (--goal LANE_ID | "
               "--route ID,ID,...) [--cloud-topic T] [--deskew | --no-deskew] [--config DIR] [--params FILE] "
               "[--hand-off messages|core]\n",
               why.c_str());
  return 2;
}

// The nodelets whose parameters the pipeline's stages take, by the node names of launch/stack.launch.
const std::vector<std::string> kNodelets{"ground_segmentation", "free_space", "objects", "lane_map_server",
                                         "grid_characterizer"};

bool isInteger(const std::string& t) {
  const std::size_t a = !t.empty() && (t[0] == '-' || t[0] == '+') ? 1 : 0;
  if (a >= t.size()) return false;
  for (std::size_t i = a; i < t.size(); ++i)
    if (!std::isdigit(static_cast<unsigned char>(t[i]))) return false;
  return true;
}

// [-+]digits[.digits][e[-+]digits] (at least one digit before the exponent), read whole by strtod.
bool isDecimal(const std::string& t) {
  bool digit = false;
  for (char c : t) {
    if (std::isdigit(static_cast<unsigned char>(c))) {
      digit = true;
    } else if (c != '-' && c != '+' && c != '.' && c != 'e' && c != 'E') {
      return false;
    }
  }
  if (!digit) return false;
  char* end = nullptr;
  std::strtod(t.c_str(), &end);
  return end == t.c_str() + t.size();
}

/// A YAML value as rosparam loads it into the parameter server: maps to structs, sequences to arrays, plain scalars
/// to bool (YAML 1.1 words), int (32-bit, as XmlRpc's; wider: double), double or string; quoted ones stay strings.
/// Nulls are absent (false).
bool toXmlRpc(const YAML::Node& n, XmlRpc::XmlRpcValue& out) {
  out = XmlRpc::XmlRpcValue();
  if (n.IsMap()) {
    out.begin();  // an empty struct stays a struct
    for (const auto& kv : n) {
      XmlRpc::XmlRpcValue v;
      if (toXmlRpc(kv.second, v)) out[kv.first.as<std::string>()] = v;
    }
    if (out.getType() != XmlRpc::XmlRpcValue::TypeStruct) out = XmlRpc::XmlRpcValue();
    return true;
  }
  if (n.IsSequence()) {
    out.setSize(static_cast<int>(n.size()));
    for (std::size_t i = 0; i < n.size(); ++i) {
      XmlRpc::XmlRpcValue v;
      toXmlRpc(n[i], v);
      out[static_cast<int>(i)] = v;
    }
    return true;
  }
  if (!n.IsScalar()) return false;
  const std::string text = n.Scalar();
  if (n.Tag() == "!") {
    out = text;
    return true;
  }
  std::string lower = text;
  std::transform(lower.begin(), lower.end(), lower.begin(), [](unsigned char c) { return std::tolower(c); });
  if (lower == "~" || lower == "null" || text.empty()) return false;
  if (lower == "true" || lower == "yes" || lower == "on") {
    out = true;
  } else if (lower == "false" || lower == "no" || lower == "off") {
    out = false;
  } else if (isInteger(text)) {
    const double d = std::stod(text);
    if (d >= -2147483648.0 && d <= 2147483647.0) {
      out = static_cast<int>(d);
    } else {
      out = text;  // a 64-bit lane id: laneIdParam reads it from a string
    }
  } else if (isDecimal(text)) {
    out = std::stod(text);
  } else if (lower == ".inf" || lower == "+.inf" || lower == "-.inf") {
    out = text[0] == '-' ? -HUGE_VAL : HUGE_VAL;
  } else if (lower == ".nan") {
    out = std::nan("");
  } else {
    out = text;
  }
  return true;
}

/// Sets every parameter of @p from in @p into (nested structs merged, as rosparam load does).
void overlay(XmlRpc::XmlRpcValue& into, XmlRpc::XmlRpcValue& from) {
  if (from.getType() != XmlRpc::XmlRpcValue::TypeStruct || into.getType() != XmlRpc::XmlRpcValue::TypeStruct) {
    into = from;
    return;
  }
  for (auto& kv : from) overlay(into[kv.first], kv.second);
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  std::string in_path, out_path, map_source, cloud_topic = "/velodyne_points";
  core::LaneId goal = 0;
  std::vector<core::LaneId> route_lanes;  // --route
  std::optional<bool> deskew;
  bool core_hand_off = false;                                    // --hand-off core
  std::vector<std::pair<std::string, std::string>> param_files;  // (--config | --params, path) in order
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
    } else if (args[i] == "--hand-off") {
      const std::string v = args[++i];
      if (v != "messages" && v != "core") return usage("--hand-off '" + v + "' must be messages or core");
      core_hand_off = v == "core";
    } else if (args[i] == "--cloud-topic") {
      cloud_topic = args[++i];
    } else if (args[i] == "--config" || args[i] == "--params") {
      param_files.emplace_back(args[i], args[i + 1]);
      ++i;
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
  if (goal != 0 && !route_lanes.empty()) return usage("--goal and --route exclude each other");
  if (goal == 0 && !route_lanes.empty()) goal = route_lanes.back();
  // The nodelets' parameters, read by their own loaders.
  std::map<std::string, XmlRpc::XmlRpcValue> trees;
  rg::GroundSegmentationNodeletParams gs;
  rg::FreeSpaceNodeletParams fs;
  rg::ObjectsNodeletParams ob;
  rg::LaneMapServerNodeletParams lms;
  rg::GridCharacterizerNodeletParams gc;
  try {
    for (auto& [kind, path] : param_files) {
      if (kind == "--config") {
        if (!std::filesystem::is_directory(path)) throw std::runtime_error("--config " + path + ": not a folder");
        for (const std::string& name : kNodelets) {
          const std::string file = path + "/" + name + ".yaml";
          if (!std::filesystem::exists(file)) continue;
          XmlRpc::XmlRpcValue v;
          toXmlRpc(YAML::LoadFile(file), v);
          overlay(trees[name], v);
        }
        continue;
      }
      XmlRpc::XmlRpcValue v;
      toXmlRpc(YAML::LoadFile(path), v);
      if (v.getType() != XmlRpc::XmlRpcValue::TypeStruct) {
        throw std::runtime_error("--params " + path + ": not a map of nodelet names to their parameters");
      }
      for (auto& kv : v) {
        if (std::find(kNodelets.begin(), kNodelets.end(), kv.first) == kNodelets.end()) {
          std::string known;
          for (const auto& n : kNodelets) known += " " + n;
          throw std::runtime_error("--params " + path + ": '" + kv.first + "' is not one of the nodelets:" + known);
        }
        overlay(trees[kv.first], kv.second);
      }
    }
    auto source = [&trees](const std::string& name) { return rg::ParamSource(trees[name], "/" + name); };
    gs = rg::loadGroundSegmentationParams(source("ground_segmentation"));
    fs = rg::loadFreeSpaceParams(source("free_space"));
    ob = rg::loadObjectsParams(source("objects"));
    lms = rg::loadLaneMapServerParams(source("lane_map_server"), false);
    gc = rg::loadGridCharacterizerParams(source("grid_characterizer"));
  } catch (const std::exception& e) {  // ParamError, YAML's
    std::fprintf(stderr, "offline_lane_grid: parameters: %s\n", e.what());
    return 1;
  }
  if (!map_source.empty()) lms.map_path = map_source;
  if (goal != 0) lms.stage.goal_lane = goal;
  if (!route_lanes.empty()) lms.stage.goal_lane = 0;  // the route's last lane (setRoute below)
  if (deskew) gs.stage.deskew = *deskew;
  map_source = lms.map_path;
  if (map_source.empty()) return usage("--map is required (or lane_map_server's map_path in the parameters)");
  if (goal == 0) goal = lms.stage.goal_lane;
  if (goal == 0) return usage("--goal or --route is required (or lane_map_server's goal_lanelet in the parameters)");
  // One process, one tf tree: every stage looks up the same two frames.
  const std::string map_frame = lms.map_frame, base_frame = gs.base_frame;
  for (const auto& [what, frame] :
       std::vector<std::pair<std::string, std::string>>{{"free_space/fixed_frame", fs.fixed_frame},
                                                        {"objects/fixed_frame", ob.fixed_frame},
                                                        {"ground_segmentation/fixed_frame", gs.fixed_frame}}) {
    if (frame != map_frame) {
      std::fprintf(stderr, "offline_lane_grid: parameters: %s = '%s' differs from lane_map_server/map_frame = '%s'\n",
                   what.c_str(), frame.c_str(), map_frame.c_str());
      return 1;
    }
  }
  for (const auto& [what, frame] : std::vector<std::pair<std::string, std::string>>{
           {"objects/base_frame", ob.base_frame}, {"lane_map_server/base_frame", lms.base_frame}}) {
    if (frame != base_frame) {
      std::fprintf(stderr,
                   "offline_lane_grid: parameters: %s = '%s' differs from ground_segmentation/base_frame = '%s'\n",
                   what.c_str(), frame.c_str(), base_frame.c_str());
      return 1;
    }
  }
  const std::string partial = out_path + ".partial";
  try {
    auto map = std::make_shared<const core::LaneMap>(core::loadMapSource(map_source, rg::mapOptions(lms)));
    if (map->find(goal) == nullptr) {
      std::fprintf(stderr, "offline_lane_grid: goal lane %lld is not in map %s (%zu lanes)\n",
                   static_cast<long long>(goal), map_source.c_str(), map->size());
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
    sensor_msgs::PointCloud2 deskewed;
    std::size_t deskewed_clouds = 0;
    std::string time_field;
    // The nodelets' stages in their order, handing over through their messages (bit for bit the stack's grids).
    const core::PipelineParams params{gs.stage, fs.stage, ob.stage, lms.stage, gc.stage};
    const rg::MessageHandOff hand_off;
    core::Pipeline pipeline(params, map, core_hand_off ? nullptr : &hand_off);
    if (!route_lanes.empty()) {
      core::RouteFailure why;
      auto given = pipeline.route().routeFromLanes(*map, route_lanes, &why);
      if (!given) {
        std::fprintf(stderr, "offline_lane_grid: --route refused: %s\n", why.reason.c_str());
        return 1;
      }
      pipeline.route().setRoute(std::move(*given));
    }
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
      if (gs.stage.deskew) {
        // Once, for every stage (as the ground-segmentation nodelet does it).
        using Status = ilg::ros_glue::DeskewOutcome::Status;
        const ilg::ros_glue::DeskewOutcome d = ilg::ros_glue::deskewCloud(
            *cloud, tf, gs.fixed_frame, gs.stage.deskew_pose_step_s, pipeline.ground().deskewer(), deskewed);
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
      core::ScanInput scan;
      try {
        const ros::Time st = cloud->header.stamp;
        scan.sensor_in_base = tf2::transformToEigen(tf.lookupTransform(base_frame, cloud->header.frame_id, st));
        scan.sensor_in_fixed = tf2::transformToEigen(tf.lookupTransform(map_frame, cloud->header.frame_id, st));
        rg::egoPose(tf.lookupTransform(map_frame, base_frame, st), scan.ego_xy, scan.ego_yaw);
      } catch (const std::exception& e) {  // tf2's, and ros::Time's on an out-of-range stamp
        drop("no transform", "scan " + std::to_string(clouds) + ": " + e.what());
        continue;
      }
      if (!view) {
        drop("bad layout", "scan " + std::to_string(clouds) + ": " + why);
        continue;
      }
      scan.cloud = *view;
      scan.stamp_ns = static_cast<int64_t>(cloud->header.stamp.toNSec());
      // The free space's field of view along the sweep: poses from the bag's tf, looked up as the nodelet does.
      scan.sweep_poses = [&tf, &map_frame, frame = cloud->header.frame_id, stamp = cloud->header.stamp](
                             const std::vector<double>& times, std::vector<core::PoseKnot>& knots) {
        return !ilg::ros_glue::lookupSweepPoses(tf, map_frame, frame, stamp, times, knots);
      };
      try {
        const core::ScanResult& r = pipeline.run(scan);
        routed += r.route.status == core::RouteFollower::Status::Ok ? 1 : 0;
        for (const auto& gl : r.lane_grid.lanes) {
          for (const auto& c : gl.cells) {
            if (c.state != core::CellState::Hidden) continue;
            ++hidden_cells;
            hidden_proven += c.provably_empty ? 1 : 0;
          }
        }
        const std::string& restart = pipeline.characterizer().characterizer().hiddenSpace().lastReset();
        hidden_restarts += !restart.empty() && restart != "first frame" ? 1 : 0;
        ilg::LaneGrid lg;
        lg.header.stamp = cloud->header.stamp;
        lg.header.frame_id = map_frame;
        lg.status = core::CharacterizerStage::coversPath(r.aoi) ? ilg::LaneGrid::OK : ilg::LaneGrid::DEGRADED;
        lg.status_message = "offline; AOI: " + r.aoi.message;
        ilg::ros_glue::toMsg(r.lane_grid, r.aoi, lg);
        out.write("/lane_grid", m.getTime(), lg);
        ilg::TrackedObjectArray objects;
        objects.header = lg.header;
        objects.source = "lidar_tracker";
        for (const auto& o : pipeline.objects().objects()) {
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
    if (!gs.stage.deskew) {
      std::printf("offline_lane_grid: deskew off (--no-deskew or deskew: false)\n");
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
