// How thin any valid abutment can make the crown at a vertex. See thickness_bound.h.
#include <crownlink/core/exceptions.h>
#include <crownlink/core/parallel.h>
#include <crownlink/design/insertion_bound.h>
#include <crownlink/design/thickness_bound.h>
#include <crownlink/geometry/ball_field.h>
#include <crownlink/geometry/closest_point.h>

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>

namespace crownlink {
namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kOnSphere = 1e-9;  // mm: a point this far inside a ball counts as on its sphere
constexpr int kMaxExits = 256;      // ball exits along one ray before giving up (a ray crosses a few)
constexpr int kRecent = 32;         // balls a search remembers for ending rays early (it meets about 20)
}  // namespace

std::vector<Vec3> sphere_directions(int n) {
  std::vector<Vec3> d;
  d.reserve(static_cast<size_t>(n));
  const double golden = M_PI * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < n; ++i) {
    const double z = 1.0 - 2.0 * (i + 0.5) / n;
    const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
    d.emplace_back(r * std::cos(golden * i), r * std::sin(golden * i), z);
  }
  return d;
}

ClearPoint nearest_clear_point(const BallField& phi, const SurfaceDistance& surface, const Vec3& c, int hint_vertex,
                               const Vec3& inward, const std::vector<Vec3>& directions,
                               const ThicknessBoundOptions& options, SideCache* sides) {
  // Distance along d to the first point in no ball, if it is inside the crown and nearer than `limit`.
  // Exact, from ball exit to ball exit: the segment from a point inside a ball to where the ray leaves that
  // ball lies in it, so the first exit that no other ball holds is the first clear point (a few steps
  // where sphere tracing and bisection to a tolerance took a dozen or two queries).
  // Every ray starts at c: its first query is the same. The rays traced one after another are close
  // (the local search's eight around the best), so the balls the previous ray exited, step by step, are
  // the hints of this one's queries (BallField::nearest: the same answers, found sooner).
  const BallField::Nearest at_c = phi.nearest(c, 0.0);
  int hints[kMaxExits];
  std::fill(std::begin(hints), std::end(hints), -1);
  // The balls this search has met (up to kRecent, the oldest replaced). A ball that holds both a walk's
  // point p and the point at the walk's limit, deeper than the on-sphere tolerance, holds the segment
  // between them (|x - c_k| - r_k is convex along a line): no point the walk would visit before the
  // limit is clear, so it would end at kInf, and it ends there at once. Most rays of the local search
  // end so, without a query.
  int recent[kRecent];
  int num_recent = 0, next_recent = 0;
  auto remember = [&](int k) {
    for (int m = 0; m < num_recent; ++m)
      if (recent[m] == k) return;
    recent[next_recent] = k;
    next_recent = (next_recent + 1) % kRecent;
    num_recent = std::min(num_recent + 1, kRecent);
  };
  auto holds_deeply = [&](int k, const Vec3& x) {
    const double r = phi.radius(k) - 2.0 * kOnSphere;
    return r > 0.0 && (x - phi.centre(k)).squaredNorm() < r * r;
  };
  auto trace = [&](const Vec3& d, double limit) {
    double h = 0.0;
    const Vec3 at_limit = c + limit * d;  // not finite while no ray has found a clear point
    const bool can_end_early = at_limit.allFinite();
    for (int step = 0; step < kMaxExits; ++step) {
      const Vec3 p = c + h * d;
      if (can_end_early)
        for (int m = 0; m < num_recent; ++m)
          if (holds_deeply(recent[m], p) && holds_deeply(recent[m], at_limit)) return kInf;
      const BallField::Nearest ball = step == 0 ? at_c : phi.nearest(p, 0.0, hints[step]);
      if (ball.found) {
        hints[step] = ball.ball;
        remember(ball.ball);
      }
      if (!ball.found || ball.phi >= -kOnSphere) {  // p is in no ball (on a sphere within rounding)
        if (step == 0) return 0.0;
        const bool inside = sides ? sides->inside(p, hint_vertex, hint_vertex)
                                  : surface.signed_distance_from_hint(p, hint_vertex) < 0.0;
        if (!inside) return kInf;  // beyond a wall
        return h;
      }
      const Vec3 e = p - ball.centre;
      const double r = e.norm() - ball.phi;  // the ball's radius (phi = |e| - r)
      const double b = e.dot(d);
      h += -b + std::sqrt(std::max(b * b - (e.squaredNorm() - r * r), 0.0)) + kOnSphere;  // its exit
      if (h >= limit) return kInf;
    }
    return kInf;
  };
  const Vec3 n = inward.norm() > 1e-12 ? Vec3(inward.normalized()) : Vec3::UnitZ();
  ClearPoint best;
  Vec3 best_dir = n;
  for (const Vec3& d : directions) {
    if (d.dot(n) < -0.3) continue;  // rays far outward leave the crown at once
    const double t = trace(d, best.distance);
    if (t < best.distance) {
      best.distance = t;
      best_dir = d;
    }
  }
  if (!std::isfinite(best.distance)) return best;
  // Local search on the sphere of directions about the best ray, halving the step.
  double step = options.initial_step > 0
                    ? options.initial_step
                    : 2.0 * std::sqrt(4.0 * M_PI / static_cast<double>(std::max<size_t>(directions.size(), 1)));
  for (int level = 0; level < options.refine_levels; ++level, step *= 0.5) {
    for (int round = 0; round < options.rounds_per_level; ++round) {
      const Vec3 e1 = best_dir.unitOrthogonal(), e2 = best_dir.cross(e1);
      bool improved = false;
      for (int k = 0; k < 8; ++k) {
        const double a = k * M_PI / 4.0;
        const Vec3 d = (best_dir + step * (std::cos(a) * e1 + std::sin(a) * e2)).normalized();
        const double t = trace(d, best.distance);
        if (t < best.distance) {
          best.distance = t;
          best_dir = d;
          improved = true;
        }
      }
      if (!improved) break;
    }
  }
  best.point = c + best.distance * best_dir;
  return best;
}

