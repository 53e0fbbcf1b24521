// Picking: ray–triangle and ray–mesh hits, barycentrics, nearest vertex, interpolation, the section's
// clip plane; and the colour maps and line batches the viewer draws with.
#include <crownlink/viewer/camera.h>
#include <crownlink/viewer/colormap.h>
#include <crownlink/viewer/line_geometry.h>
#include <crownlink/viewer/mesh_arrays.h>
#include <crownlink/viewer/picking.h>

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <tuple>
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
  // The range's ends in either order give the same colours.
  for (float value : {0.5f, 1.0f, 1.2f, 1.5f, 2.2f})
    EXPECT_EQ(cv::range_color(value, 1.5f, 1.0f), cv::range_color(value, 1.0f, 1.5f)) << value;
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

TEST(Picking, AClipPlaneLetsTheRayPassToWhatTheSectionKeeps) {
  Cube cube;
  const cv::Ray ray{{0.8f, 0.3f, 5.0f}, {0, 0, -1}};
  // The section keeps z <= 0.5 (−z + 0.5 >= 0): the top face is cut away, the ray reaches the bottom.
  const auto hit = cv::pick_mesh(ray, cube.p, cube.idx, glm::vec4(0, 0, -1, 0.5f));
  ASSERT_TRUE(hit.has_value());
  EXPECT_NEAR(hit->point.z, 0.0f, 1e-5f);
  EXPECT_TRUE(hit->face == 0 || hit->face == 1);
  // A plane keeping everything the ray meets changes nothing; one keeping nothing of it misses.
  EXPECT_NEAR(cv::pick_mesh(ray, cube.p, cube.idx, glm::vec4(0, 0, 1, 10.0f))->point.z, 1.0f, 1e-5f);
  EXPECT_FALSE(cv::pick_mesh(ray, cube.p, cube.idx, glm::vec4(1, 0, 0, -0.9f)).has_value());
}

TEST(Colormap, UndercutColoursRunFromOrangeToMagenta) {
  EXPECT_EQ(cv::undercut_color(0.0f), cv::kShallowUndercutColor);
  EXPECT_EQ(cv::undercut_color(0.5f), cv::kDeepUndercutColor);
  EXPECT_EQ(cv::undercut_color(3.0f), cv::kDeepUndercutColor);  // saturates
  const glm::vec3 mid = cv::undercut_color(0.25f);
  EXPECT_NEAR(mid.b, 0.5f * (cv::kShallowUndercutColor.b + cv::kDeepUndercutColor.b), 1e-6f);
  // Neither an in-range green nor a too-thick blue: red leads, and green is the least channel when deep.
  EXPECT_GT(cv::kDeepUndercutColor.r, cv::kDeepUndercutColor.g + 0.5f);
  EXPECT_GT(cv::kShallowUndercutColor.r, cv::kShallowUndercutColor.b + 0.5f);
}

TEST(LineGeometry, PlaneSectionOfASphereIsOneClosedCircle) {
  // A UV sphere of radius 2 cut at z = 0.7 (between its rings): a circle of radius sqrt(4 − 0.49).
  const float r = 2.0f;
  const int rings = 40, segments = 80;
  std::vector<glm::vec3> p{{0, 0, r}, {0, 0, -r}};
  for (int i = 1; i < rings; ++i)
    for (int j = 0; j < segments; ++j) {
      const float th = 3.14159265f * static_cast<float>(i) / rings, ph = 6.2831853f * static_cast<float>(j) / segments;
      p.emplace_back(r * std::sin(th) * std::cos(ph), r * std::sin(th) * std::sin(ph), r * std::cos(th));
    }
  auto at = [&](int i, int j) { return static_cast<std::uint32_t>(2 + (i - 1) * segments + (j % segments)); };
  std::vector<std::uint32_t> idx;
  for (int j = 0; j < segments; ++j) {
    idx.insert(idx.end(), {0u, at(1, j), at(1, j + 1)});
    idx.insert(idx.end(), {1u, at(rings - 1, j + 1), at(rings - 1, j)});
    for (int i = 1; i + 1 < rings; ++i) {
      idx.insert(idx.end(), {at(i, j), at(i + 1, j), at(i + 1, j + 1)});
      idx.insert(idx.end(), {at(i, j), at(i + 1, j + 1), at(i, j + 1)});
    }
  }
  std::vector<glm::vec4> colors;  // red = height: the section's ends are coloured by their height
  colors.reserve(p.size());
  for (const glm::vec3& q : p) colors.emplace_back(q.z, 0, 0, 1);
  std::vector<cv::LineVertex> v;
  const int n = cv::append_plane_section(v, p, idx, {0, 0, 0.7f}, {0, 0, 1}, colors, {1, 1, 1, 1});
  ASSERT_EQ(v.size(), 2u * static_cast<std::size_t>(n));
  EXPECT_EQ(n, 2 * segments);  // one band of quads is cut, two triangles each
  float length = 0.0f;
  std::map<std::tuple<float, float, float>, int> ends;  // every end shared by exactly two segments
  for (std::size_t k = 0; k < v.size(); ++k) {
    EXPECT_NEAR(v[k].position.z, 0.7f, 1e-5f);
    EXPECT_NEAR(v[k].color.r, 0.7f, 1e-5f);
    EXPECT_LE(std::hypot(v[k].position.x, v[k].position.y), std::sqrt(r * r - 0.49f) + 1e-4f);
    ++ends[{v[k].position.x, v[k].position.y, v[k].position.z}];
    if (k % 2 == 1) length += glm::length(v[k].position - v[k - 1].position);
  }
  for (const auto& [point, count] : ends) EXPECT_EQ(count, 2);
  EXPECT_NEAR(length, 2.0f * 3.14159265f * std::sqrt(r * r - 0.49f), 0.01f * length);
  // Without colours for every position, the one colour; a plane missing the sphere adds nothing.
  v.clear();
  cv::append_plane_section(v, p, idx, {0, 0, 0.7f}, {0, 0, 1}, {}, {0, 1, 1, 1});
  EXPECT_EQ(v.front().color, glm::vec4(0, 1, 1, 1));
  EXPECT_EQ(cv::append_plane_section(v, p, idx, {0, 0, 2.5f}, {0, 0, 1}, {}, {1, 1, 1, 1}), 0);
}
