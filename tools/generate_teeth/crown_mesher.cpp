#include "crown_mesher.h"

#include <crownlink/core/exceptions.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <thread>
#include <unordered_map>
#include <vector>

namespace crownlink::toothgen {

namespace {
constexpr double kTwoPi = 2.0 * std::numbers::pi;

/// Runs body(i) for i in [0, n) on two threads (the machine budget). Every i writes only its own
/// outputs, so the result does not depend on the scheduling.
template <class Body>
void parallel_for(int n, const Body& body) {
  constexpr int kThreads = 2;
  std::vector<std::thread> threads;
  for (int t = 1; t < kThreads; ++t)
    threads.emplace_back([&, t] {
      for (int i = t; i < n; i += kThreads) body(i);
    });
  for (int i = 0; i < n; i += kThreads) body(i);
  for (std::thread& th : threads) th.join();
}
}  // namespace

// ---- CrownSurface -------------------------------------------------------------------------------------

Vec3 CrownSurface::direction(double psi, double theta) {
  return {std::sin(psi) * std::cos(theta), std::sin(psi) * std::sin(theta), std::cos(psi)};
}

double CrownSurface::ray_root(const Vec3& origin, const Vec3& dir, double guess) const {
  auto g = [&](double r) { return shape_.field(origin + r * dir); };
  double lo = std::max(0.0, guess - 0.15), hi = guess + 0.15;
  double flo = g(lo), fhi = g(hi);
  for (double step = 0.3; flo > 0.0; step *= 2.0) {
    if (lo == 0.0) throw SolveError("tooth generator: the ray origin lies outside the crown");
    hi = lo;
    fhi = flo;
    lo = std::max(0.0, lo - step);
    flo = g(lo);
  }
  for (double step = 0.3; fhi < 0.0; step *= 2.0) {
    if (hi > 100.0) throw SolveError("tooth generator: a ray from the star centre never leaves the crown");
    lo = hi;
    flo = fhi;
    hi += step;
    fhi = g(hi);
  }
  // Illinois variant of regula falsi: superlinear and always bracketed.
  int side = 0;
  double best = 0.5 * (lo + hi);
  for (int it = 0; it < 100 && hi - lo > 1e-12; ++it) {
    best = (lo * fhi - hi * flo) / (fhi - flo);
    const double fr = g(best);
    if (std::abs(fr) < 1e-13) break;
    if (fr > 0.0) {
      hi = best;
      fhi = fr;
      if (side == 1) flo *= 0.5;
      side = 1;
    } else {
      lo = best;
      flo = fr;
      if (side == -1) fhi *= 0.5;
      side = -1;
    }
  }
  return best;
}

Vec3 CrownSurface::on_ray(const Vec3& dir, double guess) const {
  return centre_ + ray_root(centre_, dir, guess) * dir;
}

Vec3 CrownSurface::project(const Vec3& p) const {
  const Vec3 d = p - centre_;
  const double r = d.norm();
  return on_ray(d / r, r);
}

Vec3 CrownSurface::gradient(const Vec3& p) const {
  constexpr double h = 1e-5;
  Vec3 g;
  for (int a = 0; a < 3; ++a) {
    Vec3 q = p, r = p;
    q[a] += h;
    r[a] -= h;
    g[a] = (shape_.field(q) - shape_.field(r)) / (2.0 * h);
  }
  return g;
}

Vec3 CrownSurface::project_along_gradient(const Vec3& p) const {
  Vec3 x = p;
  for (int it = 0; it < 8; ++it) {
    const double f = shape_.field(x);
    if (std::abs(f) < 1e-11) break;
    const Vec3 g = gradient(x);
    x -= f * g / g.squaredNorm();
  }
  return x;
}

Vec3 CrownSurface::margin_point(double theta) const {
  const Vec3 origin(0.0, 0.0, shape_.margin_height(theta));
  const Vec3 dir(std::cos(theta), std::sin(theta), 0.0);
  return origin + ray_root(origin, dir, 4.0) * dir;
}

double CrownSurface::margin_polar_angle(double theta) const {
  const Vec3 d = margin_point(theta) - centre_;
  return std::atan2(std::hypot(d.x(), d.y()), d.z());
}

// ---- the ring mesh --------------------------------------------------------------------------------------

namespace {

/// Surface samples on a (theta, t) grid: t = normalised arc length along each meridian from the pole
/// (t = 0) to the margin (t = 1).
struct MeridianTable {
  int n_theta = 0, n_t = 0;
  std::vector<double> psi;     ///< [i * n_t + k]
  std::vector<Vec3> points;    ///< surface points at (theta_i, t_k)
  std::vector<double> length;  ///< meridian arc length per theta_i

