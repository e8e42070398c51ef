#include "interaction_lane_grid/core/perception/free_space.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <type_traits>
#include <utility>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "interaction_lane_grid/core/common/errors.hpp"
#include "interaction_lane_grid/core/common/input_checks.hpp"
#include "interaction_lane_grid/core/perception/lidar_spec.hpp"

namespace interaction_lane_grid {
namespace core {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kTwoPi = 2.0 * kPi;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr float kNoGround = -1.0f;  // ground_range_ of a bin without ground return
constexpr std::size_t kMaxCells = 100000000;
constexpr std::size_t kMinPolygonVertices = 16;
// Chords of the simplified free polygon span less than this, so it stays star-shaped about the polar origin.
constexpr double kMaxChordSpanRad = 0.5 * kPi;
// Margins of the FOV ring over the free polygon's extreme vertices [-], [rad]: far above rounding even at UTM
// coordinates (ulp ~1e-9 m), far below anything visible (0.1 mm at 100 m).
constexpr double kFovInflation = 1e-6;
constexpr double kFovAngleMargin = 1e-6;
constexpr std::uint32_t kNoKey = 0xFFFFFFFFu;  // above the bits of every finite float key
// Blocks of kBlock x kBlock cells are classified whole when their range bounds allow (most of them).
constexpr std::uint32_t kBlock = 16;
constexpr std::uint8_t kBlockUnknown = 0, kBlockFree = 1, kBlockMixed = 2;

/// atan2 to ~2e-6 rad (a bin is 3.5e-3 rad) for the per-point loops, where std::atan2 would cost as much as all
/// the rest of a point's processing.
inline float fastAtan2(float y, float x) {
  const float ax = std::fabs(x), ay = std::fabs(y);
  const float mx = ax > ay ? ax : ay, mn = ax > ay ? ay : ax;
  if (mx == 0.0f) return 0.0f;
  const float a = mn / mx, s = a * a;
  float r = a * (0.99997726f +
                 s * (-0.33262347f + s * (0.19354346f + s * (-0.11643287f + s * (0.05265332f + s * -0.01172120f)))));
  if (ay > ax) r = 1.57079633f - r;
  if (x < 0.0f) r = 3.14159265f - r;
  return y < 0.0f ? -r : r;
}

/// Bin of an azimuth [rad] in [-pi, pi] (FreeSpaceEstimator::binOf): bins of @p bins_ per revolution from -pi.
struct AzimuthBins {
  double inv_step;  // bins per radian
  std::size_t bins;
  std::size_t of(double azimuth_rad) const {
    const auto b = static_cast<long>((azimuth_rad + kPi) * inv_step);
    if (b < 0) return 0;
    return static_cast<std::size_t>(b) >= bins ? static_cast<std::size_t>(b) - bins : static_cast<std::size_t>(b);
  }
};

/// The x, y, z fields of a view, copied out of it: the view's data is bytes, which may alias anything, so the
/// compiler would otherwise reload the view's fields after every store in the loops.
struct XyzReader {
  const std::uint8_t* data;
  std::size_t stride, xo, yo, zo;
  /// x, y, z are consecutive floats and 16 bytes from x stay inside the point's record: four points load as four
  /// 16-byte words (the Velodyne / LidarPoint layouts).
  bool packed;
  explicit XyzReader(const PointCloudView& v)
      : data(v.data),
        stride(v.stride),
        xo(v.x_offset),
        yo(v.y_offset),
        zo(v.z_offset),
        packed(v.y_offset == v.x_offset + 4 && v.z_offset == v.x_offset + 8 && v.stride >= v.x_offset + 16) {}
  void read(std::size_t i, float* x, float* y, float* z) const {
    const std::uint8_t* p = data + i * stride;
    std::memcpy(x, p + xo, sizeof(float));
    std::memcpy(y, p + yo, sizeof(float));
    std::memcpy(z, p + zo, sizeof(float));
  }
};

/// A run of points moved to the fixed frame (PointTransform::applyRun): offsets from the polar origin, height and
/// horizontal range [m], and whether to use them (finite, range within [min_range, max_range]). Small enough to
/// stay in L1 between the vector pass that fills it and the scalar pass that bins it.
struct PointRun {
  static constexpr std::size_t kSize = 256;
  static constexpr std::uint32_t kOutside = 0xFFFFFFFFu;
  alignas(16) float dx[kSize], dy[kSize], pz[kSize], range[kSize];
  alignas(16) std::uint32_t cell[kSize];      // with a CellMap: grid index of the point's cell, kOutside off the grid
  alignas(16) std::uint32_t atan_bin[kSize];  // bin of fastAtan2(dy, dx)
  alignas(16) std::uint8_t valid[kSize];
};

/// Cells of the grid from offsets to the polar origin (the window centre) [m]: column = dx * inv_res + half_x.
struct CellMap {
  float inv_res, half_x, half_y, nx, ny;
  std::uint32_t row_cells;
  /// The same float operations as the vector pass; truncation is floor for the non-negative values kept
  /// (std::floor is a libm call without SSE4.1).
  std::uint32_t cellOf(float dx, float dy) const {
    const float cx = dx * inv_res + half_x, cy = dy * inv_res + half_y;
    if (!(cx >= 0.0f && cy >= 0.0f && cx < nx && cy < ny)) return PointRun::kOutside;
    return static_cast<std::uint32_t>(cy) * row_cells + static_cast<std::uint32_t>(cx);
  }
};

#if defined(__SSE2__)
/// bins.of(fastAtan2(dy, dx)) of four points: the scalar operations lane by lane, in the same order (the
/// branches as selects), so the same bits.
inline void atanBins(__m128 x, __m128 y, const AzimuthBins& bins, std::uint32_t* out) {
  const __m128 sign = _mm_set1_ps(-0.0f);
  const __m128 ax = _mm_andnot_ps(sign, x), ay = _mm_andnot_ps(sign, y);
  const __m128 x_wider = _mm_cmpgt_ps(ax, ay);
  const __m128 mx = _mm_or_ps(_mm_and_ps(x_wider, ax), _mm_andnot_ps(x_wider, ay));
  const __m128 mn = _mm_or_ps(_mm_and_ps(x_wider, ay), _mm_andnot_ps(x_wider, ax));
  const __m128 a = _mm_div_ps(mn, mx), s = _mm_mul_ps(a, a);
  __m128 t = _mm_add_ps(_mm_set1_ps(0.05265332f), _mm_mul_ps(s, _mm_set1_ps(-0.01172120f)));
  t = _mm_add_ps(_mm_set1_ps(-0.11643287f), _mm_mul_ps(s, t));
  t = _mm_add_ps(_mm_set1_ps(0.19354346f), _mm_mul_ps(s, t));
  t = _mm_add_ps(_mm_set1_ps(-0.33262347f), _mm_mul_ps(s, t));
  t = _mm_add_ps(_mm_set1_ps(0.99997726f), _mm_mul_ps(s, t));
  __m128 r = _mm_mul_ps(a, t);
  const __m128 y_wider = _mm_cmpgt_ps(ay, ax);
  r = _mm_or_ps(_mm_and_ps(y_wider, _mm_sub_ps(_mm_set1_ps(1.57079633f), r)), _mm_andnot_ps(y_wider, r));
  const __m128 x_neg = _mm_cmplt_ps(x, _mm_setzero_ps());
  r = _mm_or_ps(_mm_and_ps(x_neg, _mm_sub_ps(_mm_set1_ps(3.14159265f), r)), _mm_andnot_ps(x_neg, r));
  r = _mm_xor_ps(r, _mm_and_ps(_mm_cmplt_ps(y, _mm_setzero_ps()), sign));  // y < 0: -r
  r = _mm_andnot_ps(_mm_cmpeq_ps(mx, _mm_setzero_ps()), r);                // mx == 0: 0
  const __m128d pi = _mm_set1_pd(kPi), inv = _mm_set1_pd(bins.inv_step);
  const __m128i b01 = _mm_cvttpd_epi32(_mm_mul_pd(_mm_add_pd(_mm_cvtps_pd(r), pi), inv));
  const __m128i b23 = _mm_cvttpd_epi32(_mm_mul_pd(_mm_add_pd(_mm_cvtps_pd(_mm_movehl_ps(r, r)), pi), inv));
  __m128i b = _mm_unpacklo_epi64(b01, b23);
  b = _mm_andnot_si128(_mm_cmpgt_epi32(_mm_setzero_si128(), b), b);  // < 0: 0
  const __m128i n = _mm_set1_epi32(static_cast<std::int32_t>(bins.bins));
  b = _mm_sub_epi32(b, _mm_and_si128(_mm_cmpgt_epi32(b, _mm_sub_epi32(n, _mm_set1_epi32(1))), n));  // >= n: - n
  _mm_storeu_si128(reinterpret_cast<__m128i*>(out), b);
}
#endif

/// Sensor-to-map transform for the per-point loops, in float and relative to the polar origin: float keeps the
/// loops short, and relative coordinates are small (< 150 m), so float is exact to ~10 um even at UTM offsets.
struct PointTransform {
  float r[9];
  float tx, ty, tz;
  PointTransform(const Eigen::Isometry3d& sensor_in_map, const Point2& origin) {
    const Eigen::Matrix3d m = sensor_in_map.linear();
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) r[3 * i + j] = static_cast<float>(m(i, j));
    }
    tx = static_cast<float>(sensor_in_map.translation().x() - origin.x());
    ty = static_cast<float>(sensor_in_map.translation().y() - origin.y());
    tz = static_cast<float>(sensor_in_map.translation().z());
  }
  /// Point @p i of @p in, moved; false for a non-finite point.
  bool apply(const XyzReader& in, std::size_t i, float* dx, float* dy, float* pz) const {
    float x = 0.0f, y = 0.0f, z = 0.0f;
    in.read(i, &x, &y, &z);
    if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) return false;
    *dx = r[0] * x + r[1] * y + r[2] * z + tx;
    *dy = r[3] * x + r[4] * y + r[5] * z + ty;
    *pz = r[6] * x + r[7] * y + r[8] * z + tz;
    return true;
  }
  /// Points [i, i + n) of @p in (n <= PointRun::kSize) moved, with their ranges and validity. Packed points four
  /// at a time with SSE2: the same float operations in the same order as apply() (no FMA), so the same bits.
  /// With @p cells also the cell of every point.
  /// With @p cells also the cell of every point. Every point's bin by fastAtan2, @p bins (vector lanes: the same
  /// float and double operations, so the same bins).
  void applyRun(const XyzReader& in, std::size_t i, std::size_t n, float min_r, float max_r, const AzimuthBins& bins,
                PointRun* out, const CellMap* cells = nullptr) const {
    std::size_t j = 0;
#if defined(__SSE2__)
    if (in.packed) {
      const __m128i exp = _mm_set1_epi32(0x7f800000);
      const __m128 lo = _mm_set1_ps(min_r), hi = _mm_set1_ps(max_r);
      const __m128 r0 = _mm_set1_ps(r[0]), r1 = _mm_set1_ps(r[1]), r2 = _mm_set1_ps(r[2]);
      const __m128 r3 = _mm_set1_ps(r[3]), r4 = _mm_set1_ps(r[4]), r5 = _mm_set1_ps(r[5]);
      const __m128 r6 = _mm_set1_ps(r[6]), r7 = _mm_set1_ps(r[7]), r8 = _mm_set1_ps(r[8]);
      const __m128 vtx = _mm_set1_ps(tx), vty = _mm_set1_ps(ty), vtz = _mm_set1_ps(tz);
      // Cell constants out of the loop (the stores to *out may alias *cells for the compiler).
      const CellMap cm = cells != nullptr ? *cells : CellMap{0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0};
      const __m128 c_inv = _mm_set1_ps(cm.inv_res), c_hx = _mm_set1_ps(cm.half_x), c_hy = _mm_set1_ps(cm.half_y);
      const __m128 c_nx = _mm_set1_ps(cm.nx), c_ny = _mm_set1_ps(cm.ny);
      const __m128i c_rc = _mm_set1_epi32(static_cast<std::int32_t>(cm.row_cells));
      const AzimuthBins ab = bins;
      // Byte j of kValid[m]: bit j of the 4-bit mask m.
      static constexpr std::uint32_t kValid[16] = {
          0x00000000, 0x00000001, 0x00000100, 0x00000101, 0x00010000, 0x00010001, 0x00010100, 0x00010101,
          0x01000000, 0x01000001, 0x01000100, 0x01000101, 0x01010000, 0x01010001, 0x01010100, 0x01010101};
      const std::uint8_t* p = in.data + i * in.stride + in.xo;
      for (; j + 4 <= n; j += 4, p += 4 * in.stride) {
        __m128 x = _mm_loadu_ps(reinterpret_cast<const float*>(p));
        __m128 y = _mm_loadu_ps(reinterpret_cast<const float*>(p + in.stride));
        __m128 z = _mm_loadu_ps(reinterpret_cast<const float*>(p + 2 * in.stride));
        __m128 w = _mm_loadu_ps(reinterpret_cast<const float*>(p + 3 * in.stride));
        _MM_TRANSPOSE4_PS(x, y, z, w);  // x, y, z: the four points' coordinates
        // Finite: exponent bits not all set, in all three coordinates.
        const __m128i nf = _mm_or_si128(_mm_cmpeq_epi32(_mm_and_si128(_mm_castps_si128(x), exp), exp),
                                        _mm_or_si128(_mm_cmpeq_epi32(_mm_and_si128(_mm_castps_si128(y), exp), exp),
                                                     _mm_cmpeq_epi32(_mm_and_si128(_mm_castps_si128(z), exp), exp)));
        const __m128 dx =
            _mm_add_ps(_mm_add_ps(_mm_add_ps(_mm_mul_ps(r0, x), _mm_mul_ps(r1, y)), _mm_mul_ps(r2, z)), vtx);
        const __m128 dy =
            _mm_add_ps(_mm_add_ps(_mm_add_ps(_mm_mul_ps(r3, x), _mm_mul_ps(r4, y)), _mm_mul_ps(r5, z)), vty);
        const __m128 pz =
            _mm_add_ps(_mm_add_ps(_mm_add_ps(_mm_mul_ps(r6, x), _mm_mul_ps(r7, y)), _mm_mul_ps(r8, z)), vtz);
        const __m128 range = _mm_sqrt_ps(_mm_add_ps(_mm_mul_ps(dx, dx), _mm_mul_ps(dy, dy)));
        const __m128 ok =
            _mm_andnot_ps(_mm_castsi128_ps(nf), _mm_and_ps(_mm_cmpge_ps(range, lo), _mm_cmple_ps(range, hi)));
        _mm_store_ps(out->dx + j, dx);
        _mm_store_ps(out->dy + j, dy);
        _mm_store_ps(out->pz + j, pz);
        _mm_store_ps(out->range + j, range);
        std::memcpy(out->valid + j, &kValid[_mm_movemask_ps(ok)], 4);
        atanBins(dx, dy, ab, out->atan_bin + j);
        if (cells != nullptr) {
          const __m128 cx = _mm_add_ps(_mm_mul_ps(dx, c_inv), c_hx);
          const __m128 cy = _mm_add_ps(_mm_mul_ps(dy, c_inv), c_hy);
          const __m128 zero = _mm_setzero_ps();
          const __m128i inside =
              _mm_castps_si128(_mm_and_ps(_mm_and_ps(_mm_cmpge_ps(cx, zero), _mm_cmpge_ps(cy, zero)),
                                          _mm_and_ps(_mm_cmplt_ps(cx, c_nx), _mm_cmplt_ps(cy, c_ny))));
          // row * row_cells + column in uint32 (SSE2 multiplies lanes 0, 2 and 1, 3 into 64 bits).
          const __m128i row = _mm_cvttps_epi32(cy), col = _mm_cvttps_epi32(cx);
          const __m128i p02 = _mm_shuffle_epi32(_mm_mul_epu32(row, c_rc), _MM_SHUFFLE(0, 0, 2, 0));
          const __m128i p13 = _mm_shuffle_epi32(_mm_mul_epu32(_mm_srli_si128(row, 4), c_rc), _MM_SHUFFLE(0, 0, 2, 0));
          const __m128i index = _mm_add_epi32(_mm_unpacklo_epi32(p02, p13), col);
          // Off the grid: all bits set (kOutside).
          _mm_storeu_si128(reinterpret_cast<__m128i*>(out->cell + j),
                           _mm_or_si128(index, _mm_andnot_si128(inside, _mm_set1_epi32(-1))));
        }
      }
    }
#endif
    for (; j < n; ++j) {
      out->valid[j] = 0;
      if (!apply(in, i + j, &out->dx[j], &out->dy[j], &out->pz[j])) continue;
      out->range[j] = std::sqrt(out->dx[j] * out->dx[j] + out->dy[j] * out->dy[j]);
      out->valid[j] = out->range[j] >= min_r && out->range[j] <= max_r ? 1 : 0;
      out->atan_bin[j] = static_cast<std::uint32_t>(bins.of(fastAtan2(out->dy[j], out->dx[j])));
      if (cells != nullptr) out->cell[j] = cells->cellOf(out->dx[j], out->dy[j]);
    }
  }
};

