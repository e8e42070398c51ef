#include "interaction_lane_grid/core/perception/ground_segmentation.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>

#include "interaction_lane_grid/core/common/errors.hpp"
#include "interaction_lane_grid/core/common/input_checks.hpp"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace interaction_lane_grid {
namespace core {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr float kPiF = 3.14159265358979323846f;
constexpr std::uint32_t kNoCell = std::numeric_limits<std::uint32_t>::max();
/// Resolution of the horizontal-range lookup table; bin edges are rounded to it so the table is exact [m].
constexpr double kLutStep = 0.05;
constexpr int kMaxLowest = 16;
/// Points this much nearer than a vertical structure's face are not its foot (range noise, ~3 sigma) [m].
constexpr float kFootMargin = 0.06f;
/// Weight of a new observation in a sector's smoothed radial slope [-].
constexpr float kSlopeGain = 0.5f;

void require(bool ok, const char* field, const std::string& domain) {
  if (!ok) throw InvalidArgument(std::string("GroundSegmentationParams.") + field + " must be " + domain);
}

bool finiteIn(double v, double lo, double hi) { return std::isfinite(v) && v >= lo && v <= hi; }

/// atan2 to ~1e-5 rad: enough to pick a 2 degree sector, and several times cheaper than std::atan2 in the per-point
/// loop. Minimax polynomial for atan on [0, 1] after octant reduction.
inline float fastAtan2(float y, float x) {
  const float ax = std::fabs(x);
  const float ay = std::fabs(y);
  const float mx = std::max(ax, ay);
  const float mn = std::min(ax, ay);
  const float a = mn / (mx + 1e-30f);
  const float s = a * a;
  float r = ((-0.0464964749f * s + 0.15931422f) * s - 0.327622764f) * s * a + a;
  r = ay > ax ? 0.5f * kPiF - r : r;
  r = x < 0.0f ? kPiF - r : r;
  return std::copysign(r, y);
}

/// Rigid transform in float, for the per-point loop.
struct TransformF {
  float r00, r01, r02, r10, r11, r12, r20, r21, r22, tx, ty, tz;
};

/// Base-frame coordinates, horizontal range from (ox, oy) and scaled azimuth ((atan2 + pi) * scale) of m points.
/// NaN / inf inputs give garbage outputs, which the caller does not read. The SSE2 path (every x86-64) does four
/// points at a time: the compiler does not vectorise the scalar loop itself (sqrt's errno, FP selects).
void transformBlock(const TransformF& t, float ox, float oy, float scale, const float* bx, const float* by,
                    const float* bz, std::size_t m, float* gx, float* gy, float* gz, float* gr, float* ga) {
  std::size_t j = 0;
#if defined(__SSE2__)
  const __m128 r00 = _mm_set1_ps(t.r00), r01 = _mm_set1_ps(t.r01), r02 = _mm_set1_ps(t.r02);
  const __m128 r10 = _mm_set1_ps(t.r10), r11 = _mm_set1_ps(t.r11), r12 = _mm_set1_ps(t.r12);
  const __m128 r20 = _mm_set1_ps(t.r20), r21 = _mm_set1_ps(t.r21), r22 = _mm_set1_ps(t.r22);
  const __m128 tx = _mm_set1_ps(t.tx), ty = _mm_set1_ps(t.ty), tz = _mm_set1_ps(t.tz);
  const __m128 vox = _mm_set1_ps(ox), voy = _mm_set1_ps(oy), vscale = _mm_set1_ps(scale);
  const __m128 sign = _mm_set1_ps(-0.0f), tiny = _mm_set1_ps(1e-30f), zero = _mm_setzero_ps();
  const __m128 pi = _mm_set1_ps(kPiF), half_pi = _mm_set1_ps(0.5f * kPiF);
  const __m128 c3 = _mm_set1_ps(-0.0464964749f), c2 = _mm_set1_ps(0.15931422f), c1 = _mm_set1_ps(-0.327622764f);
  const auto select = [](__m128 mask, __m128 a, __m128 b) {
    return _mm_or_ps(_mm_and_ps(mask, a), _mm_andnot_ps(mask, b));
  };
  for (; j + 4 <= m; j += 4) {
    const __m128 x = _mm_loadu_ps(bx + j), y = _mm_loadu_ps(by + j), z = _mm_loadu_ps(bz + j);
    const __m128 xb =
        _mm_add_ps(_mm_add_ps(_mm_mul_ps(r00, x), _mm_mul_ps(r01, y)), _mm_add_ps(_mm_mul_ps(r02, z), tx));
    const __m128 yb =
        _mm_add_ps(_mm_add_ps(_mm_mul_ps(r10, x), _mm_mul_ps(r11, y)), _mm_add_ps(_mm_mul_ps(r12, z), ty));
    const __m128 zb =
        _mm_add_ps(_mm_add_ps(_mm_mul_ps(r20, x), _mm_mul_ps(r21, y)), _mm_add_ps(_mm_mul_ps(r22, z), tz));
    _mm_storeu_ps(gx + j, xb);
    _mm_storeu_ps(gy + j, yb);
    _mm_storeu_ps(gz + j, zb);
    const __m128 dx = _mm_sub_ps(xb, vox), dy = _mm_sub_ps(yb, voy);
    _mm_storeu_ps(gr + j, _mm_sqrt_ps(_mm_add_ps(_mm_mul_ps(dx, dx), _mm_mul_ps(dy, dy))));
    const __m128 ax = _mm_andnot_ps(sign, dx), ay = _mm_andnot_ps(sign, dy);
    const __m128 a = _mm_div_ps(_mm_min_ps(ax, ay), _mm_add_ps(_mm_max_ps(ax, ay), tiny));
    const __m128 s = _mm_mul_ps(a, a);
    __m128 r =
        _mm_add_ps(_mm_mul_ps(_mm_mul_ps(_mm_add_ps(_mm_mul_ps(_mm_add_ps(_mm_mul_ps(c3, s), c2), s), c1), s), a), a);
    r = select(_mm_cmpgt_ps(ay, ax), _mm_sub_ps(half_pi, r), r);
    r = select(_mm_cmplt_ps(dx, zero), _mm_sub_ps(pi, r), r);
    r = _mm_or_ps(r, _mm_and_ps(sign, dy));  // copysign: r >= 0 here
    _mm_storeu_ps(ga + j, _mm_mul_ps(_mm_add_ps(r, pi), vscale));
  }
#endif
  for (; j < m; ++j) {
    const float x = bx[j], y = by[j], z = bz[j];
    gx[j] = t.r00 * x + t.r01 * y + t.r02 * z + t.tx;
    gy[j] = t.r10 * x + t.r11 * y + t.r12 * z + t.ty;
    gz[j] = t.r20 * x + t.r21 * y + t.r22 * z + t.tz;
    const float dx = gx[j] - ox, dy = gy[j] - oy;
    gr[j] = std::sqrt(dx * dx + dy * dy);
    ga[j] = (fastAtan2(dy, dx) + kPiF) * scale;
  }
}

inline float readFloat(const std::uint8_t* p) {
  float v;
  std::memcpy(&v, p, sizeof(v));
  return v;
}

}  // namespace

