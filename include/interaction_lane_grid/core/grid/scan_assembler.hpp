#pragma once

// Puts one scan's inputs together before the lane grid is characterized: the occupancy grid and, computed from the
// same sweep by other nodelets (equal stamps), e.g. the area of interest, the tracked objects and the field of view,
// arriving in any order. Taking "the latest of each" instead often paired a scan's grid with the previous scan's
// objects (a new track's blocker appeared a scan late), and a stalled input made the grid miss it altogether.

#include <algorithm>
#include <array>
#include <cstdint>
#include <deque>
#include <optional>
#include <tuple>
#include <utility>
#include <vector>

#include "interaction_lane_grid/core/common/errors.hpp"

namespace interaction_lane_grid {
namespace core {

struct ScanAssemblerParams {
  /// Longest time a grid waits for the same scan's other inputs [ns] (the caller's clock, e.g. wall time), >= 0.
  int64_t max_wait_ns = 150'000'000;
  /// Grids waiting at once; one more releases the oldest with what it has, >= 1.
  std::size_t max_pending = 3;
  /// Messages kept per input to pair with later grids, >= 1.
  std::size_t history = 5;
};

/// The input a grid was given: its own stamp's when `exact`, else the nearest in stamp among those received (no
/// value when none was): the caller judges the age and, for moving things, predicts.
template <class T>
struct ChosenInput {
  std::optional<T> value;
  int64_t stamp_ns = 0;
  bool exact = false;
};

/// Pairs grids (G) with inputs In... of the same stamp. Inputs go in with their stamp and the caller's clock; what
/// is complete, expired or can no longer be completed comes out, in stamp order. Not thread-safe (the caller holds
/// its lock). G and In... should be cheap to copy (shared pointers).
template <class G, class... In>
class ScanAssembler {
 public:
  static constexpr std::size_t kInputs = sizeof...(In);

  struct Scan {
    int64_t stamp_ns = 0;
    G grid{};
    std::tuple<ChosenInput<In>...> inputs;
    int64_t waited_ns = 0;  ///< from the grid's arrival to its release [ns]
  };

  explicit ScanAssembler(const ScanAssemblerParams& p = {}) : p_(p) {
    if (p_.max_wait_ns < 0) throw InvalidArgument("scan assembler: max_wait_ns must be >= 0");
    if (p_.max_pending < 1) throw InvalidArgument("scan assembler: max_pending must be >= 1");
    if (p_.history < 1) throw InvalidArgument("scan assembler: history must be >= 1");
    expect_.fill(true);
  }

  /// Which inputs grids wait for (false for one no source publishes now, or one not stamped per scan: a grid then
  /// goes out without waiting for it).
  void expect(const std::array<bool, kInputs>& which) { expect_ = which; }

  std::vector<Scan> addGrid(int64_t stamp_ns, const G& grid, int64_t now_ns) {
    Pending g;
    g.scan.stamp_ns = stamp_ns;
    g.scan.grid = grid;
    g.arrived_ns = now_ns;
    // Keep stamp order even if grids come out of order (several callback threads).
    auto at =
        std::find_if(pending_.begin(), pending_.end(), [&](const Pending& q) { return q.scan.stamp_ns > stamp_ns; });
    pending_.insert(at, g);
    return release(now_ns, false);
  }

  /// Input I (its position in In...).
  template <std::size_t I>
  std::vector<Scan> add(int64_t stamp_ns, const std::tuple_element_t<I, std::tuple<In...>>& value, int64_t now_ns) {
    auto& h = std::get<I>(history_);
    bool replaced = false;
    for (auto& s : h.items) {
      if (s.first == stamp_ns) {
        s.second = value;  // a re-publication of the same scan: the newer wins
        replaced = true;
      }
    }
    if (!replaced) {
      h.items.emplace_back(stamp_ns, value);
      if (h.items.size() > p_.history) h.items.pop_front();
    }
    h.newest = std::max(h.newest.value_or(stamp_ns), stamp_ns);
    return release(now_ns, false);
  }

  /// Releases grids that waited max_wait_ns (call periodically).
  std::vector<Scan> expire(int64_t now_ns) { return release(now_ns, false); }
  /// Releases every waiting grid with what it has.
  std::vector<Scan> flush(int64_t now_ns) { return release(now_ns, true); }

  std::size_t pending() const { return pending_.size(); }
  /// Forgets everything (time went back: a replayed bag looping).
  void clear() {
    pending_.clear();
    std::apply([](auto&... h) { ((h.items.clear(), h.newest.reset()), ...); }, history_);
  }

 private:
  template <class T>
  struct History {
    std::deque<std::pair<int64_t, T>> items;  // (stamp, value), oldest first
    std::optional<int64_t> newest;            // newest stamp ever added
  };
  struct Pending {
    Scan scan;
    int64_t arrived_ns = 0;
  };

  static int64_t distance(int64_t a, int64_t b) { return a > b ? a - b : b - a; }

  // The exact stamp's input is here, or it can no longer come: its source has moved past this stamp (one source's
  // messages come in stamp order, so a newer one means this scan's was dropped upstream).
  template <class T>
  static bool settled(const History<T>& h, int64_t stamp_ns) {
    for (const auto& s : h.items)
      if (s.first == stamp_ns) return true;
    return h.newest && *h.newest > stamp_ns;
  }

  template <class T>
  static ChosenInput<T> choose(const History<T>& h, int64_t stamp_ns) {
    ChosenInput<T> c;
    const std::pair<int64_t, T>* best = nullptr;
    for (const auto& s : h.items) {
      if (best == nullptr) {
        best = &s;
        continue;
      }
      const int64_t d = distance(s.first, stamp_ns), bd = distance(best->first, stamp_ns);
      if (d < bd || (d == bd && s.first < best->first)) best = &s;  // a tie: the older (it has happened)
    }
    if (best != nullptr) {
      c.value = best->second;
      c.stamp_ns = best->first;
      c.exact = best->first == stamp_ns;
    }
    return c;
  }

  template <std::size_t... I>
  bool complete(int64_t stamp_ns, std::index_sequence<I...>) const {
    return ((!expect_[I] || settled(std::get<I>(history_), stamp_ns)) && ...);
  }
  template <std::size_t... I>
  void fill(Scan& s, std::index_sequence<I...>) const {
    ((std::get<I>(s.inputs) = choose(std::get<I>(history_), s.stamp_ns)), ...);
  }

  std::vector<Scan> release(int64_t now_ns, bool all) {
    std::vector<Scan> out;
    while (!pending_.empty()) {
      Pending& g = pending_.front();
      const bool done = complete(g.scan.stamp_ns, std::index_sequence_for<In...>{});
      const bool expired = now_ns - g.arrived_ns >= p_.max_wait_ns;
      // Only the oldest decides: later grids wait behind it so that grids leave in stamp order.
      if (!all && !done && !expired && pending_.size() <= p_.max_pending) break;
      Scan s = g.scan;
      s.waited_ns = std::max<int64_t>(0, now_ns - g.arrived_ns);
      fill(s, std::index_sequence_for<In...>{});
      out.push_back(std::move(s));
      pending_.pop_front();
    }
    return out;
  }

  ScanAssemblerParams p_;
  std::array<bool, kInputs> expect_{};
  std::deque<Pending> pending_;
  std::tuple<History<In>...> history_;
};

}  // namespace core
}  // namespace interaction_lane_grid
