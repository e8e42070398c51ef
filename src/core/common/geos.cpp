#include "interaction_lane_grid/core/common/geos.hpp"

#include <cstdarg>

#include "interaction_lane_grid/core/common/errors.hpp"

namespace interaction_lane_grid {
namespace core {
namespace geos {

Context::Context() : handle_(GEOS_init_r()) {
  if (handle_ == nullptr) throw GeometryError("GEOS_init_r failed");
  GEOSContext_setErrorMessageHandler_r(handle_, &Context::onError, this);
}

Context::~Context() { GEOS_finish_r(handle_); }

void Context::onError(const char* message, void* userdata) {
  static_cast<Context*>(userdata)->last_error_ = message != nullptr ? message : "unknown GEOS error";
}

std::string Context::takeError() {
  std::string e;
  e.swap(last_error_);
  return e;
}

void Geometry::reset() {
  if (g_ != nullptr && ctx_ != nullptr) GEOSGeom_destroy_r(ctx_->handle(), g_);
  g_ = nullptr;
}

namespace {
[[noreturn]] void fail(Context& ctx, const std::string& what) {
  std::string e = ctx.takeError();
  throw GeometryError("GEOS " + what + " failed" + (e.empty() ? std::string() : ": " + e));
}
}  // namespace

Geometry makePolygon(Context& ctx, const Ring2& ring) {
  if (ring.size() < 3) throw GeometryError("a polygon needs at least 3 vertices, got " + std::to_string(ring.size()));
  GEOSContextHandle_t h = ctx.handle();
  const auto n = static_cast<unsigned>(ring.size());
  GEOSCoordSequence* seq = GEOSCoordSeq_create_r(h, n + 1, 2);
  if (seq == nullptr) fail(ctx, "coordinate sequence");
  for (unsigned i = 0; i <= n; ++i) {
    const Point2& p = ring[i % n];
    GEOSCoordSeq_setXY_r(h, seq, i, p.x(), p.y());
  }
  GEOSGeometry* shell = GEOSGeom_createLinearRing_r(h, seq);  // takes ownership of seq
  if (shell == nullptr) fail(ctx, "linear ring");
  GEOSGeometry* poly = GEOSGeom_createPolygon_r(h, shell, nullptr, 0);  // takes ownership of shell
  if (poly == nullptr) fail(ctx, "polygon");
  return Geometry(ctx, poly);
}

bool isValid(Context& ctx, const Geometry& g, std::string* reason) {
  const char v = GEOSisValid_r(ctx.handle(), g.get());
  if (v == 2) fail(ctx, "validity check");
  if (v == 0 && reason != nullptr) {
    char* r = GEOSisValidReason_r(ctx.handle(), g.get());
    *reason = r != nullptr ? r : "invalid";
    if (r != nullptr) GEOSFree_r(ctx.handle(), r);
  }
  return v == 1;
}

Geometry makeValid(Context& ctx, const Geometry& g) {
  GEOSGeometry* r = GEOSMakeValid_r(ctx.handle(), g.get());
  if (r == nullptr) fail(ctx, "make-valid");
  return Geometry(ctx, r);
}

double area(Context& ctx, const Geometry& g) {
  double a = 0.0;
  if (GEOSArea_r(ctx.handle(), g.get(), &a) == 0) fail(ctx, "area");
  return a;
}

Geometry intersection(Context& ctx, const Geometry& a, const Geometry& b) {
  GEOSGeometry* r = GEOSIntersection_r(ctx.handle(), a.get(), b.get());
  if (r == nullptr) fail(ctx, "intersection");
  return Geometry(ctx, r);
}

Geometry clipByBox(Context& ctx, const Geometry& g, const Box2& box) {
  GEOSGeometry* r = GEOSClipByRect_r(ctx.handle(), g.get(), box.min.x(), box.min.y(), box.max.x(), box.max.y());
  if (r == nullptr) fail(ctx, "clip by rectangle");
  return Geometry(ctx, r);
}

double intersectionArea(Context& ctx, const Geometry& a, const Geometry& b) {
  if (GEOSIntersects_r(ctx.handle(), a.get(), b.get()) != 1) return 0.0;
  Geometry i = intersection(ctx, a, b);
  return area(ctx, i);
}

Prepared::Prepared(Context& ctx, const Geometry& g) : ctx_(&ctx), p_(GEOSPrepare_r(ctx.handle(), g.get())) {
  if (p_ == nullptr) fail(ctx, "prepare");
}

Prepared::~Prepared() { GEOSPreparedGeom_destroy_r(ctx_->handle(), p_); }

bool Prepared::intersects(const Geometry& other) const {
  const char r = GEOSPreparedIntersects_r(ctx_->handle(), p_, other.get());
  if (r == 2) fail(*ctx_, "prepared intersects");
  return r == 1;
}

std::vector<Point2> vertices(Context& ctx, const Geometry& g) {
  std::vector<Point2> out;
  GEOSGeometry* pts = GEOSGeom_extractUniquePoints_r(ctx.handle(), g.get());
  if (pts == nullptr) fail(ctx, "point extraction");
  Geometry owner(ctx, pts);
  const int n = GEOSGetNumGeometries_r(ctx.handle(), pts);
  out.reserve(static_cast<std::size_t>(std::max(n, 0)));
  for (int i = 0; i < n; ++i) {
    const GEOSGeometry* p = GEOSGetGeometryN_r(ctx.handle(), pts, i);
    double x = 0.0, y = 0.0;
    if (GEOSGeomGetX_r(ctx.handle(), p, &x) == 1 && GEOSGeomGetY_r(ctx.handle(), p, &y) == 1) out.emplace_back(x, y);
  }
  return out;
}

}  // namespace geos
}  // namespace core
}  // namespace interaction_lane_grid
