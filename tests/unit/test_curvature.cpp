#include <crownlink/core/exceptions.h>
#include <crownlink/geometry/curvature.h>
#include <crownlink/mesh/mesh_topology.h>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <numeric>
#include <random>

#include "test_helpers.h"
#include "test_helpers_frame.h"

using namespace crownlink;

namespace {
double total_area(const TriMesh& m) {
  double a = 0;
  for (const auto& f : m.faces)
    a += 0.5 * (m.vertices[f[1]] - m.vertices[f[0]]).cross(m.vertices[f[2]] - m.vertices[f[0]]).norm();
  return a;
}
double sum(const std::vector<double>& v) {
  return std::accumulate(v.begin(), v.end(), 0.0);
}
}  // namespace

TEST(Curvature, SphereOfRadiusRHasKOneOverRSquaredWithinTwoPercent) {
  const double r = 3.0;
  const TriMesh m = test::icosphere(r, 4);
  const MeshTopology t(m);
  const GaussianCurvature g = gaussian_curvature(m, t);
  for (int v = 0; v < m.num_vertices(); ++v) EXPECT_NEAR(g.k[v] * r * r, 1.0, 0.02) << "vertex " << v;
}

TEST(Curvature, PlaneInteriorIsFlatAndBoundaryCarriesTheTurningAngle) {
  const int n = 8;
  const TriMesh m = test::grid(4.0, n);
  const MeshTopology t(m);
  const GaussianCurvature g = gaussian_curvature(m, t);
  int corners = 0;
  for (int v = 0; v < m.num_vertices(); ++v) {
    if (!t.is_boundary_vertex(v)) {
      EXPECT_NEAR(g.k[v], 0.0, 1e-12);
      continue;
    }
    // π − Σθ: π/2 at the four corners, 0 along the straight sides.
    const bool corner = t.neighbors(v).size() <= 3;
    corners += corner;
    EXPECT_NEAR(g.angle_defect[v], corner ? std::numbers::pi / 2 : 0.0, 1e-12) << "vertex " << v;
  }
  EXPECT_EQ(corners, 4);
}

TEST(Curvature, GaussBonnetHoldsExactlyOnClosedMeshes) {
  for (const TriMesh& m : {test::icosphere(2.0, 3), test::box({0, 0, 0}, {1, 2, 3}, 4),
                           test::concatenate(test::icosphere(1.0, 1), test::icosphere(1.0, 2, {5, 0, 0}))}) {
    const MeshTopology t(m);
    const GaussianCurvature g = gaussian_curvature(m, t);
    const int chi = m.num_vertices() - t.num_edges() + m.num_faces();
    double integral = 0;
    for (int v = 0; v < m.num_vertices(); ++v) integral += g.k[v] * g.area[v];
    EXPECT_NEAR(integral, 2.0 * std::numbers::pi * chi, 1e-9);
    EXPECT_NEAR(sum(g.angle_defect), 2.0 * std::numbers::pi * chi, 1e-9);
  }
}

TEST(Curvature, GaussBonnetWithGeodesicBoundaryTermOnAnOpenCrown) {
  // Hemisphere: a disc (χ = 1); interior 2π−Σθ plus boundary π−Σθ sum to 2π.
  const TriMesh m = test::hemisphere(4.0, 10, 40);
  const MeshTopology t(m);
  const GaussianCurvature g = gaussian_curvature(m, t);
  EXPECT_NEAR(sum(g.angle_defect), 2.0 * std::numbers::pi, 1e-9);
}

TEST(Curvature, MixedAreasTileTheSurfaceIncludingObtuseTriangles) {
  TriMesh m = test::grid(5.0, 12);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> jitter(-0.17, 0.17);  // many obtuse triangles at spacing 0.42
  const MeshTopology t(m);
  int obtuse = 0;
  for (int v = 0; v < m.num_vertices(); ++v)
    if (!t.is_boundary_vertex(v)) m.vertices[v] += Vec3(jitter(rng), jitter(rng), jitter(rng));
  for (const auto& f : m.faces)
    for (int i = 0; i < 3; ++i)
      obtuse += (m.vertices[f[(i + 1) % 3]] - m.vertices[f[i]]).dot(m.vertices[f[(i + 2) % 3]] - m.vertices[f[i]]) < 0;
  ASSERT_GT(obtuse, 20);
  const auto area = mixed_voronoi_areas(m);
  EXPECT_NEAR(sum(area), total_area(m), 1e-9 * total_area(m));
  for (double a : area) EXPECT_GT(a, 0.0);
}

