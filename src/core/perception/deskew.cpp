#include "interaction_lane_grid/core/perception/deskew.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <type_traits>

#include "interaction_lane_grid/core/common/errors.hpp"

namespace interaction_lane_grid {
namespace core {

namespace {

constexpr double kToleranceS = 1e-3;  // stamp convention and knot coverage

void requireField(bool ok, const char* field, const std::string& rule) {
  if (!ok) throw InvalidArgument(std::string("DeskewParams.") + field + " " + rule);
}

// The record layout in locals: the loops' writes through `out` (bytes) may alias anything, and would otherwise make
// the compiler reload the view for every point.
struct Records {
  explicit Records(const PointCloudView& c)
      : in(c.data),
        stride(c.stride),
        n(c.count),
        xo(c.x_offset),
        yo(c.y_offset),
        zo(c.z_offset),
        to(static_cast<std::size_t>(c.time_offset)) {}
  template <typename Raw>
  void read(std::size_t i, float& x, float& y, float& z, Raw& raw) const {
    const uint8_t* rec = in + i * stride;
    std::memcpy(&x, rec + xo, 4);
    std::memcpy(&y, rec + yo, 4);
    std::memcpy(&z, rec + zo, 4);
    std::memcpy(&raw, rec + to, sizeof(Raw));
  }
  const uint8_t* in;
  std::size_t stride, n, xo, yo, zo, to;
};

// The per-point loop, one instance per storage type so the time read is not a switch per point. Branch-free (a NaN
// point stays NaN: the organised clouds' misses would make a branch unpredictable) and in SSE packets of the
// table's 4-float columns. The bin is computed in float for float32 and uint32 times (< 1e-3 bin of error) and in
// double for absolute float64 times (1.7e9 s).
template <typename Raw>
void deskewLoop(const PointCloudView& cloud, const std::vector<Eigen::Matrix4f>& table, double t_lo, double step,
                uint8_t* out) {
  using Arith = typename std::conditional<std::is_same<Raw, double>::value, double, float>::type;
  // bin = round((raw * scale - origin - t_lo) / step) = raw * a + b, clamped (b includes the rounding 0.5).
  const Arith a = static_cast<Arith>(cloud.time_scale / step);
  const Arith b = static_cast<Arith>((-cloud.time_origin_s - t_lo) / step + 0.5);
  const Arith last = static_cast<Arith>(table.size() - 1);
  const Eigen::Matrix4f* const m0 = table.data();
  const Records r(cloud);
  for (std::size_t i = 0; i < r.n; ++i) {
    float x, y, z;
    Raw raw;
    r.read(i, x, y, z, raw);
    Arith f = static_cast<Arith>(raw) * a + b;
    f = f >= Arith(0) ? std::min(f, last) : Arith(0);  // written so that NaN lands in bin 0
    const Eigen::Matrix4f& m = m0[static_cast<int>(f)];
    const Eigen::Vector4f q = m.col(0) * x + m.col(1) * y + m.col(2) * z + m.col(3);
    uint8_t* dst = out + i * r.stride;
    std::memcpy(dst + r.xo, &q[0], 4);
    std::memcpy(dst + r.yo, &q[1], 4);
    std::memcpy(dst + r.zo, &q[2], 4);
  }
}

// The raw extremes of the stored values (scale and origin are applied once at the end: both are monotonic, the scale
// being positive). Branch-free like deskewLoop: a point counts when x + y + z is finite (any NaN or infinite
// coordinate makes the sum non-finite).
template <typename Raw>
PointTimeSpan measureLoop(const PointCloudView& cloud) {
  using Arith = typename std::conditional<std::is_same<Raw, double>::value, double, float>::type;
  constexpr Arith kInf = std::numeric_limits<Arith>::infinity();
  // Four independent accumulators, points i, i + 1, i + 2, i + 3 in each: with one, the loop would run at the
  // latency of its min / max chain per point rather than at the loads' pace. Min, max and counts do not depend on the
  // order, so the result is the one-accumulator loop's.
  constexpr std::size_t kLanes = 4;
  Arith lo[kLanes], hi[kLanes];
  std::size_t timed[kLanes], bad[kLanes];
  for (std::size_t k = 0; k < kLanes; ++k) {
    lo[k] = kInf;
    hi[k] = -kInf;
    timed[k] = bad[k] = 0;
  }
  const Records r(cloud);
  auto take = [&](std::size_t i, std::size_t k) {
    float x, y, z;
    Raw raw;
    r.read(i, x, y, z, raw);
    const Arith t = static_cast<Arith>(raw);
    const bool valid = std::isfinite(x + y + z);
    const bool ok = valid && std::isfinite(t);
    timed[k] += ok ? 1 : 0;
    bad[k] += valid && !ok ? 1 : 0;
    lo[k] = std::min(lo[k], ok ? t : kInf);
    hi[k] = std::max(hi[k], ok ? t : -kInf);
  };
  std::size_t i = 0;
  for (; i + kLanes <= r.n; i += kLanes) {
    for (std::size_t k = 0; k < kLanes; ++k) take(i + k, k);
  }
  for (; i < r.n; ++i) take(i, 0);
  for (std::size_t k = 1; k < kLanes; ++k) {
    lo[0] = std::min(lo[0], lo[k]);
    hi[0] = std::max(hi[0], hi[k]);
    timed[0] += timed[k];
    bad[0] += bad[k];
  }
  PointTimeSpan s;
  s.timed = timed[0];
  s.bad = bad[0];
  if (s.timed > 0) {
    s.min_s = static_cast<double>(lo[0]) * cloud.time_scale - cloud.time_origin_s;
    s.max_s = static_cast<double>(hi[0]) * cloud.time_scale - cloud.time_origin_s;
  }
  return s;
}

}  // namespace

void DeskewParams::validate() const {
  requireField(std::isfinite(max_time_span_s) && max_time_span_s > 0.0 && max_time_span_s <= 2.0, "max_time_span_s",
               "must be in (0, 2] [s]");
  requireField(std::isfinite(time_step_s) && time_step_s > 0.0 && time_step_s <= 0.01, "time_step_s",
               "must be in (0, 0.01] [s]");
}

PointTimeSpan measurePointTimes(const PointCloudView& cloud) {
  if (!cloud.hasTime()) throw InvalidArgument("measurePointTimes: the cloud has no per-point time field");
  if (!(std::isfinite(cloud.time_scale) && cloud.time_scale > 0.0 && std::isfinite(cloud.time_origin_s))) {
    throw InvalidArgument("measurePointTimes: time_scale must be > 0 and time_origin_s finite");
  }
  switch (cloud.time_type) {
    case PointTimeType::kUint32:
      return measureLoop<uint32_t>(cloud);
    case PointTimeType::kFloat64:
      return measureLoop<double>(cloud);
    case PointTimeType::kFloat32:
      break;
  }
  return measureLoop<float>(cloud);
}

std::optional<std::string> checkPointTimes(const PointTimeSpan& span, const DeskewParams& params) {
  if (span.bad > 0) {
    return std::to_string(span.bad) + " of " + std::to_string(span.bad + span.timed) +
           " valid points have a NaN or infinite time";
  }
  if (span.timed == 0) return std::nullopt;
  const double bound = params.max_time_span_s;
  if (!(span.span() <= bound)) {
    return "point times span " + std::to_string(span.span()) + " s (" + std::to_string(span.min_s) + " .. " +
           std::to_string(span.max_s) + " s after the stamp), more than one sweep (max_time_span " +
           std::to_string(bound) + " s): wrong field, unit or stamp";
  }
  if (!(std::abs(span.min_s) <= bound && std::abs(span.max_s) <= bound)) {
    return "point times " + std::to_string(span.min_s) + " .. " + std::to_string(span.max_s) +
           " s after the stamp: the sweep is not at its stamp (more than max_time_span " + std::to_string(bound) +
           " s away): wrong field, unit or stamp";
  }
  return std::nullopt;
}

StampConvention stampConvention(const PointTimeSpan& span) {
  if (span.min_s >= -kToleranceS && span.min_s <= kToleranceS) return StampConvention::kSweepStart;
  if (span.max_s >= -kToleranceS && span.max_s <= kToleranceS) return StampConvention::kSweepEnd;
  if (span.min_s < 0.0 && span.max_s > 0.0) return StampConvention::kInside;
  return StampConvention::kOutside;
}

const char* toString(StampConvention convention) {
  switch (convention) {
    case StampConvention::kSweepStart:
      return "stamp at the sweep start (times >= 0)";
    case StampConvention::kSweepEnd:
      return "stamp at the sweep end (times <= 0)";
    case StampConvention::kInside:
      return "stamp inside the sweep";
    case StampConvention::kOutside:
      return "stamp outside the sweep";
  }
  return "?";
}

std::vector<double> poseKnotTimes(const PointTimeSpan& span, double max_step_s) {
  if (!(std::isfinite(max_step_s) && max_step_s > 0.0)) {
    throw InvalidArgument("poseKnotTimes: max_step_s must be > 0 [s]");
  }
  const double lo = std::min(span.min_s, 0.0), hi = std::max(span.max_s, 0.0);
  std::vector<double> times;
  // Each side of 0 on its own even grid, so that 0 (the reference pose) is a knot.
  if (lo < 0.0) {
    const int n = static_cast<int>(std::ceil(-lo / max_step_s - 1e-9));
    for (int k = n; k >= 1; --k) times.push_back(lo * k / n);
  }
  times.push_back(0.0);
  if (hi > 0.0) {
    const int n = static_cast<int>(std::ceil(hi / max_step_s - 1e-9));
    for (int k = 1; k <= n; ++k) times.push_back(hi * k / n);
  }
  return times;
}

Eigen::Isometry3d interpolatePose(const std::vector<PoseKnot>& knots, double t_s) {
  if (knots.empty()) throw InvalidArgument("interpolatePose: no pose knots");
  if (knots.size() == 1 || t_s <= knots.front().t_s) return knots.front().sensor_in_fixed;
  if (t_s >= knots.back().t_s) return knots.back().sensor_in_fixed;
  const auto it =
      std::upper_bound(knots.begin(), knots.end(), t_s, [](double t, const PoseKnot& k) { return t < k.t_s; });
  const PoseKnot& b = *it;
  const PoseKnot& a = *(it - 1);
  const double s = (t_s - a.t_s) / (b.t_s - a.t_s);
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  const Eigen::Quaterniond qa(a.sensor_in_fixed.rotation()), qb(b.sensor_in_fixed.rotation());
  pose.linear() = qa.slerp(s, qb).toRotationMatrix();
  pose.translation() = (1.0 - s) * a.sensor_in_fixed.translation() + s * b.sensor_in_fixed.translation();
  return pose;
}

Deskewer::Deskewer(const DeskewParams& params) : params_(params) { params_.validate(); }

void Deskewer::deskew(const PointCloudView& cloud, const PointTimeSpan& span, const std::vector<PoseKnot>& knots,
                      uint8_t* out) {
  if (!cloud.hasTime()) throw InvalidArgument("Deskewer::deskew: the cloud has no per-point time field");
  if (const auto bad = checkPointTimes(span, params_)) throw InvalidArgument("Deskewer::deskew: " + *bad);
  if (knots.empty()) throw InvalidArgument("Deskewer::deskew: no pose knots");
  for (std::size_t k = 0; k < knots.size(); ++k) {
    if (!std::isfinite(knots[k].t_s) || !knots[k].sensor_in_fixed.matrix().allFinite()) {
      throw InvalidArgument("Deskewer::deskew: pose knot " + std::to_string(k) + " is not finite");
    }
    if (k > 0 && !(knots[k].t_s > knots[k - 1].t_s)) {
      throw InvalidArgument("Deskewer::deskew: pose knot times must be strictly increasing (knot " + std::to_string(k) +
                            ")");
    }
  }
  max_travel_m_ = 0.0;
  if (span.timed == 0 || cloud.count == 0 || out == nullptr) return;
  const double need_lo = std::min(span.min_s, 0.0), need_hi = std::max(span.max_s, 0.0);
  if (knots.size() > 1 && (knots.front().t_s > need_lo + kToleranceS || knots.back().t_s < need_hi - kToleranceS)) {
    throw InvalidArgument("Deskewer::deskew: pose knots " + std::to_string(knots.front().t_s) + " .. " +
                          std::to_string(knots.back().t_s) + " s do not cover the point times and the stamp (" +
                          std::to_string(need_lo) + " .. " + std::to_string(need_hi) + " s)");
  }
  const double step = params_.time_step_s;
  const double t_lo = span.min_s;
  const std::size_t bins = static_cast<std::size_t>(std::floor(span.span() / step)) + 2;
  // The knots relative to the pose at the stamp, then one pose per time step between them. Normalised linear
  // quaternion interpolation instead of slerp: between knots milliseconds apart the sensor turns by milliradians, where
  // the two differ by far less than float precision, and the table is built per cloud.
  const Eigen::Isometry3d ref_inv = interpolatePose(knots, 0.0).inverse();
  rel_q_.resize(knots.size());
  rel_p_.resize(knots.size());
  for (std::size_t k = 0; k < knots.size(); ++k) {
    const Eigen::Isometry3d rel = ref_inv * knots[k].sensor_in_fixed;
    rel_q_[k] = Eigen::Quaterniond(rel.rotation());
    if (k > 0 && rel_q_[k].dot(rel_q_[k - 1]) < 0.0) rel_q_[k].coeffs() *= -1.0;  // the short way round
    rel_p_[k] = rel.translation();
  }
  table_.resize(bins);
  std::size_t seg = 0;  // knots[seg] .. knots[seg + 1] hold the current time
  for (std::size_t k = 0; k < bins; ++k) {
    const double t = t_lo + static_cast<double>(k) * step;
    while (seg + 2 < knots.size() && t > knots[seg + 1].t_s) ++seg;
    Eigen::Quaterniond q = rel_q_[seg];
    Eigen::Vector3d p = rel_p_[seg];
    if (knots.size() > 1) {
      const double f = std::clamp((t - knots[seg].t_s) / (knots[seg + 1].t_s - knots[seg].t_s), 0.0, 1.0);
      q.coeffs() = (1.0 - f) * rel_q_[seg].coeffs() + f * rel_q_[seg + 1].coeffs();
      q.normalize();
      p = (1.0 - f) * rel_p_[seg] + f * rel_p_[seg + 1];
    }
    table_[k].setZero();
    table_[k].topLeftCorner<3, 3>() = q.toRotationMatrix().cast<float>();
    table_[k].block<3, 1>(0, 3) = p.cast<float>();
    max_travel_m_ = std::max(max_travel_m_, p.norm());
  }
  switch (cloud.time_type) {
    case PointTimeType::kFloat32:
      deskewLoop<float>(cloud, table_, t_lo, step, out);
      break;
    case PointTimeType::kUint32:
      deskewLoop<uint32_t>(cloud, table_, t_lo, step, out);
      break;
    case PointTimeType::kFloat64:
      deskewLoop<double>(cloud, table_, t_lo, step, out);
      break;
  }
}

}  // namespace core
}  // namespace interaction_lane_grid
