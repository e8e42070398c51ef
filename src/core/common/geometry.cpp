#include "interaction_lane_grid/core/common/geometry.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "interaction_lane_grid/core/common/errors.hpp"

namespace interaction_lane_grid {
namespace core {

double signedArea(const Ring2& ring) {
  double a = 0.0;
  const std::size_t n = ring.size();
  for (std::size_t i = 0; i < n; ++i) {
    const Point2& p = ring[i];
    const Point2& q = ring[(i + 1) % n];
    a += p.x() * q.y() - q.x() * p.y();
  }
  return 0.5 * a;
}

double convexClipArea(const Ring2& ring, const Ring2& convex) {
  Ring2 a, b;
  return convexClipArea(ring, convex, a, b);
}

double convexClipArea(const Ring2& ring, const Ring2& convex, Ring2& out, Ring2& in) {
  const std::size_t m = convex.size();
  if (ring.size() < 3 || m < 3) return 0.0;
  const double orientation = signedArea(convex) > 0.0 ? 1.0 : -1.0;
  out.assign(ring.begin(), ring.end());
  for (std::size_t e = 0; e < m && !out.empty(); ++e) {
    const Point2& a = convex[e];
    const Point2& b = convex[(e + 1) % m];
    // > 0: on the inner side of edge a -> b.
    auto side = [&](const Point2& p) {
      return orientation * ((b.x() - a.x()) * (p.y() - a.y()) - (b.y() - a.y()) * (p.x() - a.x()));
    };
    in.swap(out);
    out.clear();
    for (std::size_t i = 0; i < in.size(); ++i) {
      const Point2& p = in[i];
      const Point2& q = in[(i + 1) % in.size()];
      const double sp = side(p), sq = side(q);
      if (sp >= 0.0) out.push_back(p);
      if ((sp >= 0.0) != (sq >= 0.0)) out.push_back(p + (q - p) * (sp / (sp - sq)));
    }
  }
  return out.size() < 3 ? 0.0 : std::abs(signedArea(out));
}

bool pointInRing(const Ring2& ring, const Point2& p) {
  bool inside = false;
  const std::size_t n = ring.size();
  for (std::size_t i = 0, j = n - 1; i < n; j = i++) {
    const Point2& a = ring[i];
    const Point2& b = ring[j];
    if ((a.y() > p.y()) != (b.y() > p.y())) {
      const double x = a.x() + (p.y() - a.y()) * (b.x() - a.x()) / (b.y() - a.y());
      if (p.x() < x) inside = !inside;
    }
  }
  return inside;
}

double wrapAngle(double a) {
  a = std::fmod(a + M_PI, 2.0 * M_PI);
  if (a <= 0.0) a += 2.0 * M_PI;
  return a - M_PI;
}

Polyline::Polyline(std::vector<Point2> points) : points_(std::move(points)) {
  if (points_.size() < 2) {
    throw InvalidArgument("a polyline needs at least 2 points, got " + std::to_string(points_.size()));
  }
  s_.resize(points_.size());
  s_[0] = 0.0;
  for (std::size_t i = 0; i < points_.size(); ++i) {
    if (!points_[i].allFinite()) throw InvalidArgument("polyline point " + std::to_string(i) + " is not finite");
    if (i > 0) s_[i] = s_[i - 1] + (points_[i] - points_[i - 1]).norm();
  }
  const std::size_t segments = points_.size() - 1;
  if (segments > 4 * kChunk) {
    const std::size_t chunks = (segments + kChunk - 1) / kChunk;
    std::vector<Point2> lo(chunks), hi(chunks);
    for (std::size_t k = 0; k < chunks; ++k) {
      const std::size_t first = k * kChunk, last = std::min(segments, first + kChunk);  // vertices first..last
      lo[k] = hi[k] = points_[first];
      for (std::size_t i = first + 1; i <= last; ++i) {
        lo[k] = lo[k].cwiseMin(points_[i]);
        hi[k] = hi[k].cwiseMax(points_[i]);
      }
    }
    tree_min_.push_back(std::move(lo));
    tree_max_.push_back(std::move(hi));
    while (tree_min_.back().size() > 1) {
      const auto& cl = tree_min_.back();
      const auto& ch = tree_max_.back();
      std::vector<Point2> pl((cl.size() + 1) / 2), ph(pl.size());
      for (std::size_t j = 0; j < pl.size(); ++j) {
        pl[j] = cl[2 * j];
        ph[j] = ch[2 * j];
        if (2 * j + 1 < cl.size()) {
          pl[j] = pl[j].cwiseMin(cl[2 * j + 1]);
          ph[j] = ph[j].cwiseMax(ch[2 * j + 1]);
        }
      }
      tree_min_.push_back(std::move(pl));
      tree_max_.push_back(std::move(ph));
    }
  }
}

std::size_t Polyline::segmentAt(double s) const {
  // Index i of the segment [i, i+1] containing s.
  auto it = std::upper_bound(s_.begin(), s_.end(), s);
  std::size_t i = it == s_.begin() ? 0 : static_cast<std::size_t>(it - s_.begin()) - 1;
  return std::min(i, points_.size() - 2);
}

Point2 Polyline::pointAt(double s) const {
  if (s <= 0.0) return points_.front();
  if (s >= length()) return points_.back();
  const std::size_t i = segmentAt(s);
  const double seg = s_[i + 1] - s_[i];
  const double t = seg > 0.0 ? (s - s_[i]) / seg : 0.0;
  return points_[i] + t * (points_[i + 1] - points_[i]);
}

double Polyline::headingAt(double s) const {
  std::size_t i = segmentAt(std::clamp(s, 0.0, length()));
  // Skip zero-length segments so a duplicated vertex does not give a heading of 0.
  std::size_t j = i;
  while (j + 1 < points_.size() && (points_[j + 1] - points_[j]).squaredNorm() < 1e-18) ++j;
  if (j + 1 >= points_.size()) {
    j = i;
    while (j > 0 && (points_[j + 1] - points_[j]).squaredNorm() < 1e-18) --j;
  }
  const Point2 d = points_[j + 1] - points_[j];
  return std::atan2(d.y(), d.x());
}

void Polyline::projectOnSegment(const Point2& p, std::size_t i, double* best_d2, PolylineProjection* best) const {
  const Point2 a = points_[i];
  const Point2 d = points_[i + 1] - a;
  const double len2 = d.squaredNorm();
  double t = len2 > 0.0 ? (p - a).dot(d) / len2 : 0.0;
  t = std::clamp(t, 0.0, 1.0);
  const Point2 foot = a + t * d;
  const double d2 = (p - foot).squaredNorm();
  if (d2 < *best_d2 || (d2 == *best_d2 && i < best->segment)) {
    *best_d2 = d2;
    best->segment = i;
    best->s = s_[i] + t * std::sqrt(len2);
    const double cross = d.x() * (p.y() - a.y()) - d.y() * (p.x() - a.x());
    best->distance = std::sqrt(d2);
    best->lateral = cross >= 0.0 ? best->distance : -best->distance;
  }
}

void Polyline::searchTree(const Point2& p, std::size_t level, std::size_t node, double* best_d2,
                          PolylineProjection* best) const {
  if (level == 0) {
    const std::size_t last = std::min(points_.size() - 1, (node + 1) * kChunk);
    for (std::size_t i = node * kChunk; i < last; ++i) projectOnSegment(p, i, best_d2, best);
    return;
  }
  // Squared distance from p to a box: a lower bound for every segment under it (equal: it may hold a tie with a
  // lower index, so it is searched).
  auto bound = [&](std::size_t l, std::size_t k) {
    const Point2 q = p.cwiseMax(tree_min_[l][k]).cwiseMin(tree_max_[l][k]);
    return (p - q).squaredNorm();
  };
  const std::size_t a = 2 * node, b = 2 * node + 1;
  const std::size_t n = tree_min_[level - 1].size();
  if (b >= n) {
    if (bound(level - 1, a) <= *best_d2) searchTree(p, level - 1, a, best_d2, best);
    return;
  }
  const double ba = bound(level - 1, a), bb = bound(level - 1, b);
  // The nearer box first: its answer prunes the other more often.
  const std::size_t first = bb < ba ? b : a, second = bb < ba ? a : b;
  if (std::min(ba, bb) <= *best_d2) searchTree(p, level - 1, first, best_d2, best);
  if (std::max(ba, bb) <= *best_d2) searchTree(p, level - 1, second, best_d2, best);
}

PolylineProjection Polyline::project(const Point2& p) const {
  PolylineProjection best;
  best.segment = std::numeric_limits<std::size_t>::max();
  double best_d2 = std::numeric_limits<double>::infinity();
  if (tree_min_.empty()) {
    for (std::size_t i = 0; i + 1 < points_.size(); ++i) projectOnSegment(p, i, &best_d2, &best);
  } else {
    searchTree(p, tree_min_.size() - 1, 0, &best_d2, &best);
  }
  if (best.segment == std::numeric_limits<std::size_t>::max()) best.segment = 0;  // no segment (or p not finite)
  return best;
}

std::vector<Point2> Polyline::slice(double s0, double s1) const {
  s0 = std::clamp(s0, 0.0, length());
  s1 = std::clamp(s1, 0.0, length());
  std::vector<Point2> out;
  if (s1 < s0) return out;
  out.push_back(pointAt(s0));
  for (std::size_t i = 0; i < points_.size(); ++i) {
    if (s_[i] > s0 + 1e-9 && s_[i] < s1 - 1e-9) out.push_back(points_[i]);
  }
  out.push_back(pointAt(s1));
  return out;
}

Polyline Polyline::resampled(double step) const {
  if (!(step > 0.0)) throw InvalidArgument("resampling step must be > 0, got " + std::to_string(step));
  const double len = length();
  const auto n = static_cast<std::size_t>(std::max(1.0, std::ceil(len / step - 1e-9)));
  std::vector<Point2> pts;
  pts.reserve(n + 1);
  for (std::size_t k = 0; k <= n; ++k) pts.push_back(pointAt(len * static_cast<double>(k) / static_cast<double>(n)));
  return Polyline(std::move(pts));
}

Polyline Polyline::reversed() const {
  std::vector<Point2> pts(points_.rbegin(), points_.rend());
  return Polyline(std::move(pts));
}

}  // namespace core
}  // namespace interaction_lane_grid
