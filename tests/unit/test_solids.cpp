#include <crownlink/core/exceptions.h>
#include <crownlink/design/solids.h>
#include <crownlink/mesh/mesh_topology.h>
#include <crownlink/mesh/self_intersection.h>

#include <gtest/gtest.h>

#include <cmath>

#include "test_helpers.h"

using namespace crownlink;

TEST(Solids, ClosedBoxIsWatertightAndOutward) {
  const WatertightReport r = check_watertight(test::box({0, 0, 0}, {1, 2, 3}, 2));
  EXPECT_TRUE(r.ok()) << r.describe();
  EXPECT_NEAR(r.volume, 6.0, 1e-12);
}

TEST(Solids, OpenHemisphereIsNotWatertight) {
  const WatertightReport r = check_watertight(test::hemisphere(5, 8, 32));
  EXPECT_FALSE(r.watertight);
  EXPECT_EQ(r.boundary_edges, 32);
}

TEST(Solids, FlippedFaceIsInconsistent) {
  TriMesh m = test::box({0, 0, 0}, {1, 1, 1}, 1);
  std::swap(m.faces[0][1], m.faces[0][2]);
  const WatertightReport r = check_watertight(m);
  EXPECT_FALSE(r.watertight);
  EXPECT_GT(r.inconsistent_edges, 0);
}

TEST(Solids, CapClosesHemisphereWatertightOutwardWithTheRightVolume) {
  const TriMesh h = test::hemisphere(5, 16, 64);
  const MeshTopology t(h);
  const TriMesh closed = close_loop(h, t.boundary_loops().front(), Vec3::UnitZ());
  const WatertightReport r = check_watertight(closed);
  EXPECT_TRUE(r.ok()) << r.describe();
  // Inscribed polyhedron: a little below the analytic 2/3 π r³.
  const double analytic = 2.0 / 3.0 * M_PI * 125.0;
  EXPECT_LT(r.volume, analytic);
  EXPECT_GT(r.volume, 0.97 * analytic);
}

TEST(Solids, CapWorksWhateverTheViewDirectionSign) {
  const TriMesh h = test::hemisphere(5, 8, 32);
  const MeshTopology t(h);
  const TriMesh closed = close_loop(h, t.boundary_loops().front(), -Vec3::UnitZ());
  EXPECT_TRUE(check_watertight(closed).ok());
}

TEST(Solids, ALoopThatIsNotSimpleSeenAlongTheAxisIsClosedByAFanAroundItsCentroid) {
  // Seen along X the hemisphere's rim is a segment: no ear to clip, so the cap is the fan around the
  // rim's centroid (the equator's centre), still watertight and outward, with the same disc. Off the
  // origin, so that the centroid is not the zero vector.
  TriMesh h = test::hemisphere(5, 16, 64);
  for (Vec3& v : h.vertices) v += Vec3(1, 2, 3);
  const MeshTopology t(h);
  const std::vector<int>& loop = t.boundary_loops().front();
  const TriMesh closed = close_loop(h, loop, Vec3::UnitX());
  ASSERT_EQ(closed.num_vertices(), h.num_vertices() + 1);
  EXPECT_EQ(closed.num_faces(), h.num_faces() + static_cast<int>(loop.size()));
  Vec3 centroid = Vec3::Zero();
  for (int v : loop) centroid += h.vertices[v];
  centroid /= static_cast<double>(loop.size());
  EXPECT_NEAR((closed.vertices.back() - centroid).norm(), 0.0, 1e-12);
  const WatertightReport r = check_watertight(closed);
  EXPECT_TRUE(r.ok()) << r.describe();
  const double analytic = 2.0 / 3.0 * M_PI * 125.0;
  EXPECT_LT(r.volume, analytic);
  EXPECT_GT(r.volume, 0.97 * analytic);
}

TEST(Solids, CrownSolidOfConcentricHemispheresIsWatertightShell) {
  const TriMesh outer = test::hemisphere(5, 16, 64);
  TriMesh inner = outer;
  for (auto& v : inner.vertices) v *= 0.8;  // same connectivity, radius 4
  const MeshTopology t(outer);
  const TriMesh solid = crown_solid(outer, inner, t.boundary_loops().front());
  const WatertightReport r = check_watertight(solid);
  EXPECT_TRUE(r.ok()) << r.describe();
  const double analytic = 2.0 / 3.0 * M_PI * (125.0 - 64.0);
  EXPECT_NEAR(r.volume, analytic, 0.03 * analytic);
}

