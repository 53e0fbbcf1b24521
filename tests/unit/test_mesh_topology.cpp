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
