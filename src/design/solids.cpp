#include <crownlink/core/exceptions.h>
#include <crownlink/design/solids.h>
#include <crownlink/mesh/self_intersection.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>
#include <unordered_map>

namespace crownlink {
namespace {

double cross2(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return a.x() * b.y() - a.y() * b.x();
}

bool point_in_triangle(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                       const Eigen::Vector2d& c) {
  const double d1 = cross2(b - a, p - a), d2 = cross2(c - b, p - b), d3 = cross2(a - c, p - c);
  return d1 >= 0 && d2 >= 0 && d3 >= 0;
}

/// Ear clipping of a simple polygon given counter-clockwise; returns index triples into `poly`. Ears
/// whose new diagonal `taken(i, j)` says exists already are skipped (it would become a non-manifold edge).
template <class Taken>
std::vector<std::array<int, 3>> ear_clip(const std::vector<Eigen::Vector2d>& poly, const Taken& taken) {
  const int n = static_cast<int>(poly.size());
  std::vector<int> idx(n);
  for (int i = 0; i < n; ++i) idx[i] = i;
  std::vector<std::array<int, 3>> tris;
  int guard = 0;
  while (idx.size() > 3 && guard < 4 * n * n) {
    ++guard;
    const int m = static_cast<int>(idx.size());
    int best = -1;
    double best_quality = -1;
    for (int k = 0; k < m; ++k) {
      const int a = idx[(k + m - 1) % m], b = idx[k], c = idx[(k + 1) % m];
      if (cross2(poly[b] - poly[a], poly[c] - poly[b]) <= 1e-14) continue;  // reflex or flat
      if (m > 3 && taken(a, c)) continue;  // the diagonal is an edge of the surface already
      bool empty = true;
      for (int q = 0; q < m && empty; ++q) {
        const int j = idx[q];
        if (j == a || j == b || j == c) continue;
        if (point_in_triangle(poly[j], poly[a], poly[b], poly[c])) empty = false;
      }
      if (!empty) continue;
      // Prefer well-shaped ears: the smallest angle of the triangle.
      const Eigen::Vector2d ab = poly[b] - poly[a], bc = poly[c] - poly[b], ca = poly[a] - poly[c];
      const double area2 = cross2(ab, bc);
      const double quality = area2 / (ab.squaredNorm() + bc.squaredNorm() + ca.squaredNorm());
      if (quality > best_quality) {
        best_quality = quality;
        best = k;
      }
    }
    if (best < 0) throw InputError("the margin loop folds over itself seen along the tooth axis: cannot close it");
    tris.push_back({idx[(best + m - 1) % m], idx[best], idx[(best + 1) % m]});
    idx.erase(idx.begin() + best);
  }
  if (idx.size() == 3) tris.push_back({idx[0], idx[1], idx[2]});
  return tris;
}

}  // namespace

TriMesh close_loop(const TriMesh& open, const std::vector<int>& loop, const Vec3& axis) {
  if (loop.size() < 3) throw InputError("the margin loop has fewer than 3 vertices: cannot close it");
  const Vec3 z = axis.normalized();
  const Vec3 x = z.unitOrthogonal();
  const Vec3 y = z.cross(x);
  std::vector<Eigen::Vector2d> poly;
  poly.reserve(loop.size());
  for (int v : loop) poly.emplace_back(open.vertices[v].dot(x), open.vertices[v].dot(y));
  double area2 = 0;
  for (size_t i = 0; i < poly.size(); ++i) area2 += cross2(poly[i], poly[(i + 1) % poly.size()]);
  const bool ccw = area2 > 0;
  std::vector<Eigen::Vector2d> ordered(poly);
  if (!ccw) std::reverse(ordered.begin(), ordered.end());
  const int n = static_cast<int>(loop.size());
  auto vertex_of = [&](int k) { return ccw ? loop[k] : loop[n - 1 - k]; };
  // Edges of the open surface between two loop vertices (a cap triangle must not add a third face).
  std::unordered_map<int, int> loop_slot;
  for (int k = 0; k < n; ++k) loop_slot[loop[k]] = k;
  std::unordered_map<std::uint64_t, char> surface_edges;
  auto key = [](int a, int b) {
    return (static_cast<std::uint64_t>(std::min(a, b)) << 32) | static_cast<std::uint32_t>(std::max(a, b));
  };
  for (const Triangle& f : open.faces)
    for (int e = 0; e < 3; ++e)
      if (loop_slot.count(f[e]) && loop_slot.count(f[(e + 1) % 3])) surface_edges[key(f[e], f[(e + 1) % 3])] = 1;
  auto taken = [&](int i, int j) { return surface_edges.count(key(vertex_of(i), vertex_of(j))) > 0; };
  std::vector<std::array<int, 3>> tris;
  try {
    tris = ear_clip(ordered, taken);
  } catch (const InputError&) {
    // A jagged scan margin can fold over itself seen along the axis: close it with a fan around a new
    // vertex at the loop's centroid instead (still watertight and consistently oriented).
    TriMesh closed = open;
    Vec3 centre = Vec3::Zero();
    for (int v : loop) centre += open.vertices[v];
    closed.vertices.emplace_back(centre / static_cast<double>(n));
    const int c = closed.num_vertices() - 1;
    for (int k = 0; k < n; ++k) closed.faces.push_back({loop[(k + 1) % n], loop[k], c});
    return closed;
  }
  TriMesh closed = open;
  // A boundary loop runs along its faces' edges (a→b in some face); the cap must use b→a. Ears are
  // counter-clockwise in `ordered`: in loop order when ccw (so flip them), against it otherwise.
  for (const auto& t : tris) {
    const int a = vertex_of(t[0]), b = vertex_of(t[1]), c = vertex_of(t[2]);
    if (ccw)
      closed.faces.push_back({a, c, b});
    else
      closed.faces.push_back({a, b, c});
  }
  return closed;
}

TriMesh close_loop_without_crossings(const TriMesh& open, const std::vector<int>& loop, const Vec3& axis,
                                     const CapOptions& options, SelfIntersections* crossings) {
  if (!(options.skirt_depth > 0.0)) throw InputError("the skirt depth must be > 0 mm");
  TriMesh capped = close_loop(open, loop, axis);
  const size_t before = find_self_intersections(open).pairs.size();
  SelfIntersections cap_crossings = find_self_intersections(capped);
  const size_t with_cap = cap_crossings.pairs.size();
  if (with_cap <= before) {
    if (crossings) *crossings = std::move(cap_crossings);
    return capped;
  }
  // The skirt: loop vertex a gets a copy a' on the plane skirt_depth below the lowest loop vertex; the
  // wall quad of loop edge a→b (which the surface's faces run along) uses b→a, as the cap would, and
  // leaves a'→b' for the flat cap, which close_loop then adds to the new boundary loop.
  const Vec3 z = axis.normalized();
  double lowest = std::numeric_limits<double>::infinity();
  for (int v : loop) lowest = std::min(lowest, open.vertices[v].dot(z));
  const double base = lowest - options.skirt_depth;
  TriMesh walled = open;
  const int n = static_cast<int>(loop.size());
  std::vector<int> bottom(static_cast<size_t>(n));
  for (int k = 0; k < n; ++k) {
    const Vec3& x = open.vertices[loop[k]];
    walled.vertices.emplace_back(x - (x.dot(z) - base) * z);
    bottom[static_cast<size_t>(k)] = walled.num_vertices() - 1;
  }
  for (int k = 0; k < n; ++k) {
    const int a = loop[k], b = loop[(k + 1) % n];
    const int a2 = bottom[static_cast<size_t>(k)], b2 = bottom[static_cast<size_t>((k + 1) % n)];
    walled.faces.push_back({b, a, a2});
    walled.faces.push_back({b, a2, b2});
  }
  TriMesh skirted = close_loop(walled, bottom, axis);
  SelfIntersections skirt_crossings = find_self_intersections(skirted);
  const bool skirt = skirt_crossings.pairs.size() < with_cap;
  if (crossings) *crossings = std::move(skirt ? skirt_crossings : cap_crossings);
  return skirt ? skirted : capped;
}

namespace {

/// outer + reversed inner (less the inner faces marked in `left_out`) + the band between the margins.
/// `kept[k]`: margin[k] keeps its inner vertex on the band; else the band joins margin[k] to the inner
/// vertex of the last kept loop vertex before it. `band_edge` receives, per band face, its loop edge k.
TriMesh solid_with_band(const TriMesh& outer, const TriMesh& inner, const std::vector<int>& margin,
                        const std::vector<char>& kept, const std::vector<char>& left_out, std::vector<int>& band_edge) {
  const int n = outer.num_vertices(), m = static_cast<int>(margin.size());
  TriMesh solid;
  solid.vertices = outer.vertices;
  solid.vertices.insert(solid.vertices.end(), inner.vertices.begin(), inner.vertices.end());
  solid.faces = outer.faces;
  for (size_t f = 0; f < inner.faces.size(); ++f)
    if (!left_out[f]) solid.faces.push_back({inner.faces[f][0] + n, inner.faces[f][2] + n, inner.faces[f][1] + n});
  std::vector<int> inner_of(static_cast<size_t>(m));
  int start = 0;
  while (!kept[static_cast<size_t>(start)]) ++start;  // the caller keeps at least 3
  for (int j = 0, current = start; j < m; ++j) {
    const int k = (start + j) % m;
    if (kept[static_cast<size_t>(k)]) current = k;
    inner_of[static_cast<size_t>(k)] = margin[static_cast<size_t>(current)] + n;
  }
  // The margin loop runs along outer's boundary edges a→b (as in its faces); the band quad uses b→a on
  // the outer side and a'→b' on the reversed inner side; the quad of an edge ending at a vertex that
  // is not kept is one triangle.
  band_edge.clear();
  for (int k = 0; k < m; ++k) {
    const int a = margin[static_cast<size_t>(k)], b = margin[static_cast<size_t>((k + 1) % m)];
    const int ai = inner_of[static_cast<size_t>(k)], bi = inner_of[static_cast<size_t>((k + 1) % m)];
    solid.faces.push_back({b, a, ai});
    band_edge.push_back(k);
    if (bi != ai) {
      solid.faces.push_back({b, ai, bi});
      band_edge.push_back(k);
    }
  }
  return solid;
}

}  // namespace

TriMesh crown_solid(const TriMesh& outer, const TriMesh& inner, const std::vector<int>& margin,
                    SelfIntersections* crossings_out) {
  const int m = static_cast<int>(margin.size());
  const int first_band = 2 * outer.num_faces();  // while no inner face is left out
  std::vector<char> kept(static_cast<size_t>(m), 1), left_out(outer.faces.size(), 0);
  std::vector<int> band_edge;
  TriMesh solid = solid_with_band(outer, inner, margin, kept, left_out, band_edge);
  SelfIntersections crossings = find_self_intersections(solid);
  if (crossings.pairs.empty() || m < 4) {
    if (crossings_out) *crossings_out = std::move(crossings);
    return solid;
  }

  // Where the band crosses the solid, the margin is ragged: an ear (a loop vertex in one face, the
  // triangle with its two loop neighbours) whose inner triangle the smoothed inner margin flattened
  // onto its neighbours' chord or turned over, so that the band to it cuts the inner face across that
  // chord. Around each crossing band face, such an inner ear triangle is left out and the band joins the
  // ear to the inner vertex of its previous neighbour (a fan), again on the loop that remains, while
  // that lowers the crossings.
  std::vector<std::vector<int>> faces_at(static_cast<size_t>(outer.num_vertices()));
  for (size_t f = 0; f < outer.faces.size(); ++f)
    for (int c : outer.faces[f]) faces_at[static_cast<size_t>(c)].push_back(static_cast<int>(f));
  std::vector<int> before(static_cast<size_t>(m)), after(static_cast<size_t>(m));  // on the loop that remains
  for (int k = 0; k < m; ++k) {
    before[static_cast<size_t>(k)] = (k + m - 1) % m;
    after[static_cast<size_t>(k)] = (k + 1) % m;
  }
  int remaining = m;
  for (int pass = 0; pass < 4 && !crossings.pairs.empty(); ++pass) {
    // The loop vertices at the ends of the crossing band faces' edges, and their neighbours.
    const int band_start = first_band - static_cast<int>(std::count(left_out.begin(), left_out.end(), 1));
    std::vector<char> near(static_cast<size_t>(m), 0);
    for (int f : crossings.faces)
      if (f >= band_start) {
        const int k = band_edge[static_cast<size_t>(f - band_start)];
        for (int d = -1; d <= 2; ++d) near[static_cast<size_t>((k + d + m) % m)] = 1;
      }
    bool dropped = false;
    for (int k = 0; k < m && remaining > 3; ++k) {
      if (!near[static_cast<size_t>(k)] || !kept[static_cast<size_t>(k)]) continue;
      int face = -1, live = 0;
      for (int f : faces_at[static_cast<size_t>(margin[static_cast<size_t>(k)])])
        if (!left_out[static_cast<size_t>(f)]) {
          face = f;
          ++live;
        }
      if (live != 1) continue;
      const Triangle& t = outer.faces[static_cast<size_t>(face)];
      auto holds = [&](int loop_index) {
        const int w = margin[static_cast<size_t>(loop_index)];
        return t[0] == w || t[1] == w || t[2] == w;
      };
      if (!holds(before[static_cast<size_t>(k)]) || !holds(after[static_cast<size_t>(k)])) continue;
      left_out[static_cast<size_t>(face)] = 1;
      kept[static_cast<size_t>(k)] = 0;
      after[static_cast<size_t>(before[static_cast<size_t>(k)])] = after[static_cast<size_t>(k)];
      before[static_cast<size_t>(after[static_cast<size_t>(k)])] = before[static_cast<size_t>(k)];
      --remaining;
      dropped = true;
    }
    if (!dropped) break;
    std::vector<int> next_band_edge;
    TriMesh next = solid_with_band(outer, inner, margin, kept, left_out, next_band_edge);
    SelfIntersections next_crossings = find_self_intersections(next);
    if (next_crossings.pairs.size() >= crossings.pairs.size()) break;  // no better: the last solid stands
    solid = std::move(next);
    band_edge = std::move(next_band_edge);
    crossings = std::move(next_crossings);
  }
  if (crossings_out) *crossings_out = std::move(crossings);
  return solid;
}

std::string WatertightReport::describe() const {
  std::ostringstream s;
  s << (watertight ? "closed" : "not closed") << ", " << (outward ? "outward" : "inward") << ", volume " << volume
    << " mm³, boundary edges " << boundary_edges << ", non-manifold edges " << non_manifold_edges
    << ", inconsistent edges " << inconsistent_edges << ", degenerate faces " << degenerate_faces;
  return s.str();
}

WatertightReport check_watertight(const TriMesh& mesh) {
  WatertightReport r;
  std::unordered_map<std::uint64_t, int> directed;  // (a,b) → count
  directed.reserve(mesh.faces.size() * 3);
  auto key = [](int a, int b) { return (static_cast<std::uint64_t>(a) << 32) | static_cast<std::uint32_t>(b); };
  double vol6 = 0;
  for (const Triangle& f : mesh.faces) {
    const Vec3& a = mesh.vertices[f[0]];
    const Vec3& b = mesh.vertices[f[1]];
    const Vec3& c = mesh.vertices[f[2]];
    if ((b - a).cross(c - a).norm() * 0.5 < 1e-12) ++r.degenerate_faces;
    vol6 += a.dot(b.cross(c));
    for (int k = 0; k < 3; ++k) ++directed[key(f[k], f[(k + 1) % 3])];
  }
  for (const auto& [k, count] : directed) {
    const int a = static_cast<int>(k >> 32), b = static_cast<int>(k & 0xffffffffu);
    const auto it = directed.find(key(b, a));
    const int back = it == directed.end() ? 0 : it->second;
    if (a < b || back == 0) {
      const int uses = count + back;
      if (uses == 1)
        ++r.boundary_edges;
      else if (uses > 2)
        ++r.non_manifold_edges;
      else if (count != 1 || back != 1)
        ++r.inconsistent_edges;
    }
  }
  r.volume = vol6 / 6.0;
  r.watertight = r.boundary_edges == 0 && r.non_manifold_edges == 0 && r.inconsistent_edges == 0;
  r.outward = r.volume > 0;
  return r;
}

}  // namespace crownlink