/// Angle in [0, 2 pi).
double positiveAngle(double a) {
  a = std::fmod(a, kTwoPi);
  return a < 0.0 ? a + kTwoPi : a;
}

bool sectorContains(const AzimuthSector& s, double azimuth) {
  return positiveAngle(azimuth - s.start_rad) <= positiveAngle(s.end_rad - s.start_rad);
}

[[noreturn]] void badParam(const std::string& field, const std::string& why) {
  throw InvalidArgument("FreeSpaceParams." + field + " " + why);
}

void requireFinite(const std::string& field, double v) {
  if (!std::isfinite(v)) badParam(field, "must be finite, got " + std::to_string(v));
}

void requirePositive(const std::string& field, double v) {
  requireFinite(field, v);
  if (!(v > 0.0)) badParam(field, "must be > 0, got " + std::to_string(v));
}

void requireNonNegative(const std::string& field, double v) {
  requireFinite(field, v);
  if (!(v >= 0.0)) badParam(field, "must be >= 0, got " + std::to_string(v));
}

std::uint32_t cellsAlong(double size_m, double resolution_m) {
  return static_cast<std::uint32_t>(std::max(1.0, std::round(size_m / resolution_m)));
}

void checkKernel(int kernel_cells, const std::string& what) {
  if (kernel_cells < 0 || kernel_cells > 31 || (kernel_cells > 1 && kernel_cells % 2 == 0)) {
    throw InvalidArgument(what + " must be 0 or odd in [1, 31], got " + std::to_string(kernel_cells));
  }
}

/// Closing of the free mask inside @p roi; unknown cells under the closed mask for which allowed(index) holds
/// become free. @p mask and @p closed are caller buffers of at least roi.area() bytes, so the estimator does not
/// allocate per frame (OpenCV's filter engine still allocates its row buffers internally). The caller makes the
/// ROI hold every free cell with a margin of kernel_cells / 2 + 1, so closing it equals closing the whole grid.
template <typename Allowed>
std::size_t closeSpeckles(LocalOccupancyGrid& grid, int kernel_cells, const cv::Rect& roi, std::uint8_t* mask,
                          std::uint8_t* closed, Allowed allowed) {
  if (kernel_cells < 3 || roi.area() <= 0) return 0;
  const cv::Mat view(static_cast<int>(grid.height), static_cast<int>(grid.width), CV_8SC1, grid.cells.data());
  // Continuous ROI-sized masks: OpenCV sees nothing outside the ROI (no stale bytes of earlier frames).
  cv::Mat free_mask(roi.height, roi.width, CV_8UC1, mask);
  cv::Mat closed_mask(roi.height, roi.width, CV_8UC1, closed);
  cv::compare(view(roi), cv::Scalar::all(LocalOccupancyGrid::kFree), free_mask, cv::CMP_EQ);
  const cv::Mat kernel = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(kernel_cells, kernel_cells));
  cv::morphologyEx(free_mask, closed_mask, cv::MORPH_CLOSE, kernel);
  std::size_t filled = 0;
  for (int r = 0; r < roi.height; ++r) {
    const std::size_t row_start = static_cast<std::size_t>(roi.y + r) * grid.width + static_cast<std::size_t>(roi.x);
    std::int8_t* c = grid.cells.data() + row_start;
    const std::uint8_t* m = closed + static_cast<std::size_t>(r) * static_cast<std::size_t>(roi.width);
    auto fill = [&](int j) {
      if (c[j] == LocalOccupancyGrid::kUnknown && m[j] != 0 && allowed(row_start + static_cast<std::size_t>(j))) {
        c[j] = LocalOccupancyGrid::kFree;
        ++filled;
      }
    };
    int j = 0;
    // Eight cells per step: a candidate is an unknown cell (0xFF) under the closed mask (0xFF); free (0x00) and
    // occupied (0x64) cells AND 0xFF never give 0xFF, so a step without a zero byte in ~(c & m) has none.
    for (; j + 8 <= roi.width; j += 8) {
      std::uint64_t cw = 0, mw = 0;
      std::memcpy(&cw, c + j, 8);
      std::memcpy(&mw, m + j, 8);
      const std::uint64_t v = ~(cw & mw);
      if (((v - 0x0101010101010101ULL) & ~v & 0x8080808080808080ULL) == 0) continue;
      for (int k = j; k < j + 8; ++k) fill(k);
    }
    for (; j < roi.width; ++j) fill(j);
  }
  return filled;
}

}  // namespace

// ------------------------------------------------------------------------------------------------ LocalOccupancyGrid

bool LocalOccupancyGrid::cellAt(double x_m, double y_m, std::uint32_t* column, std::uint32_t* row) const {
  if (!(resolution_m > 0.0)) return false;
  const double fx = std::floor((x_m - origin_x_m) / resolution_m);
  const double fy = std::floor((y_m - origin_y_m) / resolution_m);
  if (!(fx >= 0.0 && fy >= 0.0 && fx < width && fy < height)) return false;  // also rejects NaN
  *column = static_cast<std::uint32_t>(fx);
  *row = static_cast<std::uint32_t>(fy);
  return true;
}

std::int8_t LocalOccupancyGrid::valueAt(double x_m, double y_m) const {
  std::uint32_t c = 0, r = 0;
  return cellAt(x_m, y_m, &c, &r) ? at(c, r) : kUnknown;
}

// ------------------------------------------------------------------------------------------------ FreeSpaceParams

