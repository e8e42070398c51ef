#pragma once

#include <cmath>
#include <cstdio>
#include <string>

#include "interaction_lane_grid/core/common/errors.hpp"

namespace interaction_lane_grid {
namespace core {

/// Throws InvalidArgument "OWNER.NAME must be in [lo, hi] UNIT, got V" (`(lo` when lo_open) unless v is finite and
/// in range: the range check of a Params struct's validate().
inline void requireParamIn(const char* owner, const char* name, double v, double lo, double hi, bool lo_open,
                           const char* unit) {
  if (std::isfinite(v) && (lo_open ? v > lo : v >= lo) && v <= hi) return;
  char buf[256];
  std::snprintf(buf, sizeof(buf), "%s.%s must be in %s%g, %g] %s, got %g", owner, name, lo_open ? "(" : "[", lo, hi,
                unit, v);
  throw InvalidArgument(buf);
}

}  // namespace core
}  // namespace interaction_lane_grid
