#include <crownlink/design/thickness_loop.h>
#include <crownlink/design/thickness_solve.h>
#include <crownlink/geometry/closest_point.h>
#include <crownlink/geometry/smoothing.h>

#include <algorithm>
#include <cassert>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <optional>

namespace crownlink {
namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

bool in_range(double t, const ThicknessRange& r) {
  return t >= r.lo && t <= r.hi;
}

/// Signed thickness: negative when the point is on the wrong side (crown below the abutment).
double signed_thickness(const SurfaceHit& hit, bool measured_point_should_be_outside) {
  const bool ok = hit.outside == measured_point_should_be_outside;
  return ok ? hit.distance : -hit.distance;
}

/// What the paper's iterations keep from one to the next (no allocation after the first).
struct PaperScratch {
  std::vector<int> vertices;     // the abutment vertices measured (not in the margin band, not fixed)
  std::vector<Vec3> points;      // their positions
  std::vector<int> hint_faces;   // their closest crown faces of the previous iteration (-1 at first)
  std::vector<SurfaceHit> hits;  // their closest crown points
  std::vector<int> handles;
  std::vector<Vec3> moves;
};

/// One iteration of the paper's loop. Returns the number of out-of-range abutment vertices found.
int paper_iteration(const SurfaceDistance& crown_surface, std::vector<Vec3>& abutment, Dmffd& local_dmffd,
                    const LoopContext& c, LoopResult& result, PaperScratch& w) {
  const DesignParams& p = *c.params;
  auto t0 = Clock::now();
  const int nv = static_cast<int>(abutment.size());
  if (w.vertices.empty()) {
    for (int i = 0; i < nv; ++i)
      if (!c.labels->in_margin_band[i] && (c.fixed.empty() || !c.fixed[i])) w.vertices.push_back(i);
    w.points.resize(w.vertices.size());
    w.hint_faces.assign(w.vertices.size(), -1);
  }
  // Abutment-side detection (each abutment vertex r to its closest crown point R) as one batch on every
  // core, from abutment vertex i's own crown vertex and from last iteration's faces: the same hits as one
  // query at a time (closest points are exact, ties go to the lower face), in a quarter of the time.
  for (size_t k = 0; k < w.vertices.size(); ++k) w.points[k] = abutment[static_cast<size_t>(w.vertices[k])];
  ClosestQuery query;
  query.hint_vertices = w.vertices;
  query.hint_faces = w.hint_faces;
  query.nearest_vertex = false;
  crown_surface.closest_all(w.points, w.hits, query);
  w.handles.clear();
  w.moves.clear();
  for (size_t k = 0; k < w.vertices.size(); ++k) {
    const int i = w.vertices[k];
    const SurfaceHit& hit = w.hits[k];
    w.hint_faces[k] = hit.face;
    const double t = signed_thickness(hit, false);  // the abutment lies inside the crown
    const ThicknessRange& range = p.ranges.of(c.labels->region[i]);
    if (in_range(t, range)) continue;
    Vec3 dir = abutment[i] - hit.point;  // unit(r − R): from the crown toward the abutment
    if (t < 0) dir = -dir;
    const double len = dir.norm();
    dir = len > 1e-12 ? Vec3(dir / len)
                      : Vec3(-crown_surface.vertex_normals()[crown_surface.nearest_vertex(abutment[i]).index]);
    w.handles.push_back(i);
    w.moves.emplace_back(dir * (1.5 * (demand_thickness(range) - t)));  // Eq. 4.7, sign corrected
  }
  std::vector<int>& handles = w.handles;
  std::vector<Vec3>& moves = w.moves;
  result.thickness_ms += ms_since(t0);
  if (handles.empty()) return 0;

  t0 = Clock::now();
  local_dmffd.drag(handles, moves, abutment);
  // The DMFFD moves the margin too; put it back (the margin is a fixed shoulder line).
  for (int i = 0; i < nv; ++i)
    if (!c.fixed.empty() && c.fixed[i]) abutment[i] = c.reference[i];
  result.dmffd_ms += ms_since(t0);

  t0 = Clock::now();
  SmoothOptions so;
  so.method = SmoothOptions::Method::Uniform;  // Eq. 3.3
  so.iterations = 1;
  smooth(abutment, *c.topology, so, c.fixed);
  result.smoothing_ms += ms_since(t0);
  return static_cast<int>(handles.size());
}

}  // namespace

