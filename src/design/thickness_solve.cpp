// CrownLink's thickness loop: the abutment as the weighted erosion of the crown. See thickness_solve.h
// and docs/algorithms/lffd.md.
#include <crownlink/core/exceptions.h>
#include <crownlink/core/parallel.h>
#include <crownlink/design/thickness_bound.h>
#include <crownlink/design/thickness_solve.h>
#include <crownlink/geometry/ball_field.h>
#include <crownlink/geometry/closest_point.h>
#include <crownlink/geometry/edge_geodesic.h>
#include <crownlink/geometry/membrane.h>
#include <crownlink/geometry/side_cache.h>
#include <crownlink/geometry/spatial_index.h>
#include <crownlink/geometry/vertex_normals.h>
#include <crownlink/mesh/crossing_tracker.h>

#include <algorithm>
#include <cassert>
#include <chrono>
#include <cmath>
#include <coroutine>
#include <cstdint>
#include <exception>
#include <iterator>
#include <limits>
#include <numbers>
#include <optional>
#include <utility>

namespace crownlink {
namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// Twice the area-weighted normal of face t on positions x (unnormalized).
Vec3 face_normal(std::span<const Vec3> x, const Triangle& t) {
  return (x[t[1]] - x[t[0]]).cross(x[t[2]] - x[t[0]]);
}

/// `vertices` reordered so that vertices near each other in space (at `points`) follow each other: by the
/// Morton order of a 32 × 32 × 32 grid over their box, in index order within a cell (a counting sort).
/// Loops whose iterations do not depend on each other run in this order, so that consecutive iterations
/// read the same parts of the ball tree and of the crown's surface (a mesh's own vertex order may be
/// anything: a refined mesh appends its new vertices in the order the edges were split).
std::vector<int> spatial_order(std::span<const Vec3> points, const std::vector<int>& vertices) {
  constexpr int kBits = 5, kCells = 1 << kBits;
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (int v : vertices) {
    lo = lo.cwiseMin(points[v]);
    hi = hi.cwiseMax(points[v]);
  }
  const Vec3 scale = (hi - lo).cwiseMax(Vec3::Constant(1e-9)).cwiseInverse() * (kCells - 1e-6);
  std::vector<int> key(vertices.size()), start((size_t{1} << (3 * kBits)) + 1, 0);
  for (size_t k = 0; k < vertices.size(); ++k) {
    const Vec3 q = (points[vertices[k]] - lo).cwiseProduct(scale);
    int code = 0;
    for (int b = 0; b < kBits; ++b)
      for (int a = 0; a < 3; ++a) code |= ((static_cast<int>(q[a]) >> b) & 1) << (3 * b + a);
    key[k] = code;
    ++start[static_cast<size_t>(code) + 1];
  }
  for (size_t c = 1; c < start.size(); ++c) start[c] += start[c - 1];
  std::vector<int> order(vertices.size());
  for (size_t k = 0; k < vertices.size(); ++k)
    order[static_cast<size_t>(start[static_cast<size_t>(key[k])]++)] = vertices[k];
  return order;
}

/// A face is turned over when its abutment normal does not point to its crown normal's side.
bool turned_over(const Vec3& abutment_normal, const Vec3& crown_normal) {
  return !(abutment_normal.dot(crown_normal) > 0.0);
}

/// Edge-path distance from every vertex of region `to` to the nearest vertex of the other region, up to
/// `radius` (+inf beyond): sources are the other region's vertices next to region `to`.
std::vector<double> distance_to_other_region(const TriMesh& crown, const MeshTopology& topology,
                                             const RegionLabels& labels, Region to, double radius) {
  const int nv = static_cast<int>(crown.vertices.size());
  std::vector<std::pair<int, double>> sources;
  for (int v = 0; v < nv; ++v) {
    if (labels.region[v] == to) continue;
    for (int w : topology.neighbors(v))
      if (labels.region[w] == to) {
        sources.emplace_back(v, 0.0);
        break;
      }
  }
  std::vector<double> d(nv, std::numeric_limits<double>::infinity());
  if (sources.empty()) return d;
  EdgeGeodesic geodesic(crown, topology);
  for (const auto& [v, dist] : geodesic.ball(sources, radius))
    if (labels.region[v] == to) d[v] = dist;
  return d;
}

/// The state of one measurement: signed thickness per judged vertex and how it scores.
struct Score {
  int crossing = 0;  ///< abutment faces crossing other abutment faces
  int below = 0, above = 0;
  double rms = 0.0;
  /// Fewer vertices below range first (the hard bound), then fewer crossing faces (such an abutment
  /// cannot be milled), then fewer out of range, then the RMS error.
  [[nodiscard]] bool better_than(const Score& o) const {
    if (below != o.below) return below < o.below;
    if (crossing != o.crossing) return crossing < o.crossing;
    if (below + above != o.below + o.above) return below + above < o.below + o.above;
    return rms < o.rms;
  }
};

}  // namespace

std::vector<double> ramped_region_field(const TriMesh& crown, const MeshTopology& topology, const RegionLabels& labels,
                                        double axial, double occlusal, double axial_edge, double occlusal_edge,
                                        double ramp) {
  const int nv = static_cast<int>(crown.vertices.size());
  if (labels.region.size() != crown.vertices.size())
    throw InputError("region field: the region labels do not match the crown's vertices");
  const double w = std::max(ramp, 1e-9);
  const std::vector<double> to_occlusal = distance_to_other_region(crown, topology, labels, Region::Axial, w);
  const std::vector<double> to_axial = distance_to_other_region(crown, topology, labels, Region::Occlusal, w);
  std::vector<double> f(nv);
  for (int v = 0; v < nv; ++v) {
    if (labels.region[v] == Region::Occlusal)
      f[v] = occlusal_edge + (occlusal - occlusal_edge) * std::min(1.0, to_axial[v] / w);
    else
      f[v] = axial_edge + (axial - axial_edge) * std::min(1.0, to_occlusal[v] / w);
  }
  return f;
}

namespace {
/// A clearance above a range's minimum, at most a quarter of the range.
double capped_clearance(double clearance, const ThicknessRange& r) {
  return std::clamp(clearance, 0.0, 0.25 * (r.hi - r.lo));
}
}  // namespace

