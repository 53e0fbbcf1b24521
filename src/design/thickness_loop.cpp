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

namespace crownlink {
namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

bool in_range(double t, const ThicknessRange& r) { return t >= r.lo && t <= r.hi; }

/// Signed thickness: negative when the point is on the wrong side (crown below the abutment).
double signed_thickness(const SurfaceHit& hit, bool measured_point_should_be_outside) {
  const bool ok = hit.outside == measured_point_should_be_outside;
  return ok ? hit.distance : -hit.distance;
}

/// One iteration of the paper's loop. Returns the number of out-of-range abutment vertices found.
int paper_iteration(const std::vector<Vec3>& crown, const SurfaceDistance& crown_surface,
                    std::vector<Vec3>& abutment, Dmffd& local_dmffd, const LoopContext& c, LoopResult& result,
                    std::vector<int>& handles, std::vector<Vec3>& moves) {
  const DesignParams& p = *c.params;
  (void)crown;
  auto t0 = Clock::now();
  handles.clear();
  moves.clear();
  const int nv = static_cast<int>(abutment.size());
  for (int i = 0; i < nv; ++i) {
    if (c.labels->in_margin_band[i] || (!c.fixed.empty() && c.fixed[i])) continue;
    const SurfaceHit hit = crown_surface.closest_from_hint(abutment[i], i);
    const double t = signed_thickness(hit, false);  // the abutment lies inside the crown
    const ThicknessRange& range = p.ranges.of(c.labels->region[i]);
    if (in_range(t, range)) continue;
    Vec3 dir = abutment[i] - hit.point;  // unit(r − R): from the crown toward the abutment
    if (t < 0) dir = -dir;
    const double len = dir.norm();
    dir = len > 1e-12 ? Vec3(dir / len) : Vec3(-crown_surface.vertex_normals()[hit.nearest_vertex]);
    handles.push_back(i);
    moves.push_back(dir * (1.5 * (demand_thickness(range) - t)));  // Eq. 4.7, sign corrected
  }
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

double demand_thickness(const ThicknessRange& range) { return 0.5 * (range.lo + range.hi); }

ThicknessField measure_crown_thickness(const std::vector<Vec3>& crown, const std::vector<Vec3>& abutment,
                                       const LoopContext& c) {
  SurfaceDistance surface(abutment, *c.faces, *c.topology);
  const int nv = static_cast<int>(crown.size());
  // Crown vertex v lies near abutment vertex v (shared connectivity): the hints. One batch, on every core.
  std::vector<int> hints(crown.size());
  std::iota(hints.begin(), hints.end(), 0);
  std::vector<SurfaceHit> hits;
  surface.closest_all(crown, hints, hits);
  ThicknessField f;
  f.method = ThicknessMethod::PointToSurface;
  f.value.resize(nv);
  f.closest.resize(nv);
  f.closest_vertex.resize(nv);
  f.inside.resize(nv);
  for (int v = 0; v < nv; ++v) {
    const SurfaceHit& hit = hits[static_cast<size_t>(v)];
    f.value[v] = hit.distance;
    f.closest[v] = hit.point;
    f.closest_vertex[v] = hit.nearest_vertex;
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

LoopResult run_thickness_loop(const std::vector<Vec3>& crown, std::vector<Vec3>& abutment, Dmffd& local_dmffd,
                              const LoopContext& c, int max_iterations) {
  assert(c.topology && c.faces && c.labels && c.params);
  LoopResult result;
  const int nv = static_cast<int>(abutment.size());
  if (c.params->loop == LoopVariant::Paper) {
    const auto t0 = Clock::now();
    const SurfaceDistance crown_surface(crown, *c.faces, *c.topology);
    result.thickness_ms += ms_since(t0);
    std::vector<int> handles;
    std::vector<Vec3> moves;
    for (int it = 0; it < max_iterations; ++it) {
      const int found = paper_iteration(crown, crown_surface, abutment, local_dmffd, c, result, handles, moves);
      if (found == 0) {
        result.converged = true;
        break;
      }
      ++result.iterations;
      result.limited_vertices = limit_reduction(abutment, c.reference, c.reference_normals,
                                                c.params->max_abutment_reduction);
    }
    return result;
  }
  // CrownLink: the abutment as the crown's weighted erosion (thickness_solve.h).
  const TriMesh crown_mesh{crown, *c.faces};
  const std::vector<double> targets =
      thickness_targets(crown_mesh, *c.topology, *c.labels, c.params->ranges, c.solve_options);
  std::vector<Vec3> rays(nv);
  std::vector<char> fixed(nv, 0);
  for (int i = 0; i < nv; ++i) {
    const Vec3 ray = c.directions.empty() ? Vec3(c.reference[i] - c.origin) : c.directions[i];
    rays[i] = ray.norm() > 1e-9 ? Vec3(ray.normalized()) : Vec3::UnitZ();
    // Only the margin line is held: the shoulder it defines is where the crown sits.
    fixed[i] = c.topology->is_boundary_vertex(i) || (!c.fixed.empty() && c.fixed[i] && !c.labels->in_margin_band[i]);
  }
  ThicknessSolveInput input;
  input.topology = c.topology;
  input.faces = c.faces;
  input.labels = c.labels;
  input.ranges = &c.params->ranges;
  input.fixed = fixed;
  input.rays = rays;
  input.targets = targets;
  input.center = c.origin;
  const double max_reduction = c.params->max_abutment_reduction;
  int held = 0;
  const ThicknessSolveResult r = solve_thickness(
      crown, abutment, input, max_iterations, c.solve_options, [&](std::vector<Vec3>& a) {
        held = limit_reduction(a, c.reference, c.reference_normals, max_reduction);
      });
  result.iterations = r.iterations;
  result.converged = r.all_in_range;
  result.limited_vertices = held;
  result.thickness_ms = r.thickness_ms;
  result.dmffd_ms = r.solve_ms;
  return result;
}

}  // namespace crownlink
