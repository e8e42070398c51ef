#pragma once

// Compares a LaneGrid with the simulator's ground truth (truth::LaneGridTruth, docs/ground_truth.md): cells are
// matched by lane and station overlap (the stack's AOI and the truth's may cut cells at slightly different stations).
// Judged by class: per-class recall and precision, the unsafe cells (the output says Free or Protected where the
// truth says Occupied, Safety, Hidden or Unknown), and lanes present on one side only. With the truth's road users,
// also the Occupied cells a neighbouring lane's road user put on a lane (issue 15's neighbour-lane check).

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "interaction_lane_grid/LaneGrid.h"
#include "interaction_lane_grid/TrackedObjectArray.h"

namespace interaction_lane_grid {
namespace eval {

/// One output cell in the dangerous direction.
struct UnsafeCell {
  uint64_t stamp_ns = 0;
  int64_t lane = 0;
  uint32_t index = 0;
  double s_begin = 0.0, s_end = 0.0;  ///< [m]
  uint8_t truth = 0, output = 0;      ///< LaneGridCell states
};

/// An output Occupied cell on a lane no true road user occupies there, beside a road user of another lane: a
/// neighbouring lane's car or truck spilling over (its side returns, a box too wide, turned or beside it).
struct NeighbourOccupiedCell {
  uint64_t stamp_ns = 0;
  int64_t lane = 0;
  uint32_t index = 0;
  double s_begin = 0.0, s_end = 0.0;  ///< [m]
  uint8_t truth = 0;                  ///< the truth cell's state (never OCCUPIED)
  int32_t road_user = -1;             ///< the true road user nearest the cell
  double gap = 0.0;                   ///< between its footprint and the cell [m]
};

/// A lane in one grid and not in the other.
struct LaneMismatch {
  uint64_t stamp_ns = 0;
  int64_t lane = 0;
  bool in_truth = false;  ///< true: in the truth, missing in the output; false: the reverse
};

/// Bounds a comparison must meet (a negative bound is not checked).
struct ClassBounds {
  double agreement = -1.0;            ///< overall share of compared cells in the same state
  std::array<double, 6> recall{};     ///< per truth class (LaneGridCell state): agreeing / truth cells of the class
  std::array<double, 6> precision{};  ///< per output class: agreeing / output cells of the class
  double max_unsafe_fraction = -1.0;  ///< unsafe cells / compared cells
  uint64_t min_support = 50;          ///< recall (precision) is judged only over at least this many cells
  bool lanes_must_match = true;       ///< a lane present on one side only is a violation ...
  /// ... except in up to this many frames (a known, documented defect of one scenario; 0 everywhere else)
  std::size_t max_lane_mismatch_frames = 0;
  /// Neighbour-lane Occupied cells (GridAgreement::neighbour_occupied) allowed; -1: not checked (it is counted only
  /// when compare() was given the truth's road users).
  int64_t max_neighbour_occupied = -1;
  ClassBounds() {
    recall.fill(-1.0);
    precision.fill(-1.0);
  }
};

struct GridAgreement {
  uint64_t frames = 0;            ///< frames compared
  uint64_t no_output_frames = 0;  ///< ... of which the output said NO_OUTPUT (no lanes): not judged cell by cell
  uint64_t compared = 0;          ///< cells with a truth cell overlapping at least half of them
  uint64_t agreeing = 0;          ///< ... of which in the same final state
  uint64_t unmatched = 0;         ///< output cells of a common lane with no such truth cell
  std::array<std::array<uint64_t, 6>, 6> confusion{};  ///< [truth state][output state]
  std::vector<UnsafeCell> unsafe;
  std::vector<LaneMismatch> lane_mismatches;
  bool neighbour_checked = false;  ///< the truth's road users were given: neighbour_occupied is counted
  /// Output Occupied cells where the truth's cell is not Occupied, within `reach` of a true road user that occupies
  /// no cell of that lane in the truth (every one it occupies is another lane's: it drives, stands on, a neighbour).
  std::vector<NeighbourOccupiedCell> neighbour_occupied;

  double rate() const { return compared == 0 ? 0.0 : static_cast<double>(agreeing) / compared; }
  uint64_t truthCount(int cls) const;   ///< compared cells of this truth class
  uint64_t outputCount(int cls) const;  ///< compared cells of this output class
  double recall(int cls) const;         ///< -1 when the truth has no cell of the class
  double precision(int cls) const;      ///< -1 when the output has no cell of the class
  double unsafeFraction() const { return compared == 0 ? 0.0 : static_cast<double>(unsafe.size()) / compared; }
  std::size_t laneMismatchFrames() const;  ///< frames with at least one lane on one side only
  void add(const GridAgreement& o);
  std::string table() const;    ///< confusion table as text
  std::string classes() const;  ///< per-class recall / precision and the unsafe share as text
  /// Every bound not met, one line each; the unsafe cells (by lane, cell and time relative to `t0_ns`) and the lane
  /// mismatches are listed (at most `max_listed` each) when their bound is passed.
  std::vector<std::string> violations(const ClassBounds& b, uint64_t t0_ns = 0, std::size_t max_listed = 40) const;
};

/// Compares one frame (the stamps of `output` and `truth` should be equal; `output`'s is recorded). An output with
/// status NO_OUTPUT and no lanes (the stack says it has nothing) counts as a no-output frame, not as missing lanes.
GridAgreement compare(const LaneGrid& output, const LaneGrid& truth);
/// The same, and the neighbour-lane check against the truth's road users of the same stamp (the simulator's
/// /ground_truth/objects): an output Occupied cell whose truth cell is not Occupied counts when the true road user
/// nearest it, within @p reach [m] (footprint to cell polygon), occupies no truth cell of the cell's lane.
GridAgreement compare(const LaneGrid& output, const LaneGrid& truth, const TrackedObjectArray& truth_road_users,
                      double reach = 1.5);

/// "free", "occupied", "protected", "safety", "hidden", "unknown" ("?" otherwise).
const char* stateName(int state);

}  // namespace eval
}  // namespace interaction_lane_grid
