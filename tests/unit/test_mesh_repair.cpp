// The cleaning steps one by one, on small meshes with known answers.
#include <crownlink/core/exceptions.h>
#include <crownlink/mesh/mesh_facts.h>
#include <crownlink/mesh/mesh_repair.h>

#include <gtest/gtest.h>

#include <cmath>

#include "test_helpers.h"

namespace crownlink {
namespace {

/// The triangle soup of a mesh: 3 fresh vertices per face (what an STL file holds).
TriMesh soup(const TriMesh& m) {
  TriMesh s;
  for (const Triangle& f : m.faces) {
    const int base = s.num_vertices();
    for (int c : f) s.vertices.push_back(m.vertices[c]);
    s.faces.push_back({base, base + 1, base + 2});
  }
  return s;
}

/// A Möbius strip of n quads (2n triangles): no consistent orientation exists.
TriMesh moebius(int n) {
  TriMesh m;
  for (int i = 0; i < n; ++i) {
    const double t = 2.0 * M_PI * i / n;
    for (int s : {-1, 1}) {
      const double w = 2.0 * s;
      m.vertices.emplace_back((10 + w * std::cos(t / 2)) * std::cos(t), (10 + w * std::cos(t / 2)) * std::sin(t),
                              w * std::sin(t / 2));
    }
  }
  for (int i = 0; i < n; ++i) {
    const int a = 2 * i, b = 2 * i + 1;
    // The last quad joins the strip with a half twist: bottom meets top.
    const int c = i + 1 < n ? 2 * (i + 1) : 1, d = i + 1 < n ? 2 * (i + 1) + 1 : 0;
    m.faces.push_back({a, c, d});
    m.faces.push_back({a, d, b});
  }
  return m;
}

TEST(MeshRepair, ExactWeldRestoresSharedVertices) {
  const TriMesh sphere = test::icosphere(5.0, 1);
  TriMesh s = soup(sphere);
  const WeldResult r = weld_vertices(s);
  EXPECT_EQ(r.vertices_before, 3 * sphere.num_faces());
  EXPECT_EQ(r.vertices_after, sphere.num_vertices());
  EXPECT_EQ(r.merged(), 3 * sphere.num_faces() - sphere.num_vertices());
  EXPECT_TRUE(compute_facts(s).watertight);
}

TEST(MeshRepair, ExactWeldTreatsSignedZerosAsEqualButNothingElse) {
  TriMesh m;
  m.vertices = {{0.0, 1, 1}, {-0.0, 1, 1}, {std::nextafter(0.0, 1.0), 1, 1}};
  EXPECT_EQ(weld_vertices(m).vertices_after, 2);
}

TEST(MeshRepair, ToleranceWeldMergesNearbyOnly) {
  TriMesh m;
  m.vertices = {{0, 0, 0}, {0.0009, 0, 0}, {0.0011 + 0.0009, 0, 0}, {5, 5, 5}, {5, 5, 5.0005}};
  m.faces = {{0, 2, 3}, {1, 4, 3}};
  const WeldResult r = weld_vertices(m, 0.001);
  EXPECT_EQ(r.vertices_after, 3);  // {0,1}, {2}, {3,4}
  EXPECT_EQ(m.faces[0], (Triangle{0, 1, 2}));
  EXPECT_EQ(m.faces[1], (Triangle{0, 2, 2}));  // collapsed face: for drop_degenerate_faces
}

TEST(MeshRepair, WeldRejectsABadTolerance) {
  TriMesh m = test::icosphere(1.0, 0);
  EXPECT_THROW(weld_vertices(m, -1.0), InputError);
  EXPECT_THROW(weld_vertices(m, std::nan("")), InputError);
  EXPECT_THROW(weld_vertices(m, HUGE_VAL), InputError);
  EXPECT_EQ(weld_vertices(m, 1e-300).vertices_after, 12);  // a tiny cell size must not overflow the grid
}

TEST(MeshRepair, DegenerateFacesAreCountedByKind) {
  TriMesh m = test::grid(10.0, 2);  // 8 faces
  m.faces.push_back({0, 0, 1});
  m.faces.push_back({0, 1, 2});  // vertices 0, 1, 2 lie on the row y = 0
  m.vertices.push_back(m.vertices[4]);
  m.faces.push_back({4, 5, static_cast<int>(m.vertices.size()) - 1});  // two corners at the same place
  const DegenerateResult r = drop_degenerate_faces(m);
  EXPECT_EQ(r.repeated_index_faces, 1);
  EXPECT_EQ(r.zero_area_faces, 2);
  EXPECT_EQ(r.dropped(), 3);
  EXPECT_EQ(m.num_faces(), 8);
}

TEST(MeshRepair, CountNonManifoldOnKnownCases) {
  EXPECT_TRUE(count_non_manifold(test::icosphere(1.0, 1)).manifold());
  TriMesh bowtie;
  bowtie.vertices = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {-1, 0, 0}, {-1, -1, 0}};
  bowtie.faces = {{0, 1, 2}, {0, 3, 4}};
  NonManifoldCounts c = count_non_manifold(bowtie);
  EXPECT_EQ(c.non_manifold_vertices, 1);
  EXPECT_EQ(c.non_manifold_edges, 0);
  TriMesh fin = test::box(Vec3(0, 0, 0), Vec3(1, 1, 1));
  fin.vertices.emplace_back(0.5, 0.5, 0.5);
  fin.faces.push_back({fin.faces[0][0], fin.faces[0][1], 8});
  fin.faces.push_back(fin.faces[3]);
  c = count_non_manifold(fin);
  EXPECT_EQ(c.non_manifold_edges, 1);
  EXPECT_EQ(c.duplicate_faces, 1);
  EXPECT_FALSE(c.manifold());
}

TEST(MeshRepair, BowTieIsSplitIntoTwoFans) {
  TriMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {-1, 0, 0}, {-1, -1, 0}};
  m.faces = {{0, 1, 2}, {0, 3, 4}};
  const NonManifoldRepair r = repair_non_manifold(m);
  EXPECT_EQ(r.before.non_manifold_vertices, 1);
  EXPECT_EQ(r.vertices_split, 1);
  EXPECT_EQ(r.vertices_added, 1);
  EXPECT_EQ(r.faces_dropped(), 0);
  EXPECT_EQ(m.num_vertices(), 6);
  EXPECT_EQ(m.faces[0], (Triangle{0, 1, 2}));
  EXPECT_EQ(m.faces[1], (Triangle{5, 3, 4}));
  EXPECT_EQ(m.vertices[5], m.vertices[0]);
  EXPECT_TRUE(count_non_manifold(m).manifold());
}

