// Exact closest point on a triangle (Ericson) and on a triangle mesh (kd-tree candidates with a proven
// radius, optional walk from a hint vertex). See docs/algorithms/thickness.md for the exactness argument.
#include <crownlink/core/exceptions.h>
#include <crownlink/geometry/closest_point.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <string>
#include <utility>

namespace crownlink {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// Closest point on segment [a, b]; barycentrics written into slots (ia, ib) of a zero vector.
TrianglePoint closest_on_segment(const Vec3& p, const Vec3& a, const Vec3& b, int ia, int ib) {
  const Vec3 ab = b - a;
  const double len2 = ab.squaredNorm();
  double t = len2 > 0.0 ? (p - a).dot(ab) / len2 : 0.0;
  t = std::clamp(t, 0.0, 1.0);
  TrianglePoint r;
  r.barycentric = Vec3::Zero();
  if (t <= 0.0) {
    r.point = a;
    r.barycentric[ia] = 1.0;
  } else if (t >= 1.0) {
    r.point = b;
    r.barycentric[ib] = 1.0;
  } else {
    r.point = a + t * ab;
    r.barycentric[ia] = 1.0 - t;
    r.barycentric[ib] = t;
  }
  r.squared_distance = (p - r.point).squaredNorm();
  return r;
}

TrianglePoint make(const Vec3& p, const Vec3& q, double u, double v, double w) {
  return {q, Vec3(u, v, w), (p - q).squaredNorm()};
}

/// Per-thread scratch of SurfaceDistance queries (const queries must be thread safe).
struct Scratch {
  std::vector<Neighbor> neighbors;
  std::vector<std::uint32_t> stamp;  // face -> generation of the query that tested it
  std::uint32_t generation = 0;

  void begin(size_t num_faces) {
    if (stamp.size() < num_faces) stamp.resize(num_faces, 0);
    if (++generation == 0) {  // wrapped: forget every old stamp
      std::fill(stamp.begin(), stamp.end(), 0);
      generation = 1;
    }
  }
  /// True the first time face f is seen in this query.
  bool first_visit(int f) {
    if (stamp[f] == generation) return false;
    stamp[f] = generation;
    return true;
  }
};

Scratch& scratch() {
  thread_local Scratch s;
  return s;
}

}  // namespace

double triangle_covering_radius(const Vec3& pa, const Vec3& pb, const Vec3& pc) {
  double e[3] = {(pb - pc).norm(), (pc - pa).norm(), (pa - pb).norm()};
  std::sort(e, e + 3);
  const double a = e[0], b = e[1], c = e[2];  // c longest
  const double area2 = (pb - pa).cross(pc - pa).norm();  // twice the area
  double h = 0.5 * c;
  if (area2 > 0.0) {
    if (a * a + b * b >= c * c) {
      h = a * b * c / (2.0 * area2);  // circumradius abc / (4 area)
    } else {
      const double d1 = b * b + c * c - a * a, d2 = a * a + c * c - b * b;
      h = std::max(d1 > 0.0 ? b * b * c / d1 : c, d2 > 0.0 ? a * a * c / d2 : c);
    }
  }
  if (!std::isfinite(h)) h = c;
  return std::min(h * (1.0 + 1e-9), c);
}

TrianglePoint closest_point_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 ab = b - a, ac = c - a, bc = c - b;
  // Degenerate (zero-area) triangle: it is the union of its edges.
  const double area2 = ab.cross(ac).squaredNorm();
  const double scale = std::max({ab.squaredNorm(), ac.squaredNorm(), bc.squaredNorm()});
  if (!(area2 > 1e-24 * scale * scale)) {
    TrianglePoint best = closest_on_segment(p, a, b, 0, 1);
    for (const TrianglePoint& r : {closest_on_segment(p, b, c, 1, 2), closest_on_segment(p, c, a, 2, 0)})
      if (r.squared_distance < best.squared_distance) best = r;
    return best;
  }

  // Ericson, Real-Time Collision Detection, 5.1.5: find the Voronoi region of p.
  const Vec3 ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0.0 && d2 <= 0.0) return make(p, a, 1, 0, 0);  // vertex region A

  const Vec3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0.0 && d4 <= d3) return make(p, b, 0, 1, 0);  // vertex region B

  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) {  // edge region AB
    const double v = d1 / (d1 - d3);
    return make(p, a + v * ab, 1.0 - v, v, 0.0);
  }

  const Vec3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0.0 && d5 <= d6) return make(p, c, 0, 0, 1);  // vertex region C

  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) {  // edge region AC
    const double w = d2 / (d2 - d6);
    return make(p, a + w * ac, 1.0 - w, 0.0, w);
  }

  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0) {  // edge region BC
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return make(p, b + w * bc, 0.0, 1.0 - w, w);
  }

  // Face region.
  const double denom = 1.0 / (va + vb + vc);
  const double v = vb * denom, w = vc * denom;
  return make(p, a + v * ab + w * ac, 1.0 - v - w, v, w);
}

