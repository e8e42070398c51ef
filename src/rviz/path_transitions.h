#pragma once

// Where the ego's intended path changes lanes (AreaOfInterest.path_via, issue 16), as line segments for the AOI
// display: no Ogre here, so that a unit test can check them.

#include <cstdint>
#include <vector>

#include "interaction_lane_grid/AreaOfInterest.h"

namespace interaction_lane_grid {
namespace rviz_plugin {

/// One lane change of the path: from the cell of the lane it leaves to the cell of the lane it enters, at the
/// station where the path enters the new lane (path_s_begin); or, for a piece driven along an oncoming lane against
/// its direction, that piece's cells (`cells`, from == to unused).
struct PathTransition {
  uint8_t via = 0;                    ///< AreaOfInterest.path_via value (2..6)
  int64_t lane = 0;                   ///< the path lane entered
  geometry_msgs::Point from, to;      ///< centres of the cell left and the cell entered [m]
  std::vector<const AoiCell*> cells;  ///< cells outlined: the cell entered, or the piece driven against
  bool behind = false;                ///< the piece lies behind the ego (path_behind)
};

/// The path's lane changes (path_via 2 left, 3 right, 4 into the oncoming lane, 6 back from it) and the pieces
/// driven along an oncoming lane (5). A piece whose lanes or cells are not in the message is skipped; an empty or
/// mis-sized path_via (a sender that predates it) gives none.
std::vector<PathTransition> pathTransitions(const AreaOfInterest& msg);

}  // namespace rviz_plugin
}  // namespace interaction_lane_grid
