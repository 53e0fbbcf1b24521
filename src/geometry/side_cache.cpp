// Remembered side tests. See side_cache.h.
#include <crownlink/core/exceptions.h>
#include <crownlink/geometry/side_cache.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <utility>

namespace crownlink {

SideCache::SideCache(const SurfaceDistance& surface, int slots)
    : surface_(&surface), entries_(static_cast<size_t>(std::max(slots, 0))) {
  // The boundary vertices, and the longest edge between two of them (at least the longest boundary
  // edge: a chord between two boundary vertices only makes the bound below more cautious).
  const MeshTopology& topology = surface.topology();
  const std::vector<Vec3>& x = surface.positions();
  std::vector<char> on_boundary(static_cast<size_t>(surface.num_vertices()), 0);
  for (int v = 0; v < surface.num_vertices(); ++v) {
    if (!topology.is_boundary_vertex(v)) continue;
    on_boundary[static_cast<size_t>(v)] = 1;
    for (int w : topology.neighbors(v))
      if (topology.is_boundary_vertex(w))
        boundary_edge_ = std::max(boundary_edge_, (x[static_cast<size_t>(w)] - x[static_cast<size_t>(v)]).norm());
  }
  std::vector<Vec3> points;
  for (size_t v = 0; v < on_boundary.size(); ++v)
    if (on_boundary[v]) points.push_back(x[v]);
  has_boundary_ = !points.empty();
  boundary_index_ = PointIndex(std::move(points));
}

long SideCache::queries() const {
  long n = 0;
  for (const Entry& e : entries_) n += e.queries;
  return n;
}

double SideCache::boundary_distance(const Vec3& x) const {
  if (!has_boundary_) return std::numeric_limits<double>::infinity();
  // Each point of a boundary edge is within half its length of one of its ends.
  return boundary_index_.nearest(x).distance - 0.5 * boundary_edge_;
}

bool SideCache::holds(const Entry& e, const Vec3& x) {
  if (!(e.clear > 0.0)) return false;
  const double moved = (x - e.at).norm();
  // With a relative hair for the rounding of the distances.
  return moved < e.clear * (1.0 - 1e-9) && e.margin > e.clear + 2.0 * moved + 1e-9;
}

bool SideCache::inside(const Vec3& x, int slot, int hint) {
  return inside(x, slot, hint, -1);
}

bool SideCache::inside(const Vec3& x, int slot, int hint, int donor) {
  auto check = [&](int s, const char* what) {
    if (s < 0 || s >= static_cast<int>(entries_.size()))
      throw InputError(std::string("SideCache: ") + what + " " + std::to_string(s) + " out of range [0, " +
                       std::to_string(entries_.size()) + ")");
  };
  check(slot, "slot");
  if (donor != -1) check(donor, "donor slot");
  Entry& e = entries_[static_cast<size_t>(slot)];
  if (holds(e, x)) return e.inside;
  if (donor >= 0 && donor != slot) {
    const Entry& d = entries_[static_cast<size_t>(donor)];
    if (holds(d, x)) {
      e = {d.at, d.clear, d.margin, d.inside, e.queries};
      return e.inside;
    }
  }
  const double sd = surface_->signed_distance_from_hint(x, hint);  // throws on a bad hint
  e = {x, std::abs(sd), boundary_distance(x), sd < 0.0, e.queries + 1};
  return e.inside;
}

}  // namespace crownlink