std::vector<double> thickness_targets(const TriMesh& crown, const MeshTopology& topology, const RegionLabels& labels,
                                      const ThicknessRanges& ranges, const ThicknessSolveOptions& options) {
  if (labels.region.size() != crown.vertices.size() || labels.in_margin_band.size() != crown.vertices.size())
    throw InputError("thickness targets: the region labels do not match the crown's vertices");
  ranges.validate();
  const ThicknessRange& ax = ranges.axial;
  const ThicknessRange& oc = ranges.occlusal;
  std::vector<double> t = ramped_region_field(
      crown, topology, labels, ax.lo + capped_clearance(options.clearance, ax),
      oc.lo + capped_clearance(options.clearance, oc), ax.lo + capped_clearance(options.boundary_clearance, ax),
      oc.lo + capped_clearance(options.boundary_clearance, oc), options.boundary_ramp);
  for (size_t v = 0; v < t.size(); ++v)
    if (topology.is_boundary_vertex(static_cast<int>(v)) || (labels.in_margin_band[v] && !options.margin_band_targets))
      t[v] = kNaN;
  return t;
}

double margin_line_depth(const ThicknessRanges& ranges, const ThicknessSolveOptions& options) {
  ranges.validate();
  return ranges.axial.lo + capped_clearance(options.clearance, ranges.axial);
}

namespace {

/// The coroutine a ThicknessSolve resumes: suspended at its start, at each pause and at its end. An
/// exception inside it is kept and rethrown by resume().
struct SolveTask {
  struct promise_type {
    std::exception_ptr error;
    SolveTask get_return_object() { return SolveTask{std::coroutine_handle<promise_type>::from_promise(*this)}; }
    std::suspend_always initial_suspend() noexcept { return {}; }
    std::suspend_always final_suspend() noexcept { return {}; }
    std::suspend_always yield_value(int) noexcept { return {}; }
    void return_void() noexcept {}
    void unhandled_exception() { error = std::current_exception(); }
  };
  std::coroutine_handle<promise_type> handle;

  SolveTask() = default;
  explicit SolveTask(std::coroutine_handle<promise_type> h) : handle(h) {}
  SolveTask(SolveTask&& o) noexcept : handle(std::exchange(o.handle, {})) {}
  SolveTask& operator=(SolveTask&& o) noexcept {
    if (this != &o) {
      if (handle) handle.destroy();
      handle = std::exchange(o.handle, {});
    }
    return *this;
  }
  SolveTask(const SolveTask&) = delete;
  SolveTask& operator=(const SolveTask&) = delete;
  ~SolveTask() {
    if (handle) handle.destroy();
  }
  void resume() {
    // Only after a run that threw (a finished solve is not resumed): its state is gone.
    if (handle.done()) throw SolveError("thickness solve: it stopped with an error and cannot go on; start it again");
    handle.resume();
    if (std::exception_ptr e = std::exchange(handle.promise().error, nullptr)) std::rethrow_exception(e);
  }
};

}  // namespace

/// What the solve's coroutine reads and writes; owned by ThicknessSolve, at a fixed address.
struct ThicknessSolve::State {
  const std::vector<Vec3>* crown = nullptr;
  std::vector<Vec3>* abutment = nullptr;
  ThicknessSolveInput in;
  int max_iterations = 0;
  ThicknessSolveOptions options;
  std::function<void(std::vector<Vec3>&)> clamp;
  int pause_at = 0;  ///< pause before the round with this index (rounds started, from 0)
  bool started = false, finished = false;
  ThicknessSolveResult result;
  SolveTask task;
};

