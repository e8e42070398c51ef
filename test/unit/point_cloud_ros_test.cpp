// PointCloud2 -> core view: layouts the nodelets must accept or reject (with a reason naming the problem).

#include <cstring>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <sensor_msgs/PointCloud2.h>

#include "interaction_lane_grid/ros/point_cloud.hpp"

namespace rg = interaction_lane_grid::ros_glue;
using sensor_msgs::PointField;

namespace {
sensor_msgs::PointCloud2 cloud(const std::vector<std::pair<std::string, uint8_t>>& fields, uint32_t step, uint32_t n) {
  sensor_msgs::PointCloud2 c;
  uint32_t off = 0;
  for (const auto& [name, type] : fields) {
    PointField f;
    f.name = name;
    f.offset = off;
    f.datatype = type;
    f.count = 1;
    off += type == PointField::UINT16 ? 2 : type == PointField::UINT8 ? 1 : 4;
    c.fields.push_back(f);
  }
  c.point_step = step;
  c.width = n;
  c.height = 1;
  c.row_step = step * n;
  c.data.assign(static_cast<std::size_t>(step) * n, 0);
  return c;
}
}  // namespace

TEST(PointCloudView, VelodyneLayoutIsReadInPlace) {
  auto c = cloud({{"x", PointField::FLOAT32},
                  {"y", PointField::FLOAT32},
                  {"z", PointField::FLOAT32},
                  {"intensity", PointField::FLOAT32},
                  {"ring", PointField::UINT16},
                  {"time", PointField::FLOAT32}},
                 22, 3);
  const float p[3] = {1.5f, -2.0f, 0.25f};
  std::memcpy(c.data.data() + 22, p, 12);
  const uint16_t ring = 7;
  std::memcpy(c.data.data() + 22 + 16, &ring, 2);
  std::string why;
  const auto v = rg::makeView(c, &why);
  ASSERT_TRUE(v.has_value()) << why;
  EXPECT_EQ(v->count, 3u);
  EXPECT_EQ(v->data, c.data.data()) << "a view of the message's own buffer, not a copy";
  EXPECT_FLOAT_EQ(v->x(1), 1.5f);
  EXPECT_FLOAT_EQ(v->z(1), 0.25f);
  ASSERT_TRUE(v->hasRing());
  EXPECT_EQ(v->ring(1), 7);
  EXPECT_TRUE(v->hasTime());
  // An empty cloud is a valid (empty) view.
  auto e = cloud({{"x", PointField::FLOAT32}, {"y", PointField::FLOAT32}, {"z", PointField::FLOAT32}}, 12, 0);
  ASSERT_TRUE(rg::makeView(e, &why).has_value());
}

TEST(PointCloudView, BadLayoutsAreRejectedWithAReason) {
  std::string why;
  auto no_z = cloud({{"x", PointField::FLOAT32}, {"y", PointField::FLOAT32}}, 8, 2);
  EXPECT_FALSE(rg::makeView(no_z, &why).has_value());
  EXPECT_NE(why.find("'z'"), std::string::npos) << why;
  auto doubles = cloud({{"x", PointField::FLOAT64}, {"y", PointField::FLOAT32}, {"z", PointField::FLOAT32}}, 16, 2);
  EXPECT_FALSE(rg::makeView(doubles, &why).has_value());
  EXPECT_NE(why.find("float32"), std::string::npos) << why;
  auto short_data = cloud({{"x", PointField::FLOAT32}, {"y", PointField::FLOAT32}, {"z", PointField::FLOAT32}}, 12, 4);
  short_data.data.resize(20);
  EXPECT_FALSE(rg::makeView(short_data, &why).has_value());
  EXPECT_NE(why.find("data size"), std::string::npos) << why;
  auto big = cloud({{"x", PointField::FLOAT32}, {"y", PointField::FLOAT32}, {"z", PointField::FLOAT32}}, 12, 1);
  big.is_bigendian = true;
  EXPECT_FALSE(rg::makeView(big, &why).has_value());
}

TEST(PointCloudView, SelectAndLabelKeepTheFieldLayout) {
  auto c = cloud({{"x", PointField::FLOAT32}, {"y", PointField::FLOAT32}, {"z", PointField::FLOAT32}}, 12, 4);
  for (uint32_t i = 0; i < 4; ++i) {
    const float x = static_cast<float>(i);
    std::memcpy(c.data.data() + 12 * i, &x, 4);
  }
  sensor_msgs::PointCloud2 sel, lab;
  rg::selectPoints(c, {1, 2, 1, 0}, 1, sel);
  ASSERT_EQ(sel.width, 2u);
  EXPECT_EQ(sel.fields.size(), 3u);
  float x2;
  std::memcpy(&x2, sel.data.data() + 12, 4);
  EXPECT_FLOAT_EQ(x2, 2.0f);
  rg::labelledCloud(c, {1, 2, 1, 0}, lab);
  EXPECT_EQ(lab.point_step, 13u);
  EXPECT_EQ(lab.fields.back().name, "label");
  EXPECT_EQ(lab.data[13 * 1 + 12], 2);
}
