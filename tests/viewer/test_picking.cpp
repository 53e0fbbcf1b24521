// Picking: ray–triangle and ray–mesh hits, barycentrics, nearest vertex, interpolation.
#include <crownlink/viewer/camera.h>
#include <crownlink/viewer/colormap.h>
#include <crownlink/viewer/line_geometry.h>
#include <crownlink/viewer/mesh_arrays.h>
#include <crownlink/viewer/picking.h>

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace cv = crownlink::viewer;

namespace {

/// A unit cube [0,1]^3 made of 12 outward triangles.
struct Cube {
  std::vector<glm::vec3> p{{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
  std::vector<std::uint32_t> idx{0, 2, 1, 0, 3, 2, 4, 5, 6, 4, 6, 7, 0, 1, 5, 0, 5, 4,
                                 2, 3, 7, 2, 7, 6, 1, 2, 6, 1, 6, 5, 3, 0, 4, 3, 4, 7};
};

}  // namespace

TEST(Picking, TriangleHitAndMiss) {
  const glm::vec3 a(0, 0, 0), b(2, 0, 0), c(0, 2, 0);
  cv::Ray down{{0.5f, 0.5f, 3.0f}, {0, 0, -1}};
  auto h = cv::intersect_triangle(down, a, b, c);
  ASSERT_TRUE(h.has_value());
  EXPECT_NEAR(h->t, 3.0f, 1e-5f);
  EXPECT_NEAR(h->u, 0.25f, 1e-5f);
  EXPECT_NEAR(h->v, 0.25f, 1e-5f);
  // From below (back side) also hits.
  cv::Ray up{{0.5f, 0.5f, -1.0f}, {0, 0, 1}};
  EXPECT_TRUE(cv::intersect_triangle(up, a, b, c).has_value());
  // Outside.
  cv::Ray miss{{1.5f, 1.5f, 3.0f}, {0, 0, -1}};
  EXPECT_FALSE(cv::intersect_triangle(miss, a, b, c).has_value());
  // Behind the origin.
  cv::Ray away{{0.5f, 0.5f, 3.0f}, {0, 0, 1}};
  EXPECT_FALSE(cv::intersect_triangle(away, a, b, c).has_value());
}

TEST(Picking, NearestHitOnCube) {
  Cube cube;
  cv::Ray ray{{0.8f, 0.3f, 5.0f}, {0, 0, -1}};
  auto hit = cv::pick_mesh(ray, cube.p, cube.idx);
  ASSERT_TRUE(hit.has_value());
  EXPECT_NEAR(hit->t, 4.0f, 1e-5f);  // the top face z = 1, not the bottom
  EXPECT_NEAR(hit->point.z, 1.0f, 1e-5f);
  EXPECT_TRUE(hit->face == 2 || hit->face == 3);
  // Barycentrics reproduce the point.
  const std::size_t f = static_cast<std::size_t>(hit->face) * 3;
  const glm::vec3 q = hit->barycentric[0] * cube.p[cube.idx[f]] + hit->barycentric[1] * cube.p[cube.idx[f + 1]] +
                      hit->barycentric[2] * cube.p[cube.idx[f + 2]];
  EXPECT_NEAR(glm::length(q - hit->point), 0.0f, 1e-5f);
  EXPECT_NEAR(hit->barycentric[0] + hit->barycentric[1] + hit->barycentric[2], 1.0f, 1e-5f);
  EXPECT_EQ(hit->nearest_vertex, 5);  // (1, 0, 1)
}

TEST(Picking, MissReturnsNothing) {
  Cube cube;
  cv::Ray ray{{3.0f, 3.0f, 5.0f}, {0, 0, -1}};
  EXPECT_FALSE(cv::pick_mesh(ray, cube.p, cube.idx).has_value());
  EXPECT_FALSE(cv::pick_mesh(ray, {}, {}).has_value());
}

TEST(Picking, BadIndicesAreSkipped) {
  Cube cube;
  std::vector<std::uint32_t> idx = cube.idx;
  idx[7] = 99;  // break face 2
  cv::Ray ray{{0.8f, 0.3f, 5.0f}, {0, 0, -1}};
  auto hit = cv::pick_mesh(ray, cube.p, idx);
  ASSERT_TRUE(hit.has_value());
  EXPECT_NE(hit->face, 2);
}

TEST(Picking, CameraRayHitsSphereMeshUnderCursor) {
  // An octahedron centred at the origin, seen through the camera: the pixel of a vertex picks that vertex.
  std::vector<glm::vec3> p{{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  std::vector<std::uint32_t> idx{0, 2, 4, 2, 1, 4, 1, 3, 4, 3, 0, 4, 2, 0, 5, 1, 2, 5, 3, 1, 5, 0, 3, 5};
  for (auto proj : {cv::Projection::Perspective, cv::Projection::Orthographic}) {
    cv::Camera cam;
    cam.set_viewport(640, 480);
    cam.set_projection(proj);
    cam.fit({0, 0, 0}, 1.0f);
    cam.orbit(40.0f, 25.0f);
    // Aim at a point on face (0, 2, 4): x + y + z = 1.
    const glm::vec3 on_face(0.6f, 0.25f, 0.15f);
    const glm::vec3 px = cam.project(on_face);
    auto hit = cv::pick_mesh(cam.ray_from_pixel(px.x, px.y), p, idx);
    ASSERT_TRUE(hit.has_value());
    if (glm::dot(on_face, -cam.forward()) > 0.0f) {  // the face is toward the camera
      EXPECT_EQ(hit->face, 0);
      EXPECT_NEAR(glm::length(hit->point - on_face), 0.0f, 2e-3f);
      EXPECT_EQ(hit->nearest_vertex, 0);
    }
  }
}

TEST(Picking, InterpolateAndNearestVertex) {
  Cube cube;
  std::vector<float> values(8);
  for (std::size_t i = 0; i < 8; ++i) values[i] = cube.p[i].x * 10.0f;  // linear in x
  cv::Ray ray{{0.8f, 0.3f, 5.0f}, {0, 0, -1}};
  auto hit = cv::pick_mesh(ray, cube.p, cube.idx);
  ASSERT_TRUE(hit.has_value());
  EXPECT_NEAR(cv::interpolate_at(*hit, values, cube.idx), 8.0f, 1e-4f);
  EXPECT_EQ(cv::nearest_vertex(cube.p, {0.9f, 0.9f, 0.1f}), 2);
  EXPECT_EQ(cv::nearest_vertex({}, {0, 0, 0}), -1);
}

TEST(MeshArrays, NormalsPointOutOfTheCube) {
  Cube cube;
  const auto n = cv::compute_vertex_normals(cube.p, cube.idx);
  ASSERT_EQ(n.size(), 8u);
  for (std::size_t i = 0; i < 8; ++i) {
    EXPECT_NEAR(glm::length(n[i]), 1.0f, 1e-5f);
    EXPECT_GT(glm::dot(n[i], cube.p[i] - glm::vec3(0.5f)), 0.0f);
  }
  const auto b = cv::bounds_of(cube.p);
  EXPECT_NEAR(b.radius(), std::sqrt(3.0f) / 2.0f, 1e-5f);
}

TEST(Colormap, RangeFamilies) {
  // Below: red dominates; in range: green dominates; above: blue dominates; NaN grey.
  const glm::vec3 thin = cv::range_color(0.5f, 1.0f, 1.5f);
  const glm::vec3 ok_lo = cv::range_color(1.0f, 1.0f, 1.5f);
  const glm::vec3 ok_hi = cv::range_color(1.5f, 1.0f, 1.5f);
  const glm::vec3 thick = cv::range_color(2.2f, 1.0f, 1.5f);
  EXPECT_GT(thin.r, thin.g + 0.3f);
  EXPECT_GT(ok_lo.g, ok_lo.r);
  EXPECT_GT(ok_hi.g, ok_hi.b);
  EXPECT_GT(thick.b, thick.r + 0.3f);
  EXPECT_TRUE(std::isnan(std::nanf("")) && cv::range_color(std::nanf(""), 1, 2) == cv::kNoValueColor);
}

TEST(LineGeometry, BoxAndLattice) {
  std::vector<cv::LineVertex> v;
  cv::FrameAxes f;
  cv::append_box(v, f, {0, 0, 0}, {1, 2, 3}, {1, 1, 1, 1});
  EXPECT_EQ(v.size(), 24u);
  v.clear();
  const auto pts = cv::regular_lattice(f, {0, 0, 0}, {1, 1, 1}, 2, 3, 4);
  EXPECT_EQ(pts.size(), 3u * 4u * 5u);
  cv::append_lattice(v, pts, 2, 3, 4, {1, 1, 1, 1});
  // Edges: 2*4*5 + 3*3*5 + 3*4*4 = 40 + 45 + 48.
  EXPECT_EQ(v.size(), 2u * (40u + 45u + 48u));
}