TEST(MeshRepair, TwoCubesSharingAnEdgeBecomeManifold) {
  // Cubes [0,1]^3 and [1,2]x[1,2]x[0,1] touch along the edge x=y=1: four faces per edge segment.
  const TriMesh a = test::box(Vec3(0, 0, 0), Vec3(1, 1, 1));
  const TriMesh b = test::box(Vec3(1, 1, 0), Vec3(2, 2, 1));
  TriMesh m = test::concatenate(a, b);
  weld_vertices(m);
  EXPECT_GT(count_non_manifold(m).non_manifold_edges, 0);
  const NonManifoldRepair r = repair_non_manifold(m);
  EXPECT_GT(r.edge_faces_dropped, 0);
  EXPECT_TRUE(count_non_manifold(m).manifold());
  for (const Triangle& f : m.faces)
    for (int c : f) ASSERT_LT(c, m.num_vertices());
}

TEST(MeshRepair, ExtraFaceKeepsTheOppositelyOrientedPair) {
  TriMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {0.5, 1, 0}, {0.5, -1, 0}, {0.5, 0, 1}};
  m.faces = {{0, 1, 2}, {0, 1, 4}, {1, 0, 3}};  // edge 0-1 used three times; face 2 runs it 1->0
  const NonManifoldRepair r = repair_non_manifold(m);
  EXPECT_EQ(r.edge_faces_dropped, 1);
  ASSERT_EQ(m.num_faces(), 2);
  EXPECT_EQ(m.faces[0], (Triangle{0, 1, 2}));
  EXPECT_EQ(m.faces[1], (Triangle{1, 0, 3}));
}

