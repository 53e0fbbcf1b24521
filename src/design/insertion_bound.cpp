// How thin an abutment the crown can be seated on can make the crown. See insertion_bound.h.
#include <crownlink/core/exceptions.h>
#include <crownlink/core/parallel.h>
#include <crownlink/design/insertion_bound.h>
#include <crownlink/geometry/closest_point.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <numbers>
#include <string>

namespace crownlink {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kBelowFloor = 1e-9;  // mm: a point this far below the floor sees no ball

/// The shadow floor of one ball (centre m, radius r) at horizontal distance rho from m: the least depth
/// a = h − m_h of a cone apex p (half-angle tau around −axis) whose cone meets the ball, or +inf.
/// In the half-plane (rho, a) the cone is the ray from p at angle tau from the axis: the ball meets it
/// once its centre is within r of that ray, at the apex (rho < r cos tau: a = −sqrt(r² − rho²)) or on
/// its side (a = (rho cos tau − r) / sin tau); the two agree at rho = r cos tau.
double floor_depth(double rho, double r, double sin_tau, double cos_tau) {
  if (rho < r * cos_tau) return -std::sqrt(std::max(0.0, r * r - rho * rho));
  if (sin_tau == 0.0) return rho <= r ? 0.0 : kInf;  // rho == r: the ray grazes the ball
  return (rho * cos_tau - r) / sin_tau;
}

}  // namespace