std::vector<double> least_possible_thickness(const TriMesh& crown, const MeshTopology& topology,
                                             std::span<const double> lower, std::span<const Vec3> inward,
                                             std::span<const int> vertices, const ThicknessBoundOptions& options) {
  const int nv = crown.num_vertices();
  if (static_cast<int>(lower.size()) != nv || static_cast<int>(inward.size()) != nv)
    throw InputError("least possible thickness: the lower bounds and inward directions need one entry per vertex");
  for (int j : vertices)
    if (j < 0 || j >= nv) throw InputError("least possible thickness: vertex " + std::to_string(j) + " does not exist");
  std::vector<Vec3> centres;
  std::vector<double> radii;
  for (int k = 0; k < nv; ++k)
    if (std::isfinite(lower[k])) {
      centres.push_back(crown.vertices[k]);
      radii.push_back(std::max(0.0, lower[k]));
    }
  std::vector<double> out(vertices.size(), kInf);
  if (centres.empty() || vertices.empty()) return out;
  if (options.seat_axis != Vec3::Zero()) {
    InsertionBoundOptions seated;
    seated.taper_deg = options.seat_taper_deg;
    return least_insertable_thickness(crown, topology, lower, options.seat_axis, vertices, seated);
  }
  if (options.columns_axis != Vec3::Zero())
    out = least_insertable_thickness(crown, topology, lower, options.columns_axis, vertices);
  const BallField phi(std::move(centres), std::move(radii));
  const SurfaceDistance surface(crown.vertices, crown.faces, topology);
  const std::vector<Vec3> directions = sphere_directions(std::max(options.directions, 8));

  // A few milliseconds per vertex, a few hundred vertices: handed out a few at a time to every core.
  ChunkOptions few_at_a_time;
  few_at_a_time.chunk = 2;
  few_at_a_time.min_per_thread = 4;
  parallel_chunks(
      static_cast<int>(vertices.size()),
      [&](int begin, int end) {
        for (int idx = begin; idx < end; ++idx) {
          const int j = vertices[idx];
          const double along_rays =
              nearest_clear_point(phi, surface, crown.vertices[j], j, inward[j], directions, options).distance;
          out[idx] = std::min(out[idx], along_rays);
        }
      },
      few_at_a_time);
  return out;
}

ForcedTooThick forced_too_thick(const TriMesh& crown, const MeshTopology& topology, const RegionLabels& labels,
                                const ThicknessRanges& ranges, const ThicknessField& field,
                                std::span<const Vec3> inward, const ThicknessBoundOptions& options) {
  const int nv = crown.num_vertices();
  if (static_cast<int>(field.value.size()) != nv || static_cast<int>(labels.region.size()) != nv)
    throw InputError("forced too thick: the thickness field and labels need one entry per crown vertex");
  ranges.validate();
  auto banded = [&](int v) { return !labels.in_margin_band.empty() && labels.in_margin_band[v]; };
  std::vector<double> lower(static_cast<size_t>(nv), std::numeric_limits<double>::quiet_NaN());
  std::vector<int> thick;
  for (int v = 0; v < nv; ++v) {
    if (banded(v)) continue;
    const ThicknessRange& r = ranges.of(labels.region[v]);
    lower[v] = r.lo;  // a transition-band vertex keeps its minimum but is judged apart
    const bool judged = labels.in_transition_band.empty() || !labels.in_transition_band[v];
    if (judged && std::isfinite(field.value[v]) && field.value[v] > r.hi) thick.push_back(v);
  }
  ForcedTooThick result;
  const std::vector<double> least = least_possible_thickness(crown, topology, lower, inward, thick, options);
  for (size_t k = 0; k < thick.size(); ++k) {
    const int v = thick[k];
    const bool occlusal = labels.region[v] == Region::Occlusal;
    (occlusal ? result.occlusal_checked : result.axial_checked)++;
    if (least[k] > ranges.of(labels.region[v]).hi + 0.005) (occlusal ? result.occlusal : result.axial)++;
  }
  return result;
}

json::Value forced_to_json(const ForcedTooThick& f) {
  json::Value v = json::Value::object();
  v["axial"] = f.axial;
  v["occlusal"] = f.occlusal;
  v["axial_checked"] = f.axial_checked;
  v["occlusal_checked"] = f.occlusal_checked;
  v["meaning"] =
      "too-thick vertices that no abutment meeting the minima could put in range (the nearest point clear of "
      "every minimum ball is farther than the maximum; with path_of_insertion, the nearest point whose "
      "downward cone along the path meets no minimum ball)";
  return v;
}

}  // namespace crownlink
