#pragma once
/// @file side_cache.h
/// Which side of a surface points lie on, for points that move a little at a time: the answer of
/// SurfaceDistance::signed_distance_from_hint(x, hint) < 0, exactly, remembered per moving point so that a
/// small move needs no query.
///
/// Why a remembered answer still holds: the signed distance changes sign only through 0 while the closest
/// surface point stays off the surface's open boundary (on an open surface the pseudonormal's side flips
/// beside the rim at any distance). So x is on the side of the point p last tested for the same slot when
/// |x - p| < |sd(p)| (no point between them reaches the surface) and p is farther than |sd(p)| + 2 |x - p|
/// from the boundary (no point between them has its closest point on it).
#include <crownlink/geometry/closest_point.h>
#include <crownlink/geometry/spatial_index.h>

#include <vector>

namespace crownlink {

class SideCache {
 public:
  /// Side tests against `surface` (which must outlive the cache and not move) for `slots` moving points.
  /// Finds the surface's boundary (its topology's boundary vertices) once.
  SideCache(const SurfaceDistance& surface, int slots);

  /// True when x lies inside the surface (signed distance < 0), the same answer as
  /// surface.signed_distance_from_hint(x, hint) < 0. Calls for different slots may run on different
  /// threads at once; one slot must not be used by two threads at once. Throws InputError on a slot or
  /// hint out of range.
  bool inside(const Vec3& x, int slot, int hint);
  /// The same answer, also trying what slot `donor` remembers when `slot`'s own memory does not hold x
  /// (the point a neighbour tested last is as good a witness: nothing in the rule above is particular
  /// to a slot); `slot` then remembers the donor's point. The donor must not be in use by another thread
  /// (e.g. the slot this thread handled just before). donor = -1: inside(x, slot, hint).
  bool inside(const Vec3& x, int slot, int hint, int donor);

  /// How many inside() calls needed a query of the surface (a statistic; not while inside() runs).
  [[nodiscard]] long queries() const;

 private:
  struct Entry {
    Vec3 at = Vec3::Zero();
    double clear = -1.0;  ///< |signed distance| at `at`, mm; < 0: nothing remembered
    double margin = 0.0;  ///< lower bound of the distance from `at` to the boundary, mm
    bool inside = false;
    int queries = 0;  ///< queries made for this slot
  };
  [[nodiscard]] double boundary_distance(const Vec3& x) const;
  /// Whether e's remembered point is a witness of x's side.
  [[nodiscard]] static bool holds(const Entry& e, const Vec3& x);

  const SurfaceDistance* surface_;
  std::vector<Entry> entries_;
  PointIndex boundary_index_;   ///< the boundary vertices
  double boundary_edge_ = 0.0;  ///< the longest edge between two boundary vertices, mm
  bool has_boundary_ = false;
};

}  // namespace crownlink
