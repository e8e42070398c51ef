// Latency player (issue 20, the end-to-end budget without transport): replays a simulate_scenario bag from inside
// the nodelet manager, so the clouds reach the stack's nodelets as shared pointers (no serialization, no socket), in
// a loop at the bag's own rate (stamps moved to now, one loop after the other) until `scans` clouds are out; it times
// each cloud from publishing to receiving its LaneGrid and publishes one report on ~report (std_msgs/String,
// latched): p50, p99, p99.9 and max of the latency and the manager process's CPU over the run, with and without the
// player's own thread. `latency_bench --in-manager` prints it (launch/latency.launch mode:=in_manager).
// With ~timeline true it also records the stack's stage timeline (ros/stage_timeline.hpp) and reports, per stage,
// when it began after the cloud was published and how long it ran (p50 / p99 over the scans), so that waits show as
// gaps between stages; ~timeline_csv PATH writes every entry (stage, stamp, begin and end after publishing, ms).

#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <map>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <nodelet/nodelet.h>
#include <ros/ros.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/PointCloud2.h>
#include <std_msgs/String.h>
#include <tf2_msgs/TFMessage.h>
#include <boost/make_shared.hpp>
#include <pluginlib/class_list_macros.hpp>

#include "interaction_lane_grid/LaneGrid.h"
#include "interaction_lane_grid/ros/latency_stats.hpp"
#include "interaction_lane_grid/ros/params.hpp"
#include "interaction_lane_grid/ros/stage_timeline.hpp"

namespace interaction_lane_grid {

class LatencyPlayerNodelet : public nodelet::Nodelet {
 public:
  struct Params {
    std::string bag;                               ///< a simulate_scenario bag (/velodyne_points, /tf, /tf_static)
    int scans = 300;                               ///< clouds to publish (the bag is looped) [-]
    double start_delay_s = 3.0;                    ///< wall time before the first cloud (the stack starts) [s]
    std::string cloud_topic = "/velodyne_points";  ///< where the clouds go
    std::string lane_grid_topic = "lane_grid";     ///< where their LaneGrids come back
    bool timeline = false;                         ///< report where each scan's time goes, stage by stage
    std::string timeline_csv;                      ///< every stage timeline entry into this file ("": none)
  };

  ~LatencyPlayerNodelet() override {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
  }

 private:
  struct Event {
    ros::Duration rel;  ///< after the bag's first message
    sensor_msgs::PointCloud2::ConstPtr cloud;
    tf2_msgs::TFMessage::ConstPtr tf;
    bool is_static = false;
  };

  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    report_pub_ = pnh.advertise<std_msgs::String>("report", 1, true);
    try {
      params_.bag = ros_glue::param(pnh, "bag", params_.bag);
      ros_glue::requireNonEmpty(pnh, "bag", params_.bag);
      params_.scans = ros_glue::param(pnh, "scans", params_.scans);
      ros_glue::requireInRange(pnh, "scans", params_.scans, 1, 1000000);
      params_.start_delay_s = ros_glue::param(pnh, "start_delay", params_.start_delay_s);
      ros_glue::requireInRange(pnh, "start_delay", params_.start_delay_s, 0.0, 600.0);
      params_.cloud_topic = ros_glue::param(pnh, "cloud_topic", params_.cloud_topic);
      ros_glue::requireNonEmpty(pnh, "cloud_topic", params_.cloud_topic);
      params_.lane_grid_topic = ros_glue::param(pnh, "lane_grid_topic", params_.lane_grid_topic);
      ros_glue::requireNonEmpty(pnh, "lane_grid_topic", params_.lane_grid_topic);
      params_.timeline = ros_glue::param(pnh, "timeline", params_.timeline);
      params_.timeline_csv = ros_glue::param(pnh, "timeline_csv", params_.timeline_csv);
      params_.timeline = params_.timeline || !params_.timeline_csv.empty();
      readBag();
    } catch (const std::exception& e) {
      NODELET_ERROR("latency_player not started: %s", e.what());
      publishReport(std::string("error: ") + e.what());
      return;
    }
    cloud_pub_ = nh.advertise<sensor_msgs::PointCloud2>(params_.cloud_topic, 2);
    tf_pub_ = nh.advertise<tf2_msgs::TFMessage>("/tf", 100);
    static_pub_ = nh.advertise<tf2_msgs::TFMessage>("/tf_static", 1, true);
    grid_sub_ = nh.subscribe(params_.lane_grid_topic, 20, &LatencyPlayerNodelet::onGrid, this);
    thread_ = std::thread(&LatencyPlayerNodelet::run, this);
  }