std::vector<double> least_insertable_thickness(const TriMesh& crown, const MeshTopology& topology,
                                               std::span<const double> lower, const Vec3& axis,
                                               std::span<const int> vertices, const InsertionBoundOptions& options) {
  const std::string what = "least insertable thickness: ";
  const int nv = crown.num_vertices();
  if (static_cast<int>(lower.size()) != nv)
    throw InputError(what + std::to_string(lower.size()) + " lower bounds for " + std::to_string(nv) + " vertices");
  for (const int j : vertices)
    if (j < 0 || j >= nv) throw InputError(what + "vertex " + std::to_string(j) + " does not exist");
  if (!axis.allFinite() || axis.norm() == 0.0)
    throw InputError(what + "the path of insertion must be a finite, non-zero direction");
  if (!(options.taper_deg >= 0.0 && options.taper_deg < 30.0))
    throw InputError(what + "taper_deg must be in [0, 30), got " + std::to_string(options.taper_deg));
  if (!(options.grid_step >= 0.005 && options.grid_step <= 1.0))
    throw InputError(what + "grid_step must be in [0.005, 1] mm, got " + std::to_string(options.grid_step));
  if (!(options.search_radius > 0.0 && options.search_radius <= 50.0))
    throw InputError(what + "search_radius must be in (0, 50] mm, got " + std::to_string(options.search_radius));

  std::vector<double> out(vertices.size(), kInf);
  if (vertices.empty() || nv == 0) return out;
  const Vec3 a = axis.normalized();
  const Vec3 e1 = a.unitOrthogonal(), e2 = a.cross(e1);
  const double tau = options.taper_deg * std::numbers::pi / 180.0;
  const double sin_tau = std::sin(tau), cos_tau = std::cos(tau);

  // The crown in the axis's frame: across it (x, y), along it (h).
  std::vector<double> x(nv), y(nv), h(nv);
  double x0 = kInf, y0 = kInf, x1 = -kInf, y1 = -kInf, h_top = -kInf;
  for (int v = 0; v < nv; ++v) {
    const Vec3& p = crown.vertices[v];
    x[v] = p.dot(e1);
    y[v] = p.dot(e2);
    h[v] = p.dot(a);
    x0 = std::min(x0, x[v]);
    x1 = std::max(x1, x[v]);
    y0 = std::min(y0, y[v]);
    y1 = std::max(y1, y[v]);
    h_top = std::max(h_top, h[v]);
  }
  // The abutment lies inside the crown, so columns beyond the crown's extent across the axis never hold
  // an answer: the grid covers that extent.
  const double step = options.grid_step;
  const int nx = static_cast<int>((x1 - x0) / step) + 2;
  const int ny = static_cast<int>((y1 - y0) / step) + 2;
  auto centre_x = [&](int i) { return x0 + i * step; };
  auto centre_y = [&](int j) { return y0 + j * step; };

  // The shadow floor: per column, the least height whose downward cone meets a ball. A ball reaches
  // the columns whose floor under it lies below the crown's top (higher floors change no answer).
  std::vector<double> floor(static_cast<size_t>(nx) * ny, kInf);
  // In bands of rows on both cores: each band takes every ball's part in its rows (a minimum, so the
  // order does not matter).
  constexpr int kBandRows = 8;
  parallel_for((ny + kBandRows - 1) / kBandRows,
               [&](int band) {
                 const int band_begin = band * kBandRows, band_end = std::min(ny, band_begin + kBandRows);
                 for (int k = 0; k < nv; ++k) {
                   if (!std::isfinite(lower[k])) continue;
                   const double r = std::max(0.0, lower[k]);
                   const double reach =
                       sin_tau == 0.0 ? r
                                      : (r + std::max(0.0, h_top - h[k]) * sin_tau) / cos_tau;  // floor_depth at h_top
                   const int j0 = std::max(band_begin, static_cast<int>(std::floor((y[k] - reach - y0) / step)));
                   const int j1 = std::min(band_end - 1, static_cast<int>(std::ceil((y[k] + reach - y0) / step)));
                   if (j0 > j1) continue;
                   const int i0 = std::max(0, static_cast<int>(std::floor((x[k] - reach - x0) / step)));
                   const int i1 = std::min(nx - 1, static_cast<int>(std::ceil((x[k] + reach - x0) / step)));
                   for (int j = j0; j <= j1; ++j)
                     for (int i = i0; i <= i1; ++i) {
                       const double dx = centre_x(i) - x[k], dy = centre_y(j) - y[k];
                       const double rho2 = dx * dx + dy * dy;
                       if (rho2 > reach * reach) continue;
                       const double depth = floor_depth(std::sqrt(rho2), r, sin_tau, cos_tau);
                       double& f = floor[static_cast<size_t>(j) * nx + i];
                       f = std::min(f, h[k] + depth);
                     }
                 }
               },
               1);

  // Column offsets nearest first, so that a search can stop once the nearest column left is farther
  // across the axis than its answer.
  struct Offset {
    int di, dj;
    double length;  // mm
  };
  std::vector<Offset> offsets;
  const int reach_cells = static_cast<int>(std::ceil(options.search_radius / step)) + 1;
  for (int dj = -reach_cells; dj <= reach_cells; ++dj)
    for (int di = -reach_cells; di <= reach_cells; ++di) {
      const double length = std::hypot(di, dj) * step;
      if (length <= options.search_radius + step) offsets.push_back({di, dj, length});
    }
  std::sort(offsets.begin(), offsets.end(), [](const Offset& p, const Offset& q) { return p.length < q.length; });
  const double half_diagonal = step * std::numbers::sqrt2 / 2.0;

  const SurfaceDistance surface(crown.vertices, crown.faces, topology);
  // Per vertex, best first: the columns' points wait in a heap by their distance d from c until no
  // column left can hold a nearer one (its offset less half a cell's diagonal is a lower bound on its
  // d), then the nearest is tested, so that only points nearer than the answer cost a side test. The
  // answer is the least d of the points inside, as a search of every column would find it.
  struct Candidate {
    double d;  // mm from c
    int i, j;
    bool operator>(const Candidate& o) const { return d > o.d; }
  };
  const auto later = std::greater<Candidate>();
  // `guess` (mm) only prunes: points farther than it wait for nothing; when no point within it is
  // inside, the caller searches again without it, so the answer does not depend on it.
  auto search = [&](int idx, double guess, std::vector<Candidate>& heap) {
    const int c = vertices[idx];
    const int ci = static_cast<int>(std::lround((x[c] - x0) / step));
    const int cj = static_cast<int>(std::lround((y[c] - y0) / step));
    heap.clear();
    double best = kInf;
    // Tests the waiting points nearer than `bound`, nearest first, until one is inside.
    auto test_until = [&](double bound) {
      while (!heap.empty() && heap.front().d <= bound) {
        const Candidate q = heap.front();
        std::pop_heap(heap.begin(), heap.end(), later);
        heap.pop_back();
        const double level = std::min(h[c], floor[static_cast<size_t>(q.j) * nx + q.i] - kBelowFloor);
        const Vec3 p = centre_x(q.i) * e1 + centre_y(q.j) * e2 + level * a;
        if (surface.signed_distance_from_hint(p, c) < 0.0) {
          best = q.d;
          return true;
        }
      }
      return false;
    };
    bool found = false;
    for (const Offset& o : offsets) {
      if (o.length - half_diagonal > std::min(guess, options.search_radius)) break;
      if (test_until(o.length - half_diagonal)) {
        found = true;
        break;
      }
      const int i = ci + o.di, j = cj + o.dj;
      if (i < 0 || j < 0 || i >= nx || j >= ny) continue;
      const double dx = centre_x(i) - x[c], dy = centre_y(j) - y[c];
      const double rho2 = dx * dx + dy * dy;
      if (rho2 > options.search_radius * options.search_radius) continue;
      const double level = std::min(h[c], floor[static_cast<size_t>(j) * nx + i] - kBelowFloor);
      const double dh = h[c] - level;
      const double d = std::sqrt(rho2 + dh * dh);
      if (d > guess) continue;
      heap.push_back({d, i, j});
      std::push_heap(heap.begin(), heap.end(), later);
    }
    if (!found) test_until(kInf);
    return best;
  };
  // Vertices near each other in turn, for good guesses: ordered along a Morton curve of 0.5 mm cells.
  std::vector<int> order(vertices.size());
  {
    std::vector<std::uint64_t> key(vertices.size());
    for (size_t idx = 0; idx < vertices.size(); ++idx) {
      const Vec3& p = crown.vertices[vertices[idx]];
      auto cell = [](double t) { return static_cast<std::uint64_t>(std::clamp(t / 0.5 + 1024.0, 0.0, 2047.0)); };
      std::uint64_t k = 0;
      const std::uint64_t cx = cell(p.x()), cy = cell(p.y()), cz = cell(p.z());
      for (int b = 0; b < 11; ++b)
        k |= ((cx >> b) & 1u) << (3 * b) | ((cy >> b) & 1u) << (3 * b + 1) | ((cz >> b) & 1u) << (3 * b + 2);
      key[idx] = k;
      order[idx] = static_cast<int>(idx);
    }
    std::stable_sort(order.begin(), order.end(),
                     [&](int p, int q) { return key[static_cast<size_t>(p)] < key[static_cast<size_t>(q)]; });
  }
  parallel_chunks(static_cast<int>(vertices.size()),
                  [&](int begin, int end) {
                    std::vector<Candidate> heap;
                    // The previous vertex's answer plus the distance between the two (and two cells) is
                    // above this one's on every vertex of the six crowns we have: the answers change
                    // little faster than the distance. Where it is not, the search goes again unpruned.
                    double previous = kInf;
                    int previous_vertex = -1;
                    for (int k = begin; k < end; ++k) {
                      const int idx = order[static_cast<size_t>(k)];
                      const int c = vertices[idx];
                      double guess = kInf;
                      if (std::isfinite(previous))
                        guess = previous + (crown.vertices[c] - crown.vertices[previous_vertex]).norm() + 2 * step;
                      double best = search(idx, guess, heap);
                      if (!std::isfinite(best) && std::isfinite(guess)) best = search(idx, kInf, heap);
                      out[static_cast<size_t>(idx)] = best;
                      previous = best;
                      previous_vertex = c;
                    }
                  },
                  {.chunk = 64, .min_per_thread = 64});
  return out;
}

}  // namespace crownlink
