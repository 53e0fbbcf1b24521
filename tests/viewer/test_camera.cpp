// Camera math: rays from pixels, orbit, pan, zoom toward the cursor, fit, standard views.
#include <crownlink/viewer/camera.h>

#include <glm/gtc/matrix_transform.hpp>
#include <gtest/gtest.h>

namespace cv = crownlink::viewer;

namespace {

void expect_near(const glm::vec3& a, const glm::vec3& b, float tol) {
  EXPECT_NEAR(a.x, b.x, tol);
  EXPECT_NEAR(a.y, b.y, tol);
  EXPECT_NEAR(a.z, b.z, tol);
}

cv::Camera make_camera(cv::Projection p) {
  cv::Camera cam;
  cam.set_viewport(1280, 800);
  cam.set_projection(p);
  cam.fit(glm::vec3(1.0f, 2.0f, 3.0f), 6.0f);
  return cam;
}

}  // namespace

TEST(Camera, CenterPixelRayPassesThroughTarget) {
  for (auto p : {cv::Projection::Perspective, cv::Projection::Orthographic}) {
    cv::Camera cam = make_camera(p);
    cam.orbit(37.0f, -12.0f);
    const cv::Ray ray = cam.ray_from_pixel(640.0f, 400.0f);
    EXPECT_NEAR(glm::length(ray.direction), 1.0f, 1e-5f);
    expect_near(ray.direction, cam.forward(), 1e-4f);
    // Distance from the target to the ray.
    const glm::vec3 d = cam.target() - ray.origin;
    const glm::vec3 off = d - glm::dot(d, ray.direction) * ray.direction;
    EXPECT_LT(glm::length(off), 1e-3f);
  }
}

TEST(Camera, RayFromPixelRoundTripsWithProject) {
  for (auto p : {cv::Projection::Perspective, cv::Projection::Orthographic}) {
    cv::Camera cam = make_camera(p);
    cam.orbit(-80.0f, 45.0f);
    for (glm::vec2 px : {glm::vec2(0, 0), glm::vec2(1279, 799), glm::vec2(100, 650), glm::vec2(900.5f, 33.25f)}) {
      const cv::Ray ray = cam.ray_from_pixel(px.x, px.y);
      const glm::vec3 q = ray.at(cam.distance());
      const glm::vec3 back = cam.project(q);
      EXPECT_NEAR(back.x, px.x, 0.05f);
      EXPECT_NEAR(back.y, px.y, 0.05f);
    }
  }
}

TEST(Camera, OrthographicRaysAreParallel) {
  cv::Camera cam = make_camera(cv::Projection::Orthographic);
  const cv::Ray a = cam.ray_from_pixel(10.0f, 10.0f);
  const cv::Ray b = cam.ray_from_pixel(1200.0f, 700.0f);
  expect_near(a.direction, b.direction, 1e-5f);
}

TEST(Camera, TopLeftPixelIsUpAndLeft) {
  cv::Camera cam = make_camera(cv::Projection::Perspective);
  const cv::Ray ray = cam.ray_from_pixel(0.0f, 0.0f);
  EXPECT_LT(glm::dot(ray.direction, cam.right()), 0.0f);
  EXPECT_GT(glm::dot(ray.direction, cam.up()), 0.0f);
}

TEST(Camera, OrbitKeepsTargetAndDistance) {
  cv::Camera cam = make_camera(cv::Projection::Perspective);
  const glm::vec3 target = cam.target();
  const float dist = cam.distance();
  const glm::vec3 eye0 = cam.eye();
  cam.orbit(120.0f, -75.0f);
  cam.orbit(-33.0f, 250.0f);
  expect_near(cam.target(), target, 1e-5f);
  EXPECT_NEAR(cam.distance(), dist, 1e-5f);
  EXPECT_NEAR(glm::length(cam.eye() - target), dist, 1e-3f);
  EXPECT_GT(glm::length(cam.eye() - eye0), 1.0f);  // it did move
  // Still looking at the target.
  expect_near(glm::normalize(target - cam.eye()), cam.forward(), 1e-4f);
  // Orientation stays orthonormal.
  EXPECT_NEAR(glm::dot(cam.up(), cam.right()), 0.0f, 1e-5f);
}

TEST(Camera, OrbitTurnsSceneWithCursor) {
  cv::Camera cam = make_camera(cv::Projection::Perspective);
  // The side of the scene facing the viewer follows the cursor: right when dragging right, down when
  // dragging down.
  const glm::vec3 front = cam.target() - cam.forward() * 3.0f;
  const glm::vec3 before = cam.project(front);
  cam.orbit(50.0f, 0.0f);
  EXPECT_GT(cam.project(front).x, before.x + 5.0f);
  cv::Camera cam2 = make_camera(cv::Projection::Perspective);
  cam2.orbit(0.0f, 50.0f);
  EXPECT_GT(cam2.project(front).y, before.y + 5.0f);
}

