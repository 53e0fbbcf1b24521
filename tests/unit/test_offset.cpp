// Offset along vertex normals (the inner crown: abutment + cement gap).
#include <crownlink/core/exceptions.h>
#include <crownlink/geometry/offset.h>
#include <crownlink/mesh/mesh_topology.h>
#include <crownlink/mesh/self_intersection.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "test_helpers.h"

namespace crownlink {
namespace {

TEST(Offset, IcosphereByCementGapIsExactlyConcentric) {
  // One subdivision: every vertex normal is radial by symmetry, so the offset is exact.
  const Vec3 c(0.3, 0.2, -1.0);
  const double r = 4.0;
  const TriMesh s = test::icosphere(r, 1, c);
  for (auto w : {NormalWeighting::Angle, NormalWeighting::Area}) {
    const TriMesh o = offset_along_normals(s, 0.05, w);
    EXPECT_EQ(o.faces, s.faces);
    ASSERT_EQ(o.vertices.size(), s.vertices.size());
    for (const Vec3& p : o.vertices) EXPECT_NEAR((p - c).norm(), r + 0.05, 1e-12);
  }
  const TriMesh in = offset_along_normals(s, -0.05);
  for (const Vec3& p : in.vertices) EXPECT_NEAR((p - c).norm(), r - 0.05, 1e-12);
}

TEST(Offset, FineIcosphereWithinTheNormalAngleBound) {
  // 2562 vertices whose normals are up to a few mrad off radial (θ): the offset point is at
  // |v + d n − c| = sqrt((r + d cos θ)² + (d sin θ)²), within d(1 − cos θ) of r + d (a few 1e-7 mm).
  const Vec3 c(0.3, 0.2, -1.0);
  const double r = 4.0, d = 0.05;
  const TriMesh s = test::icosphere(r, 4, c);
  const std::vector<Vec3> n = vertex_normals(s);
  const TriMesh o = offset_along_normals(s, d);
  for (size_t v = 0; v < o.vertices.size(); ++v) {
    const double cos_theta = n[v].dot((s.vertices[v] - c).normalized());
    const double expected = std::sqrt(std::pow(r + d * cos_theta, 2) + d * d * (1 - cos_theta * cos_theta));
    EXPECT_NEAR((o.vertices[v] - c).norm(), expected, 1e-12);
    EXPECT_NEAR((o.vertices[v] - c).norm(), r + d, 2e-7);
  }
}

TEST(Offset, PositionsOverloadAndPlane) {
  const TriMesh g = test::grid(3.0, 5);
  const std::vector<Vec3> p = offset_along_normals(g.vertices, g.faces, 0.2);
  for (size_t v = 0; v < p.size(); ++v) EXPECT_LT((p[v] - g.vertices[v] - Vec3(0, 0, 0.2)).norm(), 1e-15);
}

/// A V-shaped groove (open upward, the normals pointing into it) with flanks of slope 4 and 3.3 over
/// x in [-0.5, 0.5] mm, 0.02 mm apart across and 0.1 mm along y: sharper than a 0.05 mm offset can
/// follow, so the plain offset of the two flanks crosses near the crease.
TriMesh sharp_groove() {
  TriMesh m;
  const int nx = 50, ny = 10;
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i) {
      const double x = -0.5 + 0.007 + 0.02 * i, y = 0.1 * j;
      m.vertices.emplace_back(x, y, x < 0 ? -4.0 * x : 3.3 * x);
    }
  auto id = [&](int i, int j) { return j * (nx + 1) + i; };
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      m.faces.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      m.faces.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  return m;
}

TEST(Offset, WithoutCrossingsKeepsTheDistanceAndDoesNotFold) {
  const TriMesh groove = sharp_groove();
  const double d = 0.05;
  ASSERT_TRUE(find_self_intersections(groove).none());
  ASSERT_FALSE(find_self_intersections(offset_along_normals(groove, d)).none());  // the plain offset folds
  const CrossingFreeOffset o = offset_without_crossings(groove, d);
  EXPECT_EQ(o.crossing_faces, 0);
  EXPECT_TRUE(find_self_intersections(o.mesh).none());
  EXPECT_TRUE(o.crossings.none());
  EXPECT_GT(o.redirected, 0);
  EXPECT_LT(o.redirected, groove.num_vertices() / 2);  // only around the crease
  EXPECT_EQ(o.mesh.faces, groove.faces);
  for (int v = 0; v < groove.num_vertices(); ++v) {
    EXPECT_NEAR((o.mesh.vertices[v] - groove.vertices[v]).norm(), d, 1e-12);
    EXPECT_GT(o.mesh.vertices[v].z() - groove.vertices[v].z(), 0.0);  // still to the normals' side
  }
  // Where the plain offset does not fold, nothing changes.
  const TriMesh sphere = test::icosphere(4.0, 3);
  const CrossingFreeOffset same = offset_without_crossings(sphere, d);
  EXPECT_EQ(same.redirected, 0);
  EXPECT_EQ(same.mesh.vertices, offset_along_normals(sphere, d).vertices);
}

TEST(Offset, WithoutCrossingsHandsBackWhatStillCrosses) {
  // Two interpenetrating spheres (in general position: mirror images would meet edge on edge): their
  // offsets cross as the input does, whatever the directions.
  const TriMesh two = test::concatenate(test::icosphere(2.0, 2), test::icosphere(2.0, 2, Vec3(1.5, 0.1, 0.05)));
  const CrossingFreeOffset o = offset_without_crossings(two, 0.05);
  const SelfIntersections searched = find_self_intersections(o.mesh);
  ASSERT_FALSE(searched.none());
  EXPECT_TRUE(test::same_crossings(o.crossings, searched));
  EXPECT_EQ(o.crossing_faces, static_cast<int>(searched.faces.size()));
}

/// Mean change (mm) of the vertical part of the offset between consecutive vertices of the boundary loop
/// (z-up rim): how the offset rim zigzags up and down on top of the rim's own zigzag.
double rim_offset_zigzag(const TriMesh& mesh, const TriMesh& offset) {
  const MeshTopology topology(mesh);
  const std::vector<int>& loop = topology.boundary_loops().front();
  double sum = 0.0;
  for (size_t k = 0; k < loop.size(); ++k) {
    const int a = loop[k], b = loop[(k + 1) % loop.size()];
    sum += std::abs((offset.vertices[a] - mesh.vertices[a]).z() - (offset.vertices[b] - mesh.vertices[b]).z());
  }
  return sum / static_cast<double>(loop.size());
}

TEST(Offset, BoundarySmoothingStraightensTheOffsetOfARaggedRim) {
  // The ring above the rim pushed in and out by 0.15 mm in turn: the rim vertices' normals, from the
  // faces on one side only, tilt up and down in turn (as on a scanned crown's irregular margin row).
  const int rings = 16, segments = 96;
  TriMesh m = test::hemisphere(5.0, rings, segments);
  for (int j = 0; j < segments; ++j) {
    Vec3& p = m.vertices[1 + (rings - 2) * segments + j];
    const Vec3 radial(p.x(), p.y(), 0.0);
    p += (j % 2 == 0 ? 0.15 : -0.15) * radial.normalized();
  }
  const double d = 0.05;
  const CrossingFreeOffset plain = offset_without_crossings(m, d);
  const CrossingFreeOffset smooth = offset_without_crossings(m, d, 8, NormalWeighting::Angle, 0.3);
  const double before = rim_offset_zigzag(m, plain.mesh), after = rim_offset_zigzag(m, smooth.mesh);
  EXPECT_GT(before, 0.2 * d);
  EXPECT_LT(after, 0.2 * before) << before << " -> " << after;
  for (int v = 0; v < m.num_vertices(); ++v) EXPECT_NEAR((smooth.mesh.vertices[v] - m.vertices[v]).norm(), d, 1e-12);
  // Away from the rim the offset is the plain one.
  const MeshTopology topology(m);
  for (int v = 0; v < m.num_vertices(); ++v) {
    if (!topology.is_boundary_vertex(v)) {
      EXPECT_EQ(smooth.mesh.vertices[v], plain.mesh.vertices[v]);
    }
  }
  EXPECT_THROW((void)offset_without_crossings(m, d, 8, NormalWeighting::Angle, -0.1), InputError);
}

TEST(Offset, InputErrors) {
  const TriMesh s = test::icosphere(1.0, 1);
  EXPECT_THROW((void)offset_along_normals(s, std::nan("")), InputError);
  EXPECT_THROW((void)offset_along_normals(s, INFINITY), InputError);
  EXPECT_THROW((void)offset_along_normals(s, 1.01), InputError);
  EXPECT_THROW((void)offset_along_normals(s, -1.5), InputError);
  EXPECT_NO_THROW((void)offset_along_normals(s, 1.0));
  EXPECT_THROW((void)offset_without_crossings(s, 1.5), InputError);
}

}  // namespace
}  // namespace crownlink