void FreeSpaceParams::validate() const {
  requirePositive("resolution_m", resolution_m);
  requireFinite("window_size_x_m", window_size_x_m);
  if (!(window_size_x_m >= resolution_m)) badParam("window_size_x_m", "must be >= resolution_m");
  requireFinite("window_size_y_m", window_size_y_m);
  if (!(window_size_y_m >= resolution_m)) badParam("window_size_y_m", "must be >= resolution_m");
  const double cells = std::round(window_size_x_m / resolution_m) * std::round(window_size_y_m / resolution_m);
  if (cells > static_cast<double>(kMaxCells)) {
    badParam("window_size_x_m", "and window_size_y_m give " + std::to_string(cells) + " cells, more than 1e8");
  }
  requireFinite("azimuth_step_rad", azimuth_step_rad);
  if (!(azimuth_step_rad >= 1e-4 && azimuth_step_rad <= 0.1)) badParam("azimuth_step_rad", "must be in [1e-4, 0.1]");
  requireFinite("min_obstacle_height_m", min_obstacle_height_m);
  requireFinite("max_obstacle_height_m", max_obstacle_height_m);
  if (!(max_obstacle_height_m > min_obstacle_height_m)) {
    badParam("max_obstacle_height_m", "must be > min_obstacle_height_m");
  }
  requirePositive("ground_slice_m", ground_slice_m);
  requireNonNegative("near_ground_radius_m", near_ground_radius_m);
  requirePositive("fallback_sensor_height_m", fallback_sensor_height_m);
  requireNonNegative("min_range_m", min_range_m);
  requireFinite("max_range_m", max_range_m);
  if (!(max_range_m > min_range_m)) badParam("max_range_m", "must be > min_range_m");
  // One 64-bit mask of non-empty slices per bin makes the ground lookup O(1) without a per-frame pass.
  if (max_range_m / ground_slice_m >= 63.0) badParam("ground_slice_m", "must be >= max_range_m / 63");
  for (std::size_t i = 0; i < blind_sectors.size(); ++i) {
    const std::string name = "blind_sectors[" + std::to_string(i) + "]";
    requireFinite(name + ".start_rad", blind_sectors[i].start_rad);
    requireFinite(name + ".end_rad", blind_sectors[i].end_rad);
    if (positiveAngle(blind_sectors[i].end_rad - blind_sectors[i].start_rad) == 0.0) {
      badParam(name, "is empty (end_rad == start_rad modulo 2 pi)");
    }
  }
  if (beam_elevations_rad.empty()) badParam("beam_elevations_rad", "must hold at least one beam");
  for (std::size_t i = 0; i < beam_elevations_rad.size(); ++i) {
    const double e = beam_elevations_rad[i];
    if (!(std::isfinite(e) && std::fabs(e) < 0.5 * kPi)) {
      badParam("beam_elevations_rad[" + std::to_string(i) + "]",
               "must be finite in (-pi/2, pi/2), got " + std::to_string(e));
    }
  }
  requireNonNegative("min_road_user_height_m", min_road_user_height_m);
  requirePositive("fov_vertex_step_rad", fov_vertex_step_rad);
  if (fov_vertex_step_rad > 0.5) badParam("fov_vertex_step_rad", "must be <= 0.5");
  checkKernel(speckle_kernel_cells, "FreeSpaceParams.speckle_kernel_cells");
  requireNonNegative("free_polygon_tolerance_m", free_polygon_tolerance_m);
  if (free_polygon_max_vertices < kMinPolygonVertices) badParam("free_polygon_max_vertices", "must be >= 16");
  requirePositive("fusion_decay_time_s", fusion_decay_time_s);
  requireFinite("log_odds_free", log_odds_free);
  if (!(log_odds_free < 0.0)) badParam("log_odds_free", "must be < 0");
  requirePositive("log_odds_occupied", log_odds_occupied);
  requirePositive("log_odds_limit", log_odds_limit);
  requirePositive("log_odds_threshold", log_odds_threshold);
  if (!(log_odds_threshold < log_odds_limit)) badParam("log_odds_threshold", "must be < log_odds_limit");
}

std::vector<double> FreeSpaceParams::vlp32cElevationsRad() { return LidarSpec::vlp32c().elevations_rad; }

FieldOfViewLimits fieldOfViewLimits(const std::vector<double>& elevations_rad, double sensor_height_m,
                                    double max_range_m, double min_range_m, double min_road_user_height_m) {
  auto bad = [](const std::string& what) { throw InvalidArgument("fieldOfViewLimits: " + what); };
  if (elevations_rad.empty()) bad("elevations_rad is empty");
  for (std::size_t i = 0; i < elevations_rad.size(); ++i) {
    if (!(std::isfinite(elevations_rad[i]) && std::fabs(elevations_rad[i]) < 0.5 * kPi)) {
      bad("elevations_rad[" + std::to_string(i) + "] = " + std::to_string(elevations_rad[i]) +
          " is not finite in (-pi/2, pi/2)");
    }
  }
  if (!std::isfinite(sensor_height_m)) bad("sensor_height_m is not finite");
  if (!(std::isfinite(min_range_m) && min_range_m >= 0.0)) bad("min_range_m must be finite and >= 0");
  if (!(std::isfinite(max_range_m) && max_range_m > min_range_m)) bad("max_range_m must be finite and > min_range_m");
  if (!(std::isfinite(min_road_user_height_m) && min_road_user_height_m >= 0.0)) {
    bad("min_road_user_height_m must be finite and >= 0");
  }
  FieldOfViewLimits l;
  const double h = sensor_height_m;
  l.sensor_height_m = h;
  double far = 0.0, steepest = 0.0;  // steepest: tan(-e) of the steepest downward beam
  for (const double e : elevations_rad) {
    if (e >= 0.0) continue;
    const double t = std::tan(-e);
    steepest = std::max(steepest, t);
    if (h <= 0.0) continue;
    const double r = h / t;  // horizontal distance of the beam's ground hit
    if (std::hypot(r, h) <= max_range_m) far = std::max(far, r);
  }
  l.far_m = far > 0.0 ? far : max_range_m;
  double near = min_range_m;
  if (steepest > 0.0 && h > min_road_user_height_m) near = std::max(near, (h - min_road_user_height_m) / steepest);
  l.near_m = std::min(near, max_range_m);
  l.ring_end_m = steepest > 0.0 && h > 0.0 ? std::min(h / steepest, l.far_m) : l.near_m;
  l.ring_end_m = std::max(l.ring_end_m, l.near_m);
  return l;
}

void closeUnknownSpeckles(LocalOccupancyGrid& grid, int kernel_cells) {
  checkKernel(kernel_cells, "closeUnknownSpeckles kernel_cells");
  if (grid.cells.size() != static_cast<std::size_t>(grid.width) * grid.height) {
    throw InvalidArgument("closeUnknownSpeckles: cells.size() != width * height");
  }
  std::vector<std::uint8_t> mask(grid.cells.size()), closed(grid.cells.size());
  const cv::Rect all(0, 0, static_cast<int>(grid.width), static_cast<int>(grid.height));
  closeSpeckles(grid, kernel_cells, all, mask.data(), closed.data(), [](std::size_t) { return true; });
}

// ------------------------------------------------------------------------------------------------ FreeSpaceEstimator

FreeSpaceEstimator::FreeSpaceEstimator(const FreeSpaceParams& params) : params_(params) {
  params_.validate();
  const double res = params_.resolution_m;
  nx_ = cellsAlong(params_.window_size_x_m, res);
  ny_ = cellsAlong(params_.window_size_y_m, res);
  const std::size_t n = static_cast<std::size_t>(nx_) * ny_;
  bins_ = static_cast<std::size_t>(std::max(8.0, std::round(kTwoPi / params_.azimuth_step_rad)));
  bin_step_ = kTwoPi / static_cast<double>(bins_);
  inv_bin_step_ = 1.0 / bin_step_;

  grid_.resolution_m = res;
  grid_.width = nx_;
  grid_.height = ny_;
  grid_.cells.assign(n, LocalOccupancyGrid::kUnknown);

  // Polar table about the window centre (the polar origin). Ranges are quantised to 16 bits over the window's
  // half-diagonal (about 2 mm for the default window) so that a cell is 4 bytes and the per-frame pass streams
  // 4 MB instead of 8.
  const double half_diagonal = 0.5 * std::hypot(nx_ * res, ny_ * res) + res;
  range_quantum_ = half_diagonal / 65000.0;
  polar_.resize(n);
  for (std::uint32_t iy = 0; iy < ny_; ++iy) {
    const double dy = (iy + 0.5 - 0.5 * ny_) * res;
    for (std::uint32_t ix = 0; ix < nx_; ++ix) {
      const double dx = (ix + 0.5 - 0.5 * nx_) * res;
      const auto bin = static_cast<std::uint32_t>(binOf(std::atan2(dy, dx)));
      const auto rq = static_cast<std::uint32_t>(std::lround(std::hypot(dx, dy) / range_quantum_));
      polar_[static_cast<std::size_t>(iy) * nx_ + ix] = bin | (rq << 16);
    }
  }
  // Block bounds. A block's bins form one counter-clockwise interval unless it holds the origin.
  bnx_ = (nx_ + kBlock - 1) / kBlock;
  bny_ = (ny_ + kBlock - 1) / kBlock;
  blocks_.resize(static_cast<std::size_t>(bnx_) * bny_);
  block_state_.assign(blocks_.size(), kBlockMixed);
  const long half_bins = static_cast<long>(bins_ / 2);
  for (std::uint32_t by = 0; by < bny_; ++by) {
    for (std::uint32_t bx = 0; bx < bnx_; ++bx) {
      const std::uint32_t x0 = bx * kBlock, x1 = std::min(nx_, x0 + kBlock);
      const std::uint32_t y0 = by * kBlock, y1 = std::min(ny_, y0 + kBlock);
      const long ref = static_cast<long>(polar_[static_cast<std::size_t>(y0) * nx_ + x0] & 0xFFFFu);
      long d_lo = 0, d_hi = 0;
      std::uint32_t r_lo = 0xFFFFu, r_hi = 0;
      for (std::uint32_t y = y0; y < y1; ++y) {
        for (std::uint32_t x = x0; x < x1; ++x) {
          const std::uint32_t v = polar_[static_cast<std::size_t>(y) * nx_ + x];
          long d = static_cast<long>(v & 0xFFFFu) - ref;
          if (d > half_bins) d -= static_cast<long>(bins_);
          if (d < -half_bins) d += static_cast<long>(bins_);
          d_lo = std::min(d_lo, d);
          d_hi = std::max(d_hi, d);
          r_lo = std::min(r_lo, v >> 16);
          r_hi = std::max(r_hi, v >> 16);
        }
      }
      PolarBlock& b = blocks_[static_cast<std::size_t>(by) * bnx_ + bx];
      b.r_min_q = static_cast<std::uint16_t>(r_lo);
      b.r_max_q = static_cast<std::uint16_t>(r_hi);
      const long span = d_hi - d_lo + 1;
      if (span < half_bins) {
        b.bin_lo = static_cast<std::uint16_t>((ref + d_lo + static_cast<long>(bins_)) % static_cast<long>(bins_));
        b.bin_count = static_cast<std::uint16_t>(span);
      }
    }
  }
  free_lo_q_ = static_cast<std::uint16_t>(std::min(65535L, std::lround(params_.min_range_m / range_quantum_)));
  near_limit_ = params_.min_range_m;
  // 1.5 times the steepest beam's ground hit from the configured height: the first ring of ground returns.
  const double steepest = *std::min_element(params_.beam_elevations_rad.begin(), params_.beam_elevations_rad.end());
  under_radius_ = steepest < 0.0 ? 1.5 * groundShadowRadius(steepest, params_.fallback_sensor_height_m) : 0.0;

  edge_cos_.resize(bins_);
  edge_sin_.resize(bins_);
  for (std::size_t e = 0; e < bins_; ++e) {
    const double a = -kPi + static_cast<double>(e) * bin_step_;
    edge_cos_[e] = std::cos(a);
    edge_sin_[e] = std::sin(a);
  }

  slices_ = static_cast<std::size_t>(std::floor(params_.max_range_m / params_.ground_slice_m)) + 1;
  inv_ground_slice_ = 1.0 / params_.ground_slice_m;
  blind_.assign(bins_, 0);
  obstacle_range_.assign(bins_, 0.0f);
  ground_range_.assign(bins_, kNoGround);
  free_range_.assign(bins_, 0.0f);
  free_hi_q_.assign(bins_, 0);
  fill_limit_q_.assign(bins_, 0xFFFFu);
  shadowed_.assign(bins_, 0);
  far_limit_.assign(bins_, 0.0f);
  far_q_.assign(bins_, 0);
  near_lo_.assign(bins_, static_cast<float>(near_limit_));
  near_lo_q_.assign(bins_, free_lo_q_);
  ring_end_bin_.assign(bins_, 0.0f);
  far_base_.assign(bins_, 0.0f);
  unswept_.assign(bins_, 0);
  center_cos_.resize(bins_);
  center_sin_.resize(bins_);
  for (std::size_t b = 0; b < bins_; ++b) {
    center_cos_[b] = std::cos(binAzimuth(b));
    center_sin_[b] = std::sin(binAzimuth(b));
  }
  slice_sum_.assign(bins_ * slices_, 0.0f);
  slice_count_.assign(bins_ * slices_, 0);
  slice_bits_.assign(bins_, 0);
  occupied_cells_.resize(1u << 17);  // a VLP-32C scan is < 60k points; a bigger cloud grows this once
  if (params_.speckle_kernel_cells >= 3) {
    mask_a_.assign(n, 0);
    mask_b_.assign(n, 0);
  }
  if (params_.temporal_fusion) {
    log_odds_.assign(n, 0.0f);
    log_odds_scratch_.assign(n, 0.0f);
  }
  const std::size_t max_vertices = 2 * bins_ + 4;
  poly_x_.resize(max_vertices);
  poly_y_.resize(max_vertices);
  poly_angle_.resize(max_vertices);
  poly_prev_.resize(max_vertices);
  poly_next_.resize(max_vertices);
  poly_key_.resize(max_vertices);
  poly_removed_.resize(max_vertices);
  heap_.reserve(3 * max_vertices);  // initial entries + at most two re-pushes per removal
  run_start_.resize(bins_);
  run_radius_.resize(bins_);
  free_polygon_.reserve(max_vertices);
  fov_outer_.reserve(3 * bins_ + 4);
  fov_hole_.reserve(bins_ + 4);
  fov_ring_.reserve(6 * bins_ + 8);
}

