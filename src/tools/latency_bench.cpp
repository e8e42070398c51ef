// latency_bench BAG: replays a simulate_scenario bag into a running stack as live data (stamps moved to now), and
// reports the end-to-end latency from publishing each cloud to receiving its LaneGrid (p50, p99, p99.9, max) and the
// nodelet manager's CPU use over the run (from /proc). Run with launch/latency.launch. The clouds cross a socket
// into the manager, so the figures include their serialization and transport.
// latency_bench --in-manager (or ~in_manager true): the second mode, transport out of the figure. The
// LatencyPlayer nodelet replays the bag from inside the manager and measures there; this waits for its report on
// ~report_topic (default /latency_player/report) for up to ~timeout seconds (default 900) and prints it
// (launch/latency.launch mode:=in_manager).
// Exit codes: 0 measured, 1 the bag cannot be read, has no /velodyne_points, no LaneGrid came back, or the player
// reported an error or nothing in time, 2 usage.

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>
#include <string>
#include <vector>

#include <ros/ros.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/PointCloud2.h>
#include <std_msgs/String.h>
#include <tf2_msgs/TFMessage.h>
#include <xmlrpcpp/XmlRpcClient.h>

#include "interaction_lane_grid/LaneGrid.h"
#include "interaction_lane_grid/ros/latency_stats.hpp"

namespace ilg = interaction_lane_grid;

namespace {

// PID of a ROS node through its XML-RPC getPid.
int nodePid(const std::string& node) {
  XmlRpc::XmlRpcValue args, result, payload;
  args[0] = ros::this_node::getName();
  args[1] = node;
  if (!ros::master::execute("lookupNode", args, result, payload, true)) return -1;
  std::string uri = payload;
  const auto scheme = uri.find("://");
  if (scheme == std::string::npos) return -1;
  const auto host_begin = scheme + 3;
  const auto port_sep = uri.find(':', host_begin);
  if (port_sep == std::string::npos) return -1;
  const std::string host = uri.substr(host_begin, port_sep - host_begin);
  int port = 0;
  try {
    port = std::stoi(uri.substr(port_sep + 1));
  } catch (const std::exception&) {
    return -1;
  }
  XmlRpc::XmlRpcClient client(host.c_str(), port, "/");
  XmlRpc::XmlRpcValue req, res;
  req[0] = ros::this_node::getName();
  if (!client.execute("getPid", req, res) || res.size() < 3) return -1;
  return static_cast<int>(res[2]);
}

}  // namespace

/// The second mode: the LatencyPlayer nodelet's report, printed. Returns the exit code.
int printPlayerReport(ros::NodeHandle& pnh) {
  const std::string topic = pnh.param<std::string>("report_topic", "/latency_player/report");
  const double timeout_s = pnh.param<double>("timeout", 900.0);
  std::string report;
  ros::NodeHandle nh;
  auto sub = nh.subscribe<std_msgs::String>(topic, 1, [&](const std_msgs::String::ConstPtr& m) { report = m->data; });
  const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(timeout_s);
  while (ros::ok() && report.empty() && ros::WallTime::now() < deadline) {
    ros::spinOnce();
    ros::WallDuration(0.1).sleep();
  }
  if (report.empty()) {
    std::fprintf(stderr, "latency_bench: no report on %s within %.0f s (is the LatencyPlayer nodelet loaded?)\n",
                 topic.c_str(), timeout_s);
    return 1;
  }
  std::printf("latency_bench (in the manager) %s\n", report.c_str());
  return report.rfind("ok:", 0) == 0 ? 0 : 1;
}

