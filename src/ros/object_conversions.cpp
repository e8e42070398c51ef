#include "interaction_lane_grid/ros/object_conversions.hpp"

#include <cmath>

namespace interaction_lane_grid {
namespace ros_glue {

void toMsg(const core::TrackedObject& o, TrackedObject& m) {
  m.id = o.id;
  m.classification = static_cast<uint8_t>(o.cls);
  m.pose.position.x = o.box.centre.x();
  m.pose.position.y = o.box.centre.y();
  m.pose.position.z = o.z_bottom;
  m.pose.orientation.z = std::sin(0.5 * o.box.yaw);
  m.pose.orientation.w = std::cos(0.5 * o.box.yaw);
  m.dimensions.x = o.box.length;
  m.dimensions.y = o.box.width;
  m.dimensions.z = o.height;
  m.velocity.x = o.velocity.x();
  m.velocity.y = o.velocity.y();
  m.speed = static_cast<float>(o.speed());
  m.yaw_rate = static_cast<float>(o.yaw_rate);
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c)
      m.covariance[static_cast<std::size_t>(4 * r + c)] = static_cast<float>(o.covariance(r, c));
  m.quality = static_cast<float>(o.quality);
  m.age = static_cast<float>(o.age);
  m.hits = o.hits;
  m.moving = o.moving;
  m.seen_length = static_cast<float>(o.seen_length);
  m.seen_width = static_cast<float>(o.seen_width);
  m.seen_offset_x = static_cast<float>(o.seen_offset.x());
  m.seen_offset_y = static_cast<float>(o.seen_offset.y());
}

core::TrackedObject fromMsg(const TrackedObject& m) {
  core::TrackedObject o;
  o.id = m.id;
  o.cls = m.classification <= 4 ? static_cast<core::ObjectClass>(m.classification) : core::ObjectClass::Unknown;
  o.box.centre = core::Point2(m.pose.position.x, m.pose.position.y);
  const auto& q = m.pose.orientation;
  o.box.yaw = std::atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z));
  o.box.length = m.dimensions.x;
  o.box.width = m.dimensions.y;
  o.z_bottom = m.pose.position.z;
  o.height = m.dimensions.z;
  o.velocity = Eigen::Vector2d(m.velocity.x, m.velocity.y);
  o.yaw_rate = m.yaw_rate;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) o.covariance(r, c) = m.covariance[static_cast<std::size_t>(4 * r + c)];
  o.quality = m.quality;
  o.age = m.age;
  o.hits = m.hits;
  o.moving = m.moving;
  o.seen_length = m.seen_length;
  o.seen_width = m.seen_width;
  o.seen_offset = Eigen::Vector2d(m.seen_offset_x, m.seen_offset_y);
  return o;
}

std::vector<core::TrackedObject> fromMsg(const TrackedObjectArray& msg) {
  std::vector<core::TrackedObject> out;
  out.reserve(msg.objects.size());
  for (const auto& o : msg.objects) out.push_back(fromMsg(o));
  return out;
}

visualization_msgs::MarkerArray objectMarkers(const TrackedObjectArray& objects) {
  visualization_msgs::MarkerArray arr;
  visualization_msgs::Marker clear;
  clear.header = objects.header;
  clear.action = visualization_msgs::Marker::DELETEALL;
  arr.markers.push_back(clear);
  auto colour = [](uint8_t cls, std_msgs::ColorRGBA& c) {
    c.a = 0.8f;
    switch (cls) {
      case TrackedObject::CLASS_CAR:
        c.r = 1.0f, c.g = 0.55f, c.b = 0.0f;
        break;
      case TrackedObject::CLASS_TRUCK:
        c.r = 0.8f, c.g = 0.3f, c.b = 0.1f;
        break;
      case TrackedObject::CLASS_TWO_WHEELER:
        c.r = 0.9f, c.g = 0.9f, c.b = 0.1f;
        break;
      case TrackedObject::CLASS_PEDESTRIAN:
        c.r = 0.9f, c.g = 0.2f, c.b = 0.9f;
        break;
      default:
        c.r = c.g = c.b = 0.7f;
    }
  };
  int id = 0;
  for (const auto& o : objects.objects) {
    visualization_msgs::Marker box;
    box.header = objects.header;
    box.ns = "objects";
    box.id = id++;
    box.type = visualization_msgs::Marker::CUBE;
    box.pose = o.pose;
    box.pose.position.z += 0.5 * o.dimensions.z;
    box.scale = o.dimensions;
    colour(o.classification, box.color);
    arr.markers.push_back(box);
    if (o.speed > 0.1f) {
      visualization_msgs::Marker arrow = box;
      arrow.ns = "velocities";
      arrow.type = visualization_msgs::Marker::ARROW;
      arrow.pose = geometry_msgs::Pose();
      arrow.pose.orientation.w = 1.0;
      geometry_msgs::Point a, b;
      a.x = o.pose.position.x;
      a.y = o.pose.position.y;
      a.z = o.pose.position.z + o.dimensions.z + 0.3;
      b = a;
      b.x += o.velocity.x;  // one second ahead
      b.y += o.velocity.y;
      arrow.points = {a, b};
      arrow.scale.x = 0.25;
      arrow.scale.y = 0.5;
      arrow.scale.z = 0.5;
      arrow.color.r = arrow.color.g = arrow.color.b = 1.0f;
      arrow.color.a = 1.0f;
      arr.markers.push_back(arrow);
    }
    visualization_msgs::Marker text = box;
    text.ns = "ids";
    text.type = visualization_msgs::Marker::TEXT_VIEW_FACING;
    text.pose.position.z = o.pose.position.z + o.dimensions.z + 1.0;
    text.scale.x = text.scale.y = 0.0;
    text.scale.z = 1.0;
    text.color.r = text.color.g = text.color.b = text.color.a = 1.0f;
    char buf[64];
    std::snprintf(buf, sizeof(buf), "%d %.1f m/s", o.id, static_cast<double>(o.speed));
    text.text = buf;
    arr.markers.push_back(text);
  }
  return arr;
}

}  // namespace ros_glue
}  // namespace interaction_lane_grid