void FreeSpaceEstimator::setGroundHeightFunction(GroundHeightFn ground_height) {
  ground_height_ = std::move(ground_height);
}

double FreeSpaceEstimator::binAzimuth(std::size_t bin) const {
  return -kPi + (static_cast<double>(bin) + 0.5) * bin_step_;
}

// A scan comes column by column: the previous point's bin, tested against its two edges, saves the atan.
struct FreeSpaceEstimator::BinCache {
  explicit BinCache(const FreeSpaceEstimator& e)
      : est(e),
        last(e.bins_),
        blind(e.blind_.data()),
        min_r(static_cast<float>(e.params_.min_range_m)),
        max_r(static_cast<float>(e.params_.max_range_m)) {}
  /// Bin of point j of @p run (PointTransform::applyRun), in scan order (the cache follows the scan). False when
  /// the point is not to be used: no finite transform, outside [min_range, max_range] or in a blind bin.
  bool locate(const PointRun& run, std::size_t j, std::size_t* bin) {
    if (run.valid[j] == 0) return false;
    *bin = binOf(run.dx[j], run.dy[j], run.atan_bin[j]);
    return blind[*bin] == 0;
  }
  /// The point's bin: `last` while the point is within its edges, else the bin by fastAtan2 (@p atan_bin). When
  /// that is `last` anyway the edge test cannot change the answer and is skipped (most points).
  std::size_t binOf(float dx, float dy, std::size_t atan_bin) {
    if (atan_bin == last) return last;
    const bool same = static_cast<double>(dy) * cos_lo - static_cast<double>(dx) * sin_lo >= 0.0 &&
                      static_cast<double>(dy) * cos_hi - static_cast<double>(dx) * sin_hi < 0.0;
    if (same) return last;
    last = atan_bin;
    const std::size_t hi = last + 1 == est.bins_ ? 0 : last + 1;
    cos_lo = est.edge_cos_[last];
    sin_lo = est.edge_sin_[last];
    cos_hi = est.edge_cos_[hi];
    sin_hi = est.edge_sin_[hi];
    return last;
  }
  const FreeSpaceEstimator& est;
  std::size_t last;
  const std::uint8_t* blind;
  float min_r, max_r;                                             // [m]
  double cos_lo = 0.0, sin_lo = 0.0, cos_hi = 0.0, sin_hi = 0.0;  // edges of `last` (none yet: all zero fails)
};

std::size_t FreeSpaceEstimator::binOf(double azimuth_rad) const {
  return AzimuthBins{inv_bin_step_, bins_}.of(azimuth_rad);
}

double FreeSpaceEstimator::groundShadowRadius(double lowest_elevation_rad, double sensor_height_m) {
  if (!std::isfinite(lowest_elevation_rad) || !std::isfinite(sensor_height_m) || sensor_height_m < 0.0) {
    throw InvalidArgument("groundShadowRadius: needs a finite elevation and a finite height >= 0");
  }
  if (lowest_elevation_rad >= 0.0) return kInf;
  return sensor_height_m / std::tan(-lowest_elevation_rad);
}

void FreeSpaceEstimator::reset() {
  fusion_primed_ = false;
  std::fill(log_odds_.begin(), log_odds_.end(), 0.0f);
}

void FreeSpaceEstimator::update(const PointCloudView& obstacles, const PointCloudView& ground,
                                const Eigen::Isometry3d& sensor_in_map, std::int64_t stamp_ns,
                                const std::vector<PoseKnot>& sweep) {
  if (!sensor_in_map.matrix().allFinite()) throw InvalidArgument("FreeSpaceEstimator::update: non-finite pose");
  // The window origin is a cell index computed from the position: a far one overflows it.
  if (!usableCoordinate(sensor_in_map.translation().x()) || !usableCoordinate(sensor_in_map.translation().y())) {
    throw InvalidArgument("FreeSpaceEstimator::update: sensor position beyond " + std::to_string(kMaxCoordinateM) +
                          " m");
  }
  if ((obstacles.count > 0 && obstacles.data == nullptr) || (ground.count > 0 && ground.data == nullptr)) {
    throw InvalidArgument("FreeSpaceEstimator::update: a point cloud view has points but no data");
  }
  for (const PoseKnot& k : sweep) {
    if (!std::isfinite(k.t_s) || !k.sensor_in_fixed.matrix().allFinite()) {
      throw InvalidArgument("FreeSpaceEstimator::update: non-finite sweep pose");
    }
  }
  prepareFrame(sensor_in_map);
  binGround(ground, sensor_in_map, sweep);
  computeLimits(sensor_in_map, sweep);
  binObstacles(obstacles, sensor_in_map);
  finishBins();
  classifyCells();
  cleanUp();
  fuse(stamp_ns);
  buildFieldOfView();
  buildFreePolygon();
}

void FreeSpaceEstimator::prepareFrame(const Eigen::Isometry3d& sensor_in_map) {
  stats_ = FreeSpaceStats();
  const Eigen::Vector3d s = sensor_in_map.translation();
  const Eigen::Matrix3d r = sensor_in_map.linear();
  const double sensor_yaw = std::atan2(r(1, 0), r(0, 0));
  // Snapping the origin to the global lattice makes consecutive windows share cell boundaries; the polar origin
  // (window centre) is then within half a cell of the sensor on each axis.
  const double res = params_.resolution_m;
  origin_ix_ = std::llround(s.x() / res - 0.5 * nx_);
  origin_iy_ = std::llround(s.y() / res - 0.5 * ny_);
  grid_.origin_x_m = static_cast<double>(origin_ix_) * res;
  grid_.origin_y_m = static_cast<double>(origin_iy_) * res;
  polar_origin_ = Point2(grid_.origin_x_m + 0.5 * nx_ * res, grid_.origin_y_m + 0.5 * ny_ * res);

  // Blind sectors are fixed to the sensor, bins to the fixed frame.
  for (std::size_t b = 0; b < bins_; ++b) {
    const double a = binAzimuth(b) - sensor_yaw;
    std::uint8_t blind = 0;
    for (const AzimuthSector& sector : params_.blind_sectors) blind |= sectorContains(sector, a) ? 1 : 0;
    blind_[b] = blind;
  }
  std::fill(obstacle_range_.begin(), obstacle_range_.end(), std::numeric_limits<float>::infinity());
  std::fill(ground_range_.begin(), ground_range_.end(), kNoGround);
  // Clear only the slices the last frame used.
  for (std::size_t b = 0; b < bins_; ++b) {
    for (std::uint64_t bits = slice_bits_[b]; bits != 0; bits &= bits - 1) {
      const std::size_t k = b * slices_ + static_cast<std::size_t>(__builtin_ctzll(bits));
      slice_sum_[k] = 0.0f;
      slice_count_[k] = 0;
    }
    slice_bits_[b] = 0;
  }
  near_ground_sum_ = 0.0;
  near_ground_count_ = 0;
  occupied_count_ = 0;
}

