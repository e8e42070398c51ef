#pragma once

// What the rostests that play a generated scenario into the stack share: a run folder of their own, the scenario's bag
// from simulate_scenario (ILG_TOOL_DIR, a compile definition of every test target), and whether a node still lives.

#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>
#include <ros/master.h>

namespace ilg_test {

/// A fresh folder under the system's temporary folder, named `prefix` and the process id, so that two runs of a test
/// side by side (two CI clones on one machine) never share a bag.
inline std::filesystem::path runFolder(const std::string& prefix) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / (prefix + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  return dir;
}

/// Writes the scenario (a YAML file) as a bag. Without `truth_grid` only the stack's inputs (`--no-truth-grid`: seconds
/// instead of minutes); `log`, when given, receives the tool's output. Fails with the command that failed.
inline ::testing::AssertionResult simulateScenario(const std::string& scenario, const std::filesystem::path& bag,
                                                   bool truth_grid = false, const std::filesystem::path& log = {}) {
  std::string cmd = std::string(ILG_TOOL_DIR) + "/simulate_scenario - " + scenario + " " + bag.string();
  if (!truth_grid) cmd += " --no-truth-grid";
  if (!log.empty()) cmd += " > " + log.string();
  const int rc = std::system(cmd.c_str());
  if (rc == 0) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << cmd << " returned " << rc;
}

/// The node is registered with the master (false, too, when the master cannot be asked).
inline bool nodeAlive(const std::string& node) {
  ros::V_string nodes;
  return ros::master::getNodes(nodes) && std::find(nodes.begin(), nodes.end(), node) != nodes.end();
}

}  // namespace ilg_test
