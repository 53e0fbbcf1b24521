// CrownLink's thickness loop: Gauss–Newton on the exact crown-side thickness. See thickness_solve.h and
// docs/algorithms/lffd.md.
#include <crownlink/core/exceptions.h>
#include <crownlink/core/parallel.h>
#include <crownlink/design/thickness_solve.h>
#include <crownlink/geometry/closest_point.h>
#include <crownlink/geometry/edge_geodesic.h>
#include <crownlink/geometry/smoothing.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

namespace crownlink {
namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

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
  int below = 0, above = 0;
  double rms = 0.0;
  /// Fewer vertices below range first (the hard bound), then fewer out of range, then the RMS error.
  [[nodiscard]] bool better_than(const Score& o) const {
    if (below != o.below) return below < o.below;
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

std::vector<double> thickness_targets(const TriMesh& crown, const MeshTopology& topology, const RegionLabels& labels,
                                      const ThicknessRanges& ranges, const ThicknessSolveOptions& options) {
  if (labels.region.size() != crown.vertices.size() || labels.in_margin_band.size() != crown.vertices.size())
    throw InputError("thickness targets: the region labels do not match the crown's vertices");
  ranges.validate();
  const ThicknessRange& ax = ranges.axial;
  const ThicknessRange& oc = ranges.occlusal;
  // At the boundary each side aims at the bound it shares with the other side (when the ranges touch),
  // kept a little inside its own range; the lower bound of the occlusal side gets the larger safety.
  const double m = std::min(options.boundary_margin, 0.25 * std::min(ax.hi - ax.lo, oc.hi - oc.lo));
  std::vector<double> t = ramped_region_field(crown, topology, labels, 0.5 * (ax.lo + ax.hi), 0.5 * (oc.lo + oc.hi),
                                              ax.hi - 0.5 * m, oc.lo + m, options.boundary_ramp);
  for (size_t v = 0; v < t.size(); ++v)
    if (labels.in_margin_band[v]) t[v] = kNaN;
  return t;
}

ThicknessSolveResult solve_thickness(const std::vector<Vec3>& crown, std::vector<Vec3>& abutment,
                                     const ThicknessSolveInput& in, int max_iterations,
                                     const ThicknessSolveOptions& options,
                                     const std::function<void(std::vector<Vec3>&)>& clamp) {
  const int nv = static_cast<int>(abutment.size());
  if (!in.topology || !in.faces || !in.labels || !in.ranges || static_cast<int>(crown.size()) != nv ||
      static_cast<int>(in.rays.size()) != nv || static_cast<int>(in.targets.size()) != nv ||
      (!in.fixed.empty() && static_cast<int>(in.fixed.size()) != nv) ||
      static_cast<int>(in.labels->region.size()) != nv)
    throw InputError("thickness solve: crown, abutment, rays, targets and labels must all have one entry per vertex");
  ThicknessSolveResult result;
  auto t0 = Clock::now();
  const SurfaceDistance crown_surface(crown, *in.faces, *in.topology);  // the crown does not move here

  // τ: the offset distance of every free abutment vertex.
  std::vector<double> tau(nv, kNaN);
  std::vector<char> is_free(nv, 0);
  std::vector<int> free_vertices;
  for (int i = 0; i < nv; ++i) {
    if (!in.fixed.empty() && in.fixed[i]) continue;
    const ThicknessRange& r = in.ranges->of(in.labels->region[i]);
    tau[i] = std::isfinite(in.targets[i]) ? in.targets[i] : 0.5 * (r.lo + r.hi);
    is_free[i] = 1;
    free_vertices.push_back(i);
  }

  // Puts abutment vertex i where the ray from crown vertex i inward along −u_i first reaches depth τ_i
  // inside the crown (exact distance). Depth is 1-Lipschitz along the ray, so marching in steps of
  // `march` cannot jump over the first crossing; bisection then pins it. Where the ray never gets that
  // deep (a wall thinner than 2τ) the vertex is marked unreached and fill_unreached() places it.
  std::vector<char> unreached(nv, 0);
  auto project = [&](int i) {
    const Vec3& u = in.rays[i];
    const Vec3& c = crown[i];
    auto depth_at = [&](double h) { return -crown_surface.closest_from_hint(c - h * u, i).signed_distance(); };
    // Warm start: a vertex already at its depth (the previous solve's answer, away from a drag) stays.
    const double h0 = (c - abutment[i]).dot(u);
    if (h0 > 0) {
      const double d0 = -crown_surface.closest_from_hint(abutment[i], i).signed_distance();
      if (std::abs(d0 - tau[i]) <= options.tolerance) return;
    }
    const double march = 0.1, h_max = 4.0 * tau[i] + 1.0;
    double lo = 0.0, hi = -1.0, deepest = 0.0, deepest_h = 0.0;
    // March from the crown (or back toward it from a deeper warm start) to bracket the first crossing.
    double start = 0.0;
    if (h0 > march && depth_at(h0) < tau[i]) start = h0;  // still too shallow there: go on from h0
    else if (h0 > march) {
      double h = h0;
      while (h > march && depth_at(h - march) >= tau[i]) h -= march;  // walk up while deep enough
      start = std::max(0.0, h - march);
    }
    lo = start;
    for (double h = start + march; h <= h_max; h += march) {
      const double d = depth_at(h);
      if (d > deepest) {
        deepest = d;
        deepest_h = h;
      }
      if (d >= tau[i]) {
        hi = h;
        break;
      }
      lo = h;
    }
    if (hi < 0) {
      if (!unreached[i]) abutment[i] = c - deepest_h * u;  // a start for the fill
      unreached[i] = 1;
      return;
    }
    unreached[i] = 0;
    while (hi - lo > options.tolerance) {
      const double mid = 0.5 * (lo + hi);
      (depth_at(mid) >= tau[i] ? hi : lo) = mid;
    }
    abutment[i] = c - hi * u;
  };
  auto project_all = [&](const std::vector<int>& list) {
    parallel_for(static_cast<int>(list.size()), [&](int k) { project(list[k]); });
    result.projected += static_cast<int>(list.size());
  };
  // Where a ray never gets τ deep (a wall thinner than 2τ, e.g. an incisal edge) its vertex would sit on
  // the wall's medial surface, inside the ceramic; instead such vertices span a membrane between the
  // reached ones (harmonic fill by 1-ring averaging), which passes under the thin part.
  auto fill_unreached = [&]() {
    std::vector<int> holes;
    for (int i : free_vertices)
      if (unreached[i]) holes.push_back(i);
    if (holes.empty()) return;
    for (int pass = 0; pass < options.fill_passes; ++pass) {
      double moved = 0;
      for (int i : holes) {
        const auto nb = in.topology->neighbors(i);
        if (nb.empty()) continue;
        Vec3 avg = Vec3::Zero();
        for (int w : nb) avg += abutment[w];
        avg /= static_cast<double>(nb.size());
        moved = std::max(moved, (avg - abutment[i]).norm());
        abutment[i] = avg;
      }
      if (moved < 1e-4) break;
    }
  };

  std::vector<int> judged;
  for (int j = 0; j < nv; ++j)
    if (std::isfinite(in.targets[j])) judged.push_back(j);
  std::vector<SurfaceHit> hits(judged.size());
  std::vector<double> t(judged.size());
  // The abutment surface is built once and refitted after every move; each query starts at the previous
  // answer's face (a warm start: the abutment moves little between rounds).
  std::vector<Vec3> judged_points;
  for (int j : judged) judged_points.push_back(crown[j]);
  SurfaceDistance surface(abutment, *in.faces, *in.topology);
  std::vector<int> warm_faces(judged.size(), -1);
  auto evaluate = [&]() {
    const auto t1 = Clock::now();
    surface.refit(abutment);
    ClosestQuery query;
    query.hint_vertices = judged;
    if (!warm_faces.empty() && warm_faces.front() >= 0) query.hint_faces = warm_faces;
    query.nearest_vertex = false;
    if (!judged.empty()) surface.closest_all(judged_points, hits, query);
    for (size_t k = 0; k < hits.size(); ++k) warm_faces[k] = hits[k].face;
    Score sc;
    double sq = 0;
    for (size_t k = 0; k < judged.size(); ++k) {
      const int j = judged[k];
      t[k] = hits[k].signed_distance();
      const ThicknessRange& range = in.ranges->of(in.labels->region[j]);
      if (t[k] < range.lo) ++sc.below;
      else if (t[k] > range.hi) ++sc.above;
      const double e = t[k] - in.targets[j];
      sq += e * e;
    }
    sc.rms = judged.empty() ? 0.0 : std::sqrt(sq / static_cast<double>(judged.size()));
    result.thickness_ms += ms_since(t1);
    return sc;
  };

  project_all(free_vertices);
  fill_unreached();
  if (clamp) clamp(abutment);
  result.solve_ms += ms_since(t0);
  Score current = evaluate();
  std::vector<Vec3> best = abutment;
  Score best_score = current;
  int since_best = 0;
  std::vector<double> tau_floor(nv, 0.0);
  std::vector<double> request(nv);
  std::vector<char> requested(nv);
  std::vector<int> changed;
  for (int it = 0; it < max_iterations && current.below + current.above > 0; ++it) {
    t0 = Clock::now();
    // Each out-of-range crown vertex asks the abutment vertices of the face under it (and their 1-rings)
    // to change τ by its error; a thin request beats a thick one where they meet.
    std::fill(request.begin(), request.end(), 0.0);
    std::fill(requested.begin(), requested.end(), 0);
    for (size_t k = 0; k < judged.size(); ++k) {
      const int j = judged[k];
      const ThicknessRange& range = in.ranges->of(in.labels->region[j]);
      if (t[k] >= range.lo && t[k] <= range.hi) continue;
      const double delta = in.targets[j] - t[k];  // > 0: too thin, τ up
      const Triangle& f = (*in.faces)[hits[k].face];
      for (int c = 0; c < 3; ++c) {
        auto ask = [&](int v) {
          if (!is_free[v]) return;
          if (!requested[v] || delta > request[v]) request[v] = delta;
          requested[v] = 1;
        };
        ask(f[c]);
        for (int w : in.topology->neighbors(f[c])) ask(w);
      }
    }
    changed.clear();
    for (int v = 0; v < nv; ++v) {
      if (!requested[v]) continue;
      const ThicknessRange& r = in.ranges->of(in.labels->region[v]);
      const double lo = r.lo + options.tau_margin, hi = r.hi - options.tau_margin;
      const double step = std::clamp(request[v], -0.15, 0.15);
      // A vertex once asked to go deeper (a thin spot above it) never comes back up past that depth:
      // otherwise thin and thick requests take turns and the loop oscillates.
      double next = std::clamp(tau[v] + step, std::min(lo, tau[v]), std::max(hi, tau[v]));
      if (step > 0) tau_floor[v] = std::max(tau_floor[v], next);
      next = std::max(next, tau_floor[v]);
      if (std::abs(next - tau[v]) < 1e-6) continue;
      tau[v] = next;
      changed.push_back(v);
    }
    if (changed.empty()) break;  // every request is at its bound: nothing left to try
    project_all(changed);
    fill_unreached();
    if (clamp) clamp(abutment);
    result.solve_ms += ms_since(t0);
    ++result.iterations;
    current = evaluate();
    if (current.better_than(best_score)) {
      best_score = current;
      best = abutment;
      since_best = 0;
    } else if (++since_best >= options.patience) {
      break;  // the corrections compete (a thin spot next to a thick one): keep the best state
    }
  }
  if (best_score.better_than(current)) {
    abutment = best;
    current = best_score;
  }
  if (options.final_taubin > 0) {
    // Irons out the wrinkles of the offset (where neighbouring rays reach it in the wrong order); kept
    // only when it does not make the thickness worse.
    std::vector<Vec3> before = abutment;
    SmoothOptions so;
    so.method = SmoothOptions::Method::Taubin;
    so.iterations = options.final_taubin;
    std::vector<char> fixed_mask(nv, 0);
    for (int i = 0; i < nv; ++i) fixed_mask[i] = is_free[i] ? 0 : 1;
    smooth(abutment, *in.topology, so, fixed_mask);
    if (clamp) clamp(abutment);
    const Score smoothed = evaluate();
    if (current.better_than(smoothed) && (smoothed.below > current.below)) {
      abutment = std::move(before);
    } else {
      current = smoothed;
    }
  }
  result.below = current.below;
  result.above = current.above;
  result.all_in_range = current.below + current.above == 0;
  result.rms_error = current.rms;
  return result;
}

}  // namespace crownlink
