// lane_grid_load: publishes a LaneGrid of the characterizer benchmark's size (the overtaking road, three lanes over
// 200 m in 0.3 m cells: 1,953 cells) on /lane_grid at a fixed rate, with fresh stamps, and the ego's pose on tf, to
// judge whether an RViz LaneGrid display keeps up (its "Update" status gives the GUI thread's time per message).
// The cells' states cycle through all six, so every colour is drawn.
//   ~rate         messages per second (default 10)
//   ~cell_length  AOI cell length [m] (default 0.3)

#include <cmath>

#include <geometry_msgs/TransformStamped.h>
#include <ros/ros.h>
#include <tf2_ros/static_transform_broadcaster.h>
#include <boost/make_shared.hpp>

#include "interaction_lane_grid/LaneGrid.h"
#include "interaction_lane_grid/core/aoi/area_of_interest.hpp"
#include "interaction_lane_grid/core/case_study/case_study_maps.hpp"
#include "interaction_lane_grid/core/grid/lane_grid.hpp"
#include "interaction_lane_grid/core/case_study/map_source.hpp"
#include "interaction_lane_grid/core/map/routing.hpp"
#include "interaction_lane_grid/ros/lane_grid_conversions.hpp"

namespace ilg = interaction_lane_grid;
namespace core = interaction_lane_grid::core;

int main(int argc, char** argv) {
  ros::init(argc, argv, "lane_grid_load");
  ros::NodeHandle nh, pnh("~");
  const double rate = pnh.param("rate", 10.0);
  core::AoiParams p;
  p.horizon = 100.0;
  p.behind = 95.0;
  p.lane_change_rear = 95.0;
  p.cell_length = pnh.param("cell_length", 0.3);
  if (!(rate > 0.0 && rate <= 100.0) || !(p.cell_length >= 0.1)) {
    ROS_FATAL("lane_grid_load: ~rate must be in (0, 100] Hz and ~cell_length >= 0.1 m");
    return 2;
  }
  const core::LaneMap map = core::loadMapSource("builtin:overtaking");
  const core::Point2 ego(150.0, 0.0);
  const auto match = map.matchPose(ego, 0.0);
  const auto route = core::planRoute(map, match->lane, core::case_study::overtaking::kMiddleLane[4], {}, match->s);
  const core::AreaOfInterest aoi = core::computeAreaOfInterest(map, *route, ego, 0.0, 10.0, p);
  core::LaneGridCharacterizer characterizer;
  const core::LaneGridResult result = characterizer.characterize(map, aoi, core::GridView{}, {}, {});
  ilg::LaneGrid base;
  ilg::ros_glue::toMsg(result, aoi, base);
  base.header.frame_id = "map";
  std::size_t n = 0;
  for (auto& lane : base.lanes) {
    for (auto& cell : lane.cells) cell.state = static_cast<uint8_t>((n++ / 7) % 6);  // runs of 7 cells per state
  }

  tf2_ros::StaticTransformBroadcaster tf;
  geometry_msgs::TransformStamped t;
  t.header.stamp = ros::Time::now();
  t.header.frame_id = "map";
  t.child_frame_id = "base_link";
  t.transform.translation.x = ego.x();
  t.transform.translation.y = ego.y();
  t.transform.rotation.w = 1.0;
  tf.sendTransform(t);

  ros::Publisher pub = nh.advertise<ilg::LaneGrid>("lane_grid", 2);
  ROS_INFO("lane_grid_load: %zu cells on %zu lanes at %.1f Hz on %s", n, base.lanes.size(), rate,
           pub.getTopic().c_str());
  ros::Rate r(rate);
  while (ros::ok()) {
    auto msg = boost::make_shared<ilg::LaneGrid>(base);
    msg->header.stamp = ros::Time::now();
    pub.publish(ilg::LaneGrid::ConstPtr(msg));
    ros::spinOnce();
    r.sleep();
  }
  return 0;
}