// ---------------------------------------------------------------- params

void GroundSegmentationParams::validate() const {
  require(std::isfinite(sensor_x_m), "sensor_x_m", "finite");
  require(std::isfinite(sensor_y_m), "sensor_y_m", "finite");
  require(finiteIn(sensor_height_m, 1e-3, 100.0), "sensor_height_m", "in (0, 100] m");
  require(finiteIn(sensor_roll_rad, -0.25 * kPi, 0.25 * kPi), "sensor_roll_rad", "in [-pi/4, pi/4]");
  require(finiteIn(sensor_pitch_rad, -0.25 * kPi, 0.25 * kPi), "sensor_pitch_rad", "in [-pi/4, pi/4]");
  require(std::isfinite(sensor_yaw_rad), "sensor_yaw_rad", "finite");
  require(finiteIn(min_range_m, 0.0, 1000.0), "min_range_m", "in [0, 1000] m");
  require(finiteIn(max_range_m, 0.0, 1000.0) && max_range_m > min_range_m, "max_range_m", "in (min_range_m, 1000] m");
  require(sectors >= 8 && sectors <= 4096, "sectors", "in [8, 4096]");
  require(finiteIn(min_bin_length_m, 0.1, 50.0), "min_bin_length_m", "in [0.1, 50] m");
  require(finiteIn(bin_growth, 0.0, 1.0), "bin_growth", "in [0, 1]");
  require(finiteIn(band_above_m, 1e-3, 100.0), "band_above_m", "in (0, 100] m");
  require(finiteIn(band_below_m, 1e-3, 100.0), "band_below_m", "in (0, 100] m");
  require(finiteIn(band_growth, 0.0, 10.0), "band_growth", "in [0, 10] m/m");
  require(lowest_points >= 1 && lowest_points <= kMaxLowest, "lowest_points", "in [1, 16]");
  require(finiteIn(seed_band_m, 1e-3, 100.0), "seed_band_m", "in (0, 100] m");
  require(finiteIn(inlier_band_m, 1e-3, 100.0), "inlier_band_m", "in (0, 100] m");
  require(finiteIn(regularization_m, 0.0, 100.0), "regularization_m", "in [0, 100] m");
  require(finiteIn(max_slope, 1e-3, 10.0), "max_slope", "in (0, 10] m/m");
  require(finiteIn(max_slope_change, 1e-3, 10.0), "max_slope_change", "in (0, 10] m/m");
  require(min_ground_points >= 1, "min_ground_points", ">= 1");
  require(finiteIn(neighbour_step_m, 1e-3, 100.0), "neighbour_step_m", "in (0, 100] m");
  require(finiteIn(ground_threshold_m, 1e-3, 100.0), "ground_threshold_m", "in (0, 100] m");
  require(pillar_subsectors >= 1 && pillar_subsectors <= 64, "pillar_subsectors", "in [1, 64]");
  require(finiteIn(pillar_length_m, 0.05, 10.0), "pillar_length_m", "in [0.05, 10] m");
  require(finiteIn(pillar_step_m, 1e-3, 100.0), "pillar_step_m", "in (0, 100] m");
  require(finiteIn(pillar_cap_m, 1e-3, 100.0), "pillar_cap_m", "in (0, 100] m");
  // The grid must stay a sensible size (the lookup table and the cells are allocated from it).
  const double bins_upper = max_range_m / min_bin_length_m + 1.0;
  require(bins_upper * sectors <= 4.0e6, "sectors", "such that sectors * range bins <= 4e6");
  // Longest bin: the growth applied at max_range_m (plus rounding), or the minimum.
  const double longest_bin = std::max(min_bin_length_m, bin_growth * max_range_m) + 0.1;
  require(std::ceil(longest_bin / pillar_length_m) * pillar_subsectors <= 65535.0, "pillar_length_m",
          "such that pillars per cell (pillar_subsectors * longest bin / pillar_length_m) <= 65535");
}

