// dynamic_reconfigure of a running nodelet (see live_params.test): ~set_parameters changes the ground segmentation's
// ground_threshold, its output follows; a bad value is rejected naming the parameter, with nothing changed.

#include <atomic>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include <dynamic_reconfigure/Reconfigure.h>
#include <gtest/gtest.h>
#include <ros/ros.h>
#include <sensor_msgs/PointCloud2.h>
#include <boost/make_shared.hpp>

namespace {

// Flat ground 1.85 m below the sensor (the mount's height), with 0.25 m high bumps on it.
sensor_msgs::PointCloud2::Ptr cloudWithBumps(int* bumps) {
  std::vector<float> xyz;
  for (double x = 3.0; x <= 25.0; x += 0.2) {
    for (double y = -6.0; y <= 6.0; y += 0.2) {
      const bool bump = x >= 10.0 && x < 11.0 && y >= 1.0 && y < 2.0;
      xyz.insert(xyz.end(), {static_cast<float>(x), static_cast<float>(y), bump ? -1.6f : -1.85f});
      if (bump) ++*bumps;
    }
  }
  auto c = boost::make_shared<sensor_msgs::PointCloud2>();
  c->header.frame_id = "velodyne";
  c->height = 1;
  c->width = static_cast<uint32_t>(xyz.size() / 3);
  const char* names[] = {"x", "y", "z"};
  for (int i = 0; i < 3; ++i) {
    sensor_msgs::PointField f;
    f.name = names[i];
    f.offset = static_cast<uint32_t>(4 * i);
    f.datatype = sensor_msgs::PointField::FLOAT32;
    f.count = 1;
    c->fields.push_back(f);
  }
  c->point_step = 12;
  c->row_step = 12 * c->width;
  c->is_dense = true;
  c->data.resize(c->row_step);
  std::memcpy(c->data.data(), xyz.data(), c->data.size());
  return c;
}

class LiveParams : public testing::Test {
 protected:
  void SetUp() override {
    pub_ = nh_.advertise<sensor_msgs::PointCloud2>("/velodyne_points", 2);
    sub_ = nh_.subscribe<sensor_msgs::PointCloud2>("/points_nonground", 5, [this](const auto& m) {
      last_nonground_ = static_cast<int>(m->width);
    });
    cloud_ = cloudWithBumps(&bumps_);
  }
  // Publishes clouds until one published after this call comes back; its non-ground point count (-1: none came).
  int nongroundNow() {
    last_nonground_ = -1;
    const ros::WallTime end = ros::WallTime::now() + ros::WallDuration(20.0);
    while (ros::WallTime::now() < end) {
      auto c = boost::make_shared<sensor_msgs::PointCloud2>(*cloud_);
      c->header.stamp = ros::Time::now();
      pub_.publish(c);
      ros::WallDuration(0.2).sleep();
      ros::spinOnce();
      if (last_nonground_ >= 0 && ++replies_ >= 2) {  // the second reply: surely after the change
        replies_ = 0;
        return last_nonground_;
      }
    }
    return -1;
  }
  dynamic_reconfigure::Config set(const std::string& name, double value) {
    dynamic_reconfigure::Reconfigure srv;
    dynamic_reconfigure::DoubleParameter d;
    d.name = name;
    d.value = value;
    srv.request.config.doubles.push_back(d);
    EXPECT_TRUE(ros::service::call("/ground_segmentation/set_parameters", srv));
    return srv.response.config;
  }
  static double valueOf(const dynamic_reconfigure::Config& c, const std::string& name) {
    for (const auto& d : c.doubles)
      if (d.name == name) return d.value;
    return -1e300;
  }
  static std::string rejected(const dynamic_reconfigure::Config& c) {
    for (const auto& s : c.strs)
      if (s.name == "rejected") return s.value;
    return "";
  }

  ros::NodeHandle nh_;
  ros::Publisher pub_;
  ros::Subscriber sub_;
  sensor_msgs::PointCloud2::Ptr cloud_;
  int bumps_ = 0;
  int replies_ = 0;
  std::atomic<int> last_nonground_{-1};
};

}  // namespace

TEST_F(LiveParams, GroundThresholdChangesTheOutputAndBadValuesAreRejected) {
  ASSERT_TRUE(ros::service::waitForService("/ground_segmentation/set_parameters", ros::Duration(30.0)));
  ASSERT_GT(bumps_, 10);
  // The configured 0.2 m: the 0.25 m bumps are obstacles.
  const int before = nongroundNow();
  ASSERT_GT(before, 0) << "bump points are non-ground at ground_threshold 0.2";
  // Raised live to 0.4 m: they are ground.
  dynamic_reconfigure::Config c = set("ground_threshold", 0.4);
  EXPECT_EQ(rejected(c), "");
  EXPECT_DOUBLE_EQ(valueOf(c, "ground_threshold"), 0.4);
  double on_server = 0.0;
  EXPECT_TRUE(ros::param::get("/ground_segmentation/ground_threshold", on_server));
  EXPECT_DOUBLE_EQ(on_server, 0.4);
  const int after = nongroundNow();
  ASSERT_GE(after, 0);
  EXPECT_LT(after, before) << "bump points that were non-ground are ground now (" << bumps_ << " bump points)";
  std::printf("[ report ] non-ground points: %d at ground_threshold 0.2, %d at 0.4 (%d bump points)\n", before, after,
              bumps_);
  // Out of its range (the loader's: (0, 100] m): rejected naming it, nothing changed.
  c = set("ground_threshold", -1.0);
  EXPECT_NE(rejected(c).find("ground_threshold"), std::string::npos) << rejected(c);
  EXPECT_DOUBLE_EQ(valueOf(c, "ground_threshold"), 0.4);
  EXPECT_TRUE(ros::param::get("/ground_segmentation/ground_threshold", on_server));
  EXPECT_DOUBLE_EQ(on_server, 0.4);
  EXPECT_EQ(nongroundNow(), after);
  // A parameter that is not live is named too.
  c = set("no_such_parameter", 1.0);
  EXPECT_NE(rejected(c).find("no_such_parameter"), std::string::npos) << rejected(c);
  // Back to 0.2 m: obstacles again.
  c = set("ground_threshold", 0.2);
  EXPECT_EQ(rejected(c), "");
  EXPECT_EQ(nongroundNow(), before);
}

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "live_params_test");
  return RUN_ALL_TESTS();
}
