#pragma once

// What the end-to-end latency benchmarks report (latency_bench and the LatencyPlayer nodelet): a process's CPU time
// from /proc and percentiles of a sample.

#include <unistd.h>

#include <algorithm>
#include <cstddef>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

namespace interaction_lane_grid {
namespace ros_glue {

/// CPU seconds (user + system) of process @p pid so far ("self": this process); -1 when /proc cannot tell.
inline double processCpuSeconds(const std::string& pid = "self") {
  std::ifstream f("/proc/" + pid + "/stat");
  std::string s((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  const auto close = s.rfind(')');
  if (close == std::string::npos || close + 2 > s.size()) return -1.0;
  std::istringstream rest(s.substr(close + 2));
  std::string field;
  double utime = 0, stime = 0;
  for (int i = 3; i <= 15 && rest >> field; ++i) {
    if (i == 14) utime = std::stod(field);
    if (i == 15) stime = std::stod(field);
  }
  return (utime + stime) / static_cast<double>(sysconf(_SC_CLK_TCK));
}

/// The @p p quantile (0..1) of @p v, nearest rank; 0 for an empty sample.
inline double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t i = static_cast<std::size_t>(std::min<double>(v.size() - 1, p * (v.size() - 1) + 0.5));
  return v[i];
}

}  // namespace ros_glue
}  // namespace interaction_lane_grid