  [[nodiscard]] double theta(int i) const { return kTwoPi * i / n_theta; }
  /// Polar angle at (theta, t), bilinear in the table.
  [[nodiscard]] double psi_at(double th, double t) const {
    double u = th / kTwoPi * n_theta;
    u -= std::floor(u / n_theta) * n_theta;
    const int i0 = static_cast<int>(u) % n_theta, i1 = (i0 + 1) % n_theta;
    const double fu = u - std::floor(u);
    const double v = std::clamp(t, 0.0, 1.0) * (n_t - 1);
    const int k0 = std::min(static_cast<int>(v), n_t - 2);
    const double fv = v - k0;
    auto at = [&](int i, int k) { return psi[i * n_t + k]; };
    return (1 - fu) * ((1 - fv) * at(i0, k0) + fv * at(i0, k0 + 1)) +
           fu * ((1 - fv) * at(i1, k0) + fv * at(i1, k0 + 1));
  }
};

MeridianTable build_meridians(const CrownSurface& surface, int n_theta, int n_t) {
  constexpr int kFine = 400;  // samples per meridian before resampling by arc length
  MeridianTable table;
  table.n_theta = n_theta;
  table.n_t = n_t;
  table.psi.resize(static_cast<size_t>(n_theta) * n_t);
  table.points.resize(table.psi.size());
  table.length.resize(n_theta);
  parallel_for(n_theta, [&](int i) {
    std::vector<double> fine_psi(kFine + 1), arc(kFine + 1);
    std::vector<Vec3> fine(kFine + 1);
    const double th = table.theta(i);
    const double psi_max = surface.margin_polar_angle(th);
    double guess = 4.0;
    for (int j = 0; j <= kFine; ++j) {
      fine_psi[j] = psi_max * j / kFine;
      fine[j] = j == kFine ? surface.margin_point(th) : surface.on_ray(CrownSurface::direction(fine_psi[j], th), guess);
      guess = (fine[j] - surface.centre()).norm();
      arc[j] = j == 0 ? 0.0 : arc[j - 1] + (fine[j] - fine[j - 1]).norm();
    }
    table.length[i] = arc[kFine];
    int j = 0;
    for (int k = 0; k < n_t; ++k) {
      const double s = arc[kFine] * k / (n_t - 1);
      while (j + 1 < kFine && arc[j + 1] < s) ++j;
      const double f = std::clamp((s - arc[j]) / (arc[j + 1] - arc[j]), 0.0, 1.0);
      table.psi[i * n_t + k] = fine_psi[j] + f * (fine_psi[j + 1] - fine_psi[j]);
      table.points[i * n_t + k] = fine[j] + f * (fine[j + 1] - fine[j]);
    }
  });
  return table;
}

/// Circumference of the ring at normalised arc t, from the table points.
double ring_circumference(const MeridianTable& table, double t) {
  const double v = std::clamp(t, 0.0, 1.0) * (table.n_t - 1);
  const int k0 = std::min(static_cast<int>(v), table.n_t - 2);
  const double f = v - k0;
  auto point = [&](int i) {
    return ((1 - f) * table.points[i * table.n_t + k0] + f * table.points[i * table.n_t + k0 + 1]).eval();
  };
  double sum = 0.0;
  for (int i = 0; i < table.n_theta; ++i) sum += (point((i + 1) % table.n_theta) - point(i)).norm();
  return sum;
}

struct RingLayout {
  int rings = 0;            ///< rings 1..rings (ring 0 is the pole vertex)
  std::vector<int> counts;  ///< vertices per ring, index 0 = pole (1)
  int total = 0;
};

RingLayout layout_rings(const MeridianTable& table, double edge) {
  double mean_length = 0.0;
  for (double l : table.length) mean_length += l;
  mean_length /= table.n_theta;
  RingLayout layout;
  // Equilateral triangles between rings: ring spacing = edge * sqrt(3) / 2.
  layout.rings = std::max(2, static_cast<int>(std::lround(mean_length / (edge * std::sqrt(3.0) / 2.0))));
  layout.counts.push_back(1);
  layout.total = 1;
  for (int k = 1; k <= layout.rings; ++k) {
    const double c = ring_circumference(table, static_cast<double>(k) / layout.rings);
    const int n = std::max(6, static_cast<int>(std::lround(c / edge)));
    layout.counts.push_back(n);
    layout.total += n;
  }
  return layout;
}

/// Vertex positions of one ring: n points evenly spaced in arc length, starting half a step in on odd
/// rings so adjacent rings interleave. Also returns each vertex's azimuth (unwrapped, increasing).
void place_ring(const CrownSurface& surface, const MeridianTable& table, double t, bool margin, int n, double offset,
                std::vector<Vec3>& points, std::vector<double>& azimuths) {
  constexpr int kSamples = 2048;
  std::vector<Vec3> sample(kSamples + 1);
  std::vector<double> arc(kSamples + 1), th(kSamples + 1);
  for (int j = 0; j <= kSamples; ++j) {
    th[j] = kTwoPi * j / kSamples;
    if (j == kSamples) {
      sample[j] = sample[0];
    } else if (margin) {
      sample[j] = surface.margin_point(th[j]);
    } else {
      sample[j] = surface.on_ray(CrownSurface::direction(table.psi_at(th[j], t), th[j]), 4.0);
    }
    arc[j] = j == 0 ? 0.0 : arc[j - 1] + (sample[j] - sample[j - 1]).norm();
  }
  points.clear();
  azimuths.clear();
  int j = 0;
  for (int v = 0; v < n; ++v) {
    const double s = arc[kSamples] * (v + offset) / n;
    while (j + 1 < kSamples && arc[j + 1] < s) ++j;
    const double f = std::clamp((s - arc[j]) / (arc[j + 1] - arc[j]), 0.0, 1.0);
    const double a = th[j] + f * (th[j + 1] - th[j]);
    azimuths.push_back(a);
    const Vec3 guess = sample[j] + f * (sample[j + 1] - sample[j]);
    points.push_back(margin ? surface.margin_point(a) : surface.project(guess));
  }
}

/// Stitches inner ring A to outer ring B (both counter-clockwise seen from +Z) by the merge walk: each
/// step advances the ring whose next vertex comes first in azimuth.
void stitch_rings(const std::vector<int>& a_ids, const std::vector<double>& a_az, const std::vector<int>& b_ids,
                  const std::vector<double>& b_az, std::vector<Triangle>& faces) {
  const int n = static_cast<int>(a_ids.size()), m = static_cast<int>(b_ids.size());
  if (n == 0 || m == 0) return;  // nothing to stitch
  auto az = [](const std::vector<double>& v, int i) {
    const int n_ = static_cast<int>(v.size());
    const int turns = i / n_;  // whole turns past the first
    return v[i % n_] + kTwoPi * turns;
  };
  int i = 0, j = 0;
  while (i < n || j < m) {
    const bool advance_a = j == m || (i < n && az(a_az, i + 1) < az(b_az, j + 1));
    if (advance_a) {
      faces.push_back({a_ids[i % n], b_ids[j % m], a_ids[(i + 1) % n]});
      ++i;
    } else {
      faces.push_back({a_ids[i % n], b_ids[j % m], b_ids[(j + 1) % m]});
      ++j;
    }
  }
}

std::uint64_t edge_key(int a, int b) {
  return (static_cast<std::uint64_t>(std::min(a, b)) << 32) | static_cast<std::uint32_t>(std::max(a, b));
}

double corner_angle(const Vec3& apex, const Vec3& p, const Vec3& q) {
  const Vec3 u = p - apex, v = q - apex;
  return std::atan2(u.cross(v).norm(), u.dot(v));
}

/// One pass of Delaunay flips over all interior edges; returns the number of flips.
int delaunay_flip_pass(const std::vector<Vec3>& x, std::vector<Triangle>& faces) {
  struct EdgeFaces {
    int f0 = -1, f1 = -1;
  };
  std::unordered_map<std::uint64_t, EdgeFaces> edges;
  edges.reserve(faces.size() * 2);
  std::vector<std::uint64_t> order;
  for (int f = 0; f < static_cast<int>(faces.size()); ++f)
    for (int c = 0; c < 3; ++c) {
      const std::uint64_t k = edge_key(faces[f][c], faces[f][(c + 1) % 3]);
      auto [it, inserted] = edges.try_emplace(k);
      if (inserted) {
        it->second.f0 = f;
        order.push_back(k);
      } else {
        it->second.f1 = f;
      }
    }
  std::vector<char> touched(faces.size(), 0);
  int flips = 0;
  for (std::uint64_t k : order) {
    const EdgeFaces& ef = edges[k];
    if (ef.f1 < 0 || touched[ef.f0] || touched[ef.f1]) continue;
    const int a = static_cast<int>(k >> 32), b = static_cast<int>(k & 0xffffffffu);
    // Orient so that face f0 holds the directed edge a -> b.
    auto opposite = [&](int f, int u, int v) {
      for (int c = 0; c < 3; ++c)
        if (faces[f][c] == u && faces[f][(c + 1) % 3] == v) return faces[f][(c + 2) % 3];
      return -1;
    };
    int u = a, v = b, f_uv = ef.f0, f_vu = ef.f1;
    int c = opposite(f_uv, u, v);
    if (c < 0) {
      std::swap(u, v);
      c = opposite(f_uv, u, v);
    }
    const int d = opposite(f_vu, v, u);
    if (c < 0 || d < 0 || c == d) continue;
    if (corner_angle(x[c], x[u], x[v]) + corner_angle(x[d], x[v], x[u]) <= std::numbers::pi + 1e-9) continue;
    if (edges.count(edge_key(c, d))) continue;  // the flipped edge exists: flipping would be non-manifold
    const Triangle t0{c, u, d}, t1{d, v, c};
    const Vec3 n_old = (x[v] - x[u]).cross(x[c] - x[u]) + (x[u] - x[v]).cross(x[d] - x[v]);
    const Vec3 n0 = (x[t0[1]] - x[t0[0]]).cross(x[t0[2]] - x[t0[0]]);
    const Vec3 n1 = (x[t1[1]] - x[t1[0]]).cross(x[t1[2]] - x[t1[0]]);
    if (n0.dot(n_old) <= 0.0 || n1.dot(n_old) <= 0.0) continue;  // would fold over
    faces[f_uv] = t0;
    faces[f_vu] = t1;
    touched[f_uv] = touched[f_vu] = 1;
    edges[edge_key(c, d)] = EdgeFaces{f_uv, f_vu};  // later flips in this pass must see the new edge
    ++flips;
  }
  return flips;
}

/// Tangential relaxation: every interior vertex moves toward the centroid of its neighbours within its
/// tangent plane and is projected back onto the surface; margin vertices stay on the margin.
void relax(const CrownSurface& surface, std::vector<Vec3>& x, const std::vector<Triangle>& faces,
           const std::vector<char>& on_margin, int sweeps, double step) {
  const int nv = static_cast<int>(x.size());
  std::vector<std::vector<int>> nbrs(nv);
  for (const Triangle& f : faces)
    for (int c = 0; c < 3; ++c) {
      nbrs[f[c]].push_back(f[(c + 1) % 3]);
      nbrs[f[c]].push_back(f[(c + 2) % 3]);
    }
  for (auto& list : nbrs) {
    std::sort(list.begin(), list.end());
    list.erase(std::unique(list.begin(), list.end()), list.end());
  }
  std::vector<Vec3> normal(nv), next(nv);
  for (int sweep = 0; sweep < sweeps; ++sweep) {
    std::fill(normal.begin(), normal.end(), Vec3::Zero());
    for (const Triangle& f : faces) {
      const Vec3 n = (x[f[1]] - x[f[0]]).cross(x[f[2]] - x[f[0]]);
      for (int c : f) normal[c] += n;
    }
    parallel_for(nv, [&](int v) {
      if (on_margin[v]) {
        next[v] = x[v];
        return;
      }
      Vec3 centroid = Vec3::Zero();
      for (int w : nbrs[v]) centroid += x[w];
      centroid /= static_cast<double>(nbrs[v].size());
      const Vec3 n = normal[v].normalized();
      Vec3 move = centroid - x[v];
      move -= move.dot(n) * n;
      next[v] = surface.project_along_gradient(x[v] + step * move);
    });
    x.swap(next);
  }
}

}  // namespace

bool is_folded(const CrownSurface& surface, const Vec3& a, const Vec3& b, const Vec3& c) {
  // The surface normals at the corners (the corners lie on the surface); a face bridging a narrow
  // fissure has corners on both walls but still agrees with their mean, a folded face does not.
  const Vec3 mean_normal =
      surface.gradient(a).normalized() + surface.gradient(b).normalized() + surface.gradient(c).normalized();
  return (b - a).cross(c - a).dot(mean_normal) <= 0.0;
}

namespace {

/// Faces folded against the surface's outward normal (left in steep fissures).
std::vector<int> folded_faces(const CrownSurface& surface, const std::vector<Vec3>& x,
                              const std::vector<Triangle>& faces) {
  std::vector<char> bad(faces.size(), 0);
  parallel_for(static_cast<int>(faces.size()),
               [&](int f) { bad[f] = is_folded(surface, x[faces[f][0]], x[faces[f][1]], x[faces[f][2]]) ? 1 : 0; });
  std::vector<int> out;
  for (int f = 0; f < static_cast<int>(faces.size()); ++f)
    if (bad[f]) out.push_back(f);
  return out;
}

/// Unfolds what the relaxation left folded: the vertices around each folded face (two rings) are
/// relaxed again with the field gradient as their normal (the mesh normal is meaningless in a fold).
int unfold(const CrownSurface& surface, std::vector<Vec3>& x, std::vector<Triangle>& faces,
           const std::vector<char>& on_margin) {
  const int nv = static_cast<int>(x.size());
  std::vector<std::vector<int>> nbrs(nv);
  for (const Triangle& f : faces)
    for (int c = 0; c < 3; ++c) {
      nbrs[f[c]].push_back(f[(c + 1) % 3]);
      nbrs[f[c]].push_back(f[(c + 2) % 3]);
    }
  int iterations = 0;
  for (; iterations < 40; ++iterations) {
    const std::vector<int> bad = folded_faces(surface, x, faces);
    if (bad.empty()) break;
    std::vector<char> active(nv, 0);
    for (int f : bad)
      for (int c : faces[f]) active[c] = 1;
    for (int ring = 0; ring < 2; ++ring) {
      std::vector<char> grown = active;
      for (int v = 0; v < nv; ++v)
        if (active[v])
          for (int w : nbrs[v]) grown[w] = 1;
      active.swap(grown);
    }
    std::vector<int> ids;
    for (int v = 0; v < nv; ++v)
      if (active[v] && !on_margin[v]) ids.push_back(v);
    for (int sweep = 0; sweep < 4; ++sweep) {
      std::vector<Vec3> next(ids.size());
      parallel_for(static_cast<int>(ids.size()), [&](int i) {
        const int v = ids[i];
        Vec3 centroid = Vec3::Zero();
        for (int w : nbrs[v]) centroid += x[w];
        centroid /= static_cast<double>(nbrs[v].size());
        const Vec3 n = surface.gradient(x[v]).normalized();
        Vec3 move = centroid - x[v];
        move -= move.dot(n) * n;
        next[i] = surface.project_along_gradient(x[v] + 0.8 * move);
      });
      for (size_t i = 0; i < ids.size(); ++i) x[ids[i]] = next[i];
    }
    delaunay_flip_pass(x, faces);
  }
  return iterations;
}

}  // namespace

TriMesh mesh_crown(const ToothShape& shape, const MesherOptions& options, MesherReport* report) {
  const CrownSurface surface(shape);
  const MeridianTable table = build_meridians(surface, 240, 256);

  // Choose the edge length so the vertex count lands near the target (count ~ 1 / edge^2).
  double area_estimate = 0.0;
  for (int k = 0; k + 1 < table.n_t; ++k) {
    const double t = (k + 0.5) / (table.n_t - 1);
    double mean_length = 0.0;
    for (double l : table.length) mean_length += l;
    area_estimate += ring_circumference(table, t) * mean_length / table.n_theta / (table.n_t - 1);
  }
  double edge = std::sqrt(2.0 * area_estimate / (std::sqrt(3.0) * options.target_vertices));
  RingLayout layout = layout_rings(table, edge);
  for (int it = 0; it < 8 && std::abs(layout.total - options.target_vertices) > options.target_vertices / 200; ++it) {
    edge *= std::sqrt(static_cast<double>(layout.total) / options.target_vertices);
    layout = layout_rings(table, edge);
  }

  TriMesh mesh;
  std::vector<char> on_margin;
  mesh.vertices.push_back(surface.on_ray(Vec3::UnitZ(), 4.0));
  on_margin.push_back(0);
  std::vector<int> prev_ids{0};
  std::vector<double> prev_az{0.0};
  std::vector<Vec3> points;
  std::vector<double> az;
  for (int k = 1; k <= layout.rings; ++k) {
    const bool margin = k == layout.rings;
    place_ring(surface, table, static_cast<double>(k) / layout.rings, margin, layout.counts[k], (k % 2) * 0.5, points,
               az);
    std::vector<int> ids;
    for (const Vec3& p : points) {
      ids.push_back(mesh.num_vertices());
      mesh.vertices.push_back(p);
      on_margin.push_back(margin ? 1 : 0);
    }
    if (k == 1) {
      const int n = static_cast<int>(ids.size());
      for (int j = 0; j < n; ++j) mesh.faces.push_back({0, ids[j], ids[(j + 1) % n]});
    } else {
      stitch_rings(prev_ids, prev_az, ids, az, mesh.faces);
    }
    prev_ids = std::move(ids);
    prev_az = az;
  }

  int flips = 0;
  for (int round = 0; round < options.relax_rounds; ++round) {
    for (int pass = 0; pass < 10; ++pass) {
      const int f = delaunay_flip_pass(mesh.vertices, mesh.faces);
      flips += f;
      if (f == 0) break;
    }
    relax(surface, mesh.vertices, mesh.faces, on_margin, options.sweeps_per_round, options.relax_step);
  }
  const int unfold_iterations = unfold(surface, mesh.vertices, mesh.faces, on_margin);
  if (report) {
    report->target_edge = edge;
    report->rings = layout.rings;
    report->flips = flips;
    report->unfold_iterations = unfold_iterations;
  }
  return mesh;
}

}  // namespace crownlink::toothgen
