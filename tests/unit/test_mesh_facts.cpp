// Mesh facts on shapes with known answers.
#include <crownlink/core/json.h>
#include <crownlink/mesh/mesh_facts.h>
#include <crownlink/mesh/mesh_io.h>

#include <gtest/gtest.h>

#include <cmath>

#include "test_helpers.h"

namespace crownlink {
namespace {

TEST(MeshFacts, CubeIsAClosedWatertightSphereTopology) {
  const TriMesh m = test::box(Vec3(1, 2, 3), Vec3(3, 5, 7), 3);  // 2 x 3 x 4 mm
  const MeshFacts f = compute_facts(m);
  EXPECT_EQ(f.num_faces, 6 * 9 * 2);
  EXPECT_EQ(f.num_vertices, 6 * 9 + 2);  // 6n² + 2 for n x n quads per side
  EXPECT_EQ(f.euler_characteristic, 2);
  EXPECT_EQ(f.num_edges, f.num_vertices + f.num_faces - 2);
  EXPECT_TRUE(f.closed);
  EXPECT_TRUE(f.manifold);
  EXPECT_TRUE(f.orientation_consistent);
  EXPECT_TRUE(f.watertight);
  EXPECT_TRUE(f.boundary_loops.empty());
  EXPECT_EQ(f.boundary_edges, 0);
  EXPECT_EQ(f.components, 1);
  ASSERT_TRUE(f.has_volume);
  EXPECT_NEAR(f.volume, 24.0, 1e-12);
  EXPECT_NEAR(f.surface_area, 2 * (6.0 + 8.0 + 12.0), 1e-12);
  EXPECT_EQ(f.bbox_min, Vec3(1, 2, 3));
  EXPECT_EQ(f.bbox_max, Vec3(3, 5, 7));
  EXPECT_NEAR(f.bbox_diagonal, std::sqrt(4.0 + 9.0 + 16.0), 1e-12);
  EXPECT_NEAR(f.shortest_edge_length, 2.0 / 3.0, 1e-12);
  // The longest edge is a quad diagonal on the 3 x 4 sides: hypot(1, 4/3).
  EXPECT_NEAR(f.longest_edge_length, std::hypot(1.0, 4.0 / 3.0), 1e-12);
  EXPECT_GT(f.mean_edge_length, f.shortest_edge_length);
  EXPECT_LT(f.mean_edge_length, f.longest_edge_length);
}

TEST(MeshFacts, InwardCubeHasNegativeVolume) {
  TriMesh m = test::box(Vec3(0, 0, 0), Vec3(2, 2, 2));
  for (auto& f : m.faces) std::swap(f[1], f[2]);
  const MeshFacts f = compute_facts(m);
  EXPECT_TRUE(f.watertight);
  EXPECT_NEAR(f.volume, -8.0, 1e-12);
}

TEST(MeshFacts, IcosphereVolumeAndAreaApproachTheBall) {
  const double r = 5.0;
  const MeshFacts f = compute_facts(test::icosphere(r, 4));
  EXPECT_NEAR(f.volume, 4.0 / 3.0 * M_PI * r * r * r, 0.01 * 4.0 / 3.0 * M_PI * r * r * r);
  EXPECT_NEAR(f.surface_area, 4.0 * M_PI * r * r, 0.01 * 4.0 * M_PI * r * r);
  EXPECT_LT(f.volume, 4.0 / 3.0 * M_PI * r * r * r);  // inscribed polyhedron
  EXPECT_EQ(f.euler_characteristic, 2);
}

TEST(MeshFacts, HemisphereHasOneMarginLoopOfKnownLength) {
  const double r = 4.0;
  const int segments = 64;
  const MeshFacts f = compute_facts(test::hemisphere(r, 10, segments));
  ASSERT_EQ(f.boundary_loops.size(), 1u);
  EXPECT_EQ(f.boundary_loops[0].vertex_count, segments);
  EXPECT_EQ(f.boundary_edges, segments);
  // The inscribed 64-gon: 2·n·r·sin(π/n), within 0.1 % of 2πr.
  EXPECT_NEAR(f.boundary_loops[0].length, 2.0 * segments * r * std::sin(M_PI / segments), 1e-9);
  EXPECT_NEAR(f.boundary_loops[0].length, 2.0 * M_PI * r, 0.001 * 2.0 * M_PI * r);
  EXPECT_FALSE(f.closed);
  EXPECT_FALSE(f.watertight);
  EXPECT_FALSE(f.has_volume);
  EXPECT_TRUE(f.manifold);
  EXPECT_EQ(f.euler_characteristic, 1);  // a disc
}

TEST(MeshFacts, GridIsADiscWithASquareLoop) {
  const MeshFacts f = compute_facts(test::grid(6.0, 3));
  ASSERT_EQ(f.boundary_loops.size(), 1u);
  EXPECT_EQ(f.boundary_loops[0].vertex_count, 12);
  EXPECT_NEAR(f.boundary_loops[0].length, 24.0, 1e-12);
  EXPECT_NEAR(f.surface_area, 36.0, 1e-12);
  EXPECT_EQ(f.bbox_size, Vec3(6, 6, 0));
}

TEST(MeshFacts, TwoDisjointCubesAreTwoComponentsAndTheLargestIsKeptOnReading) {
  const TriMesh a = test::box(Vec3(0, 0, 0), Vec3(10, 10, 10), 2);
  const TriMesh b = test::box(Vec3(20, 0, 0), Vec3(21, 1, 1), 1);
  const TriMesh both = test::concatenate(b, a);
  const MeshFacts f = compute_facts(both);
  EXPECT_EQ(f.components, 2);
  EXPECT_EQ(f.euler_characteristic, 4);
  EXPECT_NEAR(f.volume, 1001.0, 1e-9);

  const std::string path = test::temp_dir() + "/two.ply";
  write_ply(both, path);
  const ReadResult r = read_mesh(path);
  const MeshFacts g = compute_facts(r.mesh);
  EXPECT_EQ(g.components, 1);
  EXPECT_NEAR(g.volume, 1000.0, 1e-9);
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_NE(r.warnings[0].find("2 separate components"), std::string::npos) << r.warnings[0];
}

TEST(MeshFacts, BowTieIsNotVertexManifold) {
  TriMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {-1, 0, 0}, {-1, -1, 0}};
  m.faces = {{0, 1, 2}, {0, 3, 4}};
  const MeshFacts f = compute_facts(m);
  EXPECT_TRUE(f.edge_manifold);
  EXPECT_FALSE(f.vertex_manifold);
  EXPECT_FALSE(f.manifold);
  EXPECT_EQ(f.non_manifold_vertices, 1);
  EXPECT_EQ(f.components, 1);  // vertex-connected
  // Vertex 0 has two incoming and two outgoing boundary edges: no loop is traced through it.
  EXPECT_EQ(f.boundary_edges, 6);
}

TEST(MeshFacts, FlippedFaceAndFinAreSeen) {
  TriMesh m = test::box(Vec3(0, 0, 0), Vec3(1, 1, 1));
  std::swap(m.faces[4][1], m.faces[4][2]);
  MeshFacts f = compute_facts(m);
  EXPECT_FALSE(f.orientation_consistent);
  EXPECT_TRUE(f.closed);
  EXPECT_FALSE(f.watertight);
  EXPECT_FALSE(f.has_volume);

  m = test::box(Vec3(0, 0, 0), Vec3(1, 1, 1));
  m.vertices.emplace_back(0.5, 0.5, 0.5);
  m.faces.push_back({m.faces[0][1], m.faces[0][0], 8});
  f = compute_facts(m);
  EXPECT_FALSE(f.edge_manifold);
  EXPECT_EQ(f.non_manifold_edges, 1);
  EXPECT_FALSE(f.watertight);
}

TEST(MeshFacts, DegenerateAndUnusedAreCounted) {
  TriMesh m = test::grid(1.0, 1);
  m.vertices.emplace_back(5, 5, 5);
  m.faces.push_back({0, 0, 1});
  const MeshFacts f = compute_facts(m);
  EXPECT_EQ(f.unused_vertices, 1);
  EXPECT_EQ(f.degenerate_faces, 1);
  EXPECT_EQ(f.bbox_max, Vec3(1, 1, 0));  // the unused vertex is not in the box
}

TEST(MeshFacts, AClosedMeshWithAFaceOfRepeatedCornersIsNotWatertight) {
  // A face {a, a, b} across the cube's body (a and b opposite corners) adds the edge ab, used twice by
  // it and in both directions: the mesh stays closed, manifold and consistently oriented, but a face of
  // zero area is no part of a solid's surface.
  TriMesh m = test::box(Vec3(0, 0, 0), Vec3(1, 1, 1), 1);
  int a = -1, b = -1;
  for (int v = 0; v < m.num_vertices(); ++v) {
    if (m.vertices[static_cast<size_t>(v)] == Vec3(0, 0, 0)) a = v;
    if (m.vertices[static_cast<size_t>(v)] == Vec3(1, 1, 1)) b = v;
  }
  ASSERT_GE(a, 0);
  ASSERT_GE(b, 0);
  m.faces.push_back({a, a, b});
  const MeshFacts f = compute_facts(m);
  EXPECT_EQ(f.degenerate_faces, 1);
  EXPECT_TRUE(f.closed);
  EXPECT_TRUE(f.manifold);
  EXPECT_TRUE(f.orientation_consistent);
  EXPECT_FALSE(f.watertight);
  EXPECT_FALSE(f.has_volume);
}

TEST(MeshFacts, EmptyMeshHasZeroFacts) {
  const MeshFacts f = compute_facts(TriMesh{});
  EXPECT_EQ(f.num_faces, 0);
  EXPECT_EQ(f.components, 0);
  EXPECT_FALSE(f.closed);
  EXPECT_FALSE(f.watertight);
}

TEST(MeshFacts, JsonHoldsEveryFact) {
  const MeshFacts f = compute_facts(test::hemisphere(4.0, 6, 32));
  const json::Value j = json::parse(json::dump(facts_to_json(f)));
  EXPECT_EQ(j.at("vertices").as_int(), f.num_vertices);
  EXPECT_EQ(j.at("faces").as_int(), f.num_faces);
  EXPECT_EQ(j.at("edges").as_int(), f.num_edges);
  EXPECT_EQ(j.at("euler_characteristic").as_int(), 1);
  ASSERT_EQ(j.at("boundary_loops").as_array().size(), 1u);
  EXPECT_EQ(j.at("boundary_loops").as_array()[0].at("edges").as_int(), 32);
  EXPECT_DOUBLE_EQ(j.at("boundary_loops").as_array()[0].at("length_mm").as_number(), f.boundary_loops[0].length);
  EXPECT_EQ(j.at("components").as_int(), 1);
  EXPECT_TRUE(j.at("manifold").at("edges").as_bool());
  EXPECT_TRUE(j.at("manifold").at("vertices").as_bool());
  EXPECT_TRUE(j.at("orientation_consistent").as_bool());
  EXPECT_FALSE(j.at("closed").as_bool());
  EXPECT_FALSE(j.at("watertight").as_bool());
  EXPECT_TRUE(j.at("volume_mm3").is_null());
  EXPECT_EQ(j.at("bbox").at("size").as_vec3(), f.bbox_size);
  EXPECT_DOUBLE_EQ(j.at("surface_area_mm2").as_number(), f.surface_area);
  EXPECT_DOUBLE_EQ(j.at("edge_length_mm").at("max").as_number(), f.longest_edge_length);

  const json::Value c = facts_to_json(compute_facts(test::box(Vec3(0, 0, 0), Vec3(2, 2, 2))));
  EXPECT_DOUBLE_EQ(c.at("volume_mm3").as_number(), 8.0);
}

}  // namespace
}  // namespace crownlink
