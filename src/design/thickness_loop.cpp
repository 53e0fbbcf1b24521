#include <crownlink/design/thickness_loop.h>
#include <crownlink/geometry/closest_point.h>
#include <crownlink/geometry/smoothing.h>

#include <algorithm>
#include <cassert>
#include <chrono>
#include <cmath>
#include <limits>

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

constexpr double kMaxStep = 0.2;  // mm per iteration and vertex

std::vector<SurfaceHit>& scratch_hits() {
  thread_local std::vector<SurfaceHit> hits;
  return hits;
}

/// One iteration of our loop. Returns the number of out-of-range crown vertices found (0 = converged).
/// Each out-of-range crown vertex asks the abutment triangle under it (its exact closest point) to move
/// by the deficit; the requests form a scalar field on the abutment that is spread over a few rings with
/// decay, and each abutment vertex moves along its own normal by it. Moving along the abutment's normal,
/// by a smooth scalar, never pushes a vertex sideways through a thin crown wall (an incisal edge) and
/// never makes spikes.
int crownlink_iteration(const std::vector<Vec3>& crown, std::vector<Vec3>& abutment, const LoopContext& c,
                        LoopResult& result, std::vector<double>& delta, std::vector<double>& weight,
                        std::vector<char>& constrained, double& excess) {
  const DesignParams& p = *c.params;
  const int nv = static_cast<int>(abutment.size());
  auto t0 = Clock::now();
  const SurfaceDistance surface(abutment, *c.faces, *c.topology);
  std::vector<SurfaceHit>& hits = scratch_hits();
  hits.resize(nv);
  for (int v = 0; v < nv; ++v)
    if (!c.labels->in_margin_band[v]) hits[v] = surface.closest_from_hint(crown[v], v);
  result.thickness_ms += ms_since(t0);

  t0 = Clock::now();
  std::fill(delta.begin(), delta.end(), 0.0);
  std::fill(weight.begin(), weight.end(), 0.0);
  std::fill(constrained.begin(), constrained.end(), 0);
  int violations = 0;
  excess = 0;
  for (int v = 0; v < nv; ++v) {
    if (c.labels->in_margin_band[v]) continue;
    const ThicknessRange& range = p.ranges.of(c.labels->region[v]);
    const SurfaceHit& hit = hits[v];
    const double t = signed_thickness(hit, true);  // the crown lies outside the abutment
    if (in_range(t, range)) continue;
    ++violations;
    excess += t < range.lo ? range.lo - t : t - range.hi;
    // > 0: the abutment retreats (too thin); < 0: it comes up toward the crown (too thick).
    const double d = std::clamp(demand_thickness(range) - t, -kMaxStep, kMaxStep);
    const Triangle& tri = (*c.faces)[hit.face];
    for (int k = 0; k < 3; ++k) {
      const int j = tri[k];
      const double w = std::max(hit.barycentric[k], 0.05);
      // Keep the strongest retreat request: a thin spot must win over a thick neighbour.
      if (!constrained[j] || d > delta[j]) delta[j] = d;
      weight[j] += w;
      constrained[j] = 1;
    }
  }
  if (violations == 0) {
    result.dmffd_ms += ms_since(t0);
    return 0;
  }
  // Spread the requests over a few rings with decay, so the abutment moves as a smooth bump.
  std::vector<double> next(delta);
  for (int pass = 0; pass < 3; ++pass) {
    for (int j = 0; j < nv; ++j) {
      if (constrained[j]) continue;
      double sum = 0;
      const auto nb = c.topology->neighbors(j);
      for (int k : nb) sum += delta[k];
      next[j] = nb.empty() ? 0.0 : 0.6 * sum / static_cast<double>(nb.size());
    }
    std::swap(delta, next);
    for (int j = 0; j < nv; ++j)
      if (constrained[j]) next[j] = delta[j];
  }
  // Along the ray from O (the abutment is star-shaped about O by construction, Eq. 3.2): a smooth scalar
  // along fixed rays cannot fold the surface, where the current normals of a noisy abutment could.
  for (int j = 0; j < nv; ++j) {
    if (!c.fixed.empty() && c.fixed[j]) continue;
    const Vec3 ray = c.reference[j] - c.origin;
    const double len = ray.norm();
    if (len > 1e-9) abutment[j] -= delta[j] * (ray / len);
  }
  result.dmffd_ms += ms_since(t0);

  t0 = Clock::now();
  SmoothOptions so;
  so.method = SmoothOptions::Method::Taubin;
  so.iterations = 1;
  smooth(abutment, *c.topology, so, c.fixed);
  result.smoothing_ms += ms_since(t0);
  return violations;
}

}  // namespace

double demand_thickness(const ThicknessRange& range) { return 0.5 * (range.lo + range.hi); }

ThicknessField measure_crown_thickness(const std::vector<Vec3>& crown, const std::vector<Vec3>& abutment,
                                       const LoopContext& c) {
  SurfaceDistance surface(abutment, *c.faces, *c.topology);
  const int nv = static_cast<int>(crown.size());
  ThicknessField f;
  f.method = ThicknessMethod::PointToSurface;
  f.value.resize(nv);
  f.closest.resize(nv);
  f.closest_vertex.resize(nv);
  f.inside.resize(nv);
  for (int v = 0; v < nv; ++v) {
    const SurfaceHit hit = surface.closest_from_hint(crown[v], v);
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
  std::vector<double> delta(nv), weight(nv);
  std::vector<char> constrained(nv);
  // Relaxation can stall and then drift (competing thin and thick requests in fissures): keep the best
  // abutment seen and stop after a few iterations without improvement, so the loop never leaves the
  // abutment worse than it found it.
  std::vector<Vec3> best = abutment, measured;
  double best_excess = std::numeric_limits<double>::infinity();
  int since_best = 0;
  for (int it = 0; it < max_iterations; ++it) {
    measured = abutment;  // the state this iteration measures before it moves
    double excess = 0;  // mm, summed over the out-of-range crown vertices
    const int found = crownlink_iteration(crown, abutment, c, result, delta, weight, constrained, excess);
    if (found == 0) {
      result.converged = true;
      return result;
    }
    if (excess < best_excess) {
      best_excess = excess;
      best = measured;
      since_best = 0;
    } else if (++since_best >= 4) {
      break;
    }
    ++result.iterations;
    result.limited_vertices =
        limit_reduction(abutment, c.reference, c.reference_normals, c.params->max_abutment_reduction);
  }
  abutment = best;  // the last move was not measured; the best measured state is what we keep
  return result;
}

}  // namespace crownlink
