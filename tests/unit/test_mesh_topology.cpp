#include <crownlink/mesh/mesh_topology.h>

#include <gtest/gtest.h>

using namespace crownlink;

TEST(MeshTopology, SquareOfTwoTrianglesHasOneBoundaryLoopOfFour) {
  TriMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  m.faces = {{0, 1, 2}, {0, 2, 3}};
  MeshTopology t(m);
  EXPECT_EQ(t.num_edges(), 5);
  ASSERT_EQ(t.boundary_loops().size(), 1u);
  EXPECT_EQ(t.boundary_loops()[0].size(), 4u);
  EXPECT_EQ(t.neighbors(0).size(), 3u);
  EXPECT_EQ(t.neighbors(1).size(), 2u);
  EXPECT_EQ(t.vertex_faces(0).size(), 2u);
}

#include "test_helpers.h"

TEST(MeshTopology, ClosedSphereHasNoBoundaryAndEulerCharacteristicTwo) {
  const TriMesh m = test::icosphere(1.0, 2);
  MeshTopology t(m);
  EXPECT_TRUE(t.boundary_loops().empty());
  EXPECT_EQ(m.num_vertices() - t.num_edges() + m.num_faces(), 2);
}

TEST(MeshTopology, HemisphereMarginLoopHasSegmentsVertices) {
  const TriMesh m = test::hemisphere(5.0, 8, 32);
  MeshTopology t(m);
  ASSERT_EQ(t.boundary_loops().size(), 1u);
  EXPECT_EQ(t.boundary_loops()[0].size(), 32u);
}

TEST(MeshTopology, BoxIsClosed) {
  const TriMesh m = test::box({0, 0, 0}, {1, 2, 3}, 3);
  MeshTopology t(m);
  EXPECT_TRUE(t.boundary_loops().empty());
  EXPECT_EQ(m.num_vertices() - t.num_edges() + m.num_faces(), 2);
}

TEST(MeshTopology, GrowByRingsReachesExactlyTheVerticesWithinThatManyEdges) {
  // A 10 x 10 grid: from the centre vertex, k rings reach the vertices within k edges (the grid's
  // diagonals are edges too, one per square, so the count is not a Manhattan ball: compare with a BFS).
  const TriMesh m = test::grid(10.0, 10);
  const MeshTopology t(m);
  const int centre = 5 * 11 + 5;
  std::vector<int> hops(m.num_vertices(), -1);
  std::vector<int> queue = {centre};
  hops[centre] = 0;
  for (size_t q = 0; q < queue.size(); ++q)
    for (int w : t.neighbors(queue[q]))
      if (hops[w] < 0) {
        hops[w] = hops[queue[q]] + 1;
        queue.push_back(w);
      }
  for (int rings : {0, 1, 3}) {
    std::vector<char> mask(m.num_vertices(), 0);
    mask[centre] = 1;
    t.grow_by_rings(mask, rings);
    for (int v = 0; v < m.num_vertices(); ++v) EXPECT_EQ(mask[v] != 0, hops[v] <= rings) << "vertex " << v;
  }
}