TEST(Solids, CapNeverReusesAnEdgeTheSurfaceHasBetweenTwoLoopVertices) {
  // A roof over a rhombus, ridge 0–2 along its short diagonal: the surface's edge 0–2 joins two loop
  // vertices, and the best-shaped cap (the short diagonal again) would give 0–2 a third and fourth face.
  TriMesh m;
  m.vertices = {{0.4, 0.0, 0.5}, {0.0, 1.0, 0.0}, {-0.4, 0.0, 0.5}, {0.0, -1.0, 0.0}};
  m.faces = {{0, 1, 2}, {0, 2, 3}};
  const MeshTopology t(m);
  ASSERT_EQ(t.boundary_loops().size(), 1u);
  const TriMesh closed = close_loop(m, t.boundary_loops().front(), Vec3::UnitZ());
  const WatertightReport r = check_watertight(closed);
  EXPECT_EQ(r.non_manifold_edges, 0) << r.describe();
  EXPECT_TRUE(r.watertight) << r.describe();
}

namespace {

// A tube of radius 5 mm from a scalloped margin z_m(θ) = 2 cos²θ up to z = 6, faces outward, with the
// wall at θ = -90° (where the margin is lowest) pressed inward by up to `press` mm just above the margin.
TriMesh scalloped_tube(double press) {
  const int na = 72, nt = 12;
  const double pi = std::acos(-1.0);
  TriMesh m;
  for (int j = 0; j <= nt; ++j)
    for (int i = 0; i < na; ++i) {
      const double th = 2.0 * pi * i / na, t = static_cast<double>(j) / nt;
      const double zm = 2.0 * std::cos(th) * std::cos(th);
      double dth = std::remainder(th + 0.5 * pi, 2.0 * pi);
      const double r =
          5.0 - press * std::max(0.0, 1.0 - std::abs(dth) / 0.8) * (t <= 0.4 ? std::sin(pi * t / 0.4) : 0.0);
      m.vertices.emplace_back(r * std::cos(th), r * std::sin(th), zm + t * (6.0 - zm));
    }
  for (int j = 0; j < nt; ++j)
    for (int i = 0; i < na; ++i) {
      const int a = j * na + i, b = j * na + (i + 1) % na, c = a + na, d = b + na;
      m.faces.push_back({a, b, d});
      m.faces.push_back({a, d, c});
    }
  return m;
}

}  // namespace

TEST(Solids, ASkirtClosesAScallopedMarginWhoseCapWouldCrossAPressedWall) {
  TriMesh tube = scalloped_tube(3.0);
  {
    const MeshTopology t(tube);
    ASSERT_EQ(t.boundary_loops().size(), 2u);
    for (const auto& loop : t.boundary_loops())
      if (tube.vertices[loop.front()].z() > 5.0) tube = close_loop(tube, loop, Vec3::UnitZ());  // the top
  }
  const MeshTopology t(tube);
  ASSERT_EQ(t.boundary_loops().size(), 1u);
  const std::vector<int> margin = t.boundary_loops().front();
  ASSERT_TRUE(find_self_intersections(tube).none());
  // The premise: the ear-clipped cap spans under the pressed wall and crosses it.
  const TriMesh capped = close_loop(tube, margin, Vec3::UnitZ());
  ASSERT_FALSE(find_self_intersections(capped).none());
  SelfIntersections found = test::poisoned_crossings();
  const TriMesh closed = close_loop_without_crossings(tube, margin, Vec3::UnitZ(), {}, &found);
  EXPECT_TRUE(find_self_intersections(closed).none());
  EXPECT_TRUE(test::same_crossings(found, find_self_intersections(closed)));  // the skirt's search
  const WatertightReport r = check_watertight(closed);
  EXPECT_TRUE(r.watertight) << r.describe();
  EXPECT_TRUE(r.outward) << r.describe();
  EXPECT_EQ(r.degenerate_faces, 0);
  // The skirt's base lies 0.2 mm below the lowest margin vertex, and nothing lies lower.
  double lowest = 1e9;
  for (const Vec3& v : closed.vertices) lowest = std::min(lowest, v.z());
  EXPECT_NEAR(lowest, -0.2, 1e-12);
}

TEST(Solids, WithoutACrossingTheCapIsThePlainOne) {
  TriMesh tube = scalloped_tube(0.0);
  const MeshTopology t(tube);
  std::vector<int> margin;
  for (const auto& loop : t.boundary_loops())
    if (tube.vertices[loop.front()].z() < 5.0) margin = loop;
  const TriMesh plain = close_loop(tube, margin, Vec3::UnitZ());
  SelfIntersections found = test::poisoned_crossings();
  const TriMesh closed = close_loop_without_crossings(tube, margin, Vec3::UnitZ(), {}, &found);
  EXPECT_TRUE(test::same_crossings(found, find_self_intersections(closed)));  // the cap's search
  EXPECT_EQ(closed.faces, plain.faces);
  EXPECT_EQ(closed.vertices, plain.vertices);
  EXPECT_THROW((void)close_loop_without_crossings(tube, margin, Vec3::UnitZ(), CapOptions{0.0}), InputError);
}

