#include "interaction_lane_grid/core/perception/ground_segmentation.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <string>

#include "interaction_lane_grid/core/common/errors.hpp"
#include "interaction_lane_grid/core/common/input_checks.hpp"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#define ILG_GROUND_AVX2 1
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
/// Bits set in a 4-bit mask (no popcnt instruction in baseline x86-64).
constexpr std::uint8_t kBitCount4[16] = {0, 1, 1, 2, 1, 2, 2, 3, 1, 2, 2, 3, 2, 3, 3, 4};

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
    // Grouped as in the SIMD paths, so a tilted mount gives the same coordinates whichever path a point takes.
    gx[j] = (t.r00 * x + t.r01 * y) + (t.r02 * z + t.tx);
    gy[j] = (t.r10 * x + t.r11 * y) + (t.r12 * z + t.ty);
    gz[j] = (t.r20 * x + t.r21 * y) + (t.r22 * z + t.tz);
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

#if defined(ILG_GROUND_AVX2)
/// _mm_movelh_ps / _mm_movehl_ps per 128-bit lane (for the 4 x 4 transposes in each half).
__attribute__((target("avx2"))) inline __m256 movelh256(__m256 a, __m256 b) {
  return _mm256_shuffle_ps(a, b, _MM_SHUFFLE(1, 0, 1, 0));
}
__attribute__((target("avx2"))) inline __m256 movehl256(__m256 a, __m256 b) {
  return _mm256_shuffle_ps(b, a, _MM_SHUFFLE(3, 2, 3, 2));
}

/// What the binning pass needs besides the cloud: the transform, the grid tables and the outputs.
struct BinningJob {
  TransformF t;
  float ox, oy, sector_scale, min2, max2, lut_inv_step, lut_last, s_max, subsectors, subsectors_last, pillar_inv;
  int s_count;
  const std::uint64_t* steps;  ///< per lut step: its bin's inner edge (float bits), bin << 32, last row << 48
  const std::uint8_t* data;
  std::size_t stride;
  std::uint8_t* labels;
  std::uint32_t* point_cell;
  std::uint32_t* counts;
  void* points;         ///< BinnedPoint records (16 bytes: x, y, z, pillar)
  std::uint16_t* ring;  ///< ring per point (valid ones), or null when the cloud has none
  std::size_t ring_offset;
};

