// One tf buffer per process (see shared_tf.test): what sharing keeps the same for every nodelet, and what it shares.

#include <atomic>
#include <chrono>
#include <map>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <geometry_msgs/TransformStamped.h>
#include <gtest/gtest.h>
#include <ros/ros.h>
#include <tf2_msgs/TFMessage.h>

#include "interaction_lane_grid/ros/shared_tf.hpp"

namespace rg = interaction_lane_grid::ros_glue;

namespace {

geometry_msgs::TransformStamped transform(const std::string& parent, const std::string& child, double stamp_s,
                                          double x) {
  geometry_msgs::TransformStamped t;
  t.header.frame_id = parent;
  t.header.stamp = ros::Time(stamp_s);
  t.child_frame_id = child;
  t.transform.translation.x = x;
  t.transform.rotation.w = 1.0;
  return t;
}

/// Waits until @p ok holds or 10 s passed.
template <typename F>
bool eventually(F ok) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (std::chrono::steady_clock::now() < until) {
    if (ok()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return ok();
}

TEST(SharedTf, SameSettingsShareOtherSettingsDoNot) {
  ros::NodeHandle a("stage_a"), b("stage_b");
  ASSERT_EQ(rg::sharedTfCount(), 0u);
  auto ta = rg::sharedTf(a, 1.0);
  auto tb = rg::sharedTf(b, 1.0);
  EXPECT_EQ(ta.get(), tb.get()) << "two nodelets with the default settings must share one buffer";
  EXPECT_EQ(rg::sharedTfCount(), 1u);
  auto gap = rg::sharedTf(a, 5.0);
  EXPECT_NE(gap.get(), ta.get()) << "another ~tf_max_gap must get a feed of its own";
  ros::NodeHandle remapped("stage_c", ros::M_string{{"/tf", "/tf_other"}});
  auto other = rg::sharedTf(remapped, 1.0);
  EXPECT_NE(other.get(), ta.get()) << "a remapped /tf must get a feed of its own";
  EXPECT_EQ(rg::sharedTfCount(), 3u);
  gap.reset();
  other.reset();
  ta.reset();
  EXPECT_EQ(rg::sharedTfCount(), 1u) << "still held by the second nodelet";
  tb.reset();
  EXPECT_EQ(rg::sharedTfCount(), 0u) << "the last holder's release must destroy the feed";
  // Created afresh after every holder went.
  auto again = rg::sharedTf(a, 1.0);
  EXPECT_EQ(rg::sharedTfCount(), 1u);
}

TEST(SharedTf, EveryHolderSeesTheTransformsFromManyThreads) {
  ros::NodeHandle nh;
  ros::Publisher pub = nh.advertise<tf2_msgs::TFMessage>("/tf", 100);
  std::vector<std::shared_ptr<rg::SharedTf>> holders;
  for (int i = 0; i < 5; ++i) holders.push_back(rg::sharedTf(ros::NodeHandle("stage_" + std::to_string(i)), 1.0));
  rg::SharedTf& tf = *holders.front();
  ASSERT_TRUE(eventually([&] { return pub.getNumSubscribers() > 0; }));
  // The five lookups at once, each waiting (with a timeout, as the nodelets do) for a transform still to come.
  const double t0 = ros::WallTime::now().toSec();
  std::atomic<int> found{0};
  std::vector<std::thread> lookups;
  for (int i = 0; i < 5; ++i) {
    lookups.emplace_back([&, i] {
      try {
        const auto t = holders[i]->buffer().lookupTransform("map", "velodyne", ros::Time(t0 + 0.5), ros::Duration(8.0));
        if (std::abs(t.transform.translation.x - 5.5) < 1e-9) ++found;
      } catch (const std::exception& e) {
        ADD_FAILURE() << "lookup " << i << ": " << e.what();
      }
    });
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  for (int k = 0; k <= 20; ++k) {
    tf2_msgs::TFMessage m;
    m.transforms.push_back(transform("map", "velodyne", t0 + 0.05 * k, 0.5 + 0.5 * k));  // x = 5.5 at t0 + 0.5
    pub.publish(m);
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  for (std::thread& t : lookups) t.join();
  EXPECT_EQ(found.load(), 5) << "every holder's lookup must see the shared feed's transforms";
  // Every holder is the one buffer: the feed inserted each message once.
  for (const auto& h : holders) EXPECT_EQ(&h->buffer(), &tf.buffer());
  EXPECT_GE(tf.feed().version(), 21u);
}

}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "shared_tf_test");
  return RUN_ALL_TESTS();
}