double demand_thickness(const ThicknessRange& range) {
  return 0.5 * (range.lo + range.hi);
}

ThicknessField measure_crown_thickness(const std::vector<Vec3>& crown, const std::vector<Vec3>& abutment,
                                       const LoopContext& c) {
  const int nv = static_cast<int>(crown.size());
  std::vector<SurfaceHit> own_hits;
  const std::vector<SurfaceHit>* measured = &own_hits;
  if (c.meter) {
    c.meter->measure(crown, abutment);  // refit, hinted and warm-started queries
    measured = &c.meter->hits();
  } else {
    SurfaceDistance surface(abutment, *c.faces, *c.topology);
    // Crown vertex v lies near abutment vertex v (shared connectivity): the hints. One batch, on every core.
    std::vector<int> hints(crown.size());
    std::iota(hints.begin(), hints.end(), 0);
    ClosestQuery q;
    q.hint_vertices = hints;
    q.nearest_vertex = false;  // not part of a thickness field
    surface.closest_all(crown, own_hits, q);
  }
  const std::vector<SurfaceHit>& hits = *measured;
  assert(static_cast<int>(hits.size()) == nv);
  ThicknessField f;
  f.method = ThicknessMethod::PointToSurface;
  f.value.resize(nv);
  f.closest.resize(nv);
  f.inside.resize(nv);
  for (int v = 0; v < nv; ++v) {
    const SurfaceHit& hit = hits[static_cast<size_t>(v)];
    f.value[v] = hit.distance;
    f.closest[v] = hit.point;
    f.inside[v] = hit.outside ? 0 : 1;  // the crown should be outside the abutment
  }
  return f;
}

int limit_reduction(std::vector<Vec3>& abutment, std::span<const Vec3> reference,
                    std::span<const Vec3> reference_normals, double max_reduction) {
  int held = 0;
  for (size_t i = 0; i < abutment.size(); ++i) {
    const double depth = (reference[i] - abutment[i]).dot(reference_normals[i]);  // > 0: inside
    if (depth > max_reduction) {
      abutment[i] += (depth - max_reduction) * reference_normals[i];
      ++held;
    }
  }
  return held;
}

/// What a ThicknessLoop keeps between run() calls: the solve's inputs (it points into them) and the solve.
struct ThicknessLoop::State {
  const std::vector<Vec3>* crown = nullptr;
  std::vector<Vec3>* abutment = nullptr;
  Dmffd* local_dmffd = nullptr;
  LoopContext context;
  int max_iterations = 0;
  bool finished = false;
  LoopResult result;
  // CrownLink variant
  std::vector<double> targets;
  std::vector<Vec3> rays;
  std::vector<char> fixed;
  ThicknessSolveInput input;
  int held = 0;  // vertices the last clamp held at the reduction limit
  std::optional<ThicknessSolve> solve;
  // Paper variant: the crown's surface (built by the first run) and the iterations done
  std::optional<SurfaceDistance> crown_surface;
  int paper_iterations = 0;
  PaperScratch paper;
};