void FreeSpaceEstimator::binGround(const PointCloudView& ground, const Eigen::Isometry3d& sensor_in_map,
                                   const std::vector<PoseKnot>& sweep) {
  // Along the sweep: the first and last ground returns and the one nearest a quarter of the sweep place its start,
  // end and spin (followSweep). Ground only: the objects stage sets the time of moved road users' points to 0.
  const bool timed = !sweep.empty() && ground.hasTime();
  first_ = SweepMark{kInf, 0.0f, 0.0f};
  last_ = SweepMark{-kInf, 0.0f, 0.0f};
  quarter_ = SweepMark{kInf, 0.0f, 0.0f};
  const double quarter_t = timed ? sweep.front().t_s + 0.25 * (sweep.back().t_s - sweep.front().t_s) : 0.0;
  double quarter_gap = kInf;
  const XyzReader in(ground);
  const PointTransform tf(sensor_in_map, polar_origin_);
  const float inv_slice = static_cast<float>(inv_ground_slice_);
  const float near_r = static_cast<float>(params_.near_ground_radius_m);
  const std::size_t last_slice = slices_ - 1, slices = slices_;
  const bool estimate = !ground_height_;
  float* ground_range = ground_range_.data();
  float* slice_sum = slice_sum_.data();
  std::uint16_t* slice_count = slice_count_.data();
  std::uint64_t* slice_bits = slice_bits_.data();
  std::size_t ignored = 0, used = 0, near_count = 0, under_count = 0;
  BinCache bin_cache(*this);
  double near_sum = 0.0, under_sum = 0.0;
  const float under_r = static_cast<float>(under_radius_);
  const AzimuthBins azimuth_bins{inv_bin_step_, bins_};
  PointRun run;
  for (std::size_t i0 = 0; i0 < ground.count; i0 += PointRun::kSize) {
    const std::size_t n = std::min(PointRun::kSize, ground.count - i0);
    tf.applyRun(in, i0, n, bin_cache.min_r, bin_cache.max_r, azimuth_bins, &run);
    for (std::size_t j = 0; j < n; ++j) {
      std::size_t b = 0;
      if (!bin_cache.locate(run, j, &b)) {
        ++ignored;
        continue;
      }
      const std::size_t i = i0 + j;
      const float dx = run.dx[j], dy = run.dy[j], pz = run.pz[j], range = run.range[j];
      ++used;
      ground_range[b] = std::max(ground_range[b], range);
      if (timed) {
        const double t = ground.time(i);  // NaN fails every comparison
        if (t < first_.t) first_ = SweepMark{t, dx, dy};
        if (t > last_.t) last_ = SweepMark{t, dx, dy};
        if (std::fabs(t - quarter_t) < quarter_gap) {
          quarter_gap = std::fabs(t - quarter_t);
          quarter_ = SweepMark{t, dx, dy};
        }
      }
      if (estimate) {
        const std::size_t s = std::min(last_slice, static_cast<std::size_t>(range * inv_slice));
        const std::size_t k = b * slices + s;
        slice_sum[k] += pz;
        if (slice_count[k] < 65535) ++slice_count[k];
        slice_bits[b] |= std::uint64_t{1} << s;
        if (range < near_r) {
          near_sum += pz;
          ++near_count;
        }
        if (range < under_r) {
          under_sum += pz;
          ++under_count;
        }
      }
    }
  }
  stats_.points_ignored += ignored;
  stats_.ground_points_used = used;
  fallback_ground_z_ = near_count > 0 ? near_sum / static_cast<double>(near_count)
                                      : sensor_in_map.translation().z() - params_.fallback_sensor_height_m;
  ground_under_sensor_z_ = under_count > 0 ? under_sum / static_cast<double>(under_count) : fallback_ground_z_;
}

void FreeSpaceEstimator::computeLimits(const Eigen::Isometry3d& sensor_in_map, const std::vector<PoseKnot>& sweep) {
  // H from tf's sensor z over the local ground under the sensor: the ground function there, else the mean of the
  // ground returns within under_radius_ (the steepest beams' ring, the road around the car: the 15 m disc of the
  // fallback ground also holds raised sidewalks), else the 15 m mean, else the configured height.
  const Eigen::Vector3d s = sensor_in_map.translation();
  const double ground_z = ground_height_ ? ground_height_(s.x(), s.y()) : ground_under_sensor_z_;
  const double height = std::isfinite(ground_z) ? s.z() - ground_z : params_.fallback_sensor_height_m;
  const FieldOfViewLimits l = fieldOfViewLimits(params_.beam_elevations_rad, height, params_.max_range_m,
                                                params_.min_range_m, params_.min_road_user_height_m);
  stats_.fov = l;
  near_limit_ = l.near_m;
  ring_end_ = l.ring_end_m;
  free_lo_q_ = static_cast<std::uint16_t>(std::min(65535L, std::lround(near_limit_ / range_quantum_)));
  sweep_followed_ = followSweep(sweep, l);
  stats_.sweep_followed = sweep_followed_;
  if (!sweep_followed_) {
    std::fill(near_lo_.begin(), near_lo_.end(), static_cast<float>(near_limit_));
    std::fill(near_lo_q_.begin(), near_lo_q_.end(), free_lo_q_);
    std::fill(ring_end_bin_.begin(), ring_end_bin_.end(), static_cast<float>(ring_end_));
    std::fill(unswept_.begin(), unswept_.end(), 0);
    near_floor_min_ = std::max(near_limit_, params_.resolution_m);
  }
  // Per bin: r_far, raised to a ground return more than a cell beyond it (the road is seen there: ground falling
  // away). A cell's margin keeps range noise at r_far from turning the FOV into a fine staircase.
  const float far = static_cast<float>(std::max(l.far_m, l.near_m));
  const float res = static_cast<float>(params_.resolution_m);
  const float max_r = static_cast<float>(params_.max_range_m);
  for (std::size_t b = 0; b < bins_; ++b) {
    float f = 0.0f;
    if (blind_[b] == 0 && unswept_[b] == 0) {
      f = sweep_followed_ ? far_base_[b] : far;
      if (ground_range_[b] > f + res) {
        f = std::min(max_r, ground_range_[b]);
        ++stats_.bins_far_raised;
      }
    }
    far_limit_[b] = f;
    far_q_[b] = static_cast<std::uint16_t>(std::min(65535L, std::lround(f / range_quantum_)));
  }
}

bool FreeSpaceEstimator::followSweep(const std::vector<PoseKnot>& sweep, const FieldOfViewLimits& l) {
  if (sweep.empty() || !(first_.t < last_.t) || !std::isfinite(quarter_.t)) return false;
  const double t0 = first_.t, span = last_.t - first_.t;
  const double quarter = (quarter_.t - t0) / span;
  if (!(quarter > 0.05 && quarter < 0.45)) return false;  // no return near a quarter of the sweep: no spin
  // The sensor's offset from its stamp position at kSamples + 1 times over the ground returns' span (the disc
  // centres, about the polar origin as the stamp's near disc), linear in between.
  constexpr int kSamples = 72;
  const Eigen::Vector3d ref = interpolatePose(sweep, 0.0).translation();
  double cx[kSamples + 1], cy[kSamples + 1];
  double travel = 0.0;
  for (int j = 0; j <= kSamples; ++j) {
    const Eigen::Vector3d c = interpolatePose(sweep, t0 + span * j / kSamples).translation() - ref;
    cx[j] = c.x();
    cy[j] = c.y();
    travel = std::max(travel, std::hypot(c.x(), c.y()));
  }
  auto yawOf = [](const Eigen::Isometry3d& p) { return std::atan2(p.linear()(1, 0), p.linear()(0, 0)); };
  auto wrap = [](double a) { return positiveAngle(a + kPi) - kPi; };
  const double turn = wrap(yawOf(interpolatePose(sweep, last_.t)) - yawOf(interpolatePose(sweep, t0)));
  // A still sensor (tf's interpolation of a constant pose may jitter in the last bits): the FOV about the stamp
  // pose, unchanged. A micrometre and a microradian move no cell (0.2 m) and no bin (3.5 mrad).
  if (travel < 1e-6 && std::fabs(turn) < 1e-6) return false;
  stats_.sweep_travel_m = travel;
  // The beam's fixed-frame direction at a mark's time: from the sensor then to the return.
  auto direction = [&](const SweepMark& m) {
    const Eigen::Vector3d c = interpolatePose(sweep, m.t).translation();
    return std::atan2(m.dy - (c.y() - polar_origin_.y()), m.dx - (c.x() - polar_origin_.x()));
  };
  const double start = direction(first_);
  const double spin = wrap(direction(quarter_) - start) > 0.0 ? 1.0 : -1.0;  // counter-clockwise: +1
  // Azimuth swept from the first to the last return in the spin's direction: a revolution less one column, plus
  // the ego's turn with the spin (more than 2 pi when it turns with it).
  double swept = positiveAngle(spin * (direction(last_) - start));
  const double expected = kTwoPi + spin * turn;
  if (std::fabs(swept + kTwoPi - expected) < std::fabs(swept - expected)) swept += kTwoPi;
  if (!(swept > 0.0)) return false;
  // Turning against the spin, the beam covers 2 pi - |turn| in the fixed frame: the wedge just before the start
  // (in the spin's direction) is not swept in this scan. Its sides are the start ray from the sensor at the first
  // return and the end ray from it at the last, but bins are about the polar origin: each side is placed where it
  // crosses r_far / 2, so that it is within the sensor's offset from the origin (< 0.15 m) of the true side all the
  // way to r_far. Unswept: the swept angle, signed about the start, in (wedge_lo, wedge_hi).
  const double r_near = near_limit_, r_ring = ring_end_, r_far = std::max(l.far_m, l.near_m);
  const double against = -spin * turn;
  double wedge_lo = 0.0, wedge_hi = 0.0;
  if (against > 0.0) {
    auto side = [&](double t, double azimuth) {
      const Eigen::Vector3d c = interpolatePose(sweep, t).translation();
      const double x = c.x() - polar_origin_.x() + 0.5 * r_far * std::cos(azimuth);
      const double y = c.y() - polar_origin_.y() + 0.5 * r_far * std::sin(azimuth);
      return wrap(spin * (std::atan2(y, x) - start));
    };
    wedge_hi = side(t0, start);
    wedge_lo = side(last_.t, start - spin * against);
  }
  const double res = params_.resolution_m;
  near_floor_min_ = kInf;
  double a = positiveAngle(spin * (binAzimuth(0) - start));  // swept angle at bin b's centre
  for (std::size_t b = 0; b < bins_; ++b) {
    double lo = r_near, ring = r_ring, far = 0.0;
    const double signed_a = a > kPi ? a - kTwoPi : a;
    unswept_[b] = signed_a > wedge_lo && signed_a < wedge_hi ? 1 : 0;
    if (unswept_[b] != 0) {
      ++stats_.bins_unswept;
    } else {
      lo = ring = kInf;
      // Each pass of the beam over the bin (two where the turn is with the spin): where the bin's ray from the
      // polar origin leaves the circles about the sensor then; the union of what the passes saw counts.
      const double ux = center_cos_[b], uy = center_sin_[b];
      for (double ai = a;; ai += kTwoPi) {
        const double f = std::min(1.0, ai / swept) * kSamples;
        const int j = std::min(kSamples - 1, static_cast<int>(f));
        const double w = f - j;
        const double x = cx[j] + w * (cx[j + 1] - cx[j]), y = cy[j] + w * (cy[j + 1] - cy[j]);
        const double along = x * ux + y * uy, q = along * along - (x * x + y * y);
        auto leave = [&](double r) { return along + std::sqrt(std::max(0.0, r * r + q)); };
        lo = std::min(lo, leave(r_near));
        ring = std::min(ring, leave(r_ring));
        far = std::max(far, leave(r_far));
        if (ai + kTwoPi > swept) break;
      }
      lo = std::max(0.0, lo);
    }
    near_lo_[b] = static_cast<float>(lo);
    near_lo_q_[b] = static_cast<std::uint16_t>(std::min(65535L, std::lround(lo / range_quantum_)));
    ring_end_bin_[b] = static_cast<float>(std::max(lo, ring));
    far_base_[b] = static_cast<float>(std::max(lo, far));
    near_floor_min_ = std::min(near_floor_min_, std::max(lo, res));
    a += spin * bin_step_;
    if (a >= kTwoPi) a -= kTwoPi;
    if (a < 0.0) a += kTwoPi;
  }
  return true;
}

float FreeSpaceEstimator::localGround(std::size_t bin, float range_m, double x_m, double y_m) const {
  if (ground_height_) return static_cast<float>(ground_height_(x_m, y_m));
  const std::uint64_t bits = slice_bits_[bin];
  if (bits == 0) return static_cast<float>(fallback_ground_z_);
  // The nearest non-empty slice at or in front of the point (the ground the beams to it passed over), else the
  // nearest one behind it.
  const std::size_t s =
      std::min(slices_ - 1, static_cast<std::size_t>(range_m * static_cast<float>(inv_ground_slice_)));
  const std::uint64_t in_front = bits & ((std::uint64_t{2} << s) - 1);  // s <= 62: no overflow
  const std::size_t k =
      bin * slices_ + static_cast<std::size_t>(in_front != 0 ? 63 - __builtin_clzll(in_front) : __builtin_ctzll(bits));
  return slice_sum_[k] / static_cast<float>(slice_count_[k]);
}

