#pragma once

// RViz display of AreaOfInterest messages: lanes coloured by interaction type and order (keeping blue, merging red,
// crossing orange, changing cyan; secondary paler), optional cell borders, VRU lanes (crosswalks, cycle lanes)
// outlined in their own colour, the intended path's lane changes (path_via) as arrows.

#include <memory>

#ifndef Q_MOC_RUN
#include <rviz/message_filter_display.h>

#include "aoi_visual.h"
#include "interaction_lane_grid/AreaOfInterest.h"
#endif

namespace rviz {
class BoolProperty;
class ColorProperty;
class FloatProperty;
}  // namespace rviz

namespace interaction_lane_grid {
namespace rviz_plugin {

class AoiDisplay : public rviz::MessageFilterDisplay<interaction_lane_grid::AreaOfInterest> {
  Q_OBJECT
 public:
  AoiDisplay();
  ~AoiDisplay() override;

 protected:
  void reset() override;

 private Q_SLOTS:
  void updateStyle();

 private:
  void processMessage(const interaction_lane_grid::AreaOfInterest::ConstPtr& msg) override;

  std::unique_ptr<AoiVisual> visual_;
  interaction_lane_grid::AreaOfInterest::ConstPtr last_;
  rviz::FloatProperty* alpha_;
  rviz::BoolProperty* borders_;
  rviz::ColorProperty* vru_outline_;
  rviz::BoolProperty* transitions_;
  rviz::ColorProperty* transitions_colour_;
};

}  // namespace rviz_plugin
}  // namespace interaction_lane_grid
