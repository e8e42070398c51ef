#pragma once

// RAII over the reentrant GEOS C API (the C++ API is not stable across GEOS releases). GEOS errors become
// core::GeometryError.

#include <memory>
#include <string>
#include <vector>

#include <geos_c.h>

#include "interaction_lane_grid/core/common/geometry.hpp"

namespace interaction_lane_grid {
namespace core {
namespace geos {

/// One GEOS context; not thread-safe, so use one per thread or per owning object.
class Context {
 public:
  Context();
  ~Context();
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;
  GEOSContextHandle_t handle() const { return handle_; }
  /// The last error GEOS reported through this context ("" if none), cleared by the call.
  std::string takeError();

 private:
  static void onError(const char* message, void* userdata);
  GEOSContextHandle_t handle_;
  std::string last_error_;
};

/// Owning pointer to a GEOS geometry, destroyed through its context.
class Geometry {
 public:
  Geometry() = default;
  Geometry(const Context& ctx, GEOSGeometry* g) : ctx_(&ctx), g_(g) {}
  ~Geometry() { reset(); }
  Geometry(Geometry&& o) noexcept : ctx_(o.ctx_), g_(o.g_) { o.g_ = nullptr; }
  Geometry& operator=(Geometry&& o) noexcept {
    if (this != &o) {
      reset();
      ctx_ = o.ctx_;
      g_ = o.g_;
      o.g_ = nullptr;
    }
    return *this;
  }
  Geometry(const Geometry&) = delete;
  Geometry& operator=(const Geometry&) = delete;
  const GEOSGeometry* get() const { return g_; }
  explicit operator bool() const { return g_ != nullptr; }
  void reset();

 private:
  const Context* ctx_ = nullptr;
  GEOSGeometry* g_ = nullptr;
};

/// Polygon from a ring (closed automatically). @throws GeometryError if GEOS refuses it.
Geometry makePolygon(Context& ctx, const Ring2& ring);
/// True if the polygon is valid (simple, non-degenerate); otherwise `reason` says why.
bool isValid(Context& ctx, const Geometry& g, std::string* reason = nullptr);
/// GEOS's repair of an invalid geometry (GEOSMakeValid). @throws GeometryError on failure.
Geometry makeValid(Context& ctx, const Geometry& g);
/// Area [m^2].
double area(Context& ctx, const Geometry& g);
/// Intersection geometry. @throws GeometryError on a GEOS failure.
Geometry intersection(Context& ctx, const Geometry& a, const Geometry& b);
/// The part of g inside the box (GEOSClipByRect: fast, exact for the intersection with anything inside the box).
/// @throws GeometryError on a GEOS failure.
Geometry clipByBox(Context& ctx, const Geometry& g, const Box2& box);
/// Area of the intersection [m^2]; 0 for disjoint inputs.
double intersectionArea(Context& ctx, const Geometry& a, const Geometry& b);
/// Every vertex of the geometry's polygons/lines (used to locate an overlap along a centerline).
std::vector<Point2> vertices(Context& ctx, const Geometry& g);

/// A geometry prepared for repeated predicates against many others (GEOS's indexed PreparedGeometry); it refers to
/// `g`, which must outlive it.
class Prepared {
 public:
  /// @throws GeometryError if GEOS cannot prepare it.
  Prepared(Context& ctx, const Geometry& g);
  ~Prepared();
  Prepared(const Prepared&) = delete;
  Prepared& operator=(const Prepared&) = delete;
  /// Do the two geometries share any point (touching counts)? @throws GeometryError on a GEOS failure.
  bool intersects(const Geometry& other) const;

 private:
  Context* ctx_;
  const GEOSPreparedGeometry* p_;
};

}  // namespace geos
}  // namespace core
}  // namespace interaction_lane_grid