void FreeSpaceEstimator::binObstacles(const PointCloudView& obstacles, const Eigen::Isometry3d& sensor_in_map) {
  const XyzReader in(obstacles);
  const PointTransform tf(sensor_in_map, polar_origin_);
  const float min_h = static_cast<float>(params_.min_obstacle_height_m);
  const float max_h = static_cast<float>(params_.max_obstacle_height_m);
  const float inv_res = static_cast<float>(1.0 / params_.resolution_m);
  // Cell coordinates from the polar origin: it is the window centre.
  const float half_x = 0.5f * static_cast<float>(nx_), half_y = 0.5f * static_cast<float>(ny_);
  const float nx = static_cast<float>(nx_), ny = static_cast<float>(ny_);
  const CellMap cell_map{inv_res, half_x, half_y, nx, ny, nx_};
  const double ox = polar_origin_.x(), oy = polar_origin_.y();
  const float inv_slice = static_cast<float>(inv_ground_slice_);
  const bool by_function = static_cast<bool>(ground_height_);
  if (occupied_cells_.size() < obstacles.count) occupied_cells_.resize(obstacles.count);  // a bigger cloud only
  std::uint32_t* occupied = occupied_cells_.data();
  std::size_t n_occupied = 0;
  float* obstacle_range = obstacle_range_.data();
  std::size_t ignored = 0, below = 0, above = 0, in_band = 0;
  BinCache bin_cache(*this);
  std::size_t cached_bin = bins_;
  std::uint32_t cached_slice = kNoKey;
  float cached_ground = 0.0f;
  const AzimuthBins azimuth_bins{inv_bin_step_, bins_};
  PointRun run;
  for (std::size_t i0 = 0; i0 < obstacles.count; i0 += PointRun::kSize) {
    const std::size_t n = std::min(PointRun::kSize, obstacles.count - i0);
    tf.applyRun(in, i0, n, bin_cache.min_r, bin_cache.max_r, azimuth_bins, &run, &cell_map);
    for (std::size_t j = 0; j < n; ++j) {
      std::size_t b = 0;
      if (!bin_cache.locate(run, j, &b)) {
        ++ignored;
        continue;
      }
      const float dx = run.dx[j], dy = run.dy[j], range = run.range[j];
      // Consecutive points are mostly one column on one surface: same bin and slice, same ground.
      const auto slice = static_cast<std::uint32_t>(range * inv_slice);
      if (b != cached_bin || slice != cached_slice) {
        cached_ground = localGround(b, range, ox + dx, oy + dy);
        cached_bin = b;
        cached_slice = by_function ? kNoKey : slice;  // a ground function depends on x, y: no caching
      }
      const float h = run.pz[j] - cached_ground;
      if (h < min_h) {
        ++below;
        continue;
      }
      if (h > max_h) {
        ++above;
        continue;
      }
      ++in_band;
      obstacle_range[b] = std::min(obstacle_range[b], range);
      if (run.cell[j] != PointRun::kOutside) occupied[n_occupied++] = run.cell[j];
    }
  }
  occupied_count_ = n_occupied;
  stats_.points_ignored += ignored;
  stats_.obstacle_points_below_band = below;
  stats_.obstacle_points_above_band = above;
  stats_.obstacle_points_in_band = in_band;
}

void FreeSpaceEstimator::finishBins() {
  // What the sweep never pointed at is out of the FOV like a blind sector (its points were binned all the same:
  // obstacles are Occupied wherever their points fall).
  if (sweep_followed_) {
    for (std::size_t b = 0; b < bins_; ++b) blind_[b] |= static_cast<std::uint8_t>(unswept_[b] << 1);
  }
  // Free range per bin; -1 marks "no return" until gaps are filled.
  for (std::size_t b = 0; b < bins_; ++b) {
    float fe = -1.0f;
    shadowed_[b] = 0;
    if (blind_[b] != 0) {
      fe = 0.0f;
    } else if (std::isfinite(obstacle_range_[b])) {
      fe = obstacle_range_[b];
      shadowed_[b] = 1;
      ++stats_.bins_with_obstacle;
    } else if (ground_range_[b] != kNoGround) {
      fe = ground_range_[b];
      ++stats_.bins_ground_only;
    }
    free_range_[b] = fe;
  }
  // Near ring: a bin with returns and no obstacle in it is free through the ring where no ground is seen (a road
  // user taller than min_road_user_height_m there would have been hit). Before gap filling, so filled bins inherit.
  for (std::size_t b = 0; b < bins_; ++b) {
    if (free_range_[b] > 0.0f && !std::isfinite(obstacle_range_[b]))
      free_range_[b] = std::max(free_range_[b], ring_end_bin_[b]);
  }
  if (params_.fill_single_bin_gaps) {
    // A filled bin has two neighbours with returns, so it is never the neighbour of another gap: in place is safe.
    for (std::size_t b = 0; b < bins_; ++b) {
      if (free_range_[b] >= 0.0f) continue;
      // Blind bins hold 0 and gaps -1, so > 0 means "a bin with returns".
      const float prev = free_range_[(b + bins_ - 1) % bins_], next = free_range_[(b + 1) % bins_];
      if (prev > 0.0f && next > 0.0f) {
        free_range_[b] = std::min(prev, next);
        shadowed_[b] = 1;  // the shorter neighbour may end at an obstacle: no closing beyond it either
        ++stats_.bins_gap_filled;
      }
    }
  }
  for (std::size_t b = 0; b < bins_; ++b) {
    if (free_range_[b] < 0.0f) {
      free_range_[b] = 0.0f;
      ++stats_.bins_empty;
    }
    // Nothing free beyond the field of view: there it is Unknown, not Free (nor Hidden).
    free_range_[b] = std::min(free_range_[b], far_limit_[b]);
    free_hi_q_[b] = static_cast<std::uint16_t>(std::min(65535L, std::lround(free_range_[b] / range_quantum_)));
    fill_limit_q_[b] = shadowed_[b] != 0 ? free_hi_q_[b] : static_cast<std::uint16_t>(0xFFFFu);
  }
}

namespace {

/// Minimum and maximum of a circular array over intervals of bins in O(1) (a sparse table: level k holds the min /
/// max of the 2^k values from each position, over the array written twice so that no interval wraps). Exact, like
/// the scan it replaces: a block's bins span up to half a revolution, so scanning them cost ~1 M instructions per
/// frame on the default grid. Thread-local scratch: the estimator keeps no state in it between calls.
class RangeMinMax {
 public:
  /// @p values: n entries; intervals up to @p max_len long (<= n) are queried.
  void build(const std::uint16_t* values, std::size_t n, std::size_t max_len) {
    n_ = n;
    levels_ = 1;
    while ((std::size_t{1} << levels_) <= max_len) ++levels_;
    const std::size_t width = 2 * n;
    min_.resize(levels_ * width);
    max_.resize(levels_ * width);
    for (std::size_t i = 0; i < width; ++i) min_[i] = max_[i] = values[i < n ? i : i - n];
    for (std::size_t k = 1; k < levels_; ++k) {
      const std::size_t half = std::size_t{1} << (k - 1);
      const std::uint16_t* pmin = min_.data() + (k - 1) * width;
      const std::uint16_t* pmax = max_.data() + (k - 1) * width;
      std::uint16_t* qmin = min_.data() + k * width;
      std::uint16_t* qmax = max_.data() + k * width;
      const std::size_t end = width - half;
      for (std::size_t i = 0; i < end; ++i) {
        qmin[i] = std::min(pmin[i], pmin[i + half]);
        qmax[i] = std::max(pmax[i], pmax[i + half]);
      }
    }
  }
  /// Min and max over the @p len (>= 1, <= max_len) values from @p first (< n) on, wrapping.
  void query(std::size_t first, std::size_t len, std::uint32_t* lo, std::uint32_t* hi) const {
    const std::size_t k = static_cast<std::size_t>(63 - __builtin_clzll(static_cast<unsigned long long>(len)));
    const std::size_t width = 2 * n_;
    const std::size_t a = k * width + first, b = k * width + first + len - (std::size_t{1} << k);
    *lo = std::min(min_[a], min_[b]);
    *hi = std::max(max_[a], max_[b]);
  }

 private:
  std::size_t n_ = 0, levels_ = 0;
  std::vector<std::uint16_t> min_, max_;
};

}  // namespace

void FreeSpaceEstimator::classifyCells() {
  // The bins of a block are one counter-clockwise interval of at most half a revolution (constructor).
  thread_local RangeMinMax hi_range, lo_range;
  const std::size_t max_len = std::min(bins_, bins_ / 2 + 1);
  hi_range.build(free_hi_q_.data(), bins_, max_len);
  if (sweep_followed_) lo_range.build(near_lo_q_.data(), bins_, max_len);
  for (std::size_t k = 0; k < blocks_.size(); ++k) {
    const PolarBlock& b = blocks_[k];
    std::uint8_t state = kBlockMixed;
    if (b.bin_count != 0) {
      std::uint32_t h_min = 0, h_max = 0, lo_min = free_lo_q_, lo_max = free_lo_q_;
      hi_range.query(b.bin_lo, b.bin_count, &h_min, &h_max);
      if (sweep_followed_) lo_range.query(b.bin_lo, b.bin_count, &lo_min, &lo_max);  // per-bin near limits
      if (b.r_min_q >= h_max || b.r_max_q < lo_min) {
        state = kBlockUnknown;
      } else if (b.r_min_q >= lo_max && b.r_max_q < h_min) {
        state = kBlockFree;
      }
    }
    block_state_[k] = state;
  }
  for (std::uint32_t by = 0; by < bny_; ++by) classifyBlockRow(by);
  std::int8_t* out = grid_.cells.data();
  for (std::size_t i = 0; i < occupied_count_; ++i) out[occupied_cells_[i]] = LocalOccupancyGrid::kOccupied;
}