TEST(Curvature, ObtuseTriangleSplitsHalfAndQuarters) {
  TriMesh m;
  m.vertices = {{0, 0, 0}, {4, 0, 0}, {2, 0.5, 0}};  // obtuse at vertex 2
  m.faces = {{0, 1, 2}};
  const auto area = mixed_voronoi_areas(m);
  const double a = 0.5 * 4 * 0.5;
  EXPECT_DOUBLE_EQ(area[2], a / 2);
  EXPECT_DOUBLE_EQ(area[0], a / 4);
  EXPECT_DOUBLE_EQ(area[1], a / 4);
}

TEST(Curvature, RightAndEquilateralTrianglesUseTrueVoronoiCells) {
  TriMesh eq;
  eq.vertices = {{0, 0, 0}, {1, 0, 0}, {0.5, std::sqrt(3.0) / 2, 0}};
  eq.faces = {{0, 1, 2}};
  const auto a = mixed_voronoi_areas(eq);
  for (double x : a) EXPECT_NEAR(x, std::sqrt(3.0) / 12, 1e-15);
  TriMesh right;  // right angle at 0: circumcentre at the hypotenuse midpoint, cells 1/2, 1/4, 1/4
  right.vertices = {{0, 0, 0}, {2, 0, 0}, {0, 2, 0}};
  right.faces = {{0, 1, 2}};
  const auto b = mixed_voronoi_areas(right);
  EXPECT_NEAR(b[0], 1.0, 1e-15);
  EXPECT_NEAR(b[1], 0.5, 1e-15);
  EXPECT_NEAR(b[2], 0.5, 1e-15);
}

TEST(Curvature, IsolatedVertexHasZeroCurvatureAndArea) {
  TriMesh m = test::icosphere(1.0, 1);
  m.vertices.emplace_back(9, 9, 9);
  const MeshTopology t(m);
  const GaussianCurvature g = gaussian_curvature(m, t);
  EXPECT_EQ(g.k.back(), 0.0);
  EXPECT_EQ(g.area.back(), 0.0);
}

TEST(Curvature, SmoothedFieldKeepsConstantsAndTheSphereValue) {
  const double r = 2.0;
  const TriMesh m = test::icosphere(r, 4);
  const MeshTopology t(m);
  const GaussianCurvature g = gaussian_curvature(m, t);
  const std::vector<double> ones(m.vertices.size(), 1.0);
  for (double x : smooth_vertex_field(m, t, ones, g.area, {0.5})) EXPECT_NEAR(x, 1.0, 1e-12);
  const auto s = smooth_vertex_field(m, t, g.k, g.area, {0.5});
  for (double k : s) EXPECT_NEAR(k * r * r, 1.0, 0.01);
}

TEST(Curvature, SmoothingSuppressesAVertexSpike) {
  TriMesh m = test::grid(6.0, 30);  // spacing 0.2 mm
  const MeshTopology t(m);
  const int centre = 15 * 31 + 15;
  m.vertices[centre].z() = 0.1;  // a 0.1 mm scanner spike
  const GaussianCurvature g = gaussian_curvature(m, t);
  const auto s = smooth_vertex_field(m, t, g.k, g.area, {0.6});
  EXPECT_GT(std::abs(g.k[centre]), 5.0);
  // The spike's positive defect and its ring's negative defects cancel over the disc (Gauss–Bonnet).
  EXPECT_LT(std::abs(s[centre]), 0.1 * std::abs(g.k[centre]));
}

TEST(Curvature, SmoothingRejectsBadInput) {
  const TriMesh m = test::grid(1.0, 2);
  const MeshTopology t(m);
  EXPECT_THROW((void)smooth_vertex_field(m, t, {1.0}, {1.0}), InputError);
  const std::vector<double> f(m.vertices.size(), 0.0);
  EXPECT_THROW((void)smooth_vertex_field(m, t, f, f, {-1.0}), InputError);
  EXPECT_THROW((void)smooth_vertex_field(m, t, f, f, {0.5}, {99}), InputError);
}