TEST(MeshRepair, OrientFlipsTheMinorityAndTurnsClosedMeshesOutward) {
  const TriMesh good = test::icosphere(3.0, 2);
  TriMesh m = good;
  for (int f = 0; f < 10; ++f)
    std::swap(m.faces[static_cast<size_t>(f) * 7][1], m.faces[static_cast<size_t>(f) * 7][2]);
  OrientResult r = orient_consistently(m);
  EXPECT_EQ(r.faces_flipped, 10);
  EXPECT_EQ(r.components, 1);
  EXPECT_EQ(r.closed_components_flipped, 0);
  EXPECT_EQ(m.faces, good.faces);

  for (auto& f : m.faces) std::swap(f[1], f[2]);  // all inward
  r = orient_consistently(m);
  EXPECT_EQ(r.faces_flipped, 0);
  EXPECT_EQ(r.closed_components_flipped, 1);
  EXPECT_EQ(m.faces, good.faces);
}

TEST(MeshRepair, OrientTurnsAnInwardDomeButLeavesAFlatPatch) {
  const TriMesh dome = test::hemisphere(4.0, 6, 24);
  TriMesh m = dome;
  for (auto& f : m.faces) std::swap(f[1], f[2]);
  OrientResult r = orient_consistently(m);
  EXPECT_EQ(r.open_components_flipped, 1);
  EXPECT_EQ(m.faces, dome.faces);

  TriMesh down = test::grid(10.0, 4);
  for (auto& f : down.faces) std::swap(f[1], f[2]);
  const TriMesh before = down;
  r = orient_consistently(down);
  EXPECT_EQ(r.open_components_flipped, 0);
  EXPECT_EQ(down.faces, before.faces);
  OrientOptions no_open;
  no_open.outward_open = false;
  TriMesh m2 = dome;
  for (auto& f : m2.faces) std::swap(f[1], f[2]);
  EXPECT_EQ(orient_consistently(m2, no_open).open_components_flipped, 0);
}

TEST(MeshRepair, MoebiusStripIsReportedNonOrientable) {
  TriMesh m = moebius(20);
  ASSERT_TRUE(count_non_manifold(m).manifold());
  const TriMesh before = m;
  const OrientResult r = orient_consistently(m);
  EXPECT_EQ(r.non_orientable_components, 1);
  EXPECT_EQ(r.faces_flipped, 0);
  EXPECT_EQ(m.faces, before.faces);
}

TEST(MeshRepair, LargestComponentIsKept) {
  const TriMesh small = test::icosphere(1.0, 0, Vec3(10, 0, 0));       // 20 faces
  const TriMesh big = test::icosphere(1.0, 1);                         // 80 faces
  const TriMesh tiny = test::box(Vec3(-5, -5, -5), Vec3(-4, -4, -4));  // 12 faces
  TriMesh m = test::concatenate(test::concatenate(small, big), tiny);
  EXPECT_EQ(component_face_counts(m), (std::vector<int>{80, 20, 12}));
  const ComponentResult r = keep_largest_component(m);
  EXPECT_EQ(r.components(), 3);
  EXPECT_EQ(r.faces_dropped, 32);
  EXPECT_EQ(m.num_faces(), 80);
  EXPECT_EQ(drop_unused_vertices(m), small.num_vertices() + tiny.num_vertices());
  EXPECT_EQ(m.num_vertices(), big.num_vertices());
  EXPECT_EQ(m.faces, big.faces);
}

TEST(MeshRepair, DropUnusedVerticesReindexes) {
  TriMesh m;
  m.vertices = {{9, 9, 9}, {0, 0, 0}, {8, 8, 8}, {1, 0, 0}, {0, 1, 0}};
  m.faces = {{1, 3, 4}};
  EXPECT_EQ(drop_unused_vertices(m), 2);
  EXPECT_EQ(m.faces[0], (Triangle{0, 1, 2}));
  EXPECT_EQ(m.vertices[2], Vec3(0, 1, 0));
}

}  // namespace
}  // namespace crownlink
