#pragma once

// Compares a LaneGrid with the simulator's ground truth: cells are matched by lane and station overlap (the stack's
// AOI and the truth's may cut cells at slightly different stations).

#include <array>
#include <cstdint>
#include <string>

#include "interaction_lane_grid/LaneGrid.h"

namespace interaction_lane_grid {
namespace ros_glue {

struct GridAgreement {
  uint64_t compared = 0;                               ///< cells with a truth cell overlapping at least half of them
  uint64_t agreeing = 0;                               ///< ... of which in the same final state
  std::array<std::array<uint64_t, 6>, 6> confusion{};  ///< [truth state][output state]
  double rate() const { return compared == 0 ? 0.0 : static_cast<double>(agreeing) / compared; }
  void add(const GridAgreement& o);
  std::string table() const;  ///< confusion table as text
};

GridAgreement compare(const LaneGrid& output, const LaneGrid& truth);

}  // namespace ros_glue
}  // namespace interaction_lane_grid
