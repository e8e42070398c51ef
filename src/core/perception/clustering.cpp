#include "interaction_lane_grid/core/perception/clustering.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>

#include "interaction_lane_grid/core/common/errors.hpp"
#include "interaction_lane_grid/core/common/input_checks.hpp"

namespace interaction_lane_grid {
namespace core {

namespace {

constexpr double kHalfPi = 0.5 * M_PI;
// A cluster whose longer side is shorter than this has not shown its length: its unseen depth is taken along the
// line of sight (a car seen end-on shows its 1.8 m width; its 4.5 m length runs away from the sensor).
constexpr double kShowsLength = 2.6;
// One face of a vehicle seen nearly head-on (an I-shape: little depth) no wider than the widest vehicle is its rear
// or front (a side is longer), even when a truck's 2.55-2.6 m rear reaches kShowsLength: the length runs along the
// line of sight [m].
constexpr double kEndFaceMaxDepth = 0.6;
constexpr double kEndFaceMaxWidth = 3.0;
// A person beside a vehicle or a wall is no fragment of it when at least this deep [m] (a body; a strip of a vehicle's
// face cut out by a shadow has no depth) and the gap between them is seen.
constexpr double kPersonMinDepth = 0.2;
// Truck or bus from the height of its points: cars are under 2 m; the height band (ClusteringParams::max_height)
// cuts a truck's points at 2.5 m, so its points span ~2.3 m [m]. A footprint this wide at least is required, so a
// pole or a sign post in the band is not a truck [m].
constexpr double kTruckMinHeight = 2.0;
constexpr double kTruckMinFootprint = 1.5;

// A two-wheeler seen side-on shows a face as long as a car is wide (1.0 to 2.6 m). Its profile along the face is
// its own: wheels at both ends, lower than kWheelMaxHeight and than kWheelMaxShare of the rider, who stands at least
// kRiderMinHeight tall in the middle half. A car's end face is about as tall at its corners as at its middle (the
// body to the belt line, the roof's edges 0.1-0.3 m in from the sides). The wheel zones are the outer
// kWheelZoneShare of the face at either end (a wheel's radius is a fifth of a bicycle's length; the handlebar and
// the rider's arms reach over the front wheel's inner half).
constexpr double kTwoWheelerMinFace = 1.0;
constexpr double kTwoWheelerMaxDepth = 0.8;
constexpr double kWheelZoneShare = 0.15;
constexpr double kWheelMaxHeight = 1.0;
constexpr double kWheelMaxShare = 0.55;
constexpr double kRiderMinHeight = 1.2;
// People shoulder to shoulder (closer than the fine split parts): a person-high cluster no wider than
// kGroupMaxFace, no deeper than kGroupMaxDepth, is cut between heads: bins of its face's profile (the highest point
// per bin) at least kHeadMinHeight high, each the highest within kHeadRadius, at least kHeadMinSpacing apart, with a
// dip of kHeadMinDip or more between them (the shoulders, or the legs where the torsos part). A gap without any point
// between them parts them only when it is seen (Clusterer::gapSeen: not the shadow of something nearer cutting a
// car's face in two). A car's roof is flat, a two-wheeler's rider has one head.
constexpr double kGroupMinFace = 0.75;
constexpr double kGroupMaxFace = 2.6;
constexpr double kGroupMaxDepth = 0.8;
constexpr double kHeadMinHeight = 1.2;
constexpr double kHeadRadius = 0.2;
constexpr double kHeadMinSpacing = 0.2;
constexpr double kHeadMinDip = 0.12;

/// The side-on two-wheeler profile (above) of the points idx[0, count) of a face centred on @p centre along the unit
/// vector @p face_dir, @p face long [m]. P: the clusterer's kept point (x, y in the fixed frame, h above ground).
template <class P>
bool sideOnTwoWheeler(const P* pts, const uint32_t* idx, uint32_t count, const Point2& centre, const Point2& face_dir,
                      double face) {
  const double end = (0.5 - kWheelZoneShare) * face, mid = 0.25 * face;
  float ends = 0.0f, rider = 0.0f;
  for (uint32_t k = 0; k < count; ++k) {
    const P& p = pts[idx[k]];
    const double u = std::abs((p.x - centre.x()) * face_dir.x() + (p.y - centre.y()) * face_dir.y());
    if (u >= end) {
      ends = std::max(ends, p.h);
    } else if (u <= mid) {
      rider = std::max(rider, p.h);
    }
  }
  return rider >= kRiderMinHeight && ends <= std::min(kWheelMaxHeight, kWheelMaxShare * rider);
}

/// Positions along a face (from its centre, increasing) where people shoulder to shoulder part.
struct HeadCuts {
  std::array<float, 8> at{};  // a 2.6 m face holds at most 8 heads kHeadMinSpacing apart
  std::array<bool, 8> gap{};  // no point at all between the heads there
  std::size_t n = 0;
  const float* begin() const { return at.data(); }
  const float* end() const { return at.data() + n; }
};

/// Where people shoulder to shoulder part (above), from @p centre along @p face_dir: between heads; none when the
/// face shows fewer than two. @p bin [m] follows the returns' spacing. @p profile (scratch) is left holding the
/// highest point per bin.
template <class P>
HeadCuts headCuts(const P* pts, const uint32_t* idx, uint32_t count, const Point2& centre, const Point2& face_dir,
                  double face, double bin, std::vector<float>& profile) {
  HeadCuts cuts;
  const int n = static_cast<int>(std::ceil(face / bin)) + 1;
  profile.assign(static_cast<std::size_t>(n), -1.0f);  // -1: an empty bin
  const double lo = -0.5 * face;
  for (uint32_t k = 0; k < count; ++k) {
    const P& p = pts[idx[k]];
    const double u = (p.x - centre.x()) * face_dir.x() + (p.y - centre.y()) * face_dir.y();
    const int b = std::clamp(static_cast<int>((u - lo) / bin), 0, n - 1);
    profile[static_cast<std::size_t>(b)] = std::max(profile[static_cast<std::size_t>(b)], p.h);
  }
  const int radius = std::max(1, static_cast<int>(std::lround(kHeadRadius / bin)));
  int prev = -1;
  for (int i = 0; i < n; ++i) {
    const float hi = profile[static_cast<std::size_t>(i)];
    if (hi < kHeadMinHeight) continue;
    bool head = true;
    for (int j = std::max(0, i - radius); j <= std::min(n - 1, i + radius) && head; ++j) {
      head = profile[static_cast<std::size_t>(j)] <= hi;
    }
    if (!head) continue;
    if (prev >= 0) {
      int dip = prev + 1;
      for (int j = prev + 1; j < i; ++j) {
        if (profile[static_cast<std::size_t>(j)] < profile[static_cast<std::size_t>(dip)]) dip = j;
      }
      const float lower = std::min(hi, profile[static_cast<std::size_t>(prev)]);
      const float d = profile[static_cast<std::size_t>(dip)];
      if ((i - prev) * bin >= kHeadMinSpacing && dip < i && d <= lower - kHeadMinDip) {
        if (cuts.n == cuts.at.size()) break;
        cuts.gap[cuts.n] = d < 0.0f;
        cuts.at[cuts.n++] = static_cast<float>(lo + (dip + 0.5) * bin);
      } else if (hi <= profile[static_cast<std::size_t>(prev)]) {
        continue;  // the same head (or a lower bump beside it): keep the taller
      }
    }
    prev = i;
  }
  return cuts;
}

void requireField(bool ok, const char* field, const std::string& rule) {
  if (!ok) throw InvalidArgument(std::string("ClusteringParams.") + field + " " + rule);
}

bool finitePose(const Eigen::Isometry3d& pose) { return pose.matrix().allFinite(); }

}  // namespace

void ClusteringParams::validate() const {
  requireField(std::isfinite(cell_size) && cell_size > 0.0, "cell_size", "must be > 0 [m]");
  requireField(std::isfinite(min_height), "min_height", "must be finite [m]");
  requireField(std::isfinite(max_height) && max_height > min_height, "max_height", "must be > min_height [m]");
  requireField(std::isfinite(max_range) && max_range > cell_size, "max_range", "must be > cell_size [m]");
  // The grid is dense over the range disc: bound it so a typo cannot ask for gigabytes.
  requireField(max_range / cell_size <= 4000.0, "max_range", "/ cell_size must be <= 4000 (grid too large)");
  requireField(std::isfinite(ego_min_x) && std::isfinite(ego_max_x) && ego_max_x >= ego_min_x, "ego_max_x",
               "must be finite and >= ego_min_x [m]");
  requireField(std::isfinite(ego_half_width) && ego_half_width >= 0.0, "ego_half_width", "must be >= 0 [m]");
  requireField(std::isfinite(structure_min_height) && structure_min_height > max_height, "structure_min_height",
               "must be > max_height [m]");
  requireField(std::isfinite(structure_max_height) && structure_max_height > structure_min_height,
               "structure_max_height", "must be > structure_min_height [m]");
  requireField(
      std::isfinite(structure_cell_fraction) && structure_cell_fraction > 0.0 && structure_cell_fraction <= 1.0,
      "structure_cell_fraction", "must be in (0, 1]");
  requireField(min_points >= 1, "min_points", "must be >= 1");
  requireField(max_points >= min_points, "max_points", "must be >= min_points");
  requireField(std::isfinite(min_extent) && min_extent >= 0.0, "min_extent", "must be >= 0 [m]");
  requireField(std::isfinite(max_length) && max_length > min_extent, "max_length", "must be > min_extent [m]");
  requireField(std::isfinite(max_width) && max_width > 0.0, "max_width", "must be > 0 [m]");
  requireField(std::isfinite(coarse_heading_step) && coarse_heading_step > 0.0 && coarse_heading_step <= 0.25 * M_PI,
               "coarse_heading_step", "must be in (0, pi/4] [rad]");
  requireField(std::isfinite(fine_heading_step) && fine_heading_step > 0.0 && fine_heading_step <= coarse_heading_step,
               "fine_heading_step", "must be in (0, coarse_heading_step] [rad]");
  requireField(fit_max_points >= 8, "fit_max_points", "must be >= 8");
  requireField(std::isfinite(closeness_min_distance) && closeness_min_distance > 0.0, "closeness_min_distance",
               "must be > 0 [m]");
  requireField(std::isfinite(vru_split_max_extent) && vru_split_max_extent > 0.0 && vru_split_max_extent <= 20.0,
               "vru_split_max_extent", "must be in (0, 20] [m]");
  requireField(std::isfinite(vru_split_cell) && vru_split_cell > 0.0, "vru_split_cell", "must be > 0 [m]");
  requireField(vru_split_max_extent / vru_split_cell <= 1000.0, "vru_split_cell",
               "must be >= vru_split_max_extent / 1000 (fine grid too large)");
  requireField(std::isfinite(vru_split_cell_per_m) && vru_split_cell_per_m >= 0.0, "vru_split_cell_per_m",
               "must be >= 0 [m/m]");
  requireField(std::isfinite(vru_split_min_height) && vru_split_min_height >= 0.0, "vru_split_min_height",
               "must be >= 0 [m]");
}

SweepPose SweepPose::fromBase(const Eigen::Isometry3d& base_in_fixed, const Eigen::Isometry3d& sensor_in_base) {
  SweepPose pose;
  pose.sensor_in_base = sensor_in_base;
  pose.sensor_in_fixed = base_in_fixed * sensor_in_base;
  return pose;
}

OrientedBox2 alignBoxAxes(const OrientedBox2& box, double yaw) {
  const long k = std::lround(wrapAngle(yaw - box.yaw) / kHalfPi);
  OrientedBox2 out = box;
  out.yaw = wrapAngle(box.yaw + static_cast<double>(k) * kHalfPi);
  if (k % 2 != 0) std::swap(out.length, out.width);
  return out;
}

OrientedBox2 expandBoxFromViewpoint(const OrientedBox2& observed, const Point2& viewpoint, double length,
                                    double width) {
  OrientedBox2 out = observed;
  const Point2 e1(std::cos(observed.yaw), std::sin(observed.yaw)), e2(-e1.y(), e1.x());
  const Point2 v = viewpoint - observed.centre;
  if (observed.length < length) {
    // The far side moves away from the sensor; the seen (near) side stays where the points put it.
    const double away = v.dot(e1) > 0.0 ? -1.0 : 1.0;
    out.centre += away * 0.5 * (length - observed.length) * e1;
    out.length = length;
  }
  if (observed.width < width) {
    const double away = v.dot(e2) > 0.0 ? -1.0 : 1.0;
    out.centre += away * 0.5 * (width - observed.width) * e2;
    out.width = width;
  }
  return out;
}

ObjectClass classifyBySize(double length, double width, double height) {
  if (length >= 6.5) return ObjectClass::Truck;
  // A truck or bus seen from behind shows no length, but its rear is taller than any car.
  if (height >= kTruckMinHeight && std::max(length, width) >= kTruckMinFootprint) return ObjectClass::Truck;
  if (width >= 1.3 || length >= 2.6) return ObjectClass::Car;
  if (length >= 1.2) return ObjectClass::TwoWheeler;
  if (width < 1.2 && std::max(length, width) >= kPedestrianMinExtent && height >= 1.0 &&
      height <= kPedestrianMaxHeight) {
    return ObjectClass::Pedestrian;
  }
  return ObjectClass::Unknown;
}

Clusterer::Clusterer(const ClusteringParams& params) : params_(params) {
  params_.validate();
  // One empty cell of padding on every side so the flood fill never tests bounds.
  grid_side_ = static_cast<int>(std::floor(2.0 * params_.max_range / params_.cell_size)) + 3;
  grid_.assign(static_cast<std::size_t>(grid_side_) * static_cast<std::size_t>(grid_side_), -1);
  tall_.assign(grid_.size(), 0);
  const Eigen::Index fit_n = static_cast<Eigen::Index>(params_.fit_max_points);
  fit_x_.resize(fit_n);
  fit_y_.resize(fit_n);
  proj_a_.resize(fit_n);
  proj_b_.resize(fit_n);
  for (double yaw = 0.0; yaw < kHalfPi - 1e-9; yaw += params_.coarse_heading_step) {
    coarse_cos_.push_back(static_cast<float>(std::cos(yaw)));
    coarse_sin_.push_back(static_cast<float>(std::sin(yaw)));
  }
}

const ClusteringResult& Clusterer::cluster(const PointCloudView& cloud, const SweepPose& pose) {
  return cluster(cloud, pose, PointSelection());
}

const ClusteringResult& Clusterer::cluster(const PointCloudView& cloud, const SweepPose& pose,
                                           const PointSelection& selection) {
  if (!finitePose(pose.sensor_in_base) || !finitePose(pose.sensor_in_fixed)) {
    throw InvalidArgument("Clusterer::cluster: sweep pose is not finite");
  }
  if (!usableCoordinate(pose.sensor_in_fixed.translation().x()) ||
      !usableCoordinate(pose.sensor_in_fixed.translation().y())) {
    throw InvalidArgument("Clusterer::cluster: sensor position beyond " + std::to_string(kMaxCoordinateM) + " m");
  }
  result_.objects.clear();
  result_.statics.clear();
  result_.point_indices.clear();
  result_.input_points = cloud.count;
  result_.invalid_points = 0;
  result_.filtered_points = 0;
  result_.noise_clusters = 0;
  for (uint32_t g : occupied_) grid_[g] = -1;  // clear only what the previous scan touched
  occupied_.clear();
  for (uint32_t g : tall_cells_) tall_[g] = 0;
  tall_cells_.clear();
  kept_ = 0;
  if (cloud.count == 0 || cloud.data == nullptr) return result_;

  sensor_to_fixed_ = pose.sensor_in_fixed.matrix().topRows<3>().cast<float>();
  // Sized, not cleared: growing only when a bigger cloud arrives, and written through a pointer (no per-point
  // capacity check or construction).
  if (points_.size() < cloud.count) points_.resize(cloud.count);
  KeptPoint* const kept = points_.data();
  const bool has_time = cloud.hasTime();  // the cluster's firing time, for the tracker

  const Eigen::Matrix<float, 3, 4> mount = pose.sensor_in_base.matrix().topRows<3>().cast<float>();
  const float min_h = static_cast<float>(params_.min_height), max_h = static_cast<float>(params_.max_height);
  const bool structures = params_.reject_structures;
  const float struct_lo = static_cast<float>(params_.structure_min_height);
  const float struct_hi = static_cast<float>(params_.structure_max_height);
  const bool ego_filter = params_.ego_half_width > 0.0;
  const float ego_x0 = static_cast<float>(params_.ego_min_x), ego_x1 = static_cast<float>(params_.ego_max_x);
  const float ego_hw = static_cast<float>(params_.ego_half_width);
  const double sx = pose.sensor_in_fixed.translation().x(), sy = pose.sensor_in_fixed.translation().y();
  const float range2 = static_cast<float>(params_.max_range * params_.max_range);
  const float inv_cell = static_cast<float>(1.0 / params_.cell_size);
  const float grid_origin = static_cast<float>(params_.max_range) * inv_cell + 1.0f;  // +1: the padding ring

  const uint8_t* labels = selection.labels;
  const float* heights = selection.height_above_ground;
  for (std::size_t i = 0; i < cloud.count; ++i) {
    if (labels != nullptr && labels[i] != selection.keep_label) {
      ++result_.filtered_points;
      continue;
    }
    const Eigen::Vector3f p(cloud.x(i), cloud.y(i), cloud.z(i));
    if (!p.allFinite()) {
      ++result_.invalid_points;
      continue;
    }
    const float zb = heights != nullptr ? heights[i] : mount.row(2).head<3>().dot(p) + mount(2, 3);
    const bool structure = structures && zb >= struct_lo && zb <= struct_hi;
    if (!(zb >= min_h && zb <= max_h) && !structure) {  // written so that a NaN height is dropped too
      ++result_.filtered_points;
      continue;
    }
    if (ego_filter) {
      const float xb = mount.row(0).head<3>().dot(p) + mount(0, 3);
      const float yb = mount.row(1).head<3>().dot(p) + mount(1, 3);
      if (xb >= ego_x0 && xb <= ego_x1 && std::abs(yb) <= ego_hw) {
        ++result_.filtered_points;
        continue;
      }
    }
    // Times before the stamp are negative when the driver stamps the sweep's end: kept as they are.
    float t = has_time ? static_cast<float>(cloud.time(i)) : 0.0f;
    if (!std::isfinite(t)) t = 0.0f;
    const Eigen::Matrix<float, 3, 4>& m = sensor_to_fixed_;
    const Eigen::Vector3f q = m.leftCols<3>() * p + m.col(3);
    const float dx = q.x() - static_cast<float>(sx), dy = q.y() - static_cast<float>(sy);
    if (dx * dx + dy * dy > range2) {
      ++result_.filtered_points;
      continue;
    }
    // Clamped into the padded interior: float rounding at exactly max_range must not reach the padding ring.
    const int ix = std::clamp(static_cast<int>(dx * inv_cell + grid_origin), 1, grid_side_ - 2);
    const int iy = std::clamp(static_cast<int>(dy * inv_cell + grid_origin), 1, grid_side_ - 2);
    const uint32_t g = static_cast<uint32_t>(iy * grid_side_ + ix);
    if (structure) {
      // Only marks the cell: these points are above any road user and are not clustered.
      ++result_.filtered_points;
      if (tall_[g] == 0) {
        tall_[g] = 1;
        tall_cells_.push_back(g);
      }
      continue;
    }
    if (grid_[g] < 0) {
      grid_[g] = static_cast<int32_t>(occupied_.size());
      occupied_.push_back(g);
    }
    kept[kept_++] = {q.x(), q.y(), q.z(), t, zb, static_cast<uint32_t>(grid_[g]), static_cast<uint32_t>(i)};
  }
  if (kept_ == 0) return result_;

  labelComponents();
  const std::size_t components = cluster_size_.size();

  // Counting sort of the kept points by component: each cluster becomes one contiguous run of order_.
  for (uint32_t k = 0; k < kept_; ++k) ++cluster_size_[static_cast<std::size_t>(cell_cluster_[kept[k].cell])];
  cluster_start_.resize(components);
  uint32_t run = 0;
  for (std::size_t c = 0; c < components; ++c) {
    cluster_start_[c] = run;
    run += cluster_size_[c];
    cluster_size_[c] = cluster_start_[c];  // reused as the write cursor
  }
  order_.resize(kept_);
  for (uint32_t k = 0; k < kept_; ++k) {
    order_[cluster_size_[static_cast<std::size_t>(cell_cluster_[kept[k].cell])]++] = k;
  }
  fits_.clear();
  // People shoulder to shoulder, one piece even on the fine grid: cut between their heads (headCuts). Replaces piece
  // pi of pieces_ by the group's first person and appends the others; false (nothing changed) when it is not a group.
  const float person_top = static_cast<float>(params_.max_height - kPedestrianBandTopMargin);
  auto splitGroup = [&](const Detection& det, std::size_t pi) {
    const OrientedBox2& o = det.observed;
    const double face = std::max(o.length, o.width), depth = std::min(o.length, o.width);
    if (det.cls == ObjectClass::Truck || det.cls == ObjectClass::TwoWheeler || face < kGroupMinFace ||
        face >= kGroupMaxFace || depth > kGroupMaxDepth || det.height < 1.0) {
      return false;
    }
    const auto [pf, pc] = pieces_[pi];
    uint32_t* const piece_run = &order_[pf];
    const Point2 along =
        o.length >= o.width ? Point2(std::cos(o.yaw), std::sin(o.yaw)) : Point2(-std::sin(o.yaw), std::cos(o.yaw));
    const double range = (o.centre - det.viewpoint).norm();
    const double bin = std::max(params_.vru_split_cell, params_.vru_split_cell_per_m * range);
    HeadCuts cuts = headCuts(points_.data(), piece_run, pc, o.centre, along, face, bin, fine_z_);
    // A gap with no point in it must be seen, not a shadow: a cut there is dropped otherwise.
    const int32_t component = cell_cluster_[points_[piece_run[0]].cell];
    std::size_t kept_cuts = 0;
    for (std::size_t k = 0; k < cuts.n; ++k) {
      const Point2 at = o.centre + static_cast<double>(cuts.at[k]) * along;
      if (!cuts.gap[k] || gapSeen(at.x(), at.y(), component, component)) cuts.at[kept_cuts++] = cuts.at[k];
    }
    cuts.n = kept_cuts;
    if (cuts.n == 0) return false;
    for (float h : fine_z_) {
      if (h >= person_top) return false;  // a pole or a post stands in it: not only people
    }
    // Counting sort of the piece's run by person (the cuts are increasing along the face).
    const std::size_t people = cuts.n + 1;
    fine_size_.assign(people + 1, 0);
    fine_cell_of_.resize(pc);
    for (uint32_t k = 0; k < pc; ++k) {
      const KeptPoint& p = points_[piece_run[k]];
      const float u = static_cast<float>((p.x - o.centre.x()) * along.x() + (p.y - o.centre.y()) * along.y());
      const uint32_t who = static_cast<uint32_t>(std::upper_bound(cuts.begin(), cuts.end(), u) - cuts.begin());
      fine_cell_of_[k] = who;
      ++fine_size_[who + 1];
    }
    for (std::size_t q = 1; q <= people; ++q) {
      if (fine_size_[q] < params_.min_points) return false;
      fine_size_[q] += fine_size_[q - 1];
    }
    split_buf_.resize(pc);
    for (uint32_t k = 0; k < pc; ++k) split_buf_[fine_size_[fine_cell_of_[k]]++] = piece_run[k];
    std::copy(split_buf_.begin(), split_buf_.begin() + pc, piece_run);
    // fine_size_[q] is now the end of person q's run.
    pieces_[pi] = {pf, fine_size_[0]};
    for (std::size_t q = 1; q < people; ++q)
      pieces_.push_back({pf + fine_size_[q - 1], fine_size_[q] - fine_size_[q - 1]});
    return true;
  };
  for (std::size_t c = 0; c < components; ++c) {
    const uint32_t first = cluster_start_[c];
    const uint32_t count = cluster_size_[c] - first;
    if (count < params_.min_points) {
      ++result_.noise_clusters;
      continue;
    }
    pieces_.clear();
    bool split = params_.vru_split && splitCompact(first, count);
    if (!split) pieces_.push_back({first, count});
    for (std::size_t pi = 0; pi < pieces_.size(); ++pi) {
      const auto [piece_first, piece_count] = pieces_[pi];
      Fit fit;
      fit.first = piece_first;
      fit.count = piece_count;
      fit.kind = fitCluster(&order_[piece_first], piece_count, viewpointOf(order_[piece_first]), fit.det);
      if (params_.vru_split && fit.kind == FitKind::Object && splitGroup(fit.det, pi)) {
        split = true;
        --pi;  // the piece is now the group's first person: fitted again (unsigned wrap-around, then ++)
        continue;
      }
      bool under_structure = false;
      if (fit.kind == FitKind::Object && structures) {
        if (!split) {
          under_structure = component_tall_[c] >= params_.structure_cell_fraction * component_cells_[c];
        } else {
          // A piece's own cells only: the neighbour rule of the component would lend a pole's height to the
          // pedestrian beside it. Cells are counted once per point here (dense pieces weigh their cells alike).
          uint32_t tall = 0;
          for (uint32_t k = 0; k < piece_count; ++k) tall += tall_[occupied_[points_[order_[piece_first + k]].cell]];
          under_structure = tall >= params_.structure_cell_fraction * piece_count;
        }
      }
      if (under_structure) {
        fit.kind = FitKind::Static;
        fit.det.box = fit.det.observed;
        fit.det.cls = ObjectClass::Unknown;
      }
      fits_.push_back(fit);
    }
  }
  absorbFragments();
  for (const Fit& fit : fits_) {
    if (fit.host >= 0 || fit.kind == FitKind::Noise) {
      if (fit.host < 0) ++result_.noise_clusters;
      continue;
    }
    Detection det = fit.det;
    det.first_point = static_cast<uint32_t>(result_.point_indices.size());
    det.num_points = fit.merged_count > 0 ? fit.merged_count : fit.count;
    const uint32_t* idx = fit.merged_count > 0 ? &merge_buf_[fit.merged_first] : &order_[fit.first];
    for (uint32_t k = 0; k < det.num_points; ++k) result_.point_indices.push_back(points_[idx[k]].index);
    (fit.kind == FitKind::Static ? result_.statics : result_.objects).push_back(det);
  }
  return result_;
}

void Clusterer::labelComponents() {
  cell_cluster_.assign(occupied_.size(), -1);
  cluster_size_.clear();
  component_cells_.clear();
  component_tall_.clear();
  const int side = grid_side_;
  const int neighbours[8] = {-1, 1, -side, side, -side - 1, -side + 1, side - 1, side + 1};
  for (std::size_t seed = 0; seed < occupied_.size(); ++seed) {
    if (cell_cluster_[seed] >= 0) continue;
    const int32_t label = static_cast<int32_t>(cluster_size_.size());
    cluster_size_.push_back(0);
    component_cells_.push_back(0);
    component_tall_.push_back(0);
    cell_cluster_[seed] = label;
    stack_.clear();
    stack_.push_back(static_cast<uint32_t>(seed));
    while (!stack_.empty()) {
      const uint32_t cell = stack_.back();
      stack_.pop_back();
      const int g = static_cast<int>(occupied_[cell]);
      ++component_cells_.back();
      // A structure point may fall one cell over (range noise, the grid's edges): look at the neighbours too.
      uint8_t tall = tall_[static_cast<std::size_t>(g)];
      for (int d : neighbours) tall |= tall_[static_cast<std::size_t>(g + d)];
      component_tall_.back() += tall;
      for (int d : neighbours) {
        const int32_t other = grid_[static_cast<std::size_t>(g + d)];
        if (other >= 0 && cell_cluster_[static_cast<std::size_t>(other)] < 0) {
          cell_cluster_[static_cast<std::size_t>(other)] = label;
          stack_.push_back(static_cast<uint32_t>(other));
        }
      }
    }
  }
}

bool Clusterer::splitCompact(uint32_t first, uint32_t count) {
  const KeptPoint* const pts = points_.data();
  const uint32_t* const run = &order_[first];
  float x_lo = pts[run[0]].x, x_hi = x_lo, y_lo = pts[run[0]].y, y_hi = y_lo;
  for (uint32_t k = 1; k < count; ++k) {
    const KeptPoint& p = pts[run[k]];
    x_lo = std::min(x_lo, p.x), x_hi = std::max(x_hi, p.x);
    y_lo = std::min(y_lo, p.y), y_hi = std::max(y_hi, p.y);
  }
  const double extent = params_.vru_split_max_extent;
  if (x_hi - x_lo > extent || y_hi - y_lo > extent) return false;
  // The fine cell follows the returns' spacing at the cluster's range, so one person stays one piece.
  const double range =
      std::hypot(0.5 * (x_lo + x_hi) - sensor_to_fixed_(0, 3), 0.5 * (y_lo + y_hi) - sensor_to_fixed_(1, 3));
  const double cell = std::max(params_.vru_split_cell, params_.vru_split_cell_per_m * range);
  if (cell >= params_.cell_size) return false;  // no finer than the grid: nothing to part
  const float inv = static_cast<float>(1.0 / cell);
  // A dense local grid with one empty cell of padding on every side (no bounds tests in the flood fill).
  const int nx = static_cast<int>((x_hi - x_lo) * inv) + 3, ny = static_cast<int>((y_hi - y_lo) * inv) + 3;
  fine_grid_.assign(static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny), -1);
  fine_cell_of_.resize(count);
  std::vector<uint32_t>& cells = fine_stack_;  // occupied fine cells, reused below as the flood-fill stack
  cells.clear();
  fine_label_.clear();
  for (uint32_t k = 0; k < count; ++k) {
    const KeptPoint& p = pts[run[k]];
    const int ix = std::min(nx - 2, static_cast<int>((p.x - x_lo) * inv) + 1);
    const int iy = std::min(ny - 2, static_cast<int>((p.y - y_lo) * inv) + 1);
    const uint32_t g = static_cast<uint32_t>(iy * nx + ix);
    if (fine_grid_[g] < 0) {
      fine_grid_[g] = static_cast<int32_t>(fine_label_.size());
      fine_label_.push_back(-1);
      split_buf_.resize(fine_label_.size());
      split_buf_.back() = g;  // fine cell -> grid index
    }
    fine_cell_of_[k] = static_cast<uint32_t>(fine_grid_[g]);
  }
  const int neighbours[8] = {-1, 1, -nx, nx, -nx - 1, -nx + 1, nx - 1, nx + 1};
  int32_t pieces = 0;
  for (std::size_t seed = 0; seed < fine_label_.size(); ++seed) {
    if (fine_label_[seed] >= 0) continue;
    fine_label_[seed] = pieces;
    cells.clear();
    cells.push_back(static_cast<uint32_t>(seed));
    while (!cells.empty()) {
      const int g = static_cast<int>(split_buf_[cells.back()]);
      cells.pop_back();
      for (int d : neighbours) {
        const int32_t other = fine_grid_[static_cast<std::size_t>(g + d)];
        if (other >= 0 && fine_label_[static_cast<std::size_t>(other)] < 0) {
          fine_label_[static_cast<std::size_t>(other)] = pieces;
          cells.push_back(static_cast<uint32_t>(other));
        }
      }
    }
    ++pieces;
  }
  if (pieces < 2) return false;
  fine_size_.assign(static_cast<std::size_t>(pieces), 0);
  fine_z_.assign(2 * static_cast<std::size_t>(pieces), 0.0f);
  for (int32_t q = 0; q < pieces; ++q) {
    fine_z_[2 * static_cast<std::size_t>(q)] = std::numeric_limits<float>::infinity();
    fine_z_[2 * static_cast<std::size_t>(q) + 1] = -std::numeric_limits<float>::infinity();
  }
  for (uint32_t k = 0; k < count; ++k) {
    const std::size_t q = static_cast<std::size_t>(fine_label_[fine_cell_of_[k]]);
    ++fine_size_[q];
    fine_z_[2 * q] = std::min(fine_z_[2 * q], pts[run[k]].z);
    fine_z_[2 * q + 1] = std::max(fine_z_[2 * q + 1], pts[run[k]].z);
  }
  // Parted only when two pieces stand tall (people, poles, posts): the pieces of a vehicle the finer grid cuts
  // (a roof row behind the rear face, a bumper) are not both tall, and stay one cluster as before.
  int big = 0, tall = 0;
  for (int32_t q = 0; q < pieces; ++q) {
    if (fine_size_[static_cast<std::size_t>(q)] < params_.min_points) continue;
    ++big;
    const std::size_t i = 2 * static_cast<std::size_t>(q);
    tall += fine_z_[i + 1] - fine_z_[i] >= params_.vru_split_min_height ? 1 : 0;
  }
  if (big < 2 || tall < 2) return false;
  // The gap between the two largest tall pieces must be seen, not in the shadow of something nearer: one face of a
  // car cut in two by the shadow of the car in front also gives two tall pieces (Clustering.SeparatesNearbyCars).
  int32_t first_q = -1, second_q = -1;
  for (int32_t q = 0; q < pieces; ++q) {
    const std::size_t i = 2 * static_cast<std::size_t>(q);
    if (fine_size_[static_cast<std::size_t>(q)] < params_.min_points ||
        fine_z_[i + 1] - fine_z_[i] < params_.vru_split_min_height) {
      continue;
    }
    if (first_q < 0 || fine_size_[static_cast<std::size_t>(q)] > fine_size_[static_cast<std::size_t>(first_q)]) {
      second_q = first_q;
      first_q = q;
    } else if (second_q < 0 ||
               fine_size_[static_cast<std::size_t>(q)] > fine_size_[static_cast<std::size_t>(second_q)]) {
      second_q = q;
    }
  }
  double mx = 0.0, my = 0.0;
  for (uint32_t k = 0; k < count; ++k) {
    const int32_t q = fine_label_[fine_cell_of_[k]];
    if (q != first_q && q != second_q) continue;
    const double w = 0.5 / fine_size_[static_cast<std::size_t>(q)];  // the mean of the two centroids
    mx += w * pts[run[k]].x;
    my += w * pts[run[k]].y;
  }
  const int32_t component = cell_cluster_[pts[run[0]].cell];
  if (!gapSeen(mx, my, component, component)) return false;
  // Counting sort of the run by piece; pieces below min_points go last and are dropped as noise.
  std::vector<uint32_t>& start = fine_stack_;
  start.assign(static_cast<std::size_t>(pieces) + 1, 0);
  uint32_t at = 0;
  for (int pass = 0; pass < 2; ++pass) {
    for (int32_t q = 0; q < pieces; ++q) {
      const bool kept = fine_size_[static_cast<std::size_t>(q)] >= params_.min_points;
      if (kept != (pass == 0)) continue;
      start[static_cast<std::size_t>(q)] = at;
      if (kept) pieces_.push_back({first + at, fine_size_[static_cast<std::size_t>(q)]});
      at += fine_size_[static_cast<std::size_t>(q)];
    }
  }
  split_buf_.resize(count);
  for (uint32_t k = 0; k < count; ++k) {
    split_buf_[start[static_cast<std::size_t>(fine_label_[fine_cell_of_[k]])]++] = run[k];
  }
  std::copy(split_buf_.begin(), split_buf_.begin() + count, order_.begin() + first);
  result_.noise_clusters += static_cast<std::size_t>(pieces - big);
  return true;
}

double Clusterer::closeness(std::size_t n, float c, float s) {
  // Float arrays so Eigen's explicit SIMD does the projections and reductions (the heading search is the clusterer's
  // hot loop); coordinates are relative to a point of the cluster, so float keeps sub-millimetre precision.
  auto a = proj_a_.head(static_cast<Eigen::Index>(n));
  auto b = proj_b_.head(static_cast<Eigen::Index>(n));
  const auto x = fit_x_.head(static_cast<Eigen::Index>(n));
  const auto y = fit_y_.head(static_cast<Eigen::Index>(n));
  a = c * x + s * y;
  b = c * y - s * x;
  const float a_min = a.minCoeff(), a_max = a.maxCoeff(), b_min = b.minCoeff(), b_max = b.maxCoeff();
  const float a_sum = a.sum(), b_sum = b.sum();
  // Zhang et al.: on each axis the points are measured against the edge they hug (the smaller sum of squared
  // distances), which is the visible side of the L; sum(e - a)^2 = n e^2 - 2 e sum(a) + sum(a^2), and sum(a^2) is
  // common to both edges.
  const float nf = static_cast<float>(n);
  const float a_edge =
      nf * a_max * a_max - 2.0f * a_max * a_sum < nf * a_min * a_min - 2.0f * a_min * a_sum ? a_max : a_min;
  const float b_edge =
      nf * b_max * b_max - 2.0f * b_max * b_sum < nf * b_min * b_min - 2.0f * b_min * b_sum ? b_max : b_min;
  const float d0 = static_cast<float>(params_.closeness_min_distance);
  return static_cast<double>((a_edge - a).abs().min((b_edge - b).abs()).max(d0).inverse().sum());
}

Point2 Clusterer::viewpointOf(uint32_t /*point*/) const {
  // The deskewed cloud is seen from the sensor at the stamp.
  return Point2(sensor_to_fixed_(0, 3), sensor_to_fixed_(1, 3));
}

bool Clusterer::gapSeen(double mx, double my, int32_t a, int32_t b) const {
  // The line of sight to (mx, my) crosses no cell of a component other than a and b: a gap there is seen, not the
  // shadow of something nearer.
  const double sx = sensor_to_fixed_(0, 3), sy = sensor_to_fixed_(1, 3);
  const double gap_range = std::hypot(mx - sx, my - sy);
  const int steps = static_cast<int>(gap_range / (0.5 * params_.cell_size));
  const double inv_cell = 1.0 / params_.cell_size, origin = params_.max_range * inv_cell + 1.0;
  for (int i = 1; i < steps; ++i) {
    const double f = static_cast<double>(i) / steps;
    const int ix = std::clamp(static_cast<int>(f * (mx - sx) * inv_cell + origin), 1, grid_side_ - 2);
    const int iy = std::clamp(static_cast<int>(f * (my - sy) * inv_cell + origin), 1, grid_side_ - 2);
    const int32_t other =
        grid_[static_cast<std::size_t>(iy) * static_cast<std::size_t>(grid_side_) + static_cast<std::size_t>(ix)];
    if (other < 0) continue;
    const int32_t c = cell_cluster_[static_cast<std::size_t>(other)];
    if (c != a && c != b) return false;
  }
  return true;
}

bool Clusterer::gapSeenBetween(const Fit& host, const Fit& piece) const {
  // The gap: halfway from the piece's centre to the host's nearest point.
  const Point2 c = piece.det.observed.centre;
  double best = std::numeric_limits<double>::infinity();
  Point2 g = c;
  for (uint32_t k = 0; k < host.count; ++k) {
    const KeptPoint& p = points_[order_[host.first + k]];
    const double d = std::hypot(p.x - c.x(), p.y - c.y());
    if (d < best) best = d, g = Point2(p.x, p.y);
  }
  return gapSeen(0.5 * (c.x() + g.x()), 0.5 * (c.y() + g.y()), cell_cluster_[points_[order_[host.first]].cell],
                 cell_cluster_[points_[order_[piece.first]].cell]);
}

void Clusterer::absorbFragments() {
  // Sparse roof rows, the parts of a car either side of an occluder, a bumper behind a pole: pieces of one vehicle
  // that the grid does not connect. A piece is taken as part of a bigger car or truck when one box of that class's
  // size, on the vehicle's axes, holds both: it then neither spawns a false track nor pulls the vehicle's track.
  // Placements on either side count, since the side the sensor sees may be the far one when the near one is hidden.
  constexpr double kMargin = 0.3;  // [m] tolerance on the class size
  // A truck's or bus's side seen at a grazing angle has returns further apart than a grid cell near its far end: the
  // pieces there belong to it up to the longest rigid bus (13.5 m, EU), whatever the class's default length.
  constexpr double kLongestRigidVehicle = 13.5;
  // A tall vehicle whose end face in view is a van's (1.5 to 2.3 m wide: vans 1.9-2.1 m, trucks and buses 2.5-2.6 m;
  // TrackingParams::van_max_width) and whose seen length is a van's is no truck: pieces belong to it only up to the
  // longest van. Before, a pedestrian stepping out 4 m ahead of a parked van (urban_crossing_van_crosswalk) was
  // taken as the far end of a 10 m truck, and the track's box grew over the crosswalk ramp (issue 15).
  constexpr double kVanMinEndFace = 1.5, kVanMaxWidth = 2.3, kVanMaxLength = 7.0;
  for (std::size_t k = 0; k < fits_.size(); ++k) fits_[k].rank = static_cast<uint32_t>(k);
  std::sort(fits_.begin(), fits_.end(), [](const Fit& a, const Fit& b) { return a.count > b.count; });
  bool any = false;
  for (std::size_t i = 0; i < fits_.size(); ++i) {
    Fit& host = fits_[i];
    if (host.host >= 0 || host.kind != FitKind::Object ||
        (host.det.cls != ObjectClass::Car && host.det.cls != ObjectClass::Truck)) {
      continue;
    }
    const OrientedBox2& o = host.det.observed;
    double max_u = std::max(host.det.box.length, o.length) + kMargin;
    // (Across, the truck's width: an end face seen alone is aligned to the line of sight, a few degrees off the
    // vehicle's axis, and the sparse returns of its side drift across it.)
    const double max_v = std::max(host.det.box.width, o.width) + kMargin;
    const bool van = host.det.cls == ObjectClass::Truck && o.width >= kVanMinEndFace && o.width <= kVanMaxWidth &&
                     o.length <= kVanMaxLength;
    if (van) {
      max_u = kVanMaxLength + kMargin;
    } else if (host.det.cls == ObjectClass::Truck) {
      max_u = std::max(max_u, kLongestRigidVehicle);
    }
    const Point2 e1(std::cos(o.yaw), std::sin(o.yaw)), e2(-e1.y(), e1.x());
    double u_lo = -0.5 * o.length, u_hi = 0.5 * o.length, v_lo = -0.5 * o.width, v_hi = 0.5 * o.width;
    for (std::size_t j = i + 1; j < fits_.size(); ++j) {
      Fit& piece = fits_[j];
      if (piece.host >= 0 || piece.kind == FitKind::Static) continue;
      if ((piece.det.observed.centre - o.centre).norm() > std::hypot(max_u, max_v)) continue;
      double pu_lo = u_lo, pu_hi = u_hi, pv_lo = v_lo, pv_hi = v_hi;
      for (uint32_t k = 0; k < piece.count; ++k) {
        const KeptPoint& p = points_[order_[piece.first + k]];
        const Point2 d(p.x - o.centre.x(), p.y - o.centre.y());
        const double u = d.dot(e1), v = d.dot(e2);
        pu_lo = std::min(pu_lo, u), pu_hi = std::max(pu_hi, u);
        pv_lo = std::min(pv_lo, v), pv_hi = std::max(pv_hi, v);
      }
      if (pu_hi - pu_lo > max_u || pv_hi - pv_lo > max_v) continue;
      // A person beside a parked van or a wall (12 m of wall reads as a truck) is no fragment of it: a piece of a
      // vehicle shaped like a person is cut off by the shadow of something nearer, a person stands apart in view.
      if (piece.det.cls == ObjectClass::Pedestrian &&
          std::min(piece.det.observed.length, piece.det.observed.width) >= kPersonMinDepth &&
          gapSeenBetween(host, piece)) {
        continue;
      }
      // Later pieces must fit together with this one.
      u_lo = pu_lo, u_hi = pu_hi, v_lo = pv_lo, v_hi = pv_hi;
      piece.host = static_cast<int32_t>(i);
      any = true;
    }
  }
  if (any) {
    merge_buf_.clear();
    for (std::size_t i = 0; i < fits_.size(); ++i) {
      Fit& host = fits_[i];
      const auto first_piece = std::find_if(fits_.begin() + static_cast<std::ptrdiff_t>(i) + 1, fits_.end(),
                                            [i](const Fit& f) { return f.host == static_cast<int32_t>(i); });
      if (host.host >= 0 || first_piece == fits_.end()) continue;
      host.merged_first = static_cast<uint32_t>(merge_buf_.size());
      merge_buf_.insert(merge_buf_.end(), &order_[host.first], &order_[host.first] + host.count);
      for (auto it = first_piece; it != fits_.end(); ++it) {
        if (it->host == static_cast<int32_t>(i))
          merge_buf_.insert(merge_buf_.end(), &order_[it->first], &order_[it->first] + it->count);
      }
      host.merged_count = static_cast<uint32_t>(merge_buf_.size()) - host.merged_first;
      const FitKind kind =
          fitCluster(&merge_buf_[host.merged_first], host.merged_count, viewpointOf(order_[host.first]), host.det);
      if (kind == FitKind::Static) host.kind = kind;
    }
  }
  // Back to grid order, so the output does not depend on the sort's treatment of equal sizes.
  std::sort(fits_.begin(), fits_.end(), [](const Fit& a, const Fit& b) { return a.rank < b.rank; });
}

Clusterer::FitKind Clusterer::fitCluster(const uint32_t* idx, uint32_t count, const Point2& viewpoint, Detection& det) {
  // Reference point for numerical conditioning (float coordinates in a map frame can be ~1e4 m).
  const KeptPoint& ref = points_[idx[0]];
  const double rx = ref.x, ry = ref.y;

  // Too small to be anything (a few points of spray, a leaf): not worth a heading search.
  float x_lo = ref.x, x_hi = ref.x, y_lo = ref.y, y_hi = ref.y;
  for (uint32_t k = 1; k < count; ++k) {
    const KeptPoint& p = points_[idx[k]];
    x_lo = std::min(x_lo, p.x), x_hi = std::max(x_hi, p.x);
    y_lo = std::min(y_lo, p.y), y_hi = std::max(y_hi, p.y);
  }
  if (std::hypot(x_hi - x_lo, y_hi - y_lo) < params_.min_extent) return FitKind::Noise;

  // Heading search on an evenly strided sample: the points are in firing order, so the stride spreads it along the
  // object, and the search cost is bounded whatever the range.
  const std::size_t stride = (count + params_.fit_max_points - 1) / params_.fit_max_points;
  std::size_t n = 0;
  for (uint32_t k = 0; k < count && n < params_.fit_max_points; k += static_cast<uint32_t>(stride), ++n) {
    const KeptPoint& p = points_[idx[k]];
    fit_x_[static_cast<Eigen::Index>(n)] = static_cast<float>(p.x - rx);
    fit_y_[static_cast<Eigen::Index>(n)] = static_cast<float>(p.y - ry);
  }
  // Coarse grid over [0, 90 deg), then two refinements around the best so far: steps coarse, ~coarse/4, fine. The
  // criterion's basin around the true heading is a few degrees wide, so the coarse grid lands in it.
  double best = -1.0;
  std::size_t best_k = 0;
  for (std::size_t k = 0; k < coarse_cos_.size(); ++k) {
    const double score = closeness(n, coarse_cos_[k], coarse_sin_[k]);
    if (score > best) best = score, best_k = k;
  }
  double best_yaw = static_cast<double>(best_k) * params_.coarse_heading_step;
  const double mid_step = std::max(params_.fine_heading_step, 0.25 * params_.coarse_heading_step);
  for (const auto& [span, step] :
       {std::make_pair(params_.coarse_heading_step, mid_step), std::make_pair(mid_step, params_.fine_heading_step)}) {
    if (step >= span) continue;
    const double centre_yaw = best_yaw;
    for (double off = -span + step; off < span - 1e-9; off += step) {
      if (std::abs(off) < 1e-9) continue;  // the centre was scored already
      const double yaw = centre_yaw + off;
      const double score = closeness(n, static_cast<float>(std::cos(yaw)), static_cast<float>(std::sin(yaw)));
      if (score > best) best = score, best_yaw = yaw;
    }
  }

  // Extents of every point of the cluster on the chosen axes.
  const double c = std::cos(best_yaw), s = std::sin(best_yaw);
  double a_min = std::numeric_limits<double>::infinity(), a_max = -a_min, b_min = a_min, b_max = -a_min;
  float z_min = std::numeric_limits<float>::infinity(), z_max = -z_min, h_max = -z_min;
  double t_sum = 0.0;
  for (uint32_t k = 0; k < count; ++k) {
    const KeptPoint& p = points_[idx[k]];
    const double x = p.x - rx, y = p.y - ry;
    const double a = c * x + s * y, b = -s * x + c * y;
    a_min = std::min(a_min, a);
    a_max = std::max(a_max, a);
    b_min = std::min(b_min, b);
    b_max = std::max(b_max, b);
    z_min = std::min(z_min, p.z);
    z_max = std::max(z_max, p.z);
    h_max = std::max(h_max, p.h);
    t_sum += p.t;
  }
  det = Detection();
  const double am = 0.5 * (a_min + a_max), bm = 0.5 * (b_min + b_max);
  det.observed.centre = Point2(rx + c * am - s * bm, ry + s * am + c * bm);
  det.observed.yaw = best_yaw;
  det.observed.length = a_max - a_min;
  det.observed.width = b_max - b_min;
  det.viewpoint = viewpoint;
  det.z_bottom = z_min;
  det.height = z_max - z_min;
  det.time_offset = t_sum / count;
  det.num_points = count;

  const double longer = std::max(det.observed.length, det.observed.width);
  const double shorter = std::min(det.observed.length, det.observed.width);
  const bool is_static = count > params_.max_points || longer > params_.max_length || shorter > params_.max_width;
  const bool end_face = shorter < kEndFaceMaxDepth && longer < kEndFaceMaxWidth;
  const bool length_seen = (longer >= kShowsLength && !end_face) || is_static;
  if (length_seen) {
    if (det.observed.width > det.observed.length) det.observed = alignBoxAxes(det.observed, best_yaw + kHalfPi);
  } else {
    // The length has not been seen: it runs along the line of sight.
    const Point2 los = det.observed.centre - viewpoint;
    det.observed = alignBoxAxes(det.observed, std::atan2(los.y(), los.x()));
  }
  if (!is_static) det.cls = classifyBySize(det.observed.length, det.observed.width, det.height);
  // A two-wheeler seen side-on: a face as long as a car is wide, read as the end of something long along the line of
  // sight, unless its profile is a two-wheeler's (low wheels at both ends, a rider in the middle, no taller than a
  // person: a post between two low things is none): then its length runs along the face.
  if (!length_seen && h_max < params_.max_height - kPedestrianBandTopMargin &&
      (det.cls == ObjectClass::Car || det.cls == ObjectClass::Unknown || det.cls == ObjectClass::Pedestrian)) {
    const double face = det.observed.width, depth = det.observed.length;
    const Point2 across(-std::sin(det.observed.yaw), std::cos(det.observed.yaw));
    if (face >= kTwoWheelerMinFace && depth <= kTwoWheelerMaxDepth &&
        sideOnTwoWheeler(points_.data(), idx, count, det.observed.centre, across, face)) {
      det.observed = alignBoxAxes(det.observed, det.observed.yaw + kHalfPi);
      det.cls = ObjectClass::TwoWheeler;
    }
  }
  // Heading is known modulo pi only; keep it in (-pi/2, pi/2] so equal footprints have equal yaws.
  if (det.observed.yaw > kHalfPi) det.observed.yaw -= M_PI;
  if (det.observed.yaw <= -kHalfPi) det.observed.yaw += M_PI;
  det.box = det.observed;
  if (is_static) return FitKind::Static;
  // Reaching the top of the height band: taller than a person (a pole, a post, a trunk cut by the band).
  if (det.cls == ObjectClass::Pedestrian && h_max >= params_.max_height - kPedestrianBandTopMargin) {
    det.cls = ObjectClass::Unknown;
  }
  if (det.cls != ObjectClass::Unknown) {
    const Eigen::Vector3d size = defaultSize(det.cls);
    det.box = expandBoxFromViewpoint(det.observed, viewpoint, size.x(), size.y());
  }
  return longer < params_.min_extent ? FitKind::Noise : FitKind::Object;
}

}  // namespace core
}  // namespace interaction_lane_grid