ThicknessLoop::ThicknessLoop(const std::vector<Vec3>& crown, std::vector<Vec3>& abutment, Dmffd& local_dmffd,
                             const LoopContext& c, int max_iterations)
    : state_(std::make_unique<State>()) {
  assert(c.topology && c.faces && c.labels && c.params);
  State& st = *state_;
  st.crown = &crown;
  st.abutment = &abutment;
  st.local_dmffd = &local_dmffd;
  st.context = c;
  st.max_iterations = max_iterations;
  if (c.params->loop == LoopVariant::Paper) return;
  // CrownLink: the abutment as the crown's weighted erosion (thickness_solve.h).
  const int nv = static_cast<int>(abutment.size());
  const TriMesh crown_mesh{crown, *c.faces};
  st.targets = thickness_targets(crown_mesh, *c.topology, *c.labels, c.params->ranges, c.solve_options);
  st.rays.resize(nv);
  st.fixed.assign(nv, 0);
  for (int i = 0; i < nv; ++i) {
    const Vec3 ray = c.directions.empty() ? Vec3(c.reference[i] - c.origin) : c.directions[i];
    st.rays[i] = ray.norm() > 1e-9 ? Vec3(ray.normalized()) : Vec3::UnitZ();
    // Only the margin line is held: the shoulder it defines is where the crown sits.
    st.fixed[i] = c.topology->is_boundary_vertex(i) || (!c.fixed.empty() && c.fixed[i] && !c.labels->in_margin_band[i]);
  }
  st.input.topology = c.topology;
  st.input.faces = c.faces;
  st.input.labels = c.labels;
  st.input.ranges = &c.params->ranges;
  st.input.fixed = st.fixed;
  st.input.rays = st.rays;
  st.input.targets = st.targets;
  st.input.center = c.origin;
  if (c.meter) {
    st.input.abutment_surface = &c.meter->abutment_surface();
    st.input.warm_faces = c.meter->last_faces();
  }
  st.input.crown_surface = c.crown_surface;
  State* s = &st;  // the state does not move (held by pointer)
  st.solve.emplace(crown, abutment, st.input, max_iterations, c.solve_options, [s](std::vector<Vec3>& a) {
    s->held = limit_reduction(a, s->context.reference, s->context.reference_normals,
                              s->context.params->max_abutment_reduction);
  });
}

ThicknessLoop::~ThicknessLoop() = default;
ThicknessLoop::ThicknessLoop(ThicknessLoop&&) noexcept = default;
ThicknessLoop& ThicknessLoop::operator=(ThicknessLoop&&) noexcept = default;

bool ThicknessLoop::run(int iterations) {
  State& st = *state_;
  if (st.finished) return true;
  const LoopContext& c = st.context;
  if (!st.solve) {  // Paper: its state is the abutment and the local lattice, which stay where they are
    LoopResult& result = st.result;
    if (!st.crown_surface) {
      const auto t0 = Clock::now();
      st.crown_surface.emplace(*st.crown, *c.faces, *c.topology);
      result.thickness_ms += ms_since(t0);
    }
    for (int done = 0; done < iterations && st.paper_iterations < st.max_iterations; ++done) {
      ++st.paper_iterations;
      const int found = paper_iteration(*st.crown_surface, *st.abutment, *st.local_dmffd, c, result, st.paper);
      if (found == 0) {
        result.converged = true;
        st.finished = true;
        return true;
      }
      ++result.iterations;
      result.limited_vertices =
          limit_reduction(*st.abutment, c.reference, c.reference_normals, c.params->max_abutment_reduction);
    }
    st.finished = st.paper_iterations >= st.max_iterations;
    return st.finished;
  }
  st.finished = st.solve->run(iterations);
  const ThicknessSolveResult& r = st.solve->result();
  st.result.iterations = r.iterations;
  st.result.converged = r.all_in_range;
  st.result.limited_vertices = st.held;
  st.result.thickness_ms = r.thickness_ms;
  st.result.dmffd_ms = r.solve_ms;
  st.result.erosion = r.stages;
  return st.finished;
}

bool ThicknessLoop::finished() const {
  return state_->finished;
}
LoopResult ThicknessLoop::result() const {
  return state_->result;
}
const ThicknessSolveResult* ThicknessLoop::solve_result() const {
  return state_->solve ? &state_->solve->result() : nullptr;
}

LoopResult run_thickness_loop(const std::vector<Vec3>& crown, std::vector<Vec3>& abutment, Dmffd& local_dmffd,
                              const LoopContext& context, int max_iterations) {
  ThicknessLoop loop(crown, abutment, local_dmffd, context, max_iterations);
  loop.run(std::numeric_limits<int>::max());
  return loop.result();
}

}  // namespace crownlink
