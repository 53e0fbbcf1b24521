// Umbrella smoothing (Eq. 3.3) and Taubin λ|μ: planarity, shrinkage, fixed and active vertices.
#include <crownlink/core/exceptions.h>
#include <crownlink/geometry/smoothing.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "test_helpers.h"

namespace crownlink {
namespace {

double mean_radius(const std::vector<Vec3>& p) {
  double s = 0.0;
  for (const Vec3& v : p) s += v.norm();
  return s / static_cast<double>(p.size());
}

TEST(Smoothing, PlaneGridStaysPlanarAndInteriorRelaxes) {
  TriMesh g = test::grid(10.0, 12);
  const MeshTopology topo(g);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-0.2, 0.2);
  std::vector<char> fixed(g.vertices.size(), 0);
  for (int v = 0; v < g.num_vertices(); ++v) {
    if (topo.is_boundary_vertex(v))
      fixed[v] = 1;
    else
      g.vertices[v] += Vec3(u(rng), u(rng), 0.0);  // in-plane noise
  }
  for (auto method : {SmoothOptions::Method::Uniform, SmoothOptions::Method::Taubin}) {
    std::vector<Vec3> p = g.vertices;
    SmoothOptions o;
    o.method = method;
    o.iterations = 20;
    smooth(p, topo, o, fixed);
    for (const Vec3& v : p) EXPECT_EQ(v.z(), 0.0);
  }
  // Uniform with the boundary fixed converges toward the regular grid (the discrete harmonic map).
  std::vector<Vec3> p = g.vertices;
  SmoothOptions o;
  o.iterations = 400;
  smooth(p, topo, o, fixed);
  const TriMesh reg = test::grid(10.0, 12);
  double worst = 0.0;
  for (int v = 0; v < g.num_vertices(); ++v) worst = std::max(worst, (p[v] - reg.vertices[v]).norm());
  EXPECT_LT(worst, 1e-3);
}

TEST(Smoothing, SphereShrinksUnderUniformMuchLessUnderTaubin) {
  const TriMesh s = test::icosphere(5.0, 3);
  const MeshTopology topo(s);
  std::vector<Vec3> uni = s.vertices, tau = s.vertices;
  SmoothOptions o;
  o.iterations = 10;
  smooth(uni, topo, o);
  o.method = SmoothOptions::Method::Taubin;
  smooth(tau, topo, o);
  const double shrink_uniform = 5.0 - mean_radius(uni);
  const double shrink_taubin = std::abs(5.0 - mean_radius(tau));
  EXPECT_GT(shrink_uniform, 0.25);                 // measured 0.54 mm (11 % of the radius) in 10 passes
  EXPECT_LT(shrink_taubin, 0.1 * shrink_uniform);  // measured 0.015 mm (slight growth): 36x less
  // Uniform smoothing of a sphere keeps it a sphere (about the centre), only smaller.
  const double r = mean_radius(uni);
  for (const Vec3& v : uni) EXPECT_NEAR(v.norm(), r, 0.02 * r);
}

TEST(Smoothing, FixedVerticesNeverMove) {
  const TriMesh h = test::hemisphere(4.0, 10, 24);
  const MeshTopology topo(h);
  std::vector<char> fixed(h.vertices.size(), 0);
  for (int v : topo.boundary_loops().front()) fixed[v] = 1;
  fixed[0] = 1;  // the pole too
  for (auto method : {SmoothOptions::Method::Uniform, SmoothOptions::Method::Taubin}) {
    std::vector<Vec3> p = h.vertices;
    SmoothOptions o;
    o.method = method;
    o.iterations = 15;
    smooth(p, topo, o, fixed);
    bool moved_free = false;
    for (int v = 0; v < h.num_vertices(); ++v) {
      if (fixed[v])
        EXPECT_EQ(p[v], h.vertices[v]);
      else
        moved_free |= (p[v] - h.vertices[v]).norm() > 1e-6;
    }
    EXPECT_TRUE(moved_free);
  }
}

TEST(Smoothing, ActiveSubsetMovesOnlyThoseVertices) {
  const TriMesh s = test::icosphere(5.0, 3);
  const MeshTopology topo(s);
  std::vector<Vec3> noisy = s.vertices;
  noisy[10] *= 1.1;  // a spike
  std::vector<int> active{10};
  for (int u : topo.neighbors(10)) active.push_back(u);
  active.push_back(10);  // duplicates are ignored
  std::vector<Vec3> p = noisy;
  SmoothOptions o;
  o.iterations = 3;
  smooth(p, topo, o, std::span<const int>(active));
  for (int v = 0; v < s.num_vertices(); ++v)
    if (std::find(active.begin(), active.end(), v) == active.end()) {
      EXPECT_EQ(p[v], noisy[v]);
    }
  EXPECT_LT(std::abs(p[10].norm() - 5.0), std::abs(noisy[10].norm() - 5.0));
  // With every vertex active it equals the full smoothing.
  std::vector<int> all(s.vertices.size());
  for (size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
  std::vector<Vec3> a = noisy, b = noisy;
  smooth(a, topo, o, std::span<const int>(all));
  smooth(b, topo, o);
  for (size_t i = 0; i < a.size(); ++i) EXPECT_LT((a[i] - b[i]).norm(), 1e-14);
}

TEST(Smoothing, InputErrors) {
  const TriMesh s = test::icosphere(1.0, 1);
  const MeshTopology topo(s);
  std::vector<Vec3> p = s.vertices;
  SmoothOptions o;
  o.iterations = -1;
  EXPECT_THROW(smooth(p, topo, o), InputError);
  o = {};
  o.lambda = 0.0;
  EXPECT_THROW(smooth(p, topo, o), InputError);
  o = {};
  o.method = SmoothOptions::Method::Taubin;
  o.taubin_mu = -0.4;  // must be below -lambda
  EXPECT_THROW(smooth(p, topo, o), InputError);
  o.taubin_mu = std::nan("");
  EXPECT_THROW(smooth(p, topo, o), InputError);
  o = {};
  const std::vector<char> wrong(3, 0);
  EXPECT_THROW(smooth(p, topo, o, wrong), InputError);
  std::vector<Vec3> short_p(5);
  EXPECT_THROW(smooth(short_p, topo, o), InputError);
  const std::vector<int> bad{0, 1000};
  EXPECT_THROW(smooth(p, topo, o, std::span<const int>(bad)), InputError);
  EXPECT_EQ(p, s.vertices);
}

std::vector<Vec3> circle(double r, int n, double zigzag = 0.0) {
  std::vector<Vec3> p;
  for (int i = 0; i < n; ++i) {
    const double a = 2.0 * M_PI * i / n, ri = r + (i % 2 == 0 ? zigzag : -zigzag);
    p.emplace_back(ri * std::cos(a), ri * std::sin(a), 0.0);
  }
  return p;
}

TEST(PolylineSmoothing, ACircleShrinksBySigmaSquaredOverTwoR) {
  const double r = 5.0, sigma = 0.5;
  const std::vector<Vec3> points = circle(r, 400);
  std::vector<Vec3> line = points;
  smooth_along_closed_polyline(points, line, sigma);
  for (const Vec3& p : line) EXPECT_NEAR(p.norm(), r - sigma * sigma / (2.0 * r), 0.004);  // 0.025 mm
}

TEST(PolylineSmoothing, AZigzagIsDampedAndTheLoopKept) {
  // A ragged line (0.1 mm each way, every 0.08 mm) around a circle of 5 mm: gone; the circle stays.
  const std::vector<Vec3> points = circle(5.0, 400, 0.1);
  std::vector<Vec3> line = points;
  smooth_along_closed_polyline(points, line, 0.3);
  double lo = 1e9, hi = 0.0;
  for (const Vec3& p : line) {
    lo = std::min(lo, p.norm());
    hi = std::max(hi, p.norm());
  }
  EXPECT_LT(hi - lo, 0.002);  // was 0.2
  EXPECT_NEAR(0.5 * (lo + hi), 5.0, 0.01);
}

TEST(PolylineSmoothing, ValuesOtherThanThePointsAreAveragedAlongTheLine) {
  // Constant values stay constant (the weights sum to one); sigma 0 changes nothing.
  std::vector<Vec3> points = circle(5.0, 200);
  std::vector<Vec3> constant(points.size(), Vec3(0.3, -1.0, 2.0));
  smooth_along_closed_polyline(points, constant, 0.4);
  for (const Vec3& v : constant) EXPECT_LT((v - Vec3(0.3, -1.0, 2.0)).norm(), 1e-12);
  std::vector<Vec3> same = points;
  smooth_along_closed_polyline(points, same, 0.0);
  EXPECT_EQ(same, points);
}

TEST(PolylineSmoothing, InputErrors) {
  const std::vector<Vec3> points = circle(1.0, 10);
  std::vector<Vec3> values = points;
  EXPECT_THROW(smooth_along_closed_polyline(points, values, -0.1), InputError);
  EXPECT_THROW(smooth_along_closed_polyline(points, values, std::nan("")), InputError);
  std::vector<Vec3> fewer(9);
  EXPECT_THROW(smooth_along_closed_polyline(points, fewer, 0.1), InputError);
}

}  // namespace
}  // namespace crownlink
