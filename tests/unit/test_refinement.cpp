// Longest-edge bisection (mesh/refinement.h): counts, the surface unchanged, manifold and oriented, angles.
#include <crownlink/core/exceptions.h>
#include <crownlink/mesh/mesh_facts.h>
#include <crownlink/mesh/refinement.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "test_helpers.h"

namespace crownlink {
namespace {

double smallest_angle_deg(const TriMesh& m) {
  double best = 180.0;
  for (const Triangle& f : m.faces) {
    for (int k = 0; k < 3; ++k) {
      const Vec3& p = m.vertices[static_cast<size_t>(f[static_cast<size_t>(k)])];
      const Vec3 u = m.vertices[static_cast<size_t>(f[static_cast<size_t>((k + 1) % 3)])] - p;
      const Vec3 v = m.vertices[static_cast<size_t>(f[static_cast<size_t>((k + 2) % 3)])] - p;
      best = std::min(best, std::atan2(u.cross(v).norm(), u.dot(v)) * 180.0 / M_PI);
    }
  }
  return best;
}

TEST(Refinement, LongestEdgeBisectionOfAGridHitsTheCountAndKeepsRightIsoscelesTriangles) {
  // Every grid triangle is right isosceles; bisecting its hypotenuse makes two more of them.
  const TriMesh grid = test::grid(4.0, 8);
  for (const int target : {grid.num_vertices() + 1, 500, 1234}) {
    const TriMesh fine = refine_longest_edges(grid, target).mesh;
    const MeshFacts f = compute_facts(fine);
    EXPECT_EQ(f.num_vertices, target);
    EXPECT_TRUE(f.manifold);
    EXPECT_TRUE(f.orientation_consistent);
    ASSERT_EQ(f.boundary_loops.size(), 1u);
    EXPECT_EQ(f.euler_characteristic, 1);
    EXPECT_NEAR(f.surface_area, 16.0, 1e-12);
    EXPECT_GE(smallest_angle_deg(fine), 45.0 - 1e-9);
    for (const Vec3& p : fine.vertices) EXPECT_EQ(p.z(), 0.0);
    for (const Triangle& t : fine.faces) {  // still facing +z
      const Vec3 n = (fine.vertices[static_cast<size_t>(t[1])] - fine.vertices[static_cast<size_t>(t[0])])
                         .cross(fine.vertices[static_cast<size_t>(t[2])] - fine.vertices[static_cast<size_t>(t[0])]);
      EXPECT_GT(n.z(), 0.0);
    }
  }
}

TEST(Refinement, LongestEdgeBisectionKeepsTheInputVerticesAndAClosedMeshClosed) {
  const TriMesh sphere = test::icosphere(3.0, 2);
  const MeshFacts before = compute_facts(sphere);
  const Refinement r = refine_longest_edges(sphere, 4 * sphere.num_vertices());
  const TriMesh& fine = r.mesh;
  const MeshFacts after = compute_facts(fine);
  EXPECT_EQ(after.num_vertices, 4 * sphere.num_vertices());
  EXPECT_TRUE(after.watertight);
  EXPECT_EQ(after.euler_characteristic, 2);
  EXPECT_NEAR(after.volume, before.volume, 1e-12 * before.volume);
  EXPECT_LT(after.longest_edge_length, before.longest_edge_length);
  for (int i = 0; i < sphere.num_vertices(); ++i)
    EXPECT_EQ(fine.vertices[static_cast<size_t>(i)], sphere.vertices[static_cast<size_t>(i)]);
  ASSERT_EQ(r.parents.size(), static_cast<size_t>(3 * sphere.num_vertices()));
  for (size_t k = 0; k < r.parents.size(); ++k) {  // each new vertex the midpoint of its parents
    const auto [a, b] = r.parents[k];
    EXPECT_LT(a, static_cast<int>(sphere.num_vertices() + k));
    EXPECT_LT(b, static_cast<int>(sphere.num_vertices() + k));
    EXPECT_EQ(fine.vertices[sphere.vertices.size() + k],
              Vec3(0.5 * (fine.vertices[static_cast<size_t>(a)] + fine.vertices[static_cast<size_t>(b)])));
  }
  // Deterministic: the same input gives the same mesh.
  const TriMesh again = refine_longest_edges(sphere, 4 * sphere.num_vertices()).mesh;
  EXPECT_EQ(again.faces, fine.faces);
}

TEST(Refinement, ACompanionMeshWithTheSameConnectivityIsRefinedAlike) {
  // The abutment shares the crown's faces: refined like the crown, vertex i stays under vertex i.
  const TriMesh outer = test::icosphere(3.0, 2);
  TriMesh inner = outer;
  for (Vec3& p : inner.vertices) p *= 0.5;
  const Refinement r = refine_longest_edges(outer, 2 * outer.num_vertices());
  const TriMesh fine_inner = apply_refinement(inner, r);
  EXPECT_EQ(fine_inner.faces, r.mesh.faces);
  ASSERT_EQ(fine_inner.vertices.size(), r.mesh.vertices.size());
  for (size_t i = 0; i < fine_inner.vertices.size(); ++i)
    EXPECT_LT((fine_inner.vertices[i] - 0.5 * r.mesh.vertices[i]).norm(), 1e-14);
  TriMesh other = test::icosphere(1.0, 1);
  EXPECT_THROW((void)apply_refinement(other, r), InputError);
}

TEST(Refinement, LongestEdgeBisectionLeavesAMeshAtItsTargetAlone) {
  const TriMesh grid = test::grid(1.0, 3);
  const Refinement same = refine_longest_edges(grid, grid.num_vertices());
  EXPECT_EQ(same.mesh.vertices, grid.vertices);
  EXPECT_EQ(same.mesh.faces, grid.faces);
  EXPECT_TRUE(same.parents.empty());
}

TEST(Refinement, LongestEdgeBisectionRefusesAnEdgeInThreeFaces) {
  TriMesh fan;
  fan.vertices = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, -1, 0), Vec3(0, 0, 1)};
  fan.faces = {{0, 1, 2}, {1, 0, 3}, {0, 1, 4}};
  EXPECT_THROW((void)refine_longest_edges(fan, 10), InputError);
}

TEST(Refinement, LongestEdgeBisectionRefusesInconsistentOrientation) {
  TriMesh two;
  two.vertices = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, -1, 0)};
  two.faces = {{0, 1, 2}, {0, 1, 3}};  // both run 0 -> 1
  EXPECT_THROW((void)refine_longest_edges(two, 10), InputError);
}

}  // namespace
}  // namespace crownlink