void FreeSpaceEstimator::classifyBlockRow(std::uint32_t block_row) {
  // Runs of blocks of one state, found once for the block row's 16 cell rows: far from the free border a row is a
  // few memsets; mixed runs are classified cell by cell.
  struct Run {
    std::uint32_t x0, x1;
    std::uint8_t state;
  };
  thread_local std::vector<Run> runs_of_thread;
  std::vector<Run>& runs = runs_of_thread;  // one TLS lookup (a call in a shared library), not one per use
  runs.clear();
  const std::uint8_t* states = block_state_.data() + static_cast<std::size_t>(block_row) * bnx_;
  for (std::uint32_t bx = 0; bx < bnx_;) {
    std::uint32_t end = bx + 1;
    while (end < bnx_ && states[end] == states[bx]) ++end;
    runs.push_back(Run{bx * kBlock, std::min(nx_, end * kBlock), states[bx]});
    bx = end;
  }
  // The near limit per bin along the sweep, else the frame's one (one load less per cell: the static path).
  auto classify = [this, block_row, &runs](auto per_bin) {
    constexpr bool kPerBin = decltype(per_bin)::value;
    const std::uint16_t* hi = free_hi_q_.data();
    const std::uint16_t* lo = near_lo_q_.data();
    const std::uint32_t lo_frame = free_lo_q_;
    const std::uint32_t y0 = block_row * kBlock, y1 = std::min(ny_, y0 + kBlock);
    for (std::uint32_t y = y0; y < y1; ++y) {
      std::int8_t* row = grid_.cells.data() + static_cast<std::size_t>(y) * nx_;
      const std::uint32_t* table = polar_.data() + static_cast<std::size_t>(y) * nx_;
      for (const Run& r : runs) {
        if (r.state != kBlockMixed) {
          std::memset(row + r.x0, r.state == kBlockFree ? LocalOccupancyGrid::kFree : LocalOccupancyGrid::kUnknown,
                      r.x1 - r.x0);
          continue;
        }
        // One table word, one bin lookup (L1-resident) and one byte store per cell.
        for (std::uint32_t x = r.x0; x < r.x1; ++x) {
          const std::uint32_t v = table[x];
          const std::uint32_t range = v >> 16;
          const std::uint32_t near = kPerBin ? lo[v & 0xFFFFu] : lo_frame;
          const bool free = range >= near && range < hi[v & 0xFFFFu];
          row[x] = free ? LocalOccupancyGrid::kFree : LocalOccupancyGrid::kUnknown;
        }
      }
    }
  };
  if (sweep_followed_) {
    classify(std::true_type{});
  } else {
    classify(std::false_type{});
  }
}

void FreeSpaceEstimator::cleanUp() {
  const int k = params_.speckle_kernel_cells;
  if (k < 3) return;
  // Only the bounding box of the blocks holding free cells can change (plus the kernel's reach): in a street
  // that is a small part of the window.
  std::uint32_t bx0 = bnx_, bx1 = 0, by0 = bny_, by1 = 0;
  for (std::uint32_t by = 0; by < bny_; ++by) {
    for (std::uint32_t bx = 0; bx < bnx_; ++bx) {
      if (block_state_[static_cast<std::size_t>(by) * bnx_ + bx] == kBlockUnknown) continue;
      bx0 = std::min(bx0, bx);
      bx1 = std::max(bx1, bx);
      by0 = std::min(by0, by);
      by1 = std::max(by1, by);
    }
  }
  if (bx0 > bx1) return;
  const long margin = k / 2 + 1;
  const long x0 = std::max(0L, static_cast<long>(bx0 * kBlock) - margin);
  const long y0 = std::max(0L, static_cast<long>(by0 * kBlock) - margin);
  const long x1 = std::min(static_cast<long>(nx_), static_cast<long>((bx1 + 1) * kBlock) + margin);
  const long y1 = std::min(static_cast<long>(ny_), static_cast<long>((by1 + 1) * kBlock) + margin);
  const cv::Rect roi(static_cast<int>(x0), static_cast<int>(y0), static_cast<int>(x1 - x0), static_cast<int>(y1 - y0));
  // Restricted to the FOV so that the closing cannot fill the apex of a blind sector near the sensor, and never
  // behind an obstacle of the cell's own bin: the shadow of a pedestrian or a pole far away is a few cells wide,
  // as narrow as a speckle, but it is hidden space, and calling it Free is the unsafe error.
  stats_.speckle_cells_filled = closeSpeckles(grid_, k, roi, mask_a_.data(), mask_b_.data(), [this](std::size_t i) {
    return cellInFieldOfView(i) && (polar_[i] >> 16) < fill_limit_q_[polar_[i] & 0xFFFFu];
  });
}

bool FreeSpaceEstimator::cellInFieldOfView(std::size_t index) const {
  if (index >= polar_.size()) return false;
  const std::uint32_t v = polar_[index];
  const std::uint32_t r = v >> 16;
  return blind_[v & 0xFFFFu] == 0 && r >= near_lo_q_[v & 0xFFFFu] && r <= far_q_[v & 0xFFFFu];
}

bool FreeSpaceEstimator::inFieldOfView(const Point2& p) const {
  const Point2 d = p - polar_origin_;
  const double r = d.norm();
  const std::size_t bin = binOf(std::atan2(d.y(), d.x()));
  const double near = sweep_followed_ ? static_cast<double>(near_lo_[bin]) : near_limit_;
  return blind_[bin] == 0 && r >= near && r <= static_cast<double>(far_limit_[bin]);
}

void FreeSpaceEstimator::shiftLogOdds(long long dx_cells, long long dy_cells) {
  if (dx_cells == 0 && dy_cells == 0) return;
  // New cell (i, j) is old cell (i + dx, j + dy): the window origin moved by (dx, dy) cells.
  std::fill(log_odds_scratch_.begin(), log_odds_scratch_.end(), 0.0f);
  const long long nx = nx_, ny = ny_;
  if (std::llabs(dx_cells) < nx && std::llabs(dy_cells) < ny) {
    const long long i0 = std::max(0LL, -dx_cells), i1 = std::min(nx, nx - dx_cells);
    for (long long j = std::max(0LL, -dy_cells); j < std::min(ny, ny - dy_cells); ++j) {
      const float* src = log_odds_.data() + (j + dy_cells) * nx + i0 + dx_cells;
      std::memcpy(log_odds_scratch_.data() + j * nx + i0, src, static_cast<std::size_t>(i1 - i0) * sizeof(float));
    }
  }
  log_odds_.swap(log_odds_scratch_);
}

void FreeSpaceEstimator::fuse(std::int64_t stamp_ns) {
  if (!params_.temporal_fusion) return;
  if (fusion_primed_ && stamp_ns < last_stamp_ns_) {
    reset();  // a bag restarted or time jumped back: the history belongs to another timeline
    stats_.fusion_reset = true;
  }
  float decay = 0.0f;
  if (fusion_primed_) {
    shiftLogOdds(origin_ix_ - fused_origin_ix_, origin_iy_ - fused_origin_iy_);
    const double dt = 1e-9 * static_cast<double>(stamp_ns - last_stamp_ns_);
    decay = static_cast<float>(std::exp(-dt / params_.fusion_decay_time_s));
  }
  const float l_free = static_cast<float>(params_.log_odds_free);
  const float l_occ = static_cast<float>(params_.log_odds_occupied);
  const float limit = static_cast<float>(params_.log_odds_limit);
  const float threshold = static_cast<float>(params_.log_odds_threshold);
  std::int8_t* cells = grid_.cells.data();
  float* lo = log_odds_.data();
  const std::size_t n = grid_.cells.size();
  for (std::size_t i = 0; i < n; ++i) {
    const std::int8_t c = cells[i];
    const float obs = c == LocalOccupancyGrid::kFree ? l_free : (c == LocalOccupancyGrid::kOccupied ? l_occ : 0.0f);
    const float l = std::min(limit, std::max(-limit, lo[i] * decay + obs));
    lo[i] = l;
    cells[i] = l > threshold ? LocalOccupancyGrid::kOccupied
                             : (l < -threshold ? LocalOccupancyGrid::kFree : LocalOccupancyGrid::kUnknown);
  }
  fusion_primed_ = true;
  last_stamp_ns_ = stamp_ns;
  fused_origin_ix_ = origin_ix_;
  fused_origin_iy_ = origin_iy_;
}