// ---- SurfaceDistance ------------------------------------------------------------------------------------

namespace {

/// Face indices in range (MeshTopology assumes it), else InputError.
void check_faces(const std::vector<Triangle>& faces, int nv) {
  for (size_t f = 0; f < faces.size(); ++f)
    for (int c : faces[f])
      if (c < 0 || c >= nv)
        throw InputError("SurfaceDistance: face " + std::to_string(f) + " has vertex index " + std::to_string(c) +
                         " out of range [0, " + std::to_string(nv) + ")");
}

const TriMesh& checked_faces(const TriMesh& mesh) {
  check_faces(mesh.faces, mesh.num_vertices());
  return mesh;
}

}  // namespace

SurfaceDistance::SurfaceDistance(const TriMesh& mesh, const SurfaceDistanceOptions& options)
    : SurfaceDistance(mesh.vertices, mesh.faces, MeshTopology(checked_faces(mesh)), options) {}

SurfaceDistance::SurfaceDistance(std::vector<Vec3> positions, std::vector<Triangle> faces,
                                 const MeshTopology& topology, const SurfaceDistanceOptions& options)
    : positions_(std::move(positions)), faces_(std::move(faces)), topology_(topology), options_(options) {
  if (faces_.empty()) throw InputError("SurfaceDistance: the mesh has no triangles");
  if (!(options_.long_face_factor > 0.0)) throw InputError("SurfaceDistance: long_face_factor must be > 0");
  const int nv = static_cast<int>(positions_.size());
  if (topology_.num_vertices() != nv)
    throw InputError("SurfaceDistance: the topology has " + std::to_string(topology_.num_vertices()) +
                     " vertices, the mesh " + std::to_string(nv));
  check_faces(faces_, nv);
  index_ = PointIndex({}, options_.index);
  rebuild_geometry();
}

void SurfaceDistance::update(std::vector<Vec3> positions) {
  if (positions.size() != positions_.size())
    throw InputError("SurfaceDistance::update: " + std::to_string(positions.size()) + " positions for a mesh of " +
                     std::to_string(positions_.size()) + " vertices");
  positions_ = std::move(positions);
  rebuild_geometry();
}