int main(int argc, char** argv) {
  ros::init(argc, argv, "latency_bench");
  ros::NodeHandle nh, pnh("~");
  bool in_manager = pnh.param<bool>("in_manager", false);
  for (int i = 1; i < argc; ++i) in_manager = in_manager || std::string(argv[i]) == "--in-manager";
  if (in_manager) return printPlayerReport(pnh);
  std::string bag_path = pnh.param<std::string>("bag", "");
  if (argc > 1 && argv[1][0] != '_' && argv[1][0] != '-') bag_path = argv[1];
  const std::string manager = pnh.param<std::string>("manager", "/ilg_manager");
  if (bag_path.empty()) {
    std::fprintf(stderr, "usage: latency_bench BAG (or ~bag)\n");
    return 2;
  }
  ros::Publisher cloud_pub = nh.advertise<sensor_msgs::PointCloud2>("velodyne_points", 2);
  ros::Publisher tf_pub = nh.advertise<tf2_msgs::TFMessage>("/tf", 100);
  ros::Publisher static_pub = nh.advertise<tf2_msgs::TFMessage>("/tf_static", 1, true);
  std::mutex m;
  std::map<uint64_t, ros::WallTime> sent;
  std::vector<double> latency_ms;
  auto sub = nh.subscribe<ilg::LaneGrid>("lane_grid", 20, [&](const ilg::LaneGrid::ConstPtr& g) {
    const ros::WallTime now = ros::WallTime::now();
    std::lock_guard<std::mutex> l(m);
    auto it = sent.find(g->header.stamp.toNSec());
    if (it != sent.end() && g->status != ilg::LaneGrid::NO_OUTPUT)
      latency_ms.push_back((now - it->second).toSec() * 1e3);
  });
  ros::AsyncSpinner spinner(1);
  spinner.start();

  rosbag::Bag bag;
  try {
    bag.open(bag_path);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "latency_bench: cannot read %s: %s\n", bag_path.c_str(), e.what());
    return 1;
  }
  if (rosbag::View(bag, rosbag::TopicQuery("/velodyne_points")).size() == 0) {
    std::fprintf(stderr, "latency_bench: %s has no /velodyne_points messages\n", bag_path.c_str());
    return 1;
  }
  rosbag::View view(bag, rosbag::TopicQuery(std::vector<std::string>{"/velodyne_points", "/tf", "/tf_static"}));
  ros::WallDuration(2.0).sleep();  // connections
  const int pid = nodePid(manager);
  const ros::Time bag_start = view.getBeginTime();
  const ros::Time t0 = ros::Time::now() + ros::Duration(0.5);
  const ros::WallTime w0 = ros::WallTime::now() + ros::WallDuration(0.5);
  const double cpu0 = pid > 0 ? ilg::ros_glue::processCpuSeconds(std::to_string(pid)) : -1.0;
  int clouds = 0;
  try {
    for (const rosbag::MessageInstance& msg : view) {
      const ros::Duration rel = msg.getTime() - bag_start;
      const ros::WallTime due = w0 + ros::WallDuration(rel.toSec());
      const ros::WallTime now = ros::WallTime::now();
      if (due > now) (due - now).sleep();
      if (!ros::ok()) break;
      if (auto c = msg.instantiate<sensor_msgs::PointCloud2>()) {
        auto out = boost::make_shared<sensor_msgs::PointCloud2>(*c);
        out->header.stamp = t0 + (c->header.stamp - bag_start);
        {
          std::lock_guard<std::mutex> l(m);
          sent[out->header.stamp.toNSec()] = ros::WallTime::now();
        }
        cloud_pub.publish(out);
        ++clouds;
      } else if (auto tf = msg.instantiate<tf2_msgs::TFMessage>()) {
        for (auto& t : tf->transforms) t.header.stamp = t0 + (t.header.stamp - bag_start);
        (msg.getTopic() == "/tf_static" ? static_pub : tf_pub).publish(*tf);
      }
    }
  } catch (const std::exception& e) {  // a stamp ros::Time arithmetic cannot move (out of its 32-bit range), ...
    std::fprintf(stderr, "latency_bench: %s: %s\n", bag_path.c_str(), e.what());
    return 1;
  }
  ros::WallDuration(1.0).sleep();
  const double wall = (ros::WallTime::now() - w0).toSec();
  const double cpu = pid > 0 ? ilg::ros_glue::processCpuSeconds(std::to_string(pid)) - cpu0 : -1.0;
  spinner.stop();
  std::lock_guard<std::mutex> l(m);
  double mean = 0.0;
  for (double x : latency_ms) mean += x / std::max<std::size_t>(1, latency_ms.size());
  std::printf("latency_bench %s: %d clouds at 10 Hz, %zu lane grids\n", bag_path.c_str(), clouds, latency_ms.size());
  std::printf("  cloud published -> LaneGrid received [ms]: p50 %.2f  p99 %.2f  p99.9 %.2f  max %.2f  mean %.2f\n",
              ilg::ros_glue::percentile(latency_ms, 0.5), ilg::ros_glue::percentile(latency_ms, 0.99),
              ilg::ros_glue::percentile(latency_ms, 0.999),
              latency_ms.empty() ? 0.0 : *std::max_element(latency_ms.begin(), latency_ms.end()), mean);
  if (cpu >= 0.0) {
    std::printf("  nodelet manager %s (pid %d) CPU: %.1f %% of one core over %.1f s\n", manager.c_str(), pid,
                100.0 * cpu / wall, wall);
  } else {
    std::printf("  nodelet manager %s not found: no CPU figure\n", manager.c_str());
  }
  if (latency_ms.empty()) {
    std::fprintf(stderr, "latency_bench: no LaneGrid came back on %s for %d clouds (is the stack running?)\n",
                 sub.getTopic().c_str(), clouds);
    return 1;
  }
  return 0;
}