void FreeSpaceEstimator::buildFieldOfView() {
  fov_outer_.clear();
  fov_hole_.clear();
  const double ox = polar_origin_.x(), oy = polar_origin_.y();
  // Blind runs come down to the smallest near floor (the stamp's near circle unless the FOV follows the sweep).
  const double floor_r = sweep_followed_ ? near_floor_min_ : std::max(near_limit_, params_.resolution_m);
  const std::size_t k =
      std::max<std::size_t>(1, static_cast<std::size_t>(std::floor(params_.fov_vertex_step_rad / bin_step_)));
  // Chords spanning at most k bins lie outside the circle when the vertices are pushed out by 1/cos(half span).
  // (1 + kFovInflation) keeps free vertices at exactly their far limit strictly inside despite rounding.
  const double out = (1.0 + kFovInflation) / std::cos(0.5 * static_cast<double>(k) * bin_step_);
  auto emit = [&](Ring2& ring, std::size_t edge, double radius) {
    edge %= bins_;
    ring.emplace_back(ox + radius * edge_cos_[edge], oy + radius * edge_sin_[edge]);
  };
  // The near boundary at a vertex edge: the stamp's near circle, or along the sweep the largest near limit of the
  // bins its two chords span, pushed out (the unswept near region stays outside the FOV).
  auto nearRadius = [&](std::size_t edge) {
    if (!sweep_followed_) return near_limit_;
    float r = 0.0f;
    for (std::size_t j = 0; j < 2 * k; ++j) r = std::max(r, near_lo_[(edge + bins_ - k + j) % bins_]);
    return static_cast<double>(r) * out;
  };
  if (near_limit_ > 0.0) {
    for (std::size_t e = bins_; e > 0; e -= std::min(e, k)) emit(fov_hole_, e, nearRadius(e));
  }
  // Largest far limit of bins [e, e + len) (modulo bins_), pushed out.
  auto chunkRadius = [&](std::size_t e, std::size_t len) {
    float r = 0.0f;
    for (std::size_t j = 0; j < len; ++j) r = std::max(r, far_limit_[(e + j) % bins_]);
    return std::max(static_cast<double>(r), floor_r) * out;
  };
  // A visible run [e, e + len) as a staircase of chunks of at most k bins: vertices at the chunk edges, two where
  // the radius changes. first/last: the run's end vertices at angles a0/a1 (with the margins below).
  // close: a full circle ends on its first vertex again (the one-ring FOV goes on to the near circle from there).
  auto emitVisible = [&](Ring2& ring, std::size_t e, std::size_t len, bool ends, double a0, double a1, bool close) {
    double prev = chunkRadius(e, std::min(k, len));
    if (ends) {
      ring.emplace_back(ox + prev * std::cos(a0), oy + prev * std::sin(a0));
    } else {
      emit(ring, e, prev);
    }
    for (std::size_t j = k; j < len; j += k) {
      const double r = chunkRadius(e + j, std::min(k, len - j));
      if (r != prev) {
        // A step: the farther chunk reaches kFovAngleMargin into the nearer one, so the free polygon's radial
        // steps at the same edge lie strictly inside (as at blind sectors).
        const double a =
            -kPi + static_cast<double>((e + j) % bins_) * bin_step_ + (r > prev ? -kFovAngleMargin : kFovAngleMargin);
        ring.emplace_back(ox + prev * std::cos(a), oy + prev * std::sin(a));
        ring.emplace_back(ox + r * std::cos(a), oy + r * std::sin(a));
      } else {
        emit(ring, e + j, r);
      }
      prev = r;
    }
    if (ends) {
      ring.emplace_back(ox + prev * std::cos(a1), oy + prev * std::sin(a1));
    } else if (close || prev != chunkRadius(e, std::min(k, len))) {
      emit(ring, e + len, prev);  // closing step of a full circle at edge e
    }
  };
  std::size_t start = bins_;  // an edge where visibility changes
  for (std::size_t e = 0; e < bins_ && start == bins_; ++e) {
    if (blind_[e] != blind_[(e + bins_ - 1) % bins_]) start = e;
  }
  if (start == bins_) {
    if (blind_[0] != 0) {
      for (std::size_t e = 0; e < bins_; e += k) emit(fov_outer_, e, floor_r * out);
    } else {
      emitVisible(fov_outer_, 0, bins_, false, 0.0, 0.0, false);
    }
  } else {
    // Visible runs reach kFovAngleMargin into the neighbouring blind runs: the free polygon's radial steps at the
    // same bin edges then lie strictly inside, not on a collinear FOV edge where rounding decides.
    std::size_t e = start, covered = 0;
    while (covered < bins_) {
      std::size_t len = 1;
      while (len < bins_ - covered && blind_[(e + len) % bins_] == blind_[e % bins_]) ++len;
      const bool visible = blind_[e % bins_] == 0;
      const double margin = visible ? kFovAngleMargin : -kFovAngleMargin;
      const double a0 = -kPi + static_cast<double>(e % bins_) * bin_step_ - margin;
      const double a1 = -kPi + static_cast<double>((e + len) % bins_) * bin_step_ + margin;
      if (visible) {
        emitVisible(fov_outer_, e, len, true, a0, a1, false);
      } else {
        const double radius = floor_r * out;
        fov_outer_.emplace_back(ox + radius * std::cos(a0), oy + radius * std::sin(a0));
        for (std::size_t j = k; j < len; j += k) emit(fov_outer_, e + j, radius);
        fov_outer_.emplace_back(ox + radius * std::cos(a1), oy + radius * std::sin(a1));
      }
      e += len;
      covered += len;
    }
  }

  // One ring for the topic and the characterizer: every visible run a loop near limit -> far limits -> near circle
  // back, the loops joined by bridges P_0 -> P_1 -> ... -> P_n-1 and back (chords inside the near disc).
  fov_ring_.clear();
  if (!(near_limit_ > 0.0)) {
    fov_ring_ = fov_outer_;
    return;
  }
  std::vector<std::pair<std::size_t, std::size_t>>& runs = fov_runs_;  // (first edge, bins) of the visible runs
  runs.clear();
  if (start == bins_) {
    if (blind_[0] == 0) runs.emplace_back(0, bins_);
  } else {
    for (std::size_t e = start, covered = 0; covered < bins_;) {
      std::size_t len = 1;
      while (len < bins_ - covered && blind_[(e + len) % bins_] == blind_[e % bins_]) ++len;
      if (blind_[e % bins_] == 0) runs.emplace_back(e % bins_, len);
      e += len;
      covered += len;
    }
  }
  const bool full = start == bins_;
  auto nearPoint = [&](double a, std::size_t edge) {
    const double r = nearRadius(edge);
    return Point2(ox + r * std::cos(a), oy + r * std::sin(a));
  };
  std::vector<Point2>& anchors = fov_anchors_;
  anchors.clear();
  for (const auto& [e, len] : runs) {
    const double a0 = -kPi + static_cast<double>(e) * bin_step_ - kFovAngleMargin;
    const double a1 = -kPi + static_cast<double>((e + len) % bins_) * bin_step_ + kFovAngleMargin;
    const std::size_t first = fov_ring_.size();
    // Along the sweep the near boundary is not a circle, and a chord between two loops' anchors could leave it:
    // the bridges then run through the polar origin (radial segments of the star-shaped near region).
    if (sweep_followed_ && first > 0) fov_ring_.emplace_back(ox, oy);
    const std::size_t anchor = fov_ring_.size();
    if (full) {
      emit(fov_ring_, e, nearRadius(e));
    } else {
      fov_ring_.push_back(nearPoint(a0, e));
    }
    emitVisible(fov_ring_, e, len, !full, a0, a1, true);
    if (full) {
      emit(fov_ring_, e + len, nearRadius(e + len));  // the anchor again: the way in and out share the ray
    } else {
      fov_ring_.push_back(nearPoint(a1, e + len));
    }
    for (std::size_t j = (len - 1) / k * k; j > 0; j -= k) emit(fov_ring_, e + j, nearRadius(e + j));
    anchors.push_back(fov_ring_[anchor]);
    fov_ring_.push_back(fov_ring_[anchor]);  // back at the anchor: the loop is closed
  }
  if (!anchors.empty()) {
    for (std::size_t j = anchors.size() - 1; j-- > 1;) {  // bridges back
      if (sweep_followed_) fov_ring_.emplace_back(ox, oy);
      fov_ring_.push_back(anchors[j]);
    }
    if (sweep_followed_ && anchors.size() > 1) fov_ring_.emplace_back(ox, oy);
    if (anchors.size() == 1) fov_ring_.pop_back();  // the ring closes on its first vertex anyway
  }
}

double FreeSpaceEstimator::removalKey(std::uint32_t v) const {
  const std::uint32_t p = poly_prev_[v], n = poly_next_[v];
  const double ax = poly_x_[v] - poly_x_[p], ay = poly_y_[v] - poly_y_[p];
  const double bx = poly_x_[n] - poly_x_[v], by = poly_y_[n] - poly_y_[v];
  if (ax * by - ay * bx < 0.0) return kInf;  // reflex: removing it would grow the polygon
  double span = poly_angle_[n] - poly_angle_[p];
  if (span < 0.0) span += kTwoPi;
  if (span >= kMaxChordSpanRad) return kInf;
  const double cx = poly_x_[n] - poly_x_[p], cy = poly_y_[n] - poly_y_[p];
  const double chord = std::sqrt(cx * cx + cy * cy);
  if (chord == 0.0) return kInf;
  return std::fabs(cx * ay - cy * ax) / chord;  // distance of v from the chord p-n
}

void FreeSpaceEstimator::buildFreePolygon() {
  // 1. Runs of consecutive bins whose free ranges differ by at most half the tolerance, narrow enough that the
  //    chord across a run at its smallest range sags by at most half the tolerance. Each run is drawn as that
  //    chord: inside every bin's free range, so the polygon only shrinks (the conservative side for hidden space).
  const double floor_r = std::max(near_limit_, params_.resolution_m);
  const double half_tol = 0.5 * params_.free_polygon_tolerance_m;
  // Free ranges never pass the bin's far limit (finishBins), so the polygon stays inside fieldOfViewOuter().
  // Along the sweep the floor is the bin's own near limit (blind bins: the outer ring's smallest floor).
  auto radius = [&](std::size_t b) {
    if (sweep_followed_) {
      const double fl = std::max(static_cast<double>(near_lo_[b]), params_.resolution_m);
      return blind_[b] != 0 ? near_floor_min_ : std::max(fl, static_cast<double>(free_range_[b]));
    }
    return blind_[b] != 0 ? floor_r : std::max(floor_r, static_cast<double>(free_range_[b]));
  };
  std::size_t runs = 0;
  double run_min = radius(0), run_max = run_min;
  std::size_t run_first = 0;
  for (std::size_t b = 1; b <= bins_; ++b) {
    bool extend = false;
    double r = 0.0;
    if (b < bins_) {
      r = radius(b);
      const double lo = std::min(run_min, r), hi = std::max(run_max, r);
      const double half_width = 0.5 * static_cast<double>(b + 1 - run_first) * bin_step_;
      extend =
          hi - lo <= half_tol && lo * (1.0 - std::cos(half_width)) <= half_tol && 2.0 * half_width < kMaxChordSpanRad;
      if (extend) {
        run_min = lo;
        run_max = hi;
      }
    }
    if (!extend) {
      run_start_[runs] = static_cast<std::uint32_t>(run_first);
      run_radius_[runs] = run_min;
      ++runs;
      run_first = b;
      run_min = run_max = r;
    }
  }

  // 2. Staircase of the runs: the run chords joined by radial steps at the run borders. Vertices go in azimuth
  //    order at radius > 0, every chord spans < pi: star-shaped about the polar origin, hence simple.
  std::uint32_t n = 0;
  auto push = [&](std::size_t edge, double r) {
    poly_x_[n] = r * edge_cos_[edge];
    poly_y_[n] = r * edge_sin_[edge];
    poly_angle_[n] = -kPi + static_cast<double>(edge) * bin_step_;
    ++n;
  };
  double r_prev = run_radius_[runs - 1];
  for (std::size_t j = 0; j < runs; ++j) {
    if (run_radius_[j] != r_prev) push(run_start_[j], r_prev);
    push(run_start_[j], run_radius_[j]);
    r_prev = run_radius_[j];
  }
  if (n < 3) {  // one run all around (a single chord cannot close a ring): split it at a quarter turn
    // Unreachable while runs span < pi/2, kept so that a parameter change cannot produce a degenerate ring.
    for (std::size_t q = 1; q < 4; ++q) push(q * bins_ / 4, run_radius_[0]);
  }
  simplifyFreePolygon(n);
}

void FreeSpaceEstimator::simplifyFreePolygon(std::uint32_t n) {
  // 3. Greedy removal of the convex vertex closest to the chord of its neighbours, while that distance is within
  //    half the tolerance, then further while there are too many vertices. Convex only: cutting off a convex
  //    corner shrinks the polygon, so it stays inside the free region and the FOV.
  for (std::uint32_t v = 0; v < n; ++v) {
    poly_prev_[v] = v == 0 ? n - 1 : v - 1;
    poly_next_[v] = v + 1 == n ? 0 : v + 1;
    poly_removed_[v] = 0;
  }
  auto keyBits = [](double key) {
    if (!(key < kInf)) return kNoKey;
    const float f = static_cast<float>(key);
    std::uint32_t bits = 0;
    std::memcpy(&bits, &f, sizeof(bits));  // non-negative floats order like their bit patterns
    return bits;
  };
  heap_.clear();
  for (std::uint32_t v = 0; v < n; ++v) {
    poly_key_[v] = keyBits(removalKey(v));
    if (poly_key_[v] != kNoKey) heap_.push_back(static_cast<std::uint64_t>(poly_key_[v]) << 32 | v);
  }
  const std::greater<std::uint64_t> later;
  std::make_heap(heap_.begin(), heap_.end(), later);
  std::size_t live = n;
  const std::uint32_t tolerance_bits = keyBits(0.5 * params_.free_polygon_tolerance_m);
  const std::size_t max_vertices = params_.free_polygon_max_vertices;
  while (!heap_.empty() && live > kMinPolygonVertices) {
    std::pop_heap(heap_.begin(), heap_.end(), later);
    const std::uint64_t top = heap_.back();
    heap_.pop_back();
    const auto v = static_cast<std::uint32_t>(top & 0xFFFFFFFFu);
    const auto bits = static_cast<std::uint32_t>(top >> 32);
    if (poly_removed_[v] != 0 || poly_key_[v] != bits) continue;  // stale entry
    if (bits > tolerance_bits && live <= max_vertices) break;
    const std::uint32_t p = poly_prev_[v], q = poly_next_[v];
    poly_next_[p] = q;
    poly_prev_[q] = p;
    poly_removed_[v] = 1;
    --live;
    for (const std::uint32_t u : {p, q}) {
      poly_key_[u] = keyBits(removalKey(u));
      if (poly_key_[u] != kNoKey) {
        heap_.push_back(static_cast<std::uint64_t>(poly_key_[u]) << 32 | u);
        std::push_heap(heap_.begin(), heap_.end(), later);
      }
    }
  }

  free_polygon_.clear();
  std::uint32_t v = 0;
  while (poly_removed_[v] != 0) ++v;
  const std::uint32_t first = v;
  do {
    free_polygon_.emplace_back(polar_origin_.x() + poly_x_[v], polar_origin_.y() + poly_y_[v]);
    v = poly_next_[v];
  } while (v != first);
  stats_.free_polygon_vertices = free_polygon_.size();
}

}  // namespace core
}  // namespace interaction_lane_grid
