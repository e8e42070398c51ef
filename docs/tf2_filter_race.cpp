// The heap corruption of issue 18 without RViz (docs/snapshot_stress.md): tf2 0.7.6's
// BufferCore::testTransformableRequests calls the tf2_ros::MessageFilters' callbacks after unlocking, through
// references into its callback map; a filter cleared or destroyed on another thread meanwhile is used after free.
// One thread like tf2_ros::TransformListener's (setTransform), the main thread like RViz's GUI thread (filters
// created, fed messages that wait for a transform, cleared, destroyed).
//   g++ -std=c++17 -g -O1 -fsanitize=address docs/tf2_filter_race.cpp -o build/tf2_filter_race \
//     -ltf2 -lmessage_filters -lroscpp -lrostime -lroscpp_serialization -lrosconsole -lboost_thread -lpthread
//   build/tf2_filter_race 20            # transforms applied on their own thread: heap-use-after-free within seconds
//   build/tf2_filter_race 20 serial     # applied on the main thread between the filters' work: clean
#include <atomic>
#include <cstdio>
#include <deque>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <geometry_msgs/PointStamped.h>
#include <geometry_msgs/TransformStamped.h>
#include <ros/callback_queue.h>
#include <tf2/buffer_core.h>
#include <tf2_ros/message_filter.h>

int main(int argc, char** argv) {
  const double seconds = argc > 1 ? std::atof(argv[1]) : 20.0;
  // "serial": the transforms are received on the other thread but applied on the main thread, between the filters'
  // work (what four_panel_view does: a TransformListener without a thread, its callbacks on the GUI thread).
  const bool serial = argc > 2 && std::string(argv[2]) == "serial";
  std::mutex pending_mutex;
  std::deque<geometry_msgs::TransformStamped> pending;
  ros::Time::init();
  tf2::BufferCore bc(ros::Duration(10.0));
  ros::CallbackQueue queue;
  std::atomic<bool> stop{false};
  std::atomic<int64_t> latest_ns{0};
  std::thread tf_thread([&] {
    for (int64_t i = 1; !stop; ++i) {
      geometry_msgs::TransformStamped t;
      t.header.frame_id = "map";
      t.child_frame_id = "base_link";
      t.header.stamp.fromNSec(1000000000000LL + i * 1000000LL);
      t.transform.rotation.w = 1.0;
      if (serial) {
        std::lock_guard<std::mutex> lock(pending_mutex);
        if (pending.size() < 1000) pending.push_back(t);
      } else {
        bc.setTransform(t, "tf_thread");
      }
      latest_ns = t.header.stamp.toNSec();
    }
  });
  const ros::WallTime end = ros::WallTime::now() + ros::WallDuration(seconds);
  long rounds = 0;
  while (ros::WallTime::now() < end) {
    std::vector<std::unique_ptr<tf2_ros::MessageFilter<geometry_msgs::PointStamped>>> filters;
    for (int f = 0; f < 16; ++f) {
      filters.emplace_back(new tf2_ros::MessageFilter<geometry_msgs::PointStamped>(bc, "map", 50, &queue));
      for (int m = 0; m < 20; ++m) {
        auto p = boost::make_shared<geometry_msgs::PointStamped>();
        p->header.frame_id = "base_link";
        p->header.stamp.fromNSec(latest_ns + 2000000LL);  // the next transforms make it transformable
        filters.back()->add(p);
      }
    }
    if (serial) {
      std::deque<geometry_msgs::TransformStamped> now;
      {
        std::lock_guard<std::mutex> lock(pending_mutex);
        now.swap(pending);
      }
      for (const auto& t : now) bc.setTransform(t, "tf_thread");
    }
    for (auto& f : filters) f->clear();  // RViz: Display::reset() on a fixed-frame change, a time reset
    filters.clear();                     // RViz: displays deleted (view closed)
    queue.clear();
    ++rounds;
  }
  stop = true;
  tf_thread.join();
  std::printf("tf2_filter_race: %ld rounds without a crash\n", rounds);
  return 0;
}