void SurfaceDistance::rebuild_geometry() {
  index_.rebuild(positions_);  // throws InputError on a non-finite coordinate
  const size_t nf = faces_.size(), nv = positions_.size();

  face_normals_.assign(nf, Vec3::Zero());
  face_longest_edge_.assign(nf, 0.0);
  vertex_normals_.assign(nv, Vec3::Zero());
  longest_edge_ = 0.0;
  for (size_t f = 0; f < nf; ++f) {
    const Triangle& t = faces_[f];
    const Vec3 x[3] = {positions_[t[0]], positions_[t[1]], positions_[t[2]]};
    const Vec3 n = (x[1] - x[0]).cross(x[2] - x[0]);
    const double len = n.norm();
    if (len > 0.0) face_normals_[f] = n / len;
    double longest = 0.0;
    for (int k = 0; k < 3; ++k) {
      const Vec3 e1 = x[(k + 1) % 3] - x[k], e2 = x[(k + 2) % 3] - x[k];
      longest = std::max(longest, e1.norm());
      const double angle = std::atan2(e1.cross(e2).norm(), e1.dot(e2));
      vertex_normals_[t[k]] += angle * face_normals_[f];
    }
    face_longest_edge_[f] = longest;
    longest_edge_ = std::max(longest_edge_, longest);
  }
  for (Vec3& n : vertex_normals_) {
    const double len = n.norm();
    if (len > 0.0) n /= len;
  }

  // Long faces: tested on every query so that the search radius only needs the short faces' size.
  std::vector<double> sorted = face_longest_edge_;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(nf / 2), sorted.end());
  const double cut = options_.long_face_factor * sorted[nf / 2];
  is_long_face_.assign(nf, 0);
  long_faces_.clear();
  allowance_ = 0.0;
  for (size_t f = 0; f < nf; ++f) {
    if (face_longest_edge_[f] > cut) {
      is_long_face_[f] = 1;
      long_faces_.push_back(static_cast<int>(f));
      continue;
    }
    const Triangle& t = faces_[f];
    allowance_ = std::max(allowance_, triangle_covering_radius(positions_[t[0]], positions_[t[1]], positions_[t[2]]));
  }

  // Star cylinders: the 1-ring (non-long faces) of v, a union of triangles on v and its neighbours, lies
  // within max |(u - v) . n| of the tangent plane and max lateral |u - v| of the axis (both convex).
  stars_.assign(nv, Star{});
  for (size_t v = 0; v < nv; ++v) {
    const Vec3& n = vertex_normals_[v];
    stars_[v].axis = n.squaredNorm() > 0.5 ? n : Vec3::UnitX();
  }
  for (size_t f = 0; f < nf; ++f) {
    if (is_long_face_[f]) continue;
    for (int v : faces_[f]) {
      Star& star = stars_[v];
      for (int u : faces_[f]) {
        const Vec3 e = positions_[u] - positions_[v];
        const double z = e.dot(star.axis);
        star.height = std::max(star.height, std::abs(z));
        star.radius = std::max(star.radius, (e - z * star.axis).norm());
      }
    }
  }
  for (Star& star : stars_) {  // a hair of slack against rounding
    star.height = star.height * (1.0 + 1e-9) + 1e-12;
    star.radius = star.radius * (1.0 + 1e-9) + 1e-12;
  }
}

bool SurfaceDistance::star_farther_than(const Vec3& p, int v, double limit) const {
  const Star& star = stars_[v];
  const Vec3 e = p - positions_[v];
  const double z = e.dot(star.axis);
  const double dz = std::max(0.0, std::abs(z) - star.height);
  const double r2 = std::max(0.0, e.squaredNorm() - z * z);
  double lb2 = dz * dz;
  if (r2 > star.radius * star.radius) {
    const double dr = std::sqrt(r2) - star.radius;
    lb2 += dr * dr;
  }
  return lb2 > limit * limit;
}

bool SurfaceDistance::outside_of_vertex(const Vec3& p, int v) const {
  if (v < 0 || v >= num_vertices()) throw InputError("SurfaceDistance: vertex " + std::to_string(v) + " out of range");
  return (p - positions_[v]).dot(vertex_normals_[v]) >= 0.0;
}

Vec3 SurfaceDistance::pseudonormal(int face, const Vec3& bary) const {
  const Triangle& t = faces_[face];
  int zeros = 0, zero_slot = -1, live_slot = -1;
  for (int k = 0; k < 3; ++k) {
    if (bary[k] == 0.0) {
      ++zeros;
      zero_slot = k;
    } else {
      live_slot = k;
    }
  }
  Vec3 n = face_normals_[face];
  if (zeros == 2) {  // a corner
    n = vertex_normals_[t[live_slot]];
  } else if (zeros == 1) {  // an edge: the faces holding both of its vertices
    const int a = t[(zero_slot + 1) % 3], b = t[(zero_slot + 2) % 3];
    Vec3 sum = Vec3::Zero();
    for (int f : topology_.vertex_faces(a)) {
      const Triangle& g = faces_[f];
      if (g[0] == b || g[1] == b || g[2] == b) sum += face_normals_[f];
    }
    n = sum;
  }
  if (n.squaredNorm() == 0.0) n = face_normals_[face];
  return n;
}

SurfaceDistance::Hit SurfaceDistance::closest(const Vec3& p) const {
  if (empty()) throw InputError("SurfaceDistance::closest on an empty surface");
  const Neighbor start = index_.nearest(p);
  assert(start.index >= 0);
  return solve(p, start.index, true);
}

