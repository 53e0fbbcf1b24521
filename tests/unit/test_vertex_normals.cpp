// Area- and angle-weighted unit vertex normals.
#include <crownlink/core/exceptions.h>
#include <crownlink/geometry/vertex_normals.h>

#include <gtest/gtest.h>

#include <cmath>

#include "test_helpers.h"

namespace crownlink {
namespace {

TEST(VertexNormals, SphereNormalsAreRadial) {
  const Vec3 c(1.0, -2.0, 0.5);
  const TriMesh s = test::icosphere(3.0, 4, c);
  const MeshTopology topo(s);
  double worst_of[2] = {0.0, 0.0};
  for (auto w : {NormalWeighting::Area, NormalWeighting::Angle}) {
    const std::vector<Vec3> n = vertex_normals(s, w);
    const std::vector<Vec3> g = vertex_normals(s.vertices, s.faces, topo, w);
    ASSERT_EQ(n.size(), s.vertices.size());
    double worst = 0.0;
    for (size_t v = 0; v < n.size(); ++v) {
      EXPECT_NEAR(n[v].norm(), 1.0, 1e-14);
      worst = std::max(worst, std::acos(std::min(1.0, n[v].dot((s.vertices[v] - c).normalized()))));
      EXPECT_LT((n[v] - g[v]).norm(), 1e-14);  // scatter and gather agree
      EXPECT_LT((vertex_normal(s.vertices, s.faces, topo, static_cast<int>(v), w) - g[v]).norm(), 1e-15);
    }
    worst_of[w == NormalWeighting::Angle] = worst;
  }
  // Subdivided icosphere vertices have uneven 1-rings: a few mrad off radial (measured 5.9 mrad by area,
  // 2.6 mrad by angle on these 2562 vertices). Angle weighting is the better estimate.
  EXPECT_LT(worst_of[0], 7e-3);
  EXPECT_LT(worst_of[1], 3e-3);
  EXPECT_LT(worst_of[1], worst_of[0]);
}

TEST(VertexNormals, SymmetricVerticesAreExactlyRadial) {
  // After one subdivision every vertex lies on a symmetry axis of the icosahedron (5-fold at the original
  // vertices, 2-fold at the edge midpoints), so both weightings are radial to rounding.
  const TriMesh s = test::icosphere(2.0, 1);
  for (auto w : {NormalWeighting::Area, NormalWeighting::Angle}) {
    const std::vector<Vec3> n = vertex_normals(s, w);
    for (size_t v = 0; v < n.size(); ++v) EXPECT_LT((n[v] - s.vertices[v].normalized()).norm(), 1e-14);
  }
}

TEST(VertexNormals, FlatAndCubeCorners) {
  const TriMesh g = test::grid(2.0, 4);
  for (const Vec3& n : vertex_normals(g)) EXPECT_LT((n - Vec3::UnitZ()).norm(), 1e-15);
  // A cube's corner: angle weighting gives the symmetric diagonal however the faces are split, area
  // weighting does not (the corner is in 1 or 2 triangles of each face).
  const TriMesh b = test::box(Vec3(0, 0, 0), Vec3(1, 1, 1), 1);
  const std::vector<Vec3> n = vertex_normals(b, NormalWeighting::Angle);
  for (size_t v = 0; v < b.vertices.size(); ++v) {
    const Vec3 diag = (b.vertices[v] - Vec3::Constant(0.5)).normalized();
    EXPECT_LT((n[v] - diag).norm(), 1e-14);
  }
}

TEST(VertexNormals, IsolatedVertexGetsZeroAndBadIndexThrows) {
  TriMesh t;
  t.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {5, 5, 5}};
  t.faces = {{0, 1, 2}};
  const std::vector<Vec3> n = vertex_normals(t);
  EXPECT_EQ(n[3], Vec3::Zero());
  EXPECT_LT((n[0] - Vec3::UnitZ()).norm(), 1e-15);
  t.faces.push_back({0, 1, 9});
  EXPECT_THROW((void)vertex_normals(t), InputError);
  const MeshTopology topo(test::grid(1.0, 2));
  EXPECT_THROW((void)vertex_normals(t.vertices, t.faces, topo), InputError);
}

}  // namespace
}  // namespace crownlink