/// The binning pass for points [0, n) with n a multiple of 8 and x, y, z packed at the record's start (stride >= 16),
/// eight at a time: the same float operations in the same order as the SSE2 path (no FMA: the target is avx2
/// alone), so the same cells, pillars and records, and the rings when job.ring is set. Adds the invalid points'
/// counts and raises *max_ring_out to the largest ring.
__attribute__((target("avx2"))) void binPointsAvx2(const BinningJob& job, std::size_t n, std::size_t* non_finite,
                                                   std::size_t* out_of_range, std::uint16_t* max_ring_out) {
  std::uint16_t max_ring = 0;
  const TransformF& t = job.t;
  const __m256 r00 = _mm256_set1_ps(t.r00), r01 = _mm256_set1_ps(t.r01), r02 = _mm256_set1_ps(t.r02);
  const __m256 r10 = _mm256_set1_ps(t.r10), r11 = _mm256_set1_ps(t.r11), r12 = _mm256_set1_ps(t.r12);
  const __m256 r20 = _mm256_set1_ps(t.r20), r21 = _mm256_set1_ps(t.r21), r22 = _mm256_set1_ps(t.r22);
  const __m256 tx = _mm256_set1_ps(t.tx), ty = _mm256_set1_ps(t.ty), tz = _mm256_set1_ps(t.tz);
  const __m256 vox = _mm256_set1_ps(job.ox), voy = _mm256_set1_ps(job.oy), vscale = _mm256_set1_ps(job.sector_scale);
  const __m256 sign = _mm256_set1_ps(-0.0f), tiny = _mm256_set1_ps(1e-30f), zero = _mm256_setzero_ps();
  const __m256 pi = _mm256_set1_ps(kPiF), half_pi = _mm256_set1_ps(0.5f * kPiF);
  const __m256 c3 = _mm256_set1_ps(-0.0464964749f), c2 = _mm256_set1_ps(0.15931422f),
               c1 = _mm256_set1_ps(-0.327622764f);
  const __m256 v_min2 = _mm256_set1_ps(job.min2), v_max2 = _mm256_set1_ps(job.max2);
  const __m256 v_fmax = _mm256_set1_ps(std::numeric_limits<float>::max());
  const __m256 v_lut_inv = _mm256_set1_ps(job.lut_inv_step), v_lut_last = _mm256_set1_ps(job.lut_last);
  const __m256 v_s_max = _mm256_set1_ps(job.s_max);
  const __m256 v_subs = _mm256_set1_ps(job.subsectors), v_subs_last = _mm256_set1_ps(job.subsectors_last);
  const __m256 v_pillar_inv = _mm256_set1_ps(job.pillar_inv);
  const __m256i v_s_count = _mm256_set1_epi32(job.s_count), v_low16 = _mm256_set1_epi32(0xffff);
  const __m256i v_no_cell = _mm256_set1_epi32(-1);  // kNoCell
  std::uint32_t* const counts = job.counts;
  float* const points = static_cast<float*>(job.points);
  std::size_t bad_finite = 0, bad_range = 0;
  for (std::size_t i = 0; i < n; i += 8) {
    const std::uint8_t* p = job.data + i * job.stride;
    const std::size_t st = job.stride;
    // Records 0-3 in the low lanes, 4-7 in the high lanes; transposed to x, y, z (w unused).
    __m256 p0 = _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(reinterpret_cast<const float*>(p))),
                                     _mm_loadu_ps(reinterpret_cast<const float*>(p + 4 * st)), 1);
    __m256 p1 = _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(reinterpret_cast<const float*>(p + st))),
                                     _mm_loadu_ps(reinterpret_cast<const float*>(p + 5 * st)), 1);
    __m256 p2 = _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(reinterpret_cast<const float*>(p + 2 * st))),
                                     _mm_loadu_ps(reinterpret_cast<const float*>(p + 6 * st)), 1);
    __m256 p3 = _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(reinterpret_cast<const float*>(p + 3 * st))),
                                     _mm_loadu_ps(reinterpret_cast<const float*>(p + 7 * st)), 1);
    const __m256 t0 = _mm256_unpacklo_ps(p0, p1), t1 = _mm256_unpackhi_ps(p0, p1);
    const __m256 t2 = _mm256_unpacklo_ps(p2, p3), t3 = _mm256_unpackhi_ps(p2, p3);
    const __m256 x = movelh256(t0, t2), y = movehl256(t2, t0);
    const __m256 z = movelh256(t1, t3);
    // Base frame, range and azimuth (transformBlock's operations).
    const __m256 xb = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(r00, x), _mm256_mul_ps(r01, y)),
                                    _mm256_add_ps(_mm256_mul_ps(r02, z), tx));
    const __m256 yb = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(r10, x), _mm256_mul_ps(r11, y)),
                                    _mm256_add_ps(_mm256_mul_ps(r12, z), ty));
    const __m256 zb = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(r20, x), _mm256_mul_ps(r21, y)),
                                    _mm256_add_ps(_mm256_mul_ps(r22, z), tz));
    const __m256 dx = _mm256_sub_ps(xb, vox), dy = _mm256_sub_ps(yb, voy);
    const __m256 r = _mm256_sqrt_ps(_mm256_add_ps(_mm256_mul_ps(dx, dx), _mm256_mul_ps(dy, dy)));
    const __m256 ax = _mm256_andnot_ps(sign, dx), ay = _mm256_andnot_ps(sign, dy);
    const __m256 a = _mm256_div_ps(_mm256_min_ps(ax, ay), _mm256_add_ps(_mm256_max_ps(ax, ay), tiny));
    const __m256 s = _mm256_mul_ps(a, a);
    __m256 at = _mm256_add_ps(
        _mm256_mul_ps(_mm256_mul_ps(_mm256_add_ps(_mm256_mul_ps(_mm256_add_ps(_mm256_mul_ps(c3, s), c2), s), c1), s),
                      a),
        a);
    at = _mm256_blendv_ps(at, _mm256_sub_ps(half_pi, at), _mm256_cmp_ps(ay, ax, _CMP_GT_OQ));
    at = _mm256_blendv_ps(at, _mm256_sub_ps(pi, at), _mm256_cmp_ps(dx, zero, _CMP_LT_OQ));
    at = _mm256_or_ps(at, _mm256_and_ps(sign, dy));
    const __m256 az = _mm256_mul_ps(_mm256_add_ps(at, pi), vscale);
    // Validity (sensor frame), as in the SSE2 path.
    const __m256 finite = _mm256_and_ps(_mm256_and_ps(_mm256_cmp_ps(_mm256_andnot_ps(sign, x), v_fmax, _CMP_LE_OQ),
                                                      _mm256_cmp_ps(_mm256_andnot_ps(sign, y), v_fmax, _CMP_LE_OQ)),
                                        _mm256_cmp_ps(_mm256_andnot_ps(sign, z), v_fmax, _CMP_LE_OQ));
    const __m256 rr = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(x, x), _mm256_mul_ps(y, y)), _mm256_mul_ps(z, z));
    const __m256 valid = _mm256_and_ps(
        finite, _mm256_and_ps(_mm256_cmp_ps(rr, v_min2, _CMP_GE_OQ), _mm256_cmp_ps(rr, v_max2, _CMP_LE_OQ)));
    const unsigned finite_bits = static_cast<unsigned>(_mm256_movemask_ps(finite));
    const unsigned valid_bits = static_cast<unsigned>(_mm256_movemask_ps(valid));
    bad_finite += static_cast<std::size_t>(__builtin_popcount(~finite_bits & 0xffu));
    bad_range += static_cast<std::size_t>(__builtin_popcount(finite_bits & ~valid_bits));
    // Cell and pillar: clamped in float, then truncated (minps / maxps return the bound on NaN).
    const __m256i li = _mm256_cvttps_epi32(_mm256_min_ps(_mm256_mul_ps(r, v_lut_inv), v_lut_last));
    const __m256i s_i = _mm256_cvttps_epi32(_mm256_min_ps(_mm256_max_ps(az, zero), v_s_max));
    // The bin, its inner edge and last pillar row per point: eight 8-byte table loads (three AVX2 gathers of eight
    // were a fifth of this pass on Zen 2), deinterleaved by two shuffles.
    alignas(32) std::int32_t lis[8];
    _mm256_store_si256(reinterpret_cast<__m256i*>(lis), li);
    const auto pair = [&](int a, int b) {
      return _mm_castpd_ps(
          _mm_loadh_pd(_mm_castsi128_pd(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(job.steps + lis[a]))),
                       reinterpret_cast<const double*>(job.steps + lis[b])));
    };
    const __m256 e0 = _mm256_insertf128_ps(_mm256_castps128_ps256(pair(0, 1)), pair(4, 5), 1);
    const __m256 e1 = _mm256_insertf128_ps(_mm256_castps128_ps256(pair(2, 3)), pair(6, 7), 1);
    const __m256 inner = _mm256_shuffle_ps(e0, e1, _MM_SHUFFLE(2, 0, 2, 0));
    const __m256i bin_row = _mm256_castps_si256(_mm256_shuffle_ps(e0, e1, _MM_SHUFFLE(3, 1, 3, 1)));
    const __m256i bin = _mm256_and_si256(bin_row, v_low16);
    const __m256 rows_last = _mm256_cvtepi32_ps(_mm256_srli_epi32(bin_row, 16));
    const __m256i row = _mm256_cvttps_epi32(
        _mm256_min_ps(_mm256_max_ps(_mm256_mul_ps(_mm256_sub_ps(r, inner), v_pillar_inv), zero), rows_last));
    const __m256i sub = _mm256_cvttps_epi32(_mm256_min_ps(
        _mm256_max_ps(_mm256_mul_ps(_mm256_sub_ps(az, _mm256_cvtepi32_ps(s_i)), v_subs), zero), v_subs_last));
    const __m256 pillar = _mm256_castsi256_ps(
        _mm256_cvttps_epi32(_mm256_add_ps(_mm256_mul_ps(_mm256_cvtepi32_ps(row), v_subs), _mm256_cvtepi32_ps(sub))));
    const __m256i cell = _mm256_blendv_epi8(v_no_cell, _mm256_add_epi32(_mm256_mullo_epi32(bin, v_s_count), s_i),
                                            _mm256_castps_si256(valid));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(job.point_cell + i), cell);
    // Records: transpose xb, yb, zb, pillar back to four floats per point.
    const __m256 u0 = _mm256_unpacklo_ps(xb, yb), u1 = _mm256_unpackhi_ps(xb, yb);
    const __m256 u2 = _mm256_unpacklo_ps(zb, pillar), u3 = _mm256_unpackhi_ps(zb, pillar);
    const __m256 q0 = movelh256(u0, u2), q1 = movehl256(u2, u0);
    const __m256 q2 = movelh256(u1, u3), q3 = movehl256(u3, u1);
    float* const out = points + 4 * i;  // records i..i+7: q0 = {0, 4}, q1 = {1, 5}, q2 = {2, 6}, q3 = {3, 7}
    _mm256_storeu_ps(out, _mm256_permute2f128_ps(q0, q1, 0x20));
    _mm256_storeu_ps(out + 8, _mm256_permute2f128_ps(q2, q3, 0x20));
    _mm256_storeu_ps(out + 16, _mm256_permute2f128_ps(q0, q1, 0x31));
    _mm256_storeu_ps(out + 24, _mm256_permute2f128_ps(q2, q3, 0x31));
    std::memset(job.labels + i, static_cast<int>(GroundLabel::kInvalid), 8);
    alignas(32) std::uint32_t cs[8];
    _mm256_store_si256(reinterpret_cast<__m256i*>(cs), cell);
    if (valid_bits == 0xffu) {
      for (int k = 0; k < 8; ++k) ++counts[cs[k]];
    } else {
      for (int k = 0; k < 8; ++k) {
        if (valid_bits >> k & 1u) ++counts[cs[k]];
      }
    }
    if (job.ring != nullptr) {  // while the records are in cache (a second pass would read the cloud again)
      // Every lane's ring is copied (an invalid point's is never read: it is no ground point), without a branch on
      // the validity (an organised cloud's misses are scattered); only the valid ones count towards the largest.
      for (int k = 0; k < 8; ++k) {
        std::uint16_t ring;
        std::memcpy(&ring, p + k * st + job.ring_offset, sizeof(ring));
        job.ring[i + k] = ring;
        max_ring = std::max(max_ring, (valid_bits >> k & 1u) != 0 ? ring : std::uint16_t{0});
      }
    }
  }
  *non_finite += bad_finite;
  *out_of_range += bad_range;
  *max_ring_out = std::max(*max_ring_out, max_ring);
}
#endif