  void readBag() {
    rosbag::Bag bag;
    bag.open(params_.bag);  // throws rosbag::BagException naming the file
    rosbag::View view(bag, rosbag::TopicQuery(std::vector<std::string>{"/velodyne_points", "/tf", "/tf_static"}));
    if (view.size() == 0) throw std::runtime_error(params_.bag + " has no /velodyne_points, /tf or /tf_static");
    const ros::Time begin = view.getBeginTime();
    std::size_t clouds = 0;
    for (const rosbag::MessageInstance& m : view) {
      Event e;
      e.rel = m.getTime() - begin;
      if (auto c = m.instantiate<sensor_msgs::PointCloud2>()) {
        e.cloud = c;
        ++clouds;
      } else if (auto t = m.instantiate<tf2_msgs::TFMessage>()) {
        e.tf = t;
        e.is_static = m.getTopic() == "/tf_static";
      } else {
        continue;
      }
      events_.push_back(e);
    }
    if (clouds < 2) throw std::runtime_error(params_.bag + " has fewer than two /velodyne_points messages");
    bag_begin_ = begin;
    // One loop lasts the bag plus one cloud period, so the next loop's first cloud keeps the rate.
    loop_ = events_.back().rel + (events_.back().rel - events_.front().rel) * (1.0 / static_cast<double>(clouds - 1));
  }