TEST(Camera, PanFollowsCursor) {
  for (auto p : {cv::Projection::Perspective, cv::Projection::Orthographic}) {
    cv::Camera cam = make_camera(p);
    const glm::vec3 world = cam.target();
    const glm::vec3 before = cam.project(world);
    cam.pan(40.0f, -25.0f);
    const glm::vec3 after = cam.project(world);
    EXPECT_NEAR(after.x - before.x, 40.0f, 0.05f);
    EXPECT_NEAR(after.y - before.y, -25.0f, 0.05f);
  }
}

TEST(Camera, ZoomKeepsPointUnderCursor) {
  for (auto p : {cv::Projection::Perspective, cv::Projection::Orthographic}) {
    cv::Camera cam = make_camera(p);
    const glm::vec2 cursor(300.0f, 200.0f);
    const cv::Ray r = cam.ray_from_pixel(cursor.x, cursor.y);
    // The point under the cursor at the target's depth.
    const float t = glm::dot(cam.target() - r.origin, cam.forward()) / glm::dot(r.direction, cam.forward());
    const glm::vec3 w = r.at(t);
    const float d0 = cam.distance();
    cam.zoom_at(cursor.x, cursor.y, 0.5f);
    EXPECT_NEAR(cam.distance(), 0.5f * d0, 1e-4f);
    const glm::vec3 px = cam.project(w);
    EXPECT_NEAR(px.x, cursor.x, 0.1f);
    EXPECT_NEAR(px.y, cursor.y, 0.1f);
  }
}

TEST(Camera, ZoomIsClamped) {
  cv::Camera cam = make_camera(cv::Projection::Perspective);
  for (int i = 0; i < 200; ++i) cam.zoom_at(640.0f, 400.0f, 0.5f);
  EXPECT_GT(cam.distance(), 0.0f);
  EXPECT_GT(cam.near_plane(), 0.0f);
  EXPECT_LT(cam.near_plane(), cam.far_plane());
  EXPECT_GT(cv::Camera::wheel_factor(1.0f), 0.0f);
  EXPECT_LT(cv::Camera::wheel_factor(1.0f), 1.0f);
}

TEST(Camera, FitShowsTheWholeSphere) {
  for (auto p : {cv::Projection::Perspective, cv::Projection::Orthographic}) {
    cv::Camera cam;
    cam.set_viewport(800, 1200);  // portrait: width limits
    cam.set_projection(p);
    cam.fit(glm::vec3(5, -3, 2), 4.0f);
    for (const glm::vec3& dir : {cam.right(), -cam.right(), cam.up(), -cam.up()}) {
      const glm::vec3 px = cam.project(cam.target() + 4.0f * dir);
      EXPECT_GE(px.x, 0.0f);
      EXPECT_LE(px.x, 800.0f);
      EXPECT_GE(px.y, 0.0f);
      EXPECT_LE(px.y, 1200.0f);
      EXPECT_GT(px.z, 0.0f);
      EXPECT_LT(px.z, 1.0f);
    }
  }
}

TEST(Camera, StandardViewsLookAlongTheFrame) {
  cv::ViewFrame f;
  f.center = {1, 1, 1};
  f.occlusal = glm::normalize(glm::vec3(0, 1, 1));
  f.lingual = glm::normalize(glm::vec3(1, 0, 0));
  f.distal = glm::normalize(glm::vec3(0, 1, -1));
  cv::Camera cam = make_camera(cv::Projection::Perspective);
  const float d = cam.distance();

  cam.set_standard_view(cv::StandardView::Occlusal, f);
  expect_near(cam.forward(), -f.occlusal, 1e-4f);
  expect_near(cam.up(), f.lingual, 1e-4f);
  expect_near(cam.target(), f.center, 1e-5f);
  EXPECT_NEAR(cam.distance(), d, 1e-5f);

  cam.set_standard_view(cv::StandardView::Buccal, f);
  expect_near(cam.forward(), f.lingual, 1e-4f);  // from buccal, looking lingually
  expect_near(cam.up(), f.occlusal, 1e-4f);
  cam.set_standard_view(cv::StandardView::Lingual, f);
  expect_near(cam.forward(), -f.lingual, 1e-4f);
  cam.set_standard_view(cv::StandardView::Mesial, f);
  expect_near(cam.forward(), f.distal, 1e-4f);
  cam.set_standard_view(cv::StandardView::Distal, f);
  expect_near(cam.forward(), -f.distal, 1e-4f);
  expect_near(cam.up(), f.occlusal, 1e-4f);
  // Right-handed screen basis.
  expect_near(glm::cross(cam.right(), cam.up()), -cam.forward(), 1e-4f);
}

TEST(Camera, ViewMatrixMatchesLookAt) {
  cv::Camera cam = make_camera(cv::Projection::Perspective);
  cam.orbit(15.0f, 70.0f);
  const glm::mat4 expected = glm::lookAt(cam.eye(), cam.target(), cam.up());
  const glm::mat4 actual = cam.view_matrix();
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) EXPECT_NEAR(actual[c][r], expected[c][r], 1e-4f);
}