#if defined(ILG_GROUND_AVX2)
/// The AVX2 binning when the CPU has it, unless ILG_GROUND_SEGMENTATION_NO_AVX2 is set (the tests compare both
/// paths; read per scan so that a test can switch in one process).
bool useAvx2() {
  static const bool kCpuHasAvx2 = __builtin_cpu_supports("avx2");
  return kCpuHasAvx2 && std::getenv("ILG_GROUND_SEGMENTATION_NO_AVX2") == nullptr;
}
#endif

#if defined(ILG_GROUND_AVX2)
/// Eight 16-byte records (x, y, z, meta) from r, transposed so that lane l holds record l (records 0-3 in the low
/// 128-bit lane, 4-7 in the high one: the order of the points is kept, which the compaction below relies on).
__attribute__((target("avx2"))) inline void load8(const float* r, __m256* x, __m256* y, __m256* z, __m256* meta) {
  const __m256 p0 = _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(r)), _mm_loadu_ps(r + 16), 1);
  const __m256 p1 = _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(r + 4)), _mm_loadu_ps(r + 20), 1);
  const __m256 p2 = _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(r + 8)), _mm_loadu_ps(r + 24), 1);
  const __m256 p3 = _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(r + 12)), _mm_loadu_ps(r + 28), 1);
  const __m256 t0 = _mm256_unpacklo_ps(p0, p1), t1 = _mm256_unpackhi_ps(p0, p1);
  const __m256 t2 = _mm256_unpacklo_ps(p2, p3), t3 = _mm256_unpackhi_ps(p2, p3);
  *x = movelh256(t0, t2);
  *y = movehl256(t2, t0);
  *z = movelh256(t1, t3);
  *meta = movehl256(t3, t1);
}

/// Lane indices that move the set lanes of an 8-bit mask to the front, in order (one byte per lane).
struct PackTable {
  std::uint64_t lanes[256];
  constexpr PackTable() : lanes() {
    for (int bits = 0; bits < 256; ++bits) {
      std::uint64_t v = 0;
      int out = 0;
      for (int l = 0; l < 8; ++l) {
        if ((bits >> l & 1) != 0) v |= static_cast<std::uint64_t>(l) << (8 * out++);
      }
      lanes[bits] = v;
    }
  }
};
constexpr PackTable kPack;