namespace {

SolveTask solve_body(ThicknessSolve::State& st) {
  const std::vector<Vec3>& crown = *st.crown;
  std::vector<Vec3>& abutment = *st.abutment;
  const ThicknessSolveInput& in = st.in;
  const int max_iterations = st.max_iterations;
  const ThicknessSolveOptions& options = st.options;
  const std::function<void(std::vector<Vec3>&)>& clamp = st.clamp;
  const int nv = static_cast<int>(abutment.size());
  ThicknessSolveResult& result = st.result;
  auto t0 = Clock::now();
  // The crown does not move here: its surface is built, or refitted, once.
  std::optional<SurfaceDistance> own_crown_surface;
  if (in.crown_surface)
    in.crown_surface->refit(crown);
  else
    own_crown_surface.emplace(crown, *in.faces, *in.topology);
  const SurfaceDistance& crown_surface = in.crown_surface ? *in.crown_surface : *own_crown_surface;

  std::vector<int> free_vertices, judged;
  for (int i = 0; i < nv; ++i)
    if (in.fixed.empty() || !in.fixed[i]) free_vertices.push_back(i);
  // The free vertices in space order, for the loops over them whose iterations are independent (the
  // placement, the relaxation and untangling, the re-projection): the same results in less time. The lists the
  // membranes average keep the index order (Gauss–Seidel depends on it).
  const std::vector<int> free_in_space = spatial_order(crown, free_vertices);
  std::vector<Vec3> centres;
  std::vector<double> radii;
  // Per abutment vertex, the ball its queries try first (BallField::nearest's hint): at first its own
  // crown vertex's ball, then the last ball found holding one of its points. Written only by the
  // iteration that handles the vertex.
  std::vector<int> ball_hint(nv, -1);
  // Judged: a target outside the margin band. The band's targets only place the abutment there (the
  // fixed margin line may hold it thinner; the report judges the band apart): balls after the judged ones.
  auto in_band = [&](int j) { return !in.labels->in_margin_band.empty() && in.labels->in_margin_band[j]; };
  for (int pass = 0; pass < 2; ++pass)
    for (int j = 0; j < nv; ++j)
      if (std::isfinite(in.targets[j]) && in_band(j) == (pass == 1)) {
        if (pass == 0) judged.push_back(j);
        ball_hint[j] = static_cast<int>(centres.size());
        centres.push_back(crown[j]);
        radii.push_back(in.targets[j]);
      }
  if (options.seat_axis != Vec3::Zero()) {
    // The balls' shadows along the path of insertion (ThicknessSolveOptions::seat_axis), after every
    // vertex's own ball: the loops below index the judged ones first.
    const Vec3 a = options.seat_axis.normalized();
    const double grow = std::sin(options.seat_taper_deg * std::numbers::pi / 180.0);
    double top = -std::numeric_limits<double>::infinity();
    for (const Vec3& c : crown) top = std::max(top, c.dot(a));
    auto shadow = [&](const Vec3& at, double r, double from) {
      // A copy: `at` may be an element of `centres`, which grows below (a reference would dangle).
      const Vec3 c = at;  // NOLINT(performance-unnecessary-copy-initialization)
      const double step = std::max(0.1 * r, 0.02);
      for (double z = from; c.dot(a) + z - (r + z * grow) <= top; z += step) {
        centres.emplace_back(c + z * a);
        radii.push_back(r + z * grow);
      }
    };
    const size_t own = centres.size();
    for (size_t k = 0; k < own; ++k) shadow(centres[k], radii[k], std::max(0.1 * radii[k], 0.02));
    // The margin line is fixed and has no ball, so nothing else keeps the rows above it from leaning out
    // past it (the crown flares from its margin): each crown margin vertex casts a shadow as wide as its
    // abutment vertex lies inside it across the axis, so the abutment above stays over the margin line.
    for (int i = 0; i < nv; ++i) {
      if (in.fixed.empty() || !in.fixed[i]) continue;
      const Vec3 d = abutment[i] - crown[i];
      const double across = (d - d.dot(a) * a).norm() - 2.0 * std::max(options.tolerance, 1e-6);
      if (across > 0.0) shadow(crown[i], across, 0.0);
    }
  }
  BallField phi(std::move(centres), std::move(radii));  // ball k < #judged is crown vertex judged[k]
  Vec3 centre = Vec3::Zero();
  if (in.center)
    centre = *in.center;
  else {
    for (const Vec3& c : crown) centre += c;
    if (nv > 0) centre /= static_cast<double>(nv);
  }

  const double tol = std::max(options.tolerance, 1e-6);
  // How far the ray y + t·g (t >= 0) stays inside ball k, which holds y: the larger root of
  // |y + t·g − c_k|² = r_k², in the form without cancellation.
  auto exit_from_ball = [&](const Vec3& y, const Vec3& g, int k) {
    const Vec3 e = y - phi.centre(k);
    const double a = g.squaredNorm(), b = e.dot(g), c = e.squaredNorm() - phi.radius(k) * phi.radius(k);
    if (!(c < 0.0) || !(a > 0.0)) return 0.0;  // y on the sphere (rounding) or no direction
    const double root = std::sqrt(b * b - a * c);
    return b > 0.0 ? -c / (b + root) : (root - b) / a;
  };
  // Along the ray x + h·g: x itself when it is in no ball, else the first h in (0, ahead] where φ
  // turns non-negative. From each point inside the balls the ray goes on to just past where it leaves
  // the deepest ball holding it: the segment lies inside that ball, so φ < 0 on it, and it is at least
  // the sphere-tracing step −φ (the ball B(y, −φ) lies inside the deepest ball). Where it is outside
  // every ball, that is the crossing, to `past`. (Sphere tracing and bisection stopped anywhere in a
  // last bracket of tol, after about six queries on a molar; this takes about two.) After 32 balls it
  // steps at least 4·tol and bisects back, so that a ray grazing ∂E ends too. False (out untouched)
  // when there is no such h.
  // `hint` (in/out): a ball tried first by each query (BallField::nearest), left at the last ball found
  // holding a point of the ray; `start` = φ(x) when the caller knows it (the queries are most of the cost).
  auto to_boundary = [&](const Vec3& x, const Vec3& g, double ahead, Vec3& out, int& hint, bool stop_at_medial = true,
                         std::optional<BallField::Nearest> start = std::nullopt) {
    const BallField::Nearest at_x = start ? *start : phi.nearest(x, 0.0, hint);
    if (at_x.phi >= 0) {
      out = x;
      return true;
    }
    hint = at_x.ball;
    // The ray must not pass the medial surface: once the ball that holds it deepest lies ahead of it
    // (the far side of a cusp or a thin wall), its own offset is behind it and it would land on the far
    // side's, folding the abutment.
    // Just past a sphere: far below tol, far above the rounding of x + h·g (coordinates of tens of mm).
    const double past = 1e-3 * tol;
    double lo = 0.0, h = 0.0;  // φ < 0 on [0, lo)
    int deepest = at_x.ball;
    for (int balls = 1;; ++balls) {
      const double inside = exit_from_ball(x + h * g, g, deepest);
      lo = h + inside;
      h += std::max(inside + past, balls > 32 ? 4.0 * tol : 0.0);
      if (h > ahead) return false;
      const BallField::Nearest n = phi.nearest(x + h * g, 0.0, hint);
      const Vec3 from_centre = x + h * g - n.centre;
      if (stop_at_medial && n.found && from_centre.dot(g) < -0.5 * from_centre.norm()) return false;
      if (n.phi >= 0) break;
      hint = deepest = n.ball;
    }
    double hi = h;  // φ >= 0 at hi
    while (hi - lo > tol) {
      const double mid = 0.5 * (lo + hi);
      (phi.inside(x + mid * g, hint) ? lo : hi) = mid;
    }
    out = x + hi * g;
    return true;
  };
  // Inside the crown: a ray through a wall thinner than 2 r reaches φ ≥ 0 only beyond the far side.
  // Answers are remembered per abutment vertex (geometry/side_cache.h): the relaxation moves a vertex
  // by hundredths of a mm 1-2 mm inside the crown, where most tests need no query.
  SideCache side(crown_surface, nv);  // one thread per vertex at a time in the loops below
  // `donor`: a vertex this thread tested just before (-1: none), whose remembered point may decide too.
  auto inside_crown = [&](const Vec3& x, int i, int donor = -1) { return side.inside(x, i, i, donor); };
  const double reach = 4.0 * 2.0 + 2.0;  // mm: well past any wall a ball of a clinical radius fits in

  // Every free abutment vertex on ∂E: along its own ray from the crown, else toward the centre.
  std::vector<Vec3> inward(nv, Vec3::Zero());  // the direction each vertex was placed along
  std::vector<char> placed(nv, 0);
  auto place = [&](int i, int donor) {
    const Vec3 own = -in.rays[i];
    Vec3 x;
    const BallField::Nearest at_crown = phi.nearest(crown[i], 0.0, ball_hint[i]);
    if (at_crown.phi >= 0) {  // next to the margin, outside every ball: the abutment meets the crown
      abutment[i] = crown[i];
      inward[i] = own;
      placed[i] = 1;
      return;
    }
    int& hint = ball_hint[i];
    if (to_boundary(crown[i], own, reach, x, hint, true, at_crown) && inside_crown(x, i, donor)) {
      abutment[i] = x;
      inward[i] = own;
      placed[i] = 1;
      return;
    }
    const Vec3 to_centre = centre - crown[i];
    if (to_centre.norm() > 1e-9) {
      const Vec3 g = to_centre.normalized();
      hint = at_crown.ball;
      if (to_boundary(crown[i], g, reach, x, hint, true, at_crown) && inside_crown(x, i, donor)) {
        abutment[i] = x;
        inward[i] = g;
        placed[i] = 1;
        return;
      }
    }
    placed[i] = 0;
    inward[i] = own;
  };
  // In chunks, each on one thread: the vertex before in a chunk (a neighbour in space)
  // is the side test's donor, so most placements need no query of the crown (SideCache).
  parallel_chunks(static_cast<int>(free_in_space.size()), [&](int begin, int end) {
    for (int k = begin; k < end; ++k) place(free_in_space[k], k > begin ? free_in_space[k - 1] : -1);
  });
  result.projected += static_cast<int>(free_vertices.size());

  // The repair, untangling and hole lists hold a few hundred to a few thousand vertices at a few
  // microseconds each: handed out in chunks, so that they too run on every core.
  ChunkOptions vertex_chunks;
  vertex_chunks.chunk = 64;
  vertex_chunks.min_per_thread = 128;

  // Vertices no ray placed (under a cusp tip sharper than the balls, along a thin incisal edge) span a
  // membrane between their placed neighbours (1-ring averaging), then go down to ∂E.
  // The averaging runs on a compact copy: the holes' positions, then their neighbours outside them, with
  // each hole's neighbours as indices into it (in the mesh's order, so the sums are the same). Hundreds of
  // passes over a few thousand vertices then stay in cache (average_membrane).
  std::vector<int> slot_of(nv, -1);
  std::vector<Vec3> membrane_normal(nv, Vec3::Zero());  // valid for the holes of the fill in progress
  std::vector<Vec3> fill_points;
  std::vector<int> fill_first, fill_neighbours;
  auto fill = [&](const std::vector<int>& holes, bool along_membrane) {
    const int m = static_cast<int>(holes.size());
    fill_points.clear();
    fill_first.assign(1, 0);
    fill_neighbours.clear();
    for (int k = 0; k < m; ++k) {
      slot_of[holes[k]] = k;
      fill_points.push_back(abutment[holes[k]]);
    }
    for (int k = 0; k < m; ++k) {
      for (int w : in.topology->neighbors(holes[k])) {
        if (slot_of[w] < 0) {
          slot_of[w] = static_cast<int>(fill_points.size());
          fill_points.push_back(abutment[w]);
        }
        fill_neighbours.push_back(slot_of[w]);
      }
      fill_first.push_back(static_cast<int>(fill_neighbours.size()));
    }
    MembraneOptions membrane;
    membrane.max_passes = std::max(options.fill_passes, 0);
    average_membrane(fill_points, m, fill_first, fill_neighbours, membrane);
    for (int k = 0; k < m; ++k) {
      abutment[holes[k]] = fill_points[k];
      slot_of[holes[k]] = -1;
      for (int w : in.topology->neighbors(holes[k])) slot_of[w] = -1;
    }
    // Down the membrane's own inward normal: neighbours go down nearly parallel, so the patch does not
    // fold again (rays toward one centre converge, and fold it where it is wide).
    // Only the holes' normals, each summed over its faces in the order vertex_normals() sums them (the
    // same values), all before any hole moves.
    if (along_membrane) {
      parallel_chunks(
          m,
          [&](int begin, int end) {
            for (int k = begin; k < end; ++k)
              membrane_normal[holes[k]] = vertex_normal(abutment, *in.faces, *in.topology, holes[k]);
          },
          vertex_chunks);
    }
    auto down_to_boundary = [&](int i) {
      int& hint = ball_hint[i];
      if (!phi.inside(abutment[i], hint)) return;  // the membrane passes under the balls here already
      const int at_start = hint;
      Vec3 x;
      if (along_membrane && membrane_normal[i].norm() > 0.5 &&
          to_boundary(abutment[i], -membrane_normal[i], reach, x, hint, /*stop_at_medial=*/false) &&
          inside_crown(x, i)) {
        abutment[i] = x;
        inward[i] = -membrane_normal[i];
        return;
      }
      // Inside a thin wall the balls of both sides overlap: go down the wall toward the centre, where
      // it thickens, to the first point clear of every ball.
      const Vec3 to_centre = centre - abutment[i];
      hint = at_start;
      if (to_centre.norm() > 1e-9 &&
          to_boundary(abutment[i], to_centre.normalized(), reach, x, hint, /*stop_at_medial=*/false) &&
          inside_crown(x, i)) {
        abutment[i] = x;
        inward[i] = to_centre.normalized();
      } else if (phi.project(x = abutment[i], 0.5, tol, &hint)) {
        abutment[i] = x;
      }
    };
    parallel_chunks(
        static_cast<int>(holes.size()),
        [&](int begin, int end) {
          for (int k = begin; k < end; ++k) down_to_boundary(holes[k]);
        },
        vertex_chunks);
  };
  // The faces of the abutment that cross other faces of it. Asked about 13 times per solve, mostly
  // after a repair moved a few hundred vertices or nothing: searched again only where it moved.
  CrossingTracker crossings(*in.faces, nv);
  auto crossing_faces = [&]() { return crossings.update(abutment).faces; };
  // Vertices within two rings of a fixed one: a fold held by the margin line (a scan's jagged gum
  // line) cannot be undone by re-filling the free vertices next to it, and a membrane there cuts
  // into the balls of the crown vertices above it; the repair leaves them where their rays put them.
  std::vector<char> near_fixed(nv, 0);
  if (!in.fixed.empty()) {
    for (int i = 0; i < nv; ++i) near_fixed[i] = in.fixed[i];
    in.topology->grow_by_rings(near_fixed, 2);
  }
  // The free vertices of `faces` and of `rings` rings around them.
  auto patch_around = [&](const std::vector<int>& faces, int rings) {
    std::vector<char> in_patch(nv, 0);
    for (int f : faces)
      for (int c = 0; c < 3; ++c) in_patch[(*in.faces)[f][c]] = 1;
    in.topology->grow_by_rings(in_patch, rings);
    std::vector<int> list;
    for (int i : free_vertices)
      if (in_patch[i]) list.push_back(i);
    return list;
  };
  std::vector<int> holes;
  for (int i : free_vertices)
    if (!placed[i]) holes.push_back(i);
  result.unplaced = static_cast<int>(holes.size());
  if (!holes.empty()) fill(holes, false);

  // Relaxation along ∂E: each free vertex moves toward its 1-ring centroid and back onto ∂E along its
  // direction. Rays that converge under a ridge bunch their vertices and fold the mesh; this spreads
  // them again without leaving ∂E (smoothing the abutment itself would cut into the balls).
  std::vector<Vec3> next(nv);
  std::vector<char> pinned(nv, 0);
  auto relax_one = [&](int i, bool keep_in_e) {
    next[i] = abutment[i];
    if (pinned[i]) return;  // placed at a crown vertex's nearest point of ∂E: stays
    const auto nb = in.topology->neighbors(i);
    if (nb.empty()) return;
    Vec3 avg = Vec3::Zero();
    for (int w : nb) avg += abutment[w];
    avg /= static_cast<double>(nb.size());
    Vec3 x = abutment[i] + options.relax_weight * (avg - abutment[i]);
    // Untangling keeps a centroid that lies in E (no ball entered; deeper, so thicker, never
    // thinner); the plain relaxation puts every vertex back on ∂E.
    const bool kept_in_e = keep_in_e && !phi.inside(x, ball_hint[i]);
    if (kept_in_e || (phi.project(x, 0.5, tol, &ball_hint[i]) && inside_crown(x, i))) next[i] = x;
  };
  auto relax_list = [&](const std::vector<int>& list, int passes, bool keep_in_e) {
    for (int pass = 0; pass < passes; ++pass) {
      parallel_chunks(
          static_cast<int>(list.size()),
          [&](int begin, int end) {
            for (int k = begin; k < end; ++k) relax_one(list[k], keep_in_e);
          },
          vertex_chunks);
      for (int i : list) abutment[i] = next[i];
      result.projected += static_cast<int>(list.size());
    }
  };
  auto relax = [&](int passes) { relax_list(free_in_space, passes, false); };
  // Faces turned over against their crown face (rays that reach ∂E out of order): relax their
  // vertices and 1-rings again until none is left, `untangle_passes` run out, or `untangle_patience`
  // passes in a row did not turn fewer faces than the best pass; the abutment then returns to the best.
  // A pass moves only the tangled vertices, so only their faces are tested again.
  std::vector<char> mark(nv, 0);
  std::vector<int> tangled;
  const int nf = static_cast<int>(in.faces->size());
  std::vector<Vec3> crown_normal(static_cast<size_t>(nf));  // unnormalized; the crown does not move here
  for (int f = 0; f < nf; ++f) crown_normal[f] = face_normal(crown, (*in.faces)[f]);
  std::vector<char> turned(static_cast<size_t>(nf), 0);
  auto test_turned = [&](int f) { turned[f] = turned_over(face_normal(abutment, (*in.faces)[f]), crown_normal[f]); };
  std::vector<Vec3> untangle_best;  // the abutment at the pass with the fewest turned faces
  auto untangle = [&](int passes) {
    if (passes <= 0) return;
    for (int f = 0; f < nf; ++f) test_turned(f);
    const bool keep_best = options.untangle_patience > 0;  // else every pass is kept as it comes
    int best_turned = std::numeric_limits<int>::max(), since_best = 0, now_turned = 0;
    for (int pass = 0; pass < passes; ++pass) {
      std::fill(mark.begin(), mark.end(), 0);
      tangled.clear();
      now_turned = 0;
      for (int f = 0; f < nf; ++f) {
        if (!turned[f]) continue;
        ++now_turned;
        const Triangle& t = (*in.faces)[f];
        for (int c = 0; c < 3; ++c) {
          mark[t[c]] = 1;
          for (int w : in.topology->neighbors(t[c])) mark[w] = 1;
        }
      }
      if (now_turned == 0) return;
      if (keep_best && now_turned < best_turned) {
        best_turned = now_turned;
        since_best = 0;
        untangle_best = abutment;
      } else if (keep_best && ++since_best >= options.untangle_patience) {
        break;
      }
      for (int i : free_in_space)
        if (mark[i]) tangled.push_back(i);
      if (tangled.empty()) break;  // every turned face has only fixed vertices
      relax_list(tangled, 1, true);
      for (int i : tangled)
        for (int f : in.topology->vertex_faces(i)) test_turned(f);
      if (pass + 1 == passes) now_turned = static_cast<int>(std::count(turned.begin(), turned.end(), 1));
    }
    if (now_turned > best_turned) abutment = untangle_best;
  };
  // Where the abutment passes through itself (rays from the two flanks of a cusp that crossed before
  // reaching ∂E), the crossing faces and the rings around them are filled again from the vertices
  // around them and sent down the membrane's normal to ∂E. A round that does not lower the number of
  // crossing faces is taken back and the next one tries a patch a ring wider.
  auto repair_crossings = [&](int rounds) {
    std::vector<int> faces = crossing_faces();
    for (int round = 0; round < rounds && !faces.empty(); ++round) {
      const std::vector<Vec3> before = abutment, inward_before = inward;
      std::vector<int> patch = patch_around(faces, 2 + round);
      std::erase_if(patch, [&](int i) { return near_fixed[i] != 0; });
      fill(patch, true);
      relax_list(patch, options.repair_relax_passes, /*keep_in_e=*/false);
      std::vector<int> after = crossing_faces();
      if (after.size() >= faces.size()) {
        abutment = before;
        inward = inward_before;
        // The membrane did not help (two sheets of ∂E close together under a fissure): relax the patch
        // along ∂E instead, keeping each centroid that lies in E.
        relax_list(patch, options.repair_untangle_passes, /*keep_in_e=*/true);
        after = crossing_faces();
        if (after.size() >= faces.size()) {
          abutment = before;
          continue;
        }
      }
      result.refilled += static_cast<int>(patch.size());
      faces = std::move(after);
    }
  };
  repair_crossings(options.crossing_repair_rounds);
  relax(options.relax_passes);
  untangle(options.untangle_passes);
  repair_crossings(options.crossing_repair_rounds);
  // Where the abutment crosses itself at more faces than `before_faces` (sorted), the patch around the
  // faces that newly cross, a ring wider each pass, returns to `before`; after 5 passes everything does.
  std::vector<char> keep(nv, 0);  // vertices undo_new_crossings leaves where they are
  auto undo_new_crossings = [&](const std::vector<Vec3>& before, const std::vector<int>& before_faces, bool unpin) {
    for (int pass = 0; pass < 6; ++pass) {
      const std::vector<int> now = crossing_faces();
      std::vector<int> fresh;
      std::set_difference(now.begin(), now.end(), before_faces.begin(), before_faces.end(), std::back_inserter(fresh));
      // Only where the abutment crosses itself more than before: a fold held by the fixed margin
      // vertices shifts by a face or two from round to round, and undoing that would undo the round.
      if (fresh.empty() || now.size() <= before_faces.size()) return;
      if (pass == 5) {
        abutment = before;
        if (unpin) std::fill(pinned.begin(), pinned.end(), 0);
        return;
      }
      for (int i : patch_around(fresh, pass)) {
        if (keep[i] && pass < 4) continue;
        abutment[i] = before[i];
        if (unpin) pinned[i] = 0;
      }
    }
  };
  // The reduction limit pushes vertices back one at a time onto an inward offset of the reference,
  // which folds where that offset does (under a cusp narrower than the limit): where the limit makes
  // the abutment cross itself, the vertices of the crossing faces keep their unlimited place, deeper
  // than the limit but not folded.
  std::vector<Vec3> unclamped;
  auto clamp_and_repair = [&]() {
    if (!clamp) return;
    unclamped = abutment;
    const std::vector<int> before = crossing_faces();
    clamp(abutment);
    undo_new_crossings(unclamped, before, /*unpin=*/false);
  };
  clamp_and_repair();
  result.solve_ms += ms_since(t0);

  std::vector<SurfaceHit> hits(judged.size());
  std::vector<double> t(judged.size());
  // The abutment surface is built once and refitted after every move; each query starts at the previous
  // answer's face (a warm start: the abutment moves little between rounds).
  std::vector<Vec3> judged_points;
  judged_points.reserve(judged.size());
  for (int j : judged) judged_points.push_back(crown[j]);
  std::optional<SurfaceDistance> own_surface;
  if (!in.abutment_surface) own_surface.emplace(abutment, *in.faces, *in.topology);
  SurfaceDistance& surface = in.abutment_surface ? *in.abutment_surface : *own_surface;
  std::vector<int> warm_faces(judged.size(), -1);
  const int num_faces = static_cast<int>(in.faces->size());
  if (!in.warm_faces.empty())
    for (size_t k = 0; k < judged.size(); ++k) {
      const int f = in.warm_faces[static_cast<size_t>(judged[k])];
      warm_faces[k] = f >= 0 && f < num_faces ? f : -1;
    }
  std::vector<int> last_crossing;  // the crossing faces of the state evaluate() measured last
  // The surface's generation `hits` belong to (0 = none yet): after a round that moved a few hundred
  // vertices, the next evaluation searches again only what those moves can have changed.
  std::uint64_t hits_generation = 0;
  auto evaluate = [&]() {
    const auto t1 = Clock::now();
    surface.refit(abutment);
    ClosestQuery query;
    query.hint_vertices = judged;
    query.hint_faces = warm_faces;  // -1: none yet (that query starts at its hint vertex's faces)
    query.nearest_vertex = false;
    if (!judged.empty()) {
      if (hits_generation > 0)
        surface.closest_all_since(judged_points, hits, hits_generation, query);
      else
        surface.closest_all(judged_points, hits, query);
    }
    hits_generation = surface.generation();
    for (size_t k = 0; k < hits.size(); ++k) warm_faces[k] = hits[k].face;
    Score sc;
    double sq = 0;
    for (size_t k = 0; k < judged.size(); ++k) {
      const int j = judged[k];
      // Unsigned: every vertex is placed inside the crown, and next to a fold held by the margin line
      // (a scan's jagged gum line) the open surface's pseudonormal tells the side wrongly; counting
      // those as too thin made the rounds trade them for real thin vertices.
      t[k] = hits[k].distance;
      const ThicknessRange& range = in.ranges->of(in.labels->region[j]);
      if (t[k] < range.lo)
        ++sc.below;
      else if (t[k] > range.hi)
        ++sc.above;
      const double e = t[k] - in.targets[j];
      sq += e * e;
    }
    sc.rms = judged.empty() ? 0.0 : std::sqrt(sq / static_cast<double>(judged.size()));
    result.thickness_ms += ms_since(t1);
    last_crossing = crossing_faces();
    sc.crossing = static_cast<int>(last_crossing.size());
    return sc;
  };

  Score current = evaluate();
  std::vector<Vec3> best = abutment;
  Score best_score = current;
  int since_best = 0;
  ThicknessBoundOptions snap_options;
  snap_options.refine_levels = 5;  // from a good start (the current closest point): 0.4 rad down to 0.025
  snap_options.initial_step = 0.4;
  snap_options.rounds_per_level = 2;
  std::vector<char> snapped(nv, 0), refused(nv, 0);
  std::vector<Vec3> before_snap(nv);
  std::vector<int> snap;
  std::vector<Vec3> round_start;
  // Where the rounds end (or pause): the best state measured, repaired once more (below).
  auto conclude = [&]() {
    if (best_score.better_than(current)) {
      abutment = best;
      current = best_score;
    }
    // The rounds may leave folds the first repair had removed (a kept thin-fix, a snap): one more
    // repair of the state kept, taken only if it scores better.
    if (current.crossing > 0 && options.crossing_repair_rounds > 0) {
      const std::vector<Vec3> kept = abutment;
      repair_crossings(options.crossing_repair_rounds);
      const Score repaired = evaluate();
      if (repaired.better_than(current))
        current = repaired;
      else
        abutment = kept;
    }
    result.crossings = crossings.update(abutment);  // mostly the evaluation's answer, reused
    assert(static_cast<int>(result.crossings.faces.size()) == current.crossing);
    result.crossing_faces = current.crossing;
    result.below = current.below;
    result.above = current.above;
    result.all_in_range = current.below + current.above == 0;  // judged on thickness only
    result.rms_error = current.rms;
    if (result.judged_vertices.size() != judged.size()) result.judged_vertices = judged;
    result.judged_hits = hits;
    result.hits_surface = in.abutment_surface;  // null with a surface of its own, gone after the solve
    result.hits_generation = hits_generation;
  };
  for (int it = 0; it < max_iterations && current.crossing + current.below + current.above > 0; ++it) {
    if (it >= st.pause_at) {
      // Paused: the caller sees what the solve would return if it ended here; everything the rounds
      // read back comes back on resuming, so the rounds go on exactly as if they had not paused.
      const std::vector<Vec3> work = abutment, work_inward = inward;
      const std::vector<double> work_t = t;
      const std::vector<SurfaceHit> work_hits = hits;
      const std::uint64_t work_generation = hits_generation;
      const std::vector<int> work_crossing = last_crossing;
      const Score work_current = current;
      const ThicknessSolveResult work_result = result;
      conclude();
      co_yield 0;
      if (in.crown_surface) in.crown_surface->refit(crown);  // in case another solve refitted it meanwhile
      const double thickness_ms = result.thickness_ms, solve_ms = result.solve_ms;
      abutment = work;
      inward = work_inward;
      t = work_t;
      hits = work_hits;
      hits_generation = work_generation;
      last_crossing = work_crossing;
      current = work_current;
      result = work_result;
      result.thickness_ms = thickness_ms;
      result.solve_ms = solve_ms;
    }
    t0 = Clock::now();
    round_start = abutment;
    const std::vector<int> crossing_at_start = last_crossing;  // evaluate() measured this state
    // The corners of the faces too close to a crown vertex are what this round must move: taking their
    // move back for a crossing would trade the hard lower bound for the crossing.
    std::fill(keep.begin(), keep.end(), 0);
    for (size_t k = 0; k < judged.size(); ++k)
      if (t[k] < in.ranges->of(in.labels->region[judged[k]]).lo)
        for (int c = 0; c < 3; ++c) keep[(*in.faces)[hits[k].face][c]] = 1;
    // A crown vertex still thinner than its target (the abutment's triangles cut a chord into its
    // ball, or a fixed vertex holds them there) gets a larger ball by the shortfall.
    bool changed = false;
    for (size_t k = 0; k < judged.size(); ++k) {
      const ThicknessRange& range = in.ranges->of(in.labels->region[judged[k]]);
      if (t[k] >= range.lo) continue;
      // Thin against a face a snap moved: undo that snap first (the thin bound comes first).
      bool undone = false;
      for (int c = 0; c < 3; ++c) {
        const int v = (*in.faces)[hits[k].face][c];
        if (!pinned[v]) continue;
        abutment[v] = before_snap[v];
        pinned[v] = 0;
        refused[v] = 1;
        undone = true;
      }
      if (undone) {
        changed = true;
        continue;
      }
      // Unsigned distance: a folded face can flip the sign.
      phi.radius(static_cast<int>(k)) += std::max(in.targets[judged[k]] - hits[k].distance, 0.0) + tol;
      changed = true;
    }
    if (changed) {
      phi.update_max();
      parallel_for(static_cast<int>(free_in_space.size()), [&](int k) {
        const int i = free_in_space[k];
        Vec3 x;
        if (phi.project(x = abutment[i], 0.5, tol, &ball_hint[i])) abutment[i] = x;
      });
      result.projected += static_cast<int>(free_vertices.size());
    }
    // A crown vertex too thick has its own abutment vertex where the rays and the relaxation put it;
    // the nearest point of ∂E to it may be much nearer (a crease under a ridge the rays miss): the
    // abutment vertex nearest to that point goes there (up to `snap_attempts` rounds per crown vertex).
    snap.clear();
    for (size_t k = 0; k < judged.size(); ++k) {
      const int j = judged[k];
      if (snapped[j] >= options.snap_attempts || (!in.fixed.empty() && in.fixed[j])) continue;
      if (t[k] > in.ranges->of(in.labels->region[j]).hi) snap.push_back(static_cast<int>(k));
    }
    std::vector<ClearPoint> targets_of(snap.size());
    // Each search costs about half a millisecond: handed out a few at a time, so that a few hundred of
    // them keep every core busy (parallel_for's blocks start a thread per 2,048).
    ChunkOptions few_at_a_time;
    few_at_a_time.chunk = 4;
    few_at_a_time.min_per_thread = 8;
    parallel_chunks(
        static_cast<int>(snap.size()),
        [&](int begin, int end) {
          for (int idx = begin; idx < end; ++idx) {
            const int k = snap[idx];
            const int j = judged[k];
            const Vec3 to_hit = hits[k].point - crown[j];
            const std::vector<Vec3> starts = {to_hit.norm() > 1e-9 ? Vec3(to_hit.normalized()) : Vec3(-in.rays[j]),
                                              -in.rays[j]};
            targets_of[idx] =
                nearest_clear_point(phi, crown_surface, crown[j], j, -in.rays[j], starts, snap_options, &side);
            ++snapped[j];
          }
        },
        few_at_a_time);
    if (!snap.empty()) {
      // The abutment vertex nearest to that point moves there: its neighbours are on the same sheet of
      // the abutment, so its triangles stay short (moving crown vertex j's own vertex would stretch them
      // across the crease). The nearest claim wins where two crown vertices pick the same vertex.
      const PointIndex abutment_index(abutment);
      std::vector<double> claim(nv, std::numeric_limits<double>::infinity());
      std::vector<Vec3> claimed(nv);
      std::vector<std::vector<size_t>> claims(nv);  // the snaps that want each abutment vertex
      for (size_t idx = 0; idx < snap.size(); ++idx) {
        const int k = snap[idx];
        const ClearPoint& p = targets_of[idx];
        if (!(p.distance < hits[k].distance - 0.005)) continue;
        const Neighbor n = abutment_index.nearest(p.point);
        if (n.index < 0 || (!in.fixed.empty() && in.fixed[n.index]) || refused[n.index]) continue;
        claims[static_cast<size_t>(n.index)].push_back(idx);
        if (n.distance >= claim[n.index]) continue;
        claim[n.index] = n.distance;
        claimed[n.index] = p.point;
      }
      // Under a fissure every crown vertex around it wants the vertex at its bottom: of the points they
      // ask for, the vertex takes the one that leaves the worst of them least above its maximum.
      for (int i = 0; i < nv; ++i) {
        const std::vector<size_t>& list = claims[static_cast<size_t>(i)];
        if (list.size() < 2 || !options.snap_compromise) continue;
        double best_worst = std::numeric_limits<double>::infinity();
        for (const size_t a : list) {
          double worst = 0;
          for (const size_t b : list) {
            const int jb = judged[static_cast<size_t>(snap[b])];
            const double hi = in.ranges->of(in.labels->region[jb]).hi;
            worst = std::max(worst, (crown[jb] - targets_of[a].point).norm() - hi);
          }
          if (worst < best_worst - 1e-12) {
            best_worst = worst;
            claimed[static_cast<size_t>(i)] = targets_of[a].point;
          }
        }
      }
      for (int i = 0; i < nv; ++i) {
        if (!std::isfinite(claim[i])) continue;
        before_snap[i] = abutment[i];
        abutment[i] = claimed[i];
        pinned[i] = 1;
      }
    }
    changed = changed || !snap.empty();
    if (!changed) break;
    untangle(options.untangle_passes / 3);
    // A correction that makes the abutment cross itself (a snapped vertex pulling its faces through a
    // neighbouring sheet, a grown ball pushing a fold over) is taken back where it does: the vertices of
    // the newly crossing faces, a ring wider each pass, return to where the round found them.
    undo_new_crossings(round_start, crossing_at_start, /*unpin=*/true);
    clamp_and_repair();
    result.solve_ms += ms_since(t0);
    ++result.iterations;
    current = evaluate();
    if (current.better_than(best_score)) {
      best_score = current;
      best = abutment;
      since_best = 0;
    } else if (++since_best >= options.patience) {
      break;
    }
  }
  conclude();
  st.finished = true;
}

}  // namespace

