#include <crownlink/design/solids.h>
#include <crownlink/mesh/mesh_topology.h>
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