/// The fit's candidates of one cell (fitCell's SSE2 loop, eight points at a time, the same float operations): the
/// records r[0, count) (readable up to 7 past the end) within [lo, hi] of the prior plane z = a x + b y + c and no
/// structure's foot, as residuals u = x - cx, v = y - cy, d appended in order to du, dv, dd (room for 8 more).
/// Returns their number.
__attribute__((target("avx2"))) std::size_t candidatesAvx2(const float* r, std::size_t count, float a, float b, float c,
                                                           float hi, float lo, float cx, float cy, float* du, float* dv,
                                                           float* dd) {
  const __m256 va = _mm256_set1_ps(a), vb = _mm256_set1_ps(b), vc = _mm256_set1_ps(c);
  const __m256 vhi = _mm256_set1_ps(hi), vlo = _mm256_set1_ps(lo), vcx = _mm256_set1_ps(cx), vcy = _mm256_set1_ps(cy);
  const __m256i foot_mask = _mm256_set1_epi32(0xff << 16);  // BinnedPoint::foot, the third byte of the fourth float
  const __m256i lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  std::size_t m = 0;
  for (std::size_t k = 0; k < count; k += 8, r += 32) {
    __m256 x, y, z, meta;
    load8(r, &x, &y, &z, &meta);
    const __m256 d = _mm256_sub_ps(z, _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(va, x), _mm256_mul_ps(vb, y)), vc));
    const __m256 u = _mm256_sub_ps(x, vcx), v = _mm256_sub_ps(y, vcy);
    const __m256i no_foot =
        _mm256_cmpeq_epi32(_mm256_and_si256(_mm256_castps_si256(meta), foot_mask), _mm256_setzero_si256());
    const __m256i in_cell = _mm256_cmpgt_epi32(_mm256_set1_epi32(static_cast<int>(count - k)), lane);
    const __m256 keep =
        _mm256_and_ps(_mm256_and_ps(_mm256_cmp_ps(d, vhi, _CMP_LE_OQ), _mm256_cmp_ps(d, vlo, _CMP_GE_OQ)),
                      _mm256_castsi256_ps(_mm256_and_si256(no_foot, in_cell)));
    const unsigned bits = static_cast<unsigned>(_mm256_movemask_ps(keep));
    const __m256i idx = _mm256_cvtepu8_epi32(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(&kPack.lanes[bits])));
    _mm256_storeu_ps(du + m, _mm256_permutevar8x32_ps(u, idx));
    _mm256_storeu_ps(dv + m, _mm256_permutevar8x32_ps(v, idx));
    _mm256_storeu_ps(dd + m, _mm256_permutevar8x32_ps(d, idx));
    m += static_cast<std::size_t>(__builtin_popcount(bits));
  }
  return m;
}

/// Labels of one cell's records r[0, count) (readable up to 7 past the end) against its plane (classifyRangeBin's
/// SSE2 loop, eight at a time, the same float operations): labels[index[k]] for k < count. Returns the ground count.
__attribute__((target("avx2"))) std::size_t classifyAvx2(const float* r, const std::uint32_t* index, std::size_t count,
                                                         float a, float b, float c, float threshold,
                                                         std::uint8_t* labels) {
  const __m256 va = _mm256_set1_ps(a), vb = _mm256_set1_ps(b), vc = _mm256_set1_ps(c);
  const __m256 vthr = _mm256_set1_ps(threshold);
  const __m256i foot_mask = _mm256_set1_epi32(0xff << 16);
  std::size_t ground = 0;
  for (std::size_t k = 0; k < count; k += 8, r += 32) {
    __m256 x, y, z, meta;
    load8(r, &x, &y, &z, &meta);
    const __m256 d = _mm256_sub_ps(z, _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(va, x), _mm256_mul_ps(vb, y)), vc));
    const __m256i no_foot =
        _mm256_cmpeq_epi32(_mm256_and_si256(_mm256_castps_si256(meta), foot_mask), _mm256_setzero_si256());
    unsigned bits = static_cast<unsigned>(
        _mm256_movemask_ps(_mm256_and_ps(_mm256_cmp_ps(d, vthr, _CMP_LE_OQ), _mm256_castsi256_ps(no_foot))));
    const std::size_t lanes = std::min<std::size_t>(8, count - k);
    if (lanes < 8) bits &= (1u << lanes) - 1u;
    ground += static_cast<std::size_t>(__builtin_popcount(bits));
    // a label is kNonGround (2) less is-ground
    for (std::size_t l = 0; l < lanes; ++l) labels[index[k + l]] = static_cast<std::uint8_t>(2u - (bits >> l & 1u));
  }
  return ground;
}

/// Lowest and highest z of records r[0, count) (count >= 1).
__attribute__((target("avx2"))) void zRangeAvx2(const float* r, std::size_t count, float* lo, float* hi) {
  // Two records per 256-bit load; lanes 2 and 6 are z (the other lanes' min / max are not read). A cell has at least
  // one record; an odd one out is loaded alone.
  __m256 vlo = _mm256_set1_ps(std::numeric_limits<float>::infinity());
  __m256 vhi = _mm256_set1_ps(-std::numeric_limits<float>::infinity());
  std::size_t k = 0;
  for (; k + 2 <= count; k += 2) {
    const __m256 p = _mm256_loadu_ps(r + 4 * k);
    vlo = _mm256_min_ps(p, vlo);
    vhi = _mm256_max_ps(p, vhi);
  }
  __m128 l = _mm_min_ps(_mm256_castps256_ps128(vlo), _mm256_extractf128_ps(vlo, 1));
  __m128 h = _mm_max_ps(_mm256_castps256_ps128(vhi), _mm256_extractf128_ps(vhi, 1));
  if (k < count) {
    const __m128 p = _mm_loadu_ps(r + 4 * k);
    l = _mm_min_ps(p, l);
    h = _mm_max_ps(p, h);
  }
  *lo = _mm_cvtss_f32(_mm_shuffle_ps(l, l, _MM_SHUFFLE(2, 2, 2, 2)));
  *hi = _mm_cvtss_f32(_mm_shuffle_ps(h, h, _MM_SHUFFLE(2, 2, 2, 2)));
}
#endif