ThicknessSolve::ThicknessSolve(const std::vector<Vec3>& crown, std::vector<Vec3>& abutment,
                               const ThicknessSolveInput& in, int max_iterations, const ThicknessSolveOptions& options,
                               std::function<void(std::vector<Vec3>&)> clamp)
    : state_(std::make_unique<State>()) {
  const int nv = static_cast<int>(abutment.size());
  if (!in.topology || !in.faces || !in.labels || !in.ranges || static_cast<int>(crown.size()) != nv ||
      static_cast<int>(in.rays.size()) != nv || static_cast<int>(in.targets.size()) != nv ||
      (!in.fixed.empty() && static_cast<int>(in.fixed.size()) != nv) ||
      static_cast<int>(in.labels->region.size()) != nv)
    throw InputError("thickness solve: crown, abutment, rays, targets and labels must all have one entry per vertex");
  if (!in.warm_faces.empty() && static_cast<int>(in.warm_faces.size()) != nv)
    throw InputError("thickness solve: " + std::to_string(in.warm_faces.size()) + " warm-start faces for " +
                     std::to_string(nv) + " crown vertices");
  if (in.abutment_surface &&
      (in.abutment_surface->num_vertices() != nv || in.abutment_surface->faces().size() != in.faces->size()))
    throw InputError("thickness solve: the abutment surface given is not on the abutment's connectivity");
  if (in.crown_surface &&
      (in.crown_surface->num_vertices() != nv || in.crown_surface->faces().size() != in.faces->size()))
    throw InputError("thickness solve: the crown surface given is not on the crown's connectivity");
  State& st = *state_;
  st.crown = &crown;
  st.abutment = &abutment;
  st.in = in;
  st.max_iterations = max_iterations;
  st.options = options;
  st.clamp = std::move(clamp);
  st.task = solve_body(st);  // suspended before its first line
}