  static double threadCpuSeconds() {
    timespec t{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
  }

  void onGrid(const LaneGrid::ConstPtr& g) {
    const auto now = std::chrono::steady_clock::now();
    std::lock_guard<std::mutex> lock(mutex_);
    const auto it = sent_.find(g->header.stamp.toNSec());
    if (it == sent_.end() || g->status == LaneGrid::NO_OUTPUT) return;
    latency_ms_.push_back(std::chrono::duration<double, std::milli>(now - it->second).count());
    if (params_.timeline) {
      received_ns_[it->first] = std::chrono::duration_cast<std::chrono::nanoseconds>(now.time_since_epoch()).count();
    }
    sent_.erase(it);
  }

  bool sleepUntil(std::chrono::steady_clock::time_point due) {
    while (!stop_ && ros::ok()) {
      const auto now = std::chrono::steady_clock::now();
      if (now >= due) return true;
      std::this_thread::sleep_for(
          std::min<std::chrono::steady_clock::duration>(due - now, std::chrono::milliseconds(50)));
    }
    return false;
  }

  void run() {
    using Clock = std::chrono::steady_clock;
    const auto start = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                          std::chrono::duration<double>(params_.start_delay_s));
    if (!sleepUntil(start)) return;
    const ros::Time t0 = ros::Time::now();
    if (params_.timeline) ros_glue::StageTimeline::instance().enable(true);
    const double cpu0 = ros_glue::processCpuSeconds(), own0 = threadCpuSeconds();
    int clouds = 0;
    bool static_sent = false;
    for (int loop = 0; clouds < params_.scans; ++loop) {
      const ros::Duration offset = loop_ * static_cast<double>(loop);
      for (const Event& e : events_) {
        if (clouds >= params_.scans) break;
        const ros::Duration rel = offset + e.rel;
        if (!sleepUntil(start +
                        std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(rel.toSec())))) {
          return;
        }
        if (e.cloud) {
          auto out = boost::make_shared<sensor_msgs::PointCloud2>(*e.cloud);
          out->header.stamp = t0 + offset + (e.cloud->header.stamp - bag_begin_);
          {
            std::lock_guard<std::mutex> lock(mutex_);
            const auto now = Clock::now();
            sent_[out->header.stamp.toNSec()] = now;
            if (params_.timeline) {
              published_ns_[out->header.stamp.toNSec()] =
                  std::chrono::duration_cast<std::chrono::nanoseconds>(now.time_since_epoch()).count();
            }
          }
          cloud_pub_.publish(out);
          ++clouds;
        } else if (e.tf) {
          if (e.is_static && static_sent) continue;
          auto out = boost::make_shared<tf2_msgs::TFMessage>(*e.tf);
          for (auto& t : out->transforms) t.header.stamp = t0 + offset + (t.header.stamp - bag_begin_);
          (e.is_static ? static_pub_ : tf_pub_).publish(out);
          static_sent = static_sent || e.is_static;
        }
      }
    }
    if (!sleepUntil(Clock::now() + std::chrono::seconds(1))) return;  // the last grids
    const double wall = std::chrono::duration<double>(Clock::now() - start).count();
    const double cpu = ros_glue::processCpuSeconds() - cpu0, own = threadCpuSeconds() - own0;
    std::vector<double> latency;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      latency = latency_ms_;
    }
    double mean = 0.0;
    for (double x : latency) mean += x / static_cast<double>(std::max<std::size_t>(1, latency.size()));
    char text[1024];
    std::snprintf(text, sizeof(text),
                  "%s: %s, %d clouds at the bag's rate from inside the manager, %zu lane grids\n"
                  "  cloud published -> LaneGrid received [ms]: p50 %.2f  p99 %.2f  p99.9 %.2f  max %.2f  mean %.2f\n"
                  "  manager process CPU: %.1f %% of one core over %.1f s (%.1f %% without this player's thread)",
                  latency.empty() ? "error" : "ok", params_.bag.c_str(), clouds, latency.size(),
                  ros_glue::percentile(latency, 0.5), ros_glue::percentile(latency, 0.99),
                  ros_glue::percentile(latency, 0.999),
                  latency.empty() ? 0.0 : *std::max_element(latency.begin(), latency.end()), mean, 100.0 * cpu / wall,
                  wall, 100.0 * (cpu - own) / wall);
    std::string report = text;
    if (params_.timeline) {
      ros_glue::StageTimeline::instance().enable(false);
      report += timelineReport(ros_glue::StageTimeline::instance().take());
    }
    NODELET_INFO("%s", report.c_str());
    publishReport(report);
  }

  // Per stage: when it began after its cloud was published and how long it ran, p50 / p99 over the scans whose
  // LaneGrid came back; the LaneGrid's arrival at this player last.
  std::string timelineReport(const std::vector<ros_glue::StageTimeline::Entry>& entries) {
    std::map<uint64_t, int64_t> published, received;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      published = published_ns_;
      received = received_ns_;
    }
    std::FILE* csv = params_.timeline_csv.empty() ? nullptr : std::fopen(params_.timeline_csv.c_str(), "w");
    if (csv != nullptr) std::fprintf(csv, "stage,stamp_ns,begin_ms,end_ms,cpu_ms\n");
    struct Sample {
      std::vector<double> begin, duration, cpu;  // [ms]
    };
    std::vector<std::string> order;  // stages in the order first seen
    std::map<std::string, Sample> by_stage;
    auto add = [&](const std::string& stage, uint64_t stamp, int64_t begin, int64_t end, int64_t cpu) {
      const auto p = published.find(stamp);
      if (p == published.end() || received.count(stamp) == 0) return;  // a scan without its LaneGrid
      const double b = 1e-6 * static_cast<double>(begin - p->second), e = 1e-6 * static_cast<double>(end - p->second);
      if (by_stage.count(stage) == 0) order.push_back(stage);
      Sample& s = by_stage[stage];
      s.begin.push_back(b);
      s.duration.push_back(e - b);
      s.cpu.push_back(1e-6 * static_cast<double>(cpu));
      if (csv != nullptr) {
        std::fprintf(csv, "%s,%llu,%.4f,%.4f,%.4f\n", stage.c_str(), static_cast<unsigned long long>(stamp), b, e,
                     1e-6 * static_cast<double>(cpu));
      }
    };
    for (const auto& e : entries) add(e.stage, e.stamp_ns, e.begin_ns, e.end_ns, e.cpu_ns);
    for (const auto& r : received) add("lane_grid received by the player", r.first, r.second, r.second, 0);
    if (csv != nullptr) std::fclose(csv);
    std::string out =
        "\n  stage timeline [ms after the cloud was published]: begin p50 / p99, duration p50 / p99, CPU p50 / mean";
    char line[256];
    for (const auto& stage : order) {
      const Sample& v = by_stage[stage];
      double cpu_mean = 0.0;
      for (double c : v.cpu) cpu_mean += c / static_cast<double>(v.cpu.size());
      std::snprintf(line, sizeof(line), "\n    %-42s %7.3f / %7.3f  %7.3f / %7.3f  %6.3f / %6.3f  (%zu)", stage.c_str(),
                    ros_glue::percentile(v.begin, 0.5), ros_glue::percentile(v.begin, 0.99),
                    ros_glue::percentile(v.duration, 0.5), ros_glue::percentile(v.duration, 0.99),
                    ros_glue::percentile(v.cpu, 0.5), cpu_mean, v.begin.size());
      out += line;
    }
    return out;
  }

  void publishReport(const std::string& text) {
    std_msgs::String msg;
    msg.data = text;
    report_pub_.publish(msg);
  }

  Params params_;
  std::vector<Event> events_;
  ros::Time bag_begin_;
  ros::Duration loop_;
  ros::Publisher cloud_pub_, tf_pub_, static_pub_, report_pub_;
  ros::Subscriber grid_sub_;
  std::mutex mutex_;
  std::map<std::uint64_t, std::chrono::steady_clock::time_point> sent_;
  std::vector<double> latency_ms_;
  std::map<std::uint64_t, int64_t> published_ns_, received_ns_;  // per stamp, steady clock (~timeline)
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace interaction_lane_grid

PLUGINLIB_EXPORT_CLASS(interaction_lane_grid::LatencyPlayerNodelet, nodelet::Nodelet)