/// The k (kK, or k_runtime when kK is 0) smallest of d[0, m), ascending, into out[0, k) (+inf where m < k). d must be
/// readable and padded with +inf up to the next multiple of four. Each value goes through a min / max chain of k
/// sorted slots, so no branch depends on the data (an insertion that stops at its place mispredicted once or twice per
/// value); the result is the same k smallest values whatever the method.
template <int kK>
void lowestFew(const float* d, std::size_t m, int k_runtime, float* out) {
  const int k = kK > 0 ? kK : k_runtime;
  constexpr float kInf = std::numeric_limits<float>::infinity();
  const auto insert = [&](float* slots, float v) {
    for (int j = 0; j < k; ++j) {
      const float kept = std::min(slots[j], v);
      v = std::max(slots[j], v);
      slots[j] = kept;
    }
  };
  for (int j = 0; j < k; ++j) out[j] = kInf;
#if defined(__SSE2__)
  if (m > 4) {
    // Four lanes, each its own sorted slots, then merged in two steps (lane l with l ^ 2, then with l ^ 1): every
    // lane then holds the k smallest of all.
    __m128 low[kMaxLowest];
    for (int j = 0; j < k; ++j) low[j] = _mm_set1_ps(kInf);
    for (std::size_t i = 0; i < m; i += 4) {
      __m128 t = _mm_loadu_ps(d + i);
      for (int j = 0; j < k; ++j) {
        const __m128 kept = _mm_min_ps(low[j], t);
        t = _mm_max_ps(low[j], t);
        low[j] = kept;
      }
    }
    for (int step = 0; step < 2; ++step) {
      __m128 other[kMaxLowest];
      for (int j = 0; j < k; ++j) {
        other[j] = step == 0 ? _mm_shuffle_ps(low[j], low[j], _MM_SHUFFLE(1, 0, 3, 2))
                             : _mm_shuffle_ps(low[j], low[j], _MM_SHUFFLE(2, 3, 0, 1));
      }
      for (int i = 0; i < k; ++i) {
        __m128 t = other[i];
        for (int j = i; j < k; ++j) {  // the other lane's i-th smallest cannot land before slot i
          const __m128 kept = _mm_min_ps(low[j], t);
          t = _mm_max_ps(low[j], t);
          low[j] = kept;
        }
      }
    }
    for (int j = 0; j < k; ++j) out[j] = _mm_cvtss_f32(low[j]);
    return;
  }
#endif
  for (std::size_t i = 0; i < m; ++i) insert(out, d[i]);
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

  /// Adds the candidates j < m with d[j] <= level. u, v, d must be readable (and padded with u = v = 0, d = +inf) up
  /// to the next multiple of four.
  void addSeeds(const float* u, const float* v, const float* d, std::size_t m, float level) {
#if defined(__SSE2__)
    const __m128 vl = _mm_set1_ps(level);
    accumulate(u, v, d, m, [vl](__m128, __m128, __m128 dj) { return _mm_cmple_ps(dj, vl); });
#else
    accumulate(u, v, d, m, [level](float, float, float dj) { return dj <= level; });
#endif
  }
  /// Adds the candidates j < m within band of the plane d = f0 + fa * u + fb * v (padding as in addSeeds()).
  void addInliers(const float* u, const float* v, const float* d, std::size_t m, float f0, float fa, float fb,
                  float band) {
#if defined(__SSE2__)
    const __m128 v0 = _mm_set1_ps(f0), va = _mm_set1_ps(fa), vb = _mm_set1_ps(fb), vband = _mm_set1_ps(band);
    const __m128 abs_mask = _mm_castsi128_ps(_mm_set1_epi32(0x7fffffff));
    accumulate(u, v, d, m, [=](__m128 uj, __m128 vj, __m128 dj) {
      const __m128 r = _mm_sub_ps(dj, _mm_add_ps(_mm_add_ps(v0, _mm_mul_ps(va, uj)), _mm_mul_ps(vb, vj)));
      return _mm_cmple_ps(_mm_and_ps(r, abs_mask), vband);
    });
#else
    accumulate(u, v, d, m,
               [=](float uj, float vj, float dj) { return std::fabs(dj - (f0 + fa * uj + fb * vj)) <= band; });
#endif
  }

 private:
  /// The sums are taken in float in four interleaved partial sums (j mod 4, one SSE lane each), then added in
  /// double: u, v are centred on the cell (|u|, |v| of a few metres) and d is a residual to the prior, so float's ~7
  /// digits are far more than the solve needs (the ridge term outweighs any smaller spread).
  template <typename Keep>
  void accumulate(const float* u, const float* v, const float* d, std::size_t m, Keep keep) {
    alignas(16) float acc[9][4] = {};
    const std::size_t m4 = (m + 3) & ~static_cast<std::size_t>(3);
#if defined(__SSE2__)
    __m128 an = _mm_setzero_ps(), au = an, av = an, ad = an, auu = an, auv = an, avv = an, aud = an, avd = an;
    const __m128 one = _mm_set1_ps(1.0f);
    for (std::size_t j = 0; j < m4; j += 4) {
      const __m128 uj = _mm_loadu_ps(u + j), vj = _mm_loadu_ps(v + j), dj = _mm_loadu_ps(d + j);
      const __m128 k = keep(uj, vj, dj);
      // Masked, not weighted: the padding's d = +inf times 0 would be NaN.
      const __m128 wu = _mm_and_ps(k, uj), wv = _mm_and_ps(k, vj), wd = _mm_and_ps(k, dj);
      an = _mm_add_ps(an, _mm_and_ps(k, one));
      au = _mm_add_ps(au, wu);
      av = _mm_add_ps(av, wv);
      ad = _mm_add_ps(ad, wd);
      auu = _mm_add_ps(auu, _mm_mul_ps(wu, wu));
      auv = _mm_add_ps(auv, _mm_mul_ps(wu, wv));
      avv = _mm_add_ps(avv, _mm_mul_ps(wv, wv));
      aud = _mm_add_ps(aud, _mm_mul_ps(wu, wd));
      avd = _mm_add_ps(avd, _mm_mul_ps(wv, wd));
    }
    const __m128 all[9] = {an, au, av, ad, auu, auv, avv, aud, avd};
    for (int k = 0; k < 9; ++k) _mm_store_ps(acc[k], all[k]);
#else
    for (std::size_t j = 0; j < m4; j += 4) {
      for (std::size_t l = 0; l < 4; ++l) {
        const float uj = u[j + l], vj = v[j + l], dj = d[j + l];
        if (!keep(uj, vj, dj)) continue;
        const float w[9] = {1.0f, uj, vj, dj, uj * uj, uj * vj, vj * vj, uj * dj, vj * dj};
        for (int k = 0; k < 9; ++k) acc[k][l] += w[k];
      }
    }
#endif
    double tot[9];
    for (int k = 0; k < 9; ++k) {
      tot[k] = (static_cast<double>(acc[k][0]) + acc[k][1]) + (static_cast<double>(acc[k][2]) + acc[k][3]);
    }
    n += tot[0];
    su += tot[1];
    sv += tot[2];
    sd += tot[3];
    suu += tot[4];
    suv += tot[5];
    svv += tot[6];
    sud += tot[7];
    svd += tot[8];
  }

 public:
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
  // One entry more than the table: the AVX2 binning gathers 32 bits at the last entry (its low 16 are the entry).
  range_lut_.assign(lut_size + 1, static_cast<std::uint16_t>(bins - 1));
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
  range_steps_.resize(range_lut_.size());
  for (std::size_t i = 0; i < range_lut_.size(); ++i) {
    const std::uint16_t bin = range_lut_[i];
    std::uint32_t inner_bits;
    std::memcpy(&inner_bits, &bin_inner_[bin], sizeof(inner_bits));
    range_steps_[i] = inner_bits | static_cast<std::uint64_t>(bin) << 32 |
                      static_cast<std::uint64_t>(bin_pillar_rows_[bin] - 1) << 48;
  }
  pillar_min_.assign(max_pillars, 0.0f);
  pillar_front_.assign(max_pillars, 0.0f);
  raised_pillars_.assign(max_pillars, 0);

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
  const std::size_t li = std::min(static_cast<std::size_t>(r * lut_inv_step_), range_lut_.size() - 2);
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
#if defined(ILG_GROUND_AVX2)
  avx2_ = useAvx2();
#endif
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
    sorted_.resize(n + 7);  // + padding: fitCell and the classification read a cell's points in groups of 4 or 8
    du_.resize(n + 8);      // + padding: the candidates are stored in groups of 4 or 8 (fitCell)
    dv_.resize(n + 8);
    dd_.resize(n + 8);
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
  const std::size_t lut_last = range_lut_.size() - 2;  // the last entry is padding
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
  std::size_t start = 0;  // points before this went through the AVX2 path
#if defined(ILG_GROUND_AVX2)
  if (packed_xyz && avx2_) {
    const BinningJob job{xf,
                         ox,
                         oy,
                         sector_scale,
                         min2,
                         max2,
                         lut_inv_step,
                         static_cast<float>(lut_last),
                         static_cast<float>(s_max),
                         subsectors_f,
                         static_cast<float>(subsectors - 1),
                         pillar_inv_length,
                         static_cast<int>(s_count),
                         range_steps_.data(),
                         data,
                         stride,
                         out,
                         point_cell,
                         counts,
                         points,
                         has_ring ? point_ring : nullptr,
                         ring_off};
    start = n & ~static_cast<std::size_t>(7);
    binPointsAvx2(job, start, &non_finite, &out_of_range, &max_ring);
  }
#endif
  for (std::size_t b0 = start; b0 < n; b0 += kBlock) {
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
        non_finite += kBitCount4[~finite_bits & 15];
        out_of_range += kBitCount4[finite_bits & ~valid_bits];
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
  for (std::size_t bin = 0; bin < rangeBins(); ++bin) {
    fitRangeBin(bin);
    classifyRangeBin(bin, out);  // while the bin's points are still in cache
  }
  if (has_ring) {
    // Ground points per ring, in input order, into four interleaved histograms: consecutive points share a ring, and
    // one histogram would chain every increment on the last one through memory. Points that are not ground (invalid
    // ones included, whose ring slot is stale) add 0 to ring 0.
    const std::size_t rings = static_cast<std::size_t>(max_ring) + 1;
    ring_hist_.assign(4 * rings, 0u);
    std::uint32_t* const h = ring_hist_.data();
    const std::uint8_t* const lab = out;
    std::size_t i = 0;
    const auto add = [&](std::size_t j, std::size_t copy) {
      const std::uint32_t is_ground = lab[j] == static_cast<std::uint8_t>(GroundLabel::kGround) ? 1u : 0u;
      h[copy * rings + (point_ring[j] & (0u - is_ground))] += is_ground;
    };
#if defined(__SSE2__)
    // Sixteen labels at a time; a block without ground (most of a street scan's walls and cars) is skipped.
    for (; i + 16 <= n; i += 16) {
      const __m128i block = _mm_loadu_si128(reinterpret_cast<const __m128i*>(lab + i));
      const __m128i is_ground = _mm_cmpeq_epi8(block, _mm_set1_epi8(static_cast<char>(GroundLabel::kGround)));
      if (_mm_movemask_epi8(is_ground) == 0) continue;
      for (std::size_t l = 0; l < 16; ++l) add(i + l, l & 3);
    }
#endif
    for (; i + 4 <= n; i += 4) {
      for (std::size_t l = 0; l < 4; ++l) add(i + l, l);
    }
    for (; i < n; ++i) add(i, 0);
    stats_.ground_per_ring.assign(rings, 0u);
    for (std::size_t r = 0; r < rings; ++r) {
      stats_.ground_per_ring[r] = h[r] + h[rings + r] + h[2 * rings + r] + h[3 * rings + r];
    }
  }
  stats_.non_ground = n - non_finite - out_of_range - stats_.ground;
  stats_.time_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return stats_;
}

void GroundSegmenter::classifyRangeBin(std::size_t bin, std::uint8_t* labels) {
  const float threshold = static_cast<float>(params_.ground_threshold_m);
  const BinnedPoint* const sorted = sorted_.data();
  const std::uint32_t* const sorted_index = sorted_index_.data();
  const std::uint32_t* const begins = cell_begin_.data();
  std::size_t ground = 0;
  static_assert(static_cast<int>(GroundLabel::kNonGround) - 1 == static_cast<int>(GroundLabel::kGround),
                "a label is kNonGround less is-ground");
  constexpr int kNonGround = static_cast<int>(GroundLabel::kNonGround);
  for (std::size_t c = bin * sectors(), c_end = c + sectors(); c < c_end; ++c) {
    const GroundCell g = cells_[c];
    if (g.state == GroundCellState::kGround) ++stats_.cells_ground;
    if (g.state == GroundCellState::kNoGround) ++stats_.cells_no_ground;
    std::uint32_t k = begins[c];
    const std::uint32_t end = begins[c + 1];
#if defined(ILG_GROUND_AVX2)
    if (avx2_) {
      ground += classifyAvx2(&sorted[k].x, sorted_index + k, end - k, g.a, g.b, g.c, threshold, labels);
      continue;
    }
#endif
#if defined(__SSE2__)
    // Four points at a time, the same float operations as below; the last group may read up to three records past
    // the cell (sorted_ is padded) and stores only the cell's labels. No branch depends on a point.
    const __m128 va = _mm_set1_ps(g.a), vb = _mm_set1_ps(g.b), vc = _mm_set1_ps(g.c);
    const __m128 vthr = _mm_set1_ps(threshold);
    const __m128i foot_mask = _mm_set1_epi32(0xff << 16);  // BinnedPoint::foot, the third byte of the fourth float
    for (; k < end; k += 4) {
      __m128 x = _mm_loadu_ps(&sorted[k].x), y = _mm_loadu_ps(&sorted[k + 1].x), z = _mm_loadu_ps(&sorted[k + 2].x);
      __m128 meta = _mm_loadu_ps(&sorted[k + 3].x);
      _MM_TRANSPOSE4_PS(x, y, z, meta);
      const __m128 d = _mm_sub_ps(z, _mm_add_ps(_mm_add_ps(_mm_mul_ps(va, x), _mm_mul_ps(vb, y)), vc));
      const __m128 no_foot =
          _mm_castsi128_ps(_mm_cmpeq_epi32(_mm_and_si128(_mm_castps_si128(meta), foot_mask), _mm_setzero_si128()));
      const int bits = _mm_movemask_ps(_mm_and_ps(_mm_cmple_ps(d, vthr), no_foot));
      const auto label = [&](std::uint32_t kk, unsigned l) {
        labels[sorted_index[kk]] = static_cast<std::uint8_t>(kNonGround - (bits >> l & 1));
      };
      if (k + 4 <= end) {
        ground += kBitCount4[bits];
        label(k, 0);
        label(k + 1, 1);
        label(k + 2, 2);
        label(k + 3, 3);
      } else {
        for (unsigned l = 0; l < end - k; ++l) {
          label(k + l, l);
          ground += static_cast<std::size_t>(bits >> l & 1);
        }
      }
    }
#else
    for (; k < end; ++k) {
      const BinnedPoint& q = sorted[k];
      const bool is_ground = (q.foot == 0) & (q.z - (g.a * q.x + g.b * q.y + g.c) <= threshold);
      const std::uint32_t i = sorted_index[k];
      labels[i] = static_cast<std::uint8_t>(kNonGround - static_cast<int>(is_ground));
      ground += is_ground ? 1 : 0;
    }
#endif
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
  float* const front = pillar_front_.data();
  std::uint16_t* const raised = raised_pillars_.data();
  constexpr float kInf = std::numeric_limits<float>::infinity();
  // The cell's z range first (whole records, no per-pillar work): in most cells nothing rises by the step, and then
  // no pillar can (every pillar's lowest is at least the cell's).
  float cell_lo = kInf, cell_hi = -kInf;
#if defined(ILG_GROUND_AVX2)
  if (avx2_) {
    zRangeAvx2(&first->x, count, &cell_lo, &cell_hi);
  } else
#endif
  {
    for (const BinnedPoint* q = first; q != last; ++q) {
      cell_lo = std::min(cell_lo, q->z);
      cell_hi = std::max(cell_hi, q->z);
    }
  }
  const float step = static_cast<float>(params_.pillar_step_m);
  if (cell_hi - cell_lo <= step) return;  // no pillar can rise; foot flags are still 0 from the binning
  if (sparse) {
    for (const BinnedPoint* q = first; q != last; ++q) {
      lowest[q->pillar] = kInf;
      front[q->pillar] = kInf;
    }
  } else {
    std::fill(lowest, lowest + pillars, kInf);
    std::fill(front, front + pillars, kInf);
  }
  {
    // Two halves of the cell interleaved: consecutive points usually share a pillar, and one stream chained every
    // update through the store of the one before (the minimum does not depend on the order).
    const std::size_t half = count / 2;
    const BinnedPoint* const mid = first + half;
    for (std::size_t k = 0; k < half; ++k) {
      const BinnedPoint& qa = first[k];
      const BinnedPoint& qb = mid[k];
      lowest[qa.pillar] = std::min(lowest[qa.pillar], qa.z);
      lowest[qb.pillar] = std::min(lowest[qb.pillar], qb.z);
    }
    for (const BinnedPoint* q = mid + half; q != last; ++q) lowest[q->pillar] = std::min(lowest[q->pillar], q->z);
  }
  // A pillar rises when it has a raised point: above the step over its lowest one, up to the cap (ground under a tree
  // keeps its canopy out, a wall or a vehicle side rises continuously from its foot); its face is the nearest
  // horizontal range of such a point. A point no higher than the step over the cell's lowest is nobody's raised
  // point (every pillar's lowest is at least the cell's): most ground points are dropped by that one test.
  const float cap = static_cast<float>(params_.pillar_cap_m);
  const float ox = origin_x_, oy = origin_y_;
  const float gate = cell_lo + step;
  std::size_t n_raised = 0;
  for (const BinnedPoint* q = first; q != last; ++q) {
    if (q->z <= gate) continue;
    const std::uint16_t p = q->pillar;
    const float lo = lowest[p];
    if (q->z > lo + cap || q->z <= lo + step) continue;
    const float dx = q->x - ox, dy = q->y - oy;
    const float r2 = dx * dx + dy * dy;
    if (front[p] == kInf) raised[n_raised++] = p;
    front[p] = std::min(front[p], r2);
  }
  if (n_raised == 0) return;  // foot flags stay 0
  // In a rising pillar the structure starts at its face less a margin (range noise): lower points in front of it
  // are the ground before a wall or a car side, the rest is its foot. Other pillars keep an infinite face.
  for (std::size_t k = 0; k < n_raised; ++k) {
    const std::uint16_t p = raised[k];
    const float f = std::max(std::sqrt(front[p]) - kFootMargin, 0.0f);
    front[p] = f * f;
  }
  for (BinnedPoint* q = first; q != last; ++q) {
    const float dx = q->x - ox, dy = q->y - oy;
    q->foot = dx * dx + dy * dy >= front[q->pillar] ? 1 : 0;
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

  // Candidates: residuals to the prior within the band, appended to du, dv, dd.
  std::size_t m = 0;
  const BinnedPoint* const first = sorted_.data() + begin;
  const BinnedPoint* const last = sorted_.data() + end;
  float* const du = du_.data();
  float* const dv = dv_.data();
  float* const dd = dd_.data();
  const BinnedPoint* q = first;
#if defined(ILG_GROUND_AVX2)
  if (avx2_) {
    m = candidatesAvx2(&first->x, end - begin, prior.a, prior.b, prior.c, hi, lo, cx, cy, du, dv, dd);
    q = last;
  }
#endif
#if defined(__SSE2__)
  // Four points at a time, the same float operations as one at a time; the last group reads up to three records past
  // the cell (sorted_ is padded), which a lane mask drops.
  {
    const __m128 va = _mm_set1_ps(prior.a), vb = _mm_set1_ps(prior.b), vc = _mm_set1_ps(prior.c);
    const __m128 vhi = _mm_set1_ps(hi), vlo = _mm_set1_ps(lo), vcx = _mm_set1_ps(cx), vcy = _mm_set1_ps(cy);
    const __m128i foot_mask = _mm_set1_epi32(0xff << 16);  // BinnedPoint::foot, the third byte of the fourth float
    alignas(16) float tu[4], tv[4], td[4];
    const auto group = [&](__m128 in_cell) {
      __m128 x = _mm_loadu_ps(&q[0].x), y = _mm_loadu_ps(&q[1].x), z = _mm_loadu_ps(&q[2].x);
      __m128 meta = _mm_loadu_ps(&q[3].x);
      _MM_TRANSPOSE4_PS(x, y, z, meta);
      const __m128 d = _mm_sub_ps(z, _mm_add_ps(_mm_add_ps(_mm_mul_ps(va, x), _mm_mul_ps(vb, y)), vc));
      const __m128 u = _mm_sub_ps(x, vcx), v = _mm_sub_ps(y, vcy);
      const __m128 no_foot =
          _mm_castsi128_ps(_mm_cmpeq_epi32(_mm_and_si128(_mm_castps_si128(meta), foot_mask), _mm_setzero_si128()));
      const __m128 keep =
          _mm_and_ps(_mm_and_ps(_mm_cmple_ps(d, vhi), _mm_cmpge_ps(d, vlo)), _mm_and_ps(no_foot, in_cell));
      const int bits = _mm_movemask_ps(keep);
      if (bits == 15) {
        _mm_storeu_ps(du + m, u);
        _mm_storeu_ps(dv + m, v);
        _mm_storeu_ps(dd + m, d);
        m += 4;
      } else {
        // Kept lanes appended in order without a branch per lane (du, dv, dd have room for 3 more entries).
        _mm_store_ps(tu, u);
        _mm_store_ps(tv, v);
        _mm_store_ps(td, d);
        for (int l = 0; l < 4; ++l) {
          du[m] = tu[l];
          dv[m] = tv[l];
          dd[m] = td[l];
          m += static_cast<std::size_t>(bits >> l & 1);
        }
      }
    };
    for (; q + 4 <= last; q += 4) group(_mm_castsi128_ps(_mm_set1_epi32(-1)));
    if (q < last) {
      const __m128i lane = _mm_setr_epi32(0, 1, 2, 3);
      group(_mm_castsi128_ps(_mm_cmplt_epi32(lane, _mm_set1_epi32(static_cast<int>(last - q)))));
    }
  }
#else
  for (; q != last; ++q) {
    const float d = q->z - (prior.a * q->x + prior.b * q->y + prior.c);
    if (d > hi || d < lo || q->foot != 0) continue;
    du[m] = q->x - cx;
    dv[m] = q->y - cy;
    dd[m] = d;
    ++m;
  }
#endif
  if (m < min_points) return false;
  // Padding after the last candidate (up to a multiple of four): d = +inf fails both the seed and the inlier test,
  // and is never one of the lowest.
  for (std::size_t j = m; j < m + 3; ++j) {
    du[j] = 0.0f;
    dv[j] = 0.0f;
    dd[j] = std::numeric_limits<float>::infinity();
  }
  // Seed level: the mean of the lowest few candidates (the candidates are finite, so the first min(m, k) of the k
  // smallest values are theirs), plus the band.
  const int k_lowest = params_.lowest_points;
  float lowest[kMaxLowest];
  if (k_lowest == 3) {
    lowestFew<3>(dd, m, k_lowest, lowest);
  } else {
    lowestFew<0>(dd, m, k_lowest, lowest);
  }
  const int n_lowest = static_cast<int>(std::min<std::size_t>(m, static_cast<std::size_t>(k_lowest)));
  float seed_level = 0.0f;
  for (int j = 0; j < n_lowest; ++j) seed_level += lowest[j];
  seed_level = seed_level / static_cast<float>(n_lowest) + static_cast<float>(params_.seed_band_m);

  const double ridge2 = params_.regularization_m * params_.regularization_m;
  Moments seeds;
  seeds.addSeeds(du, dv, dd, m, seed_level);
  double a, b, mu, mv, md;
  seeds.solve(ridge2, &a, &b, &mu, &mv, &md);

  // Refit on the inliers of the seed plane: brings back the ground points above the seed band (the far side of a
  // sloped cell) and drops the low outliers that set the seed level.
  const float band = static_cast<float>(params_.inlier_band_m);
  const float fa = static_cast<float>(a), fb = static_cast<float>(b);
  const float f0 = static_cast<float>(md - a * mu - b * mv);
  Moments inliers;
  inliers.addInliers(du, dv, dd, m, f0, fa, fb, band);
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