ThicknessSolve::~ThicknessSolve() = default;
ThicknessSolve::ThicknessSolve(ThicknessSolve&&) noexcept = default;
ThicknessSolve& ThicknessSolve::operator=(ThicknessSolve&&) noexcept = default;

bool ThicknessSolve::run(int rounds) {
  State& st = *state_;
  if (st.finished) return true;
  if (rounds <= 0 && st.started) return false;  // paused before a round: resuming would start it
  st.started = true;
  const long long until = static_cast<long long>(st.pause_at) + std::max(rounds, 0);
  st.pause_at = static_cast<int>(std::min<long long>(until, std::numeric_limits<int>::max()));
  st.task.resume();
  return st.finished;
}

bool ThicknessSolve::finished() const {
  return state_->finished;
}
const ThicknessSolveResult& ThicknessSolve::result() const {
  return state_->result;
}

int count_turned_faces(std::span<const Vec3> crown, std::span<const Vec3> abutment, std::span<const Triangle> faces) {
  if (crown.size() != abutment.size())
    throw InputError("count_turned_faces: " + std::to_string(crown.size()) + " crown and " +
                     std::to_string(abutment.size()) + " abutment vertices");
  int n = 0;
  for (const Triangle& t : faces) {
    for (int c = 0; c < 3; ++c)
      if (t[c] < 0 || static_cast<size_t>(t[c]) >= crown.size())
        throw InputError("count_turned_faces: face vertex " + std::to_string(t[c]) + " out of range");
    n += turned_over(face_normal(abutment, t), face_normal(crown, t)) ? 1 : 0;
  }
  return n;
}

ThicknessSolveResult solve_thickness(const std::vector<Vec3>& crown, std::vector<Vec3>& abutment,
                                     const ThicknessSolveInput& input, int max_iterations,
                                     const ThicknessSolveOptions& options,
                                     const std::function<void(std::vector<Vec3>&)>& clamp) {
  ThicknessSolve solve(crown, abutment, input, max_iterations, options, clamp);
  solve.run(std::numeric_limits<int>::max());
  return solve.result();
}

}  // namespace crownlink
