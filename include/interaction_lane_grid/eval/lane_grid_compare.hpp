#pragma once

// Compares a LaneGrid with the simulator's ground truth (truth::LaneGridTruth, docs/ground_truth.md): cells are
// matched by lane and station overlap (the stack's AOI and the truth's may cut cells at slightly different stations).
// Judged by class: per-class recall and precision, the unsafe cells (the output says Free or Protected where the
// truth says Occupied, Safety, Hidden or Unknown), and lanes present on one side only.

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "interaction_lane_grid/LaneGrid.h"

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

/// "free", "occupied", "protected", "safety", "hidden", "unknown" ("?" otherwise).
const char* stateName(int state);

}  // namespace eval
}  // namespace interaction_lane_grid