Eigen::Isometry3d GroundSegmentationParams::sensorToBase() const {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = Eigen::Vector3d(sensor_x_m, sensor_y_m, sensor_height_m);
  t.linear() = (Eigen::AngleAxisd(sensor_yaw_rad, Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(sensor_pitch_rad, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(sensor_roll_rad, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  return t;
}

// ---------------------------------------------------------------- least squares

/// Sums for the fit d = d0 + a * (u - mean u) + b * (v - mean v) of residuals d over cell coordinates (u, v).
struct GroundSegmenter::Moments {
  double n = 0, su = 0, sv = 0, sd = 0, suu = 0, suv = 0, svv = 0, sud = 0, svd = 0;

  void add(double u, double v, double d) {
    n += 1.0;
    su += u;
    sv += v;
    sd += d;
    suu += u * u;
    suv += u * v;
    svv += v * v;
    sud += u * d;
    svd += v * d;
  }

  /// Ridge solution: the slope (a, b) is pulled to 0 (the prior's slope) with weight n * ridge2, so a direction in
  /// which the points spread much less than sqrt(ridge2) (one ring, a wall foot) keeps the prior's slope.
  void solve(double ridge2, double* a, double* b, double* mu, double* mv, double* md) const {
    *mu = su / n;
    *mv = sv / n;
    *md = sd / n;
    const double cuu = suu - su * *mu + n * ridge2;
    const double cvv = svv - sv * *mv + n * ridge2;
    const double cuv = suv - su * *mv;
    const double cud = sud - su * *md;
    const double cvd = svd - sv * *md;
    const double det = cuu * cvv - cuv * cuv;
    if (!(det > 1e-12 * (cuu * cvv + 1e-30))) {
      *a = 0.0;
      *b = 0.0;
      return;
    }
    *a = (cvv * cud - cuv * cvd) / det;
    *b = (cuu * cvd - cuv * cud) / det;
  }
};

// ---------------------------------------------------------------- segmenter

GroundSegmenter::GroundSegmenter(const GroundSegmentationParams& params) { setParams(params); }

void GroundSegmenter::setParams(const GroundSegmentationParams& params) {
  params.validate();
  params_ = params;
  buildGrid();
}

void GroundSegmenter::buildGrid() {
  range_edges_.clear();
  const auto snap = [](double r) { return std::ceil(r / kLutStep - 1e-9) * kLutStep; };
  double e = 0.0;
  range_edges_.push_back(e);
  while (e < params_.max_range_m) {
    e = snap(e + std::max(params_.min_bin_length_m, params_.bin_growth * e));
    range_edges_.push_back(e);
  }
  const std::size_t bins = range_edges_.size() - 1;
  const std::size_t lut_size = static_cast<std::size_t>(std::ceil(range_edges_.back() / kLutStep)) + 1;
  range_lut_.assign(lut_size, 0);
  for (std::size_t i = 0; i < lut_size; ++i) {
    const double r = (static_cast<double>(i) + 0.5) * kLutStep;
    const auto it = std::upper_bound(range_edges_.begin(), range_edges_.end(), r);
    const std::size_t bin = static_cast<std::size_t>(it - range_edges_.begin()) - 1;
    range_lut_[i] = static_cast<std::uint16_t>(std::min(bin, bins - 1));
  }
  lut_inv_step_ = static_cast<float>(1.0 / kLutStep);
  bin_inner_.resize(bins);
  bin_pillar_rows_.resize(bins);
  bin_rows_last_.resize(bins);
  std::size_t max_pillars = 1;
  for (std::size_t k = 0; k < bins; ++k) {
    bin_inner_[k] = static_cast<float>(range_edges_[k]);
    const double rows = std::ceil((range_edges_[k + 1] - range_edges_[k]) / params_.pillar_length_m - 1e-9);
    bin_pillar_rows_[k] = static_cast<std::uint16_t>(std::max(1.0, rows));
    bin_rows_last_[k] = static_cast<float>(bin_pillar_rows_[k] - 1);
    max_pillars = std::max(max_pillars, static_cast<std::size_t>(bin_pillar_rows_[k]) * params_.pillar_subsectors);
  }
  pillar_inv_length_ = static_cast<float>(1.0 / params_.pillar_length_m);
  pillar_min_.assign(max_pillars, 0.0f);
  pillar_top_.assign(max_pillars, 0.0f);
  pillar_front_.assign(max_pillars, 0.0f);

  const std::size_t s_count = sectors();
  sector_scale_ = static_cast<float>(static_cast<double>(s_count) / (2.0 * kPi));
  sector_cos_.resize(s_count);
  sector_sin_.resize(s_count);
  for (std::size_t s = 0; s < s_count; ++s) {
    const double az = -kPi + (static_cast<double>(s) + 0.5) * 2.0 * kPi / static_cast<double>(s_count);
    sector_cos_[s] = static_cast<float>(std::cos(az));
    sector_sin_[s] = static_cast<float>(std::sin(az));
  }
  const Eigen::Vector3d origin = params_.sensorToBase().translation();
  origin_x_ = static_cast<float>(origin.x());
  origin_y_ = static_cast<float>(origin.y());

  cells_.assign(bins * s_count, GroundCell());
  bin_scratch_.assign(s_count, GroundCell());
  bin_flags_.assign(s_count, 0);
  support_range_.assign(s_count, 0.0f);
  sector_height_.assign(s_count, 0.0f);
  sector_slope_.assign(s_count, 0.0f);
  cell_begin_.assign(cells_.size() + 1, 0);
  cell_cursor_.assign(cells_.size(), 0);
  stats_ = GroundSegmentationStats();
}

std::size_t GroundSegmenter::cellOf(float dx, float dy) const {
  const float r = std::sqrt(dx * dx + dy * dy);
  const std::size_t li = std::min(static_cast<std::size_t>(r * lut_inv_step_), range_lut_.size() - 1);
  const int s_max = params_.sectors - 1;
  const int s = std::min(static_cast<int>((fastAtan2(dy, dx) + kPiF) * sector_scale_), s_max);
  return static_cast<std::size_t>(range_lut_[li]) * sectors() + static_cast<std::size_t>(std::max(s, 0));
}

std::size_t GroundSegmenter::cellIndex(double x_m, double y_m) const {
  const float dx = static_cast<float>(x_m - origin_x_);
  const float dy = static_cast<float>(y_m - origin_y_);
  if (!std::isfinite(dx) || !std::isfinite(dy)) return 0;
  return cellOf(dx, dy);
}

double GroundSegmenter::groundHeight(double x_m, double y_m) const {
  return cells_[cellIndex(x_m, y_m)].height(x_m, y_m);
}

const GroundSegmentationStats& GroundSegmenter::segment(const PointCloudView& cloud,
                                                        std::vector<std::uint8_t>& labels) {
  return segment(cloud, params_.sensorToBase(), labels);
}

const GroundSegmentationStats& GroundSegmenter::segment(const PointCloudView& cloud,
                                                        const Eigen::Isometry3d& sensor_to_base,
                                                        std::vector<std::uint8_t>& labels) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::size_t n = cloud.count;
  if (n > 0) {
    if (cloud.data == nullptr) throw InvalidArgument("GroundSegmenter::segment: null data with count > 0");
    if (cloud.stride < 12) {
      throw InvalidArgument("GroundSegmenter::segment: stride " + std::to_string(cloud.stride) +
                            " < 12 bytes (x, y, z float32)");
    }
    const auto fits = [&](std::size_t off, std::size_t size) { return off + size <= cloud.stride; };
    if (!fits(cloud.x_offset, 4) || !fits(cloud.y_offset, 4) || !fits(cloud.z_offset, 4) ||
        (cloud.hasRing() && !fits(static_cast<std::size_t>(cloud.ring_offset), 2))) {
      throw InvalidArgument("GroundSegmenter::segment: a field offset does not fit in the stride of " +
                            std::to_string(cloud.stride) + " bytes");
    }
    if (n >= kNoCell) throw InvalidArgument("GroundSegmenter::segment: more than 2^32 - 1 points");
  }
  if (!sensor_to_base.matrix().allFinite()) {
    throw InvalidArgument("GroundSegmenter::segment: sensor_to_base is not finite");
  }
  // A rigid transform within the coordinate limit: finite but huge entries overflow the float pipeline below into
  // inf - inf = NaN ranges, and a bin index is computed from them (fuzz finding, test/fuzz/regressions/point_cloud).
  // With it and the per-point range check, every transformed point is finite: the hot loop needs no check of its own.
  const Eigen::Matrix3d rigid = sensor_to_base.linear();
  if ((rigid.transpose() * rigid - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-3 ||
      sensor_to_base.translation().cwiseAbs().maxCoeff() > kMaxCoordinateM) {
    throw InvalidArgument("GroundSegmenter::segment: sensor_to_base is not a rotation and a translation within " +
                          std::to_string(kMaxCoordinateM) + " m");
  }

  const std::size_t cell_count = cells_.size();
  stats_.points = n;
  stats_.non_finite = stats_.out_of_range = stats_.ground = stats_.non_ground = 0;
  stats_.cells_ground = stats_.cells_no_ground = 0;
  stats_.ground_per_ring.clear();  // keeps its capacity
  labels.resize(n);
  if (points_.size() < n) {  // grows to the largest scan seen, then never again
    point_cell_.resize(n);
    points_.resize(n);
    point_ring_.resize(n);
    sorted_index_.resize(n);
    sorted_.resize(n);
    du_.resize(n);
    dv_.resize(n);
    dd_.resize(n);
  }

  // --- Pass 1: validity, base frame, cell, per-cell counts.
  const Eigen::Matrix3f rot = sensor_to_base.linear().cast<float>();
  const Eigen::Vector3f tr = sensor_to_base.translation().cast<float>();
  origin_x_ = tr.x();
  origin_y_ = tr.y();
  const TransformF xf{rot(0, 0), rot(0, 1), rot(0, 2), rot(1, 0), rot(1, 1), rot(1, 2),
                      rot(2, 0), rot(2, 1), rot(2, 2), tr.x(),    tr.y(),    tr.z()};
  const float min2 = static_cast<float>(params_.min_range_m * params_.min_range_m);
  const float max2 = static_cast<float>(params_.max_range_m * params_.max_range_m);
  const bool has_ring = cloud.hasRing();
  const std::size_t s_count = sectors();
  const int s_max = params_.sectors - 1;
  const std::size_t lut_last = range_lut_.size() - 1;
  const int subsectors = params_.pillar_subsectors;
  const float subsectors_f = static_cast<float>(subsectors);
  std::fill(cell_begin_.begin(), cell_begin_.end(), 0u);
  // Raw pointers: the byte-typed label stores could alias the vectors' members and force reloads every point.
  std::uint32_t* const counts = cell_begin_.data() + 1;
  std::uint8_t* const out = labels.data();
  std::uint32_t* const point_cell = point_cell_.data();
  BinnedPoint* const points = points_.data();
  std::uint16_t* const point_ring = point_ring_.data();
  const std::uint16_t* const lut = range_lut_.data();
  const float* const bin_inner = bin_inner_.data();
  const std::uint16_t* const pillar_rows = bin_pillar_rows_.data();
  const float lut_inv_step = lut_inv_step_, sector_scale = sector_scale_, pillar_inv_length = pillar_inv_length_;
  const float ox = origin_x_, oy = origin_y_;
  const std::uint8_t* const data = cloud.data;
  const std::size_t stride = cloud.stride, x_off = cloud.x_offset, y_off = cloud.y_offset, z_off = cloud.z_offset;
  const std::size_t ring_off = has_ring ? static_cast<std::size_t>(cloud.ring_offset) : 0;
  std::size_t non_finite = 0, out_of_range = 0;
  std::uint16_t max_ring = 0;
  // Points go through in blocks: gather (strided), then transform + range + azimuth four at a time (NaN / inf just
  // propagate there), then the checks and binning, four at a time too (the same float operations as the scalar
  // path, so the same cells and pillars), and the per-cell counts.
  constexpr std::size_t kBlock = 256;
  alignas(16) float bx[kBlock], by[kBlock], bz[kBlock], gx[kBlock], gy[kBlock], gz[kBlock], gr[kBlock], ga[kBlock];
  // x, y, z packed at the record's start with room for a 16-byte load: one load and a transpose per four points.
  const bool packed_xyz = x_off == 0 && y_off == 4 && z_off == 8 && stride >= 16;
  const float* const bin_rows_last = bin_rows_last_.data();
  for (std::size_t b0 = 0; b0 < n; b0 += kBlock) {
    const std::size_t m = std::min(kBlock, n - b0);
    std::size_t j = 0;
#if defined(__SSE2__)
    if (packed_xyz) {
      for (; j + 4 <= m; j += 4) {
        const std::uint8_t* p = data + (b0 + j) * stride;
        __m128 p0 = _mm_loadu_ps(reinterpret_cast<const float*>(p));
        __m128 p1 = _mm_loadu_ps(reinterpret_cast<const float*>(p + stride));
        __m128 p2 = _mm_loadu_ps(reinterpret_cast<const float*>(p + 2 * stride));
        __m128 p3 = _mm_loadu_ps(reinterpret_cast<const float*>(p + 3 * stride));
        _MM_TRANSPOSE4_PS(p0, p1, p2, p3);
        _mm_store_ps(bx + j, p0);
        _mm_store_ps(by + j, p1);
        _mm_store_ps(bz + j, p2);
      }
    }
#endif
    for (; j < m; ++j) {
      const std::uint8_t* p = data + (b0 + j) * stride;
      bx[j] = readFloat(p + x_off);
      by[j] = readFloat(p + y_off);
      bz[j] = readFloat(p + z_off);
    }
    transformBlock(xf, ox, oy, sector_scale, bx, by, bz, m, gx, gy, gz, gr, ga);
    j = 0;
#if defined(__SSE2__)
    {
      const __m128 v_min2 = _mm_set1_ps(min2), v_max2 = _mm_set1_ps(max2);
      const __m128 v_fmax = _mm_set1_ps(std::numeric_limits<float>::max());
      const __m128 v_abs = _mm_castsi128_ps(_mm_set1_epi32(0x7fffffff));
      const __m128 v_lut_inv = _mm_set1_ps(lut_inv_step), v_lut_last = _mm_set1_ps(static_cast<float>(lut_last));
      const __m128 v_zero = _mm_setzero_ps(), v_s_max = _mm_set1_ps(static_cast<float>(s_max));
      const __m128 v_subs = _mm_set1_ps(subsectors_f), v_subs_last = _mm_set1_ps(static_cast<float>(subsectors - 1));
      const __m128 v_pillar_inv = _mm_set1_ps(pillar_inv_length);
      for (; j + 4 <= m; j += 4) {
        const std::size_t i = b0 + j;
        const __m128 x = _mm_load_ps(bx + j), y = _mm_load_ps(by + j), z = _mm_load_ps(bz + j);
        const __m128 finite = _mm_and_ps(
            _mm_and_ps(_mm_cmple_ps(_mm_and_ps(v_abs, x), v_fmax), _mm_cmple_ps(_mm_and_ps(v_abs, y), v_fmax)),
            _mm_cmple_ps(_mm_and_ps(v_abs, z), v_fmax));
        const __m128 rr = _mm_add_ps(_mm_add_ps(_mm_mul_ps(x, x), _mm_mul_ps(y, y)), _mm_mul_ps(z, z));
        const __m128 in_range = _mm_and_ps(_mm_cmpge_ps(rr, v_min2), _mm_cmple_ps(rr, v_max2));
        const int finite_bits = _mm_movemask_ps(finite);
        const int valid_bits = _mm_movemask_ps(_mm_and_ps(finite, in_range));
        // Bits set in a 4-bit mask (no popcnt instruction in baseline x86-64).
        constexpr std::uint8_t kBits[16] = {0, 1, 1, 2, 1, 2, 2, 3, 1, 2, 2, 3, 2, 3, 3, 4};
        non_finite += kBits[~finite_bits & 15];
        out_of_range += kBits[finite_bits & ~valid_bits];
        // Clamped in float, then truncated: the same integers as truncating and clamping (the bounds are integers),
        // and an invalid lane's NaN becomes a bound (minps / maxps return their second operand on NaN), so every
        // table index below is in range.
        const __m128 r = _mm_load_ps(gr + j), az = _mm_load_ps(ga + j);
        alignas(16) std::int32_t li[4], si[4];
        _mm_store_si128(reinterpret_cast<__m128i*>(li),
                        _mm_cvttps_epi32(_mm_min_ps(_mm_mul_ps(r, v_lut_inv), v_lut_last)));
        const __m128i s_i = _mm_cvttps_epi32(_mm_min_ps(_mm_max_ps(az, v_zero), v_s_max));
        _mm_store_si128(reinterpret_cast<__m128i*>(si), s_i);
        const std::size_t b_0 = lut[li[0]], b_1 = lut[li[1]], b_2 = lut[li[2]], b_3 = lut[li[3]];
        const __m128 inner = _mm_setr_ps(bin_inner[b_0], bin_inner[b_1], bin_inner[b_2], bin_inner[b_3]);
        const __m128 rows_last =
            _mm_setr_ps(bin_rows_last[b_0], bin_rows_last[b_1], bin_rows_last[b_2], bin_rows_last[b_3]);
        const __m128i row =
            _mm_cvttps_epi32(_mm_min_ps(_mm_max_ps(_mm_mul_ps(_mm_sub_ps(r, inner), v_pillar_inv), v_zero), rows_last));
        const __m128i sub = _mm_cvttps_epi32(
            _mm_min_ps(_mm_max_ps(_mm_mul_ps(_mm_sub_ps(az, _mm_cvtepi32_ps(s_i)), v_subs), v_zero), v_subs_last));
        // pillar = row * subsectors + sub (exact in float); foot and pad bytes 0.
        const __m128 pillar = _mm_castsi128_ps(
            _mm_cvttps_epi32(_mm_add_ps(_mm_mul_ps(_mm_cvtepi32_ps(row), v_subs), _mm_cvtepi32_ps(sub))));
        __m128 q0 = _mm_load_ps(gx + j), q1 = _mm_load_ps(gy + j), q2 = _mm_load_ps(gz + j), q3 = pillar;
        _MM_TRANSPOSE4_PS(q0, q1, q2, q3);
        // Invalid points get a record too (never read: their cell is kNoCell) and label kInvalid; the valid ones'
        // labels are written when their cell is classified.
        _mm_storeu_ps(reinterpret_cast<float*>(points + i), q0);
        _mm_storeu_ps(reinterpret_cast<float*>(points + i + 1), q1);
        _mm_storeu_ps(reinterpret_cast<float*>(points + i + 2), q2);
        _mm_storeu_ps(reinterpret_cast<float*>(points + i + 3), q3);
        std::memset(out + i, static_cast<int>(GroundLabel::kInvalid), 4);
        const std::size_t cs[4] = {
            b_0 * s_count + static_cast<std::size_t>(si[0]), b_1 * s_count + static_cast<std::size_t>(si[1]),
            b_2 * s_count + static_cast<std::size_t>(si[2]), b_3 * s_count + static_cast<std::size_t>(si[3])};
        for (int k = 0; k < 4; ++k) {
          if ((valid_bits >> k & 1) == 0) {
            point_cell[i + k] = kNoCell;
            continue;
          }
          point_cell[i + k] = static_cast<std::uint32_t>(cs[k]);
          ++counts[cs[k]];
          if (has_ring) {
            std::uint16_t ring;
            std::memcpy(&ring, data + (i + k) * stride + ring_off, sizeof(ring));
            point_ring[i + k] = ring;
            max_ring = std::max(max_ring, ring);
          }
        }
      }
    }
#endif
    for (; j < m; ++j) {
      const std::size_t i = b0 + j;
      const float x = bx[j], y = by[j], z = bz[j];
      if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) {
        out[i] = static_cast<std::uint8_t>(GroundLabel::kInvalid);
        point_cell[i] = kNoCell;
        ++non_finite;
        continue;
      }
      const float rr = x * x + y * y + z * z;
      if (rr < min2 || rr > max2) {
        out[i] = static_cast<std::uint8_t>(GroundLabel::kInvalid);
        point_cell[i] = kNoCell;
        ++out_of_range;
        continue;
      }
      const float r = gr[j], az = ga[j];
      const std::size_t bin = lut[std::min(static_cast<std::size_t>(r * lut_inv_step), lut_last)];
      const int s = std::max(std::min(static_cast<int>(az), s_max), 0);
      const int sub =
          std::max(std::min(static_cast<int>((az - static_cast<float>(s)) * subsectors_f), subsectors - 1), 0);
      const int row = std::max(
          std::min(static_cast<int>((r - bin_inner[bin]) * pillar_inv_length), static_cast<int>(pillar_rows[bin]) - 1),
          0);
      const std::size_t c = bin * s_count + static_cast<std::size_t>(s);
      point_cell[i] = static_cast<std::uint32_t>(c);
      points[i] = BinnedPoint{gx[j], gy[j], gz[j], static_cast<std::uint16_t>(row * subsectors + sub), 0, 0};
      ++counts[c];
      if (has_ring) {
        std::uint16_t ring;
        std::memcpy(&ring, data + i * stride + ring_off, sizeof(ring));
        point_ring[i] = ring;
        max_ring = std::max(max_ring, ring);
      }
    }
  }
  stats_.non_finite = non_finite;
  stats_.out_of_range = out_of_range;

  // --- Pass 2: counting sort of the valid points by cell, so each cell's points are contiguous.
  for (std::size_t c = 0; c < cell_count; ++c) cell_begin_[c + 1] += cell_begin_[c];
  std::copy(cell_begin_.begin(), cell_begin_.end() - 1, cell_cursor_.begin());
  {
    std::uint32_t* const cursor = cell_cursor_.data();
    std::uint32_t* const sorted_index = sorted_index_.data();
    BinnedPoint* const sorted = sorted_.data();
    // The cursor of the current run of points in one cell stays in a register (scan-line ordered clouds such as
    // KITTI's put a dozen consecutive points in each cell): no store-to-load round trip per point.
    std::uint32_t run_cell = kNoCell, k = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const std::uint32_t c = point_cell[i];
      if (c == kNoCell) continue;
      if (c != run_cell) {
        if (run_cell != kNoCell) cursor[run_cell] = k;
        run_cell = c;
        k = cursor[c];
      }
      sorted_index[k] = static_cast<std::uint32_t>(i);
      sorted[k] = points[i];
      ++k;
    }
  }

  // --- Ground model, one range bin at a time from the car outwards.
  std::fill(support_range_.begin(), support_range_.end(), 0.0f);
  std::fill(sector_height_.begin(), sector_height_.end(), 0.0f);
  std::fill(sector_slope_.begin(), sector_slope_.end(), 0.0f);
  if (has_ring) stats_.ground_per_ring.assign(static_cast<std::size_t>(max_ring) + 1, 0u);
  for (std::size_t bin = 0; bin < rangeBins(); ++bin) {
    fitRangeBin(bin);
    classifyRangeBin(bin, out, has_ring);  // while the bin's points are still in cache
  }
  stats_.non_ground = n - non_finite - out_of_range - stats_.ground;
  stats_.time_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return stats_;
}

void GroundSegmenter::classifyRangeBin(std::size_t bin, std::uint8_t* labels, bool has_ring) {
  const float threshold = static_cast<float>(params_.ground_threshold_m);
  const BinnedPoint* const sorted = sorted_.data();
  const std::uint32_t* const sorted_index = sorted_index_.data();
  const std::uint32_t* const begins = cell_begin_.data();
  const std::uint16_t* const point_ring = point_ring_.data();
  std::uint32_t* const per_ring = has_ring ? stats_.ground_per_ring.data() : nullptr;
  std::size_t ground = 0;
  for (std::size_t c = bin * sectors(), c_end = c + sectors(); c < c_end; ++c) {
    const GroundCell g = cells_[c];
    if (g.state == GroundCellState::kGround) ++stats_.cells_ground;
    if (g.state == GroundCellState::kNoGround) ++stats_.cells_no_ground;
    for (std::uint32_t k = begins[c], end = begins[c + 1]; k < end; ++k) {
      const BinnedPoint& q = sorted[k];
      const bool is_ground = q.foot == 0 && q.z - (g.a * q.x + g.b * q.y + g.c) <= threshold;
      const std::uint32_t i = sorted_index[k];
      labels[i] = static_cast<std::uint8_t>(is_ground ? GroundLabel::kGround : GroundLabel::kNonGround);
      ground += is_ground ? 1 : 0;
      if (per_ring != nullptr && is_ground) ++per_ring[point_ring[i]];
    }
  }
  stats_.ground += ground;
}

void GroundSegmenter::fitRangeBin(std::size_t bin) {
  const std::size_t s_count = sectors();
  const float r_mid = static_cast<float>(0.5 * (range_edges_[bin] + range_edges_[bin + 1]));
  const GroundCell flat;  // the base plane: the ground under the car, z = 0
  // Fit every sector of this bin from its inner neighbour.
  for (std::size_t s = 0; s < s_count; ++s) {
    const std::size_t cell = bin * s_count + s;
    // Prior: the inner cell's plane with its slope along the sector replaced by the slope between the sector's
    // successive ground heights, pivoting on the last one. Near the car a cell holds one ring, which shows its height
    // but not its radial slope; without this a 6 % grade is lost within 20 m.
    // Planes are copied member by member here: a whole-struct copy of a plane just written by parts compiled to
    // overlapping 8-byte moves that miss store-to-load forwarding (half of this function's time).
    const GroundCell& inner = bin == 0 ? flat : cells_[cell - s_count];
    GroundCell prior;
    prior.a = inner.a;
    prior.b = inner.b;
    prior.c = inner.c;
    prior.state = inner.state;
    {
      const float dx = sector_cos_[s], dy = sector_sin_[s];
      const float delta = sector_slope_[s] - (prior.a * dx + prior.b * dy);
      const float pivot = support_range_[s] + origin_x_ * dx + origin_y_ * dy;  // radial coordinate, base frame
      prior.a += delta * dx;
      prior.b += delta * dy;
      prior.c -= delta * pivot;
    }
    const bool has_points = cell_begin_[cell + 1] > cell_begin_[cell];
    if (has_points) markVerticalStructures(cell);
    GroundCell& fitted = bin_scratch_[s];
    if (has_points && fitCell(cell, prior, r_mid - support_range_[s], &fitted)) {
      fitted.state = GroundCellState::kGround;
    } else {
      fitted.a = prior.a;
      fitted.b = prior.b;
      fitted.c = prior.c;
      fitted.state = has_points ? GroundCellState::kNoGround : GroundCellState::kEmpty;
    }
  }
  // A ground plane clearly above most of its azimuth neighbours is an obstacle top (roof, bonnet, truck bed) that
  // passed the local tests; decided on the unmodified fits, then applied.
  const float step = static_cast<float>(params_.neighbour_step_m);
  const auto wrap = [s_count](std::ptrdiff_t s) {  // |offset| <= 2 < s_count: no modulo needed
    const auto m = static_cast<std::ptrdiff_t>(s_count);
    return static_cast<std::size_t>(s < 0 ? s + m : s >= m ? s - m : s);
  };
  for (std::size_t s = 0; s < s_count; ++s) {
    bin_flags_[s] = 0;
    const GroundCell& own = bin_scratch_[s];
    if (own.state != GroundCellState::kGround) continue;
    const float cx = origin_x_ + r_mid * sector_cos_[s];
    const float cy = origin_y_ + r_mid * sector_sin_[s];
    const float h = own.a * cx + own.b * cy + own.c;
    int total = 0, lower = 0;
    for (std::ptrdiff_t ds : {-2, -1, 1, 2}) {
      const GroundCell& nb = bin_scratch_[wrap(static_cast<std::ptrdiff_t>(s) + ds)];
      if (nb.state != GroundCellState::kGround) continue;
      ++total;
      if (h - (nb.a * cx + nb.b * cy + nb.c) > step) ++lower;
    }
    if (total >= 2 && 2 * lower > total) bin_flags_[s] = 1;
  }
  for (std::size_t s = 0; s < s_count; ++s) {
    if (bin_flags_[s] != 0) bin_scratch_[s].state = GroundCellState::kNoGround;
  }
  // Cells without ground (shadowed behind a car, obstacle-only, rejected) take the mean plane of their accepted
  // azimuth neighbours: a better prior for the cells behind them than their own sector's extrapolation.
  for (std::size_t s = 0; s < s_count; ++s) {
    const std::size_t cell = bin * s_count + s;
    GroundCell& out = cells_[cell];
    const GroundCell& own = bin_scratch_[s];
    if (own.state == GroundCellState::kGround) {
      out = own;
      updateSector(s, r_mid, out);
      continue;
    }
    float a = 0.0f, b = 0.0f, c = 0.0f;
    int count = 0;
    for (std::ptrdiff_t ds : {-2, -1, 1, 2}) {
      const GroundCell& nb = bin_scratch_[wrap(static_cast<std::ptrdiff_t>(s) + ds)];
      if (nb.state != GroundCellState::kGround) continue;
      a += nb.a;
      b += nb.b;
      c += nb.c;
      ++count;
    }
    if (count > 0) {
      out.a = a / count;
      out.b = b / count;
      out.c = c / count;
      out.state = own.state;
      updateSector(s, r_mid, out);
    } else {
      out = own;
    }
  }
}

void GroundSegmenter::updateSector(std::size_t s, float r_mid, const GroundCell& plane) {
  const float h =
      static_cast<float>(plane.height(origin_x_ + r_mid * sector_cos_[s], origin_y_ + r_mid * sector_sin_[s]));
  const float run = r_mid - support_range_[s];
  if (run > 1e-3f) {
    // Smoothed so a kerb step does not tilt the next priors much; clamped to the plausible grades.
    // The first observation is taken whole: the base plane under the car is a calibrated point, not a guess.
    const float observed = (h - sector_height_[s]) / run;
    const float gain = support_range_[s] == 0.0f ? 1.0f : kSlopeGain;
    const float limit = static_cast<float>(params_.max_slope);
    sector_slope_[s] = std::max(-limit, std::min(limit, sector_slope_[s] + gain * (observed - sector_slope_[s])));
  }
  sector_height_[s] = h;
  support_range_[s] = r_mid;
}

void GroundSegmenter::markVerticalStructures(std::size_t cell) {
  BinnedPoint* const first = sorted_.data() + cell_begin_[cell];
  BinnedPoint* const last = sorted_.data() + cell_begin_[cell + 1];
  const std::size_t count = static_cast<std::size_t>(last - first);
  const std::size_t pillars = static_cast<std::size_t>(bin_pillar_rows_[cell / sectors()]) *
                              static_cast<std::size_t>(params_.pillar_subsectors);
  // A far cell has up to ~200 pillars and often a few dozen points: then only the points' pillars are initialised.
  const bool sparse = count < pillars;
  float* const lowest = pillar_min_.data();
  float* const top = pillar_top_.data();
  float* const front = pillar_front_.data();
  constexpr float kInf = std::numeric_limits<float>::infinity();
  if (sparse) {
    for (const BinnedPoint* q = first; q != last; ++q) lowest[q->pillar] = kInf;
  } else {
    std::fill(lowest, lowest + pillars, kInf);
  }
  float cell_lo = kInf, cell_hi = -kInf;
  for (const BinnedPoint* q = first; q != last; ++q) {
    lowest[q->pillar] = std::min(lowest[q->pillar], q->z);
    cell_lo = std::min(cell_lo, q->z);
    cell_hi = std::max(cell_hi, q->z);
  }
  const float step = static_cast<float>(params_.pillar_step_m);
  if (cell_hi - cell_lo <= step) return;  // no pillar can rise; foot flags are still 0 from the binning
  // One pass for the rise and the face: a pillar's rise counts only points up to the cap above its lowest one
  // (ground under a tree keeps its canopy out, a wall or a vehicle side rises continuously from its foot), and its
  // face is the nearest horizontal range of a raised point (above the step, up to the cap). Both are taken for every
  // pillar; only a pillar that rises more than the step (top - lowest > step) keeps its face.
  const float cap = static_cast<float>(params_.pillar_cap_m);
  const float ox = origin_x_, oy = origin_y_;
  if (sparse) {
    for (const BinnedPoint* q = first; q != last; ++q) {
      top[q->pillar] = -kInf;
      front[q->pillar] = kInf;
    }
  } else {
    std::fill(top, top + pillars, -kInf);
    std::fill(front, front + pillars, kInf);
  }
  bool any = false;  // a raised point exists: then some pillar rises
  for (const BinnedPoint* q = first; q != last; ++q) {
    const std::uint16_t p = q->pillar;
    const float lo = lowest[p];
    if (q->z > lo + cap) continue;
    top[p] = std::max(top[p], q->z);
    if (q->z <= lo + step) continue;
    any = true;
    const float dx = q->x - ox, dy = q->y - oy;
    front[p] = std::min(front[p], dx * dx + dy * dy);
  }
  if (!any) return;  // foot flags stay 0
  // In a rising pillar the structure starts at its face less a margin (range noise): lower points in front of it
  // are the ground before a wall or a car side, the rest is its foot.
  const auto faceSquared = [&](std::size_t p) {
    float f = top[p] - lowest[p] > step ? front[p] : kInf;
    if (f < kInf) f = std::max(std::sqrt(f) - kFootMargin, 0.0f);
    return f * f;
  };
  if (sparse) {
    for (BinnedPoint* q = first; q != last; ++q) {
      const float dx = q->x - ox, dy = q->y - oy;
      q->foot = dx * dx + dy * dy >= faceSquared(q->pillar) ? 1 : 0;
    }
  } else {
    for (std::size_t p = 0; p < pillars; ++p) front[p] = faceSquared(p);
    for (BinnedPoint* q = first; q != last; ++q) {
      const float dx = q->x - ox, dy = q->y - oy;
      q->foot = dx * dx + dy * dy >= front[q->pillar] ? 1 : 0;
    }
  }
}

bool GroundSegmenter::fitCell(std::size_t cell, const GroundCell& prior, double gap_m, GroundCell* out) {
  const std::uint32_t begin = cell_begin_[cell], end = cell_begin_[cell + 1];
  const std::size_t min_points = static_cast<std::size_t>(params_.min_ground_points);
  if (end - begin < min_points) return false;
  const std::size_t s = cell % sectors();
  const std::size_t bin = cell / sectors();
  const float r_mid = static_cast<float>(0.5 * (range_edges_[bin] + range_edges_[bin + 1]));
  const float cx = origin_x_ + r_mid * sector_cos_[s];
  const float cy = origin_y_ + r_mid * sector_sin_[s];
  const float widen = static_cast<float>(params_.band_growth * std::max(gap_m, 0.0));
  const float hi = static_cast<float>(params_.band_above_m) + widen;
  const float lo = -static_cast<float>(params_.band_below_m) - widen;

  // Candidates: residuals to the prior within the band; the lowest few kept sorted for the seed level.
  const int k_lowest = params_.lowest_points;
  float lowest[kMaxLowest];
  int n_lowest = 0;
  std::size_t m = 0;
  const BinnedPoint* const first = sorted_.data() + begin;
  const BinnedPoint* const last = sorted_.data() + end;
  float* const du = du_.data();
  float* const dv = dv_.data();
  float* const dd = dd_.data();
  float worst = std::numeric_limits<float>::infinity();  // the largest kept lowest once k_lowest are kept
  const auto candidate = [&](float d, float u, float v) {
    du[m] = u;
    dv[m] = v;
    dd[m] = d;
    ++m;
    if (d < worst) {  // a new lowest one: rare after the first few
      int j = n_lowest < k_lowest ? n_lowest++ : n_lowest - 1;
      while (j > 0 && lowest[j - 1] > d) {
        lowest[j] = lowest[j - 1];
        --j;
      }
      lowest[j] = d;
      if (n_lowest == k_lowest) worst = lowest[n_lowest - 1];
    }
  };
  const BinnedPoint* q = first;
#if defined(__SSE2__)
  // Four points at a time, the same float operations as below. Which points are candidates is data-dependent (it
  // mispredicts in cells that mix ground and obstacle): decided per four, with a fast path when all four or none are.
  {
    const __m128 va = _mm_set1_ps(prior.a), vb = _mm_set1_ps(prior.b), vc = _mm_set1_ps(prior.c);
    const __m128 vhi = _mm_set1_ps(hi), vlo = _mm_set1_ps(lo), vcx = _mm_set1_ps(cx), vcy = _mm_set1_ps(cy);
    const __m128i foot_mask = _mm_set1_epi32(0xff << 16);  // BinnedPoint::foot, the third byte of the fourth float
    alignas(16) float tu[4], tv[4], td[4];
    for (; q + 4 <= last; q += 4) {
      __m128 x = _mm_loadu_ps(&q[0].x), y = _mm_loadu_ps(&q[1].x), z = _mm_loadu_ps(&q[2].x);
      __m128 meta = _mm_loadu_ps(&q[3].x);
      _MM_TRANSPOSE4_PS(x, y, z, meta);
      const __m128 d = _mm_sub_ps(z, _mm_add_ps(_mm_add_ps(_mm_mul_ps(va, x), _mm_mul_ps(vb, y)), vc));
      const __m128 u = _mm_sub_ps(x, vcx), v = _mm_sub_ps(y, vcy);
      const __m128 no_foot =
          _mm_castsi128_ps(_mm_cmpeq_epi32(_mm_and_si128(_mm_castps_si128(meta), foot_mask), _mm_setzero_si128()));
      const __m128 keep = _mm_and_ps(_mm_and_ps(_mm_cmple_ps(d, vhi), _mm_cmpge_ps(d, vlo)), no_foot);
      const int bits = _mm_movemask_ps(keep);
      if (bits == 0) continue;
      if (bits == 15 && _mm_movemask_ps(_mm_cmplt_ps(d, _mm_set1_ps(worst))) == 0) {
        _mm_storeu_ps(du + m, u);
        _mm_storeu_ps(dv + m, v);
        _mm_storeu_ps(dd + m, d);
        m += 4;
        continue;
      }
      _mm_store_ps(tu, u);
      _mm_store_ps(tv, v);
      _mm_store_ps(td, d);
      for (int k = 0; k < 4; ++k) {
        if (bits >> k & 1) candidate(td[k], tu[k], tv[k]);
      }
    }
  }
#endif
  for (; q != last; ++q) {
    const float d = q->z - (prior.a * q->x + prior.b * q->y + prior.c);
    if (d > hi || d < lo || q->foot != 0) continue;
    candidate(d, q->x - cx, q->y - cy);
  }
  if (m < min_points) return false;
  float seed_level = 0.0f;
  for (int j = 0; j < n_lowest; ++j) seed_level += lowest[j];
  seed_level = seed_level / static_cast<float>(n_lowest) + static_cast<float>(params_.seed_band_m);

  const double ridge2 = params_.regularization_m * params_.regularization_m;
  Moments seeds;
  for (std::size_t j = 0; j < m; ++j) {
    if (dd[j] <= seed_level) seeds.add(du[j], dv[j], dd[j]);
  }
  double a, b, mu, mv, md;
  seeds.solve(ridge2, &a, &b, &mu, &mv, &md);

  // Refit on the inliers of the seed plane: brings back the ground points above the seed band (the far side of a
  // sloped cell) and drops the low outliers that set the seed level.
  const float band = static_cast<float>(params_.inlier_band_m);
  const float fa = static_cast<float>(a), fb = static_cast<float>(b);
  const float f0 = static_cast<float>(md - a * mu - b * mv);
  Moments inliers;
  for (std::size_t j = 0; j < m; ++j) {
    if (std::fabs(dd[j] - (f0 + fa * du[j] + fb * dv[j])) <= band) inliers.add(du[j], dv[j], dd[j]);
  }
  if (inliers.n < static_cast<double>(min_points)) return false;
  inliers.solve(ridge2, &a, &b, &mu, &mv, &md);

  const double ga = prior.a + a, gb = prior.b + b;
  if (ga * ga + gb * gb > params_.max_slope * params_.max_slope) return false;
  if (a * a + b * b > params_.max_slope_change * params_.max_slope_change) return false;
  out->a = static_cast<float>(ga);
  out->b = static_cast<float>(gb);
  out->c = static_cast<float>(prior.c + md - a * (cx + mu) - b * (cy + mv));
  return true;
}

}  // namespace core
}  // namespace interaction_lane_grid
