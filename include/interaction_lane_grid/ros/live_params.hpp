#pragma once

// dynamic_reconfigure for a nodelet's tunable parameters (rqt_reconfigure, `rosrun dynamic_reconfigure
// dynparam set`), checked by the nodelet's own loader (stage_params.hpp): the start-up range checks are the only ones,
// so a value is accepted live exactly when the nodelet would start with it. No generated Config class: the parameters
// offered are listed here by name and type; their ranges are the loader's (the descriptions' min / max are open).

#include <functional>
#include <mutex>
#include <string>
#include <vector>

#include <dynamic_reconfigure/Config.h>
#include <dynamic_reconfigure/Reconfigure.h>
#include <ros/ros.h>

#include "interaction_lane_grid/ros/params.hpp"

namespace interaction_lane_grid {
namespace ros_glue {

/// One live parameter: a private parameter of the nodelet, by its loader's name.
struct LiveParam {
  enum class Type { kDouble, kInt, kBool };
  std::string name;
  Type type = Type::kDouble;
  std::string description;
  std::function<double()> value;  ///< the value in force (the nodelet's loaded parameters; bools as 0 / 1)
};

/// Serves ~set_parameters (dynamic_reconfigure/Reconfigure) and publishes ~parameter_descriptions and
/// ~parameter_updates (latched). A request's values are put over the node's private parameters and the whole set is
/// given to @p apply as a ParamSource; @p apply runs the nodelet's loader and swaps the result in, or throws (a
/// ParamError naming the parameter) to reject it: then nothing changes, the error is logged, and the response holds
/// the unchanged values and a string "rejected" with the error. Accepted values are written to the parameter server.
class LiveParams {
 public:
  using Apply = std::function<void(const ParamSource& candidate)>;
  LiveParams(const ros::NodeHandle& pnh, std::vector<LiveParam> params, Apply apply);

  /// The error of the last rejected request ("" when the last one was accepted).
  std::string lastError() const;

 private:
  bool onSet(dynamic_reconfigure::Reconfigure::Request& req, dynamic_reconfigure::Reconfigure::Response& res);
  dynamic_reconfigure::Config current() const;  // the listed parameters' values as the loader would read them

  ros::NodeHandle pnh_;
  std::vector<LiveParam> params_;
  Apply apply_;
  mutable std::mutex mutex_;
  std::string last_error_;
  ros::Publisher descriptions_pub_, updates_pub_;
  ros::ServiceServer service_;
};

}  // namespace ros_glue
}  // namespace interaction_lane_grid