SurfaceDistance::Hit SurfaceDistance::closest_from_hint(const Vec3& p, int hint_vertex) const {
  if (empty()) throw InputError("SurfaceDistance::closest_from_hint on an empty surface");
  if (hint_vertex < 0 || hint_vertex >= num_vertices())
    throw InputError("SurfaceDistance: hint vertex " + std::to_string(hint_vertex) + " out of range [0, " +
                     std::to_string(num_vertices()) + ")");
  return solve(p, hint_vertex, false);
}

SurfaceDistance::Hit SurfaceDistance::solve(const Vec3& p, int start, bool start_is_nearest) const {
  Scratch& s = scratch();
  s.begin(faces_.size());

  Hit hit;
  double best_sq = kInf;
  auto test = [&](int f) {
    const Triangle& t = faces_[f];
    const TrianglePoint r = closest_point_on_triangle(p, positions_[t[0]], positions_[t[1]], positions_[t[2]]);
    if (r.squared_distance < best_sq) {
      best_sq = r.squared_distance;
      hit.point = r.point;
      hit.barycentric = r.barycentric;
      hit.face = f;
    }
  };
  auto test_around = [&](int v) {
    for (int f : topology_.vertex_faces(v))
      if (s.first_visit(f)) test(f);
  };

  // 1. Local phase: a vertex with faces near p, then its faces.
  int m = start;
  double dm = (p - positions_[m]).norm();
  if (!start_is_nearest) {  // greedy descent over vertex distances (strictly decreasing: terminates)
    for (bool moved = true; moved;) {
      moved = false;
      for (int n : topology_.neighbors(m)) {
        const double dn = (p - positions_[n]).norm();
        if (dn < dm) {
          m = n;
          dm = dn;
          moved = true;
        }
      }
    }
  }
  int nearest = m;  // the nearest vertex seen so far (exact already when start_is_nearest)
  double nearest_d = dm;
  if (topology_.vertex_faces(m).empty()) {  // an unreferenced vertex: the nearest vertex that has faces
    for (int k = 8;; k *= 2) {
      const std::vector<Neighbor> near = index_.k_nearest(p, k);
      const auto it = std::find_if(near.begin(), near.end(),
                                   [&](const Neighbor& n) { return !topology_.vertex_faces(n.index).empty(); });
      if (it != near.end()) {
        m = it->index;
        dm = it->distance;
        break;
      }
      assert(static_cast<int>(near.size()) < num_vertices());  // some vertex has faces
    }
  }
  test_around(m);
  // Face walk: the faces around the current best face's corners, while that improves.
  for (int round = 0; round < 256 && hit.face >= 0; ++round) {
    const int before = hit.face;
    for (int c : faces_[before]) test_around(c);
    if (hit.face == before) break;
  }
  // Long faces are tested every time (they are not covered by the radius allowance).
  for (int f : long_faces_)
    if (s.first_visit(f)) test(f);

  // 2. Certification. The closest face T* (if short) has a corner within d* + h_T* <= best + allowance,
  // and that corner's star contains T*, so its star bound is <= d* <= best: it is not skipped.
  double best = std::sqrt(best_sq);
  const double radius = (best + allowance_) * (1.0 + 1e-12) + 1e-12;
  index_.radius_neighbors(p, radius, s.neighbors, false);
  for (const Neighbor& nb : s.neighbors) {
    if (nb.distance < nearest_d || (nb.distance == nearest_d && nb.index < nearest)) {
      nearest = nb.index;
      nearest_d = nb.distance;
    }
    if (star_farther_than(p, nb.index, best * (1.0 + 1e-12) + 1e-12)) continue;
    const double before = best_sq;
    test_around(nb.index);
    if (best_sq < before) best = std::sqrt(best_sq);
  }
  // The nearest vertex is certain when it is inside the searched ball; otherwise (only possible when the
  // closest face is a long face, or the start was an unreferenced vertex) ask the kd-tree.
  if (!start_is_nearest && nearest_d > radius) {
    const Neighbor n = index_.nearest(p);
    nearest = n.index;
    nearest_d = n.distance;
  }

  assert(hit.face >= 0);
  hit.distance = best;
  hit.nearest_vertex = nearest;
  hit.nearest_vertex_distance = nearest_d;
  hit.outside = (p - hit.point).dot(pseudonormal(hit.face, hit.barycentric)) >= 0.0;
  return hit;
}

}  // namespace crownlink