namespace {

// Concentric hemispheres (radius 5 and 4, vertex i under vertex i) whose margin has an ear: a vertex v
// in one face only, the triangle (q, p, v) hanging 0.1 mm below the margin edge p→q. With `turned`, the
// inner ear vertex lies 0.02 mm above its neighbours' chord instead of below it, as the smoothing of a
// ragged inner margin leaves it.
struct EaredShells {
  TriMesh outer, inner;
  std::vector<int> margin;
  int ear_face = -1;
};

EaredShells eared_shells(bool turned) {
  EaredShells s;
  s.outer = test::hemisphere(5, 16, 64);
  std::vector<int> loop = MeshTopology(s.outer).boundary_loops().front();
  const int p = loop[0], q = loop[1];
  const int v = s.outer.num_vertices();
  s.outer.vertices.emplace_back(0.5 * (s.outer.vertices[p] + s.outer.vertices[q]) + Vec3(0, 0, -0.1));
  s.ear_face = s.outer.num_faces();
  s.outer.faces.push_back({q, p, v});  // uses q→p, the reverse of the boundary edge p→q: consistent
  loop.insert(loop.begin() + 1, v);    // the loop now runs p→v→q
  s.margin = loop;
  s.inner = s.outer;
  for (Vec3& x : s.inner.vertices) x *= 0.8;
  if (turned) s.inner.vertices[v] = 0.5 * (s.inner.vertices[p] + s.inner.vertices[q]) * 0.99 + Vec3(0, 0, 0.02);
  return s;
}

// crown_solid() without its repair: outer + reversed inner + the band quads.
TriMesh plain_solid(const EaredShells& s) {
  const int n = s.outer.num_vertices(), m = static_cast<int>(s.margin.size());
  TriMesh solid = test::concatenate(s.outer, s.inner);
  for (int f = s.outer.num_faces(); f < solid.num_faces(); ++f) std::swap(solid.faces[f][1], solid.faces[f][2]);
  for (int k = 0; k < m; ++k) {
    const int a = s.margin[k], b = s.margin[(k + 1) % m];
    solid.faces.push_back({b, a, a + n});
    solid.faces.push_back({b, a + n, b + n});
  }
  return solid;
}

}  // namespace

TEST(Solids, CrownSolidLeavesOutATurnedInnerEarWhereTheBandWouldCrossIt) {
  const EaredShells s = eared_shells(/*turned=*/true);
  ASSERT_TRUE(check_watertight(plain_solid(s)).ok());
  // The premise: the band to the turned inner ear vertex cuts the inner face across its neighbours' chord.
  ASSERT_FALSE(find_self_intersections(plain_solid(s)).none());
  SelfIntersections found = test::poisoned_crossings();
  const TriMesh solid = crown_solid(s.outer, s.inner, s.margin, &found);
  EXPECT_TRUE(find_self_intersections(solid).none());
  EXPECT_TRUE(test::same_crossings(found, find_self_intersections(solid)));
  const WatertightReport r = check_watertight(solid);
  EXPECT_TRUE(r.ok()) << r.describe();
  EXPECT_EQ(r.degenerate_faces, 0);
  // Just the inner ear triangle is left out; the band's quad into the ear becomes one triangle.
  const int nf = s.outer.num_faces(), m = static_cast<int>(s.margin.size()), n = s.outer.num_vertices();
  EXPECT_EQ(solid.num_faces(), 2 * nf - 1 + 2 * m - 1);
  const Triangle& ear = s.outer.faces[static_cast<size_t>(s.ear_face)];
  const Triangle reversed_inner_ear{ear[0] + n, ear[2] + n, ear[1] + n};
  EXPECT_EQ(std::count(solid.faces.begin(), solid.faces.end(), reversed_inner_ear), 0);
}

TEST(Solids, CrownSolidKeepsAnInnerEarTheBandDoesNotCross) {
  const EaredShells s = eared_shells(/*turned=*/false);
  ASSERT_TRUE(find_self_intersections(plain_solid(s)).none());
  SelfIntersections found = test::poisoned_crossings();
  const TriMesh solid = crown_solid(s.outer, s.inner, s.margin, &found);
  EXPECT_EQ(solid.faces, plain_solid(s).faces);
  EXPECT_EQ(solid.vertices, plain_solid(s).vertices);
  EXPECT_TRUE(test::same_crossings(found, find_self_intersections(solid)));
}

TEST(Solids, CrownSolidHandsBackTheCrossingsItCouldNotRemove) {
  // A sphere poking through the outer and inner surfaces, far from the margin: no ear to leave out.
  EaredShells s = eared_shells(/*turned=*/true);
  const TriMesh ball = test::icosphere(0.6, 2, Vec3(0, 0, 4.5));
  s.outer = test::concatenate(s.outer, ball);
  TriMesh inner_ball = ball;
  for (Vec3& x : inner_ball.vertices) x *= 0.8;
  s.inner = test::concatenate(s.inner, inner_ball);
  SelfIntersections found = test::poisoned_crossings();
  const TriMesh solid = crown_solid(s.outer, s.inner, s.margin, &found);
  const SelfIntersections searched = find_self_intersections(solid);
  ASSERT_FALSE(searched.none());
  EXPECT_TRUE(test::same_crossings(found, searched));
}
