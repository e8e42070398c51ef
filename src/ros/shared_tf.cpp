#include "interaction_lane_grid/ros/shared_tf.hpp"

#include <cstdlib>
#include <cstring>
#include <map>
#include <mutex>
#include <tuple>

namespace interaction_lane_grid {
namespace ros_glue {

namespace {

using Key = std::tuple<std::string, std::string, double>;  // resolved /tf, resolved /tf_static, max gap [s]

struct Registry {
  std::mutex mutex;
  std::map<Key, std::weak_ptr<SharedTf>> feeds;
};

Registry& registry() {
  static Registry* r = new Registry;  // never destroyed: nodelets may release their buffer during static teardown
  return *r;
}

}  // namespace

std::shared_ptr<SharedTf> sharedTf(const ros::NodeHandle& nh, double max_gap_s) {
  // A buffer per caller, as before sharing (measuring what sharing saves, same binary, same conditions).
  const char* per_nodelet = std::getenv("ILG_TF_BUFFER_PER_NODELET");
  if (per_nodelet != nullptr && std::strcmp(per_nodelet, "1") == 0) return std::make_shared<SharedTf>(nh, max_gap_s);
  const Key key(nh.resolveName("/tf"), nh.resolveName("/tf_static"), max_gap_s);
  Registry& r = registry();
  std::lock_guard<std::mutex> lock(r.mutex);
  for (auto it = r.feeds.begin(); it != r.feeds.end();) {  // forget the expired ones (few: one per setting)
    it = it->second.expired() ? r.feeds.erase(it) : std::next(it);
  }
  if (std::shared_ptr<SharedTf> existing = r.feeds[key].lock()) return existing;
  auto created = std::make_shared<SharedTf>(nh, max_gap_s);
  r.feeds[key] = created;
  return created;
}

std::size_t sharedTfCount() {
  Registry& r = registry();
  std::lock_guard<std::mutex> lock(r.mutex);
  std::size_t n = 0;
  for (const auto& [key, feed] : r.feeds) n += feed.expired() ? 0 : 1;
  return n;
}

}  // namespace ros_glue
}  // namespace interaction_lane_grid
