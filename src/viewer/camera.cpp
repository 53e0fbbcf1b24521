#include <crownlink/viewer/camera.h>

#include <glm/gtc/matrix_transform.hpp>

#include <algorithm>
#include <cmath>

namespace crownlink::viewer {

namespace {

/// A unit vector orthogonal to `a`, as close to `hint` as possible (any orthogonal one if hint ∥ a).
glm::vec3 orthogonalized(const glm::vec3& a, const glm::vec3& hint) {
  glm::vec3 v = hint - glm::dot(hint, a) * a;
  if (glm::length(v) < 1e-6f) {
    v = std::abs(a.x) < 0.9f ? glm::vec3(1, 0, 0) : glm::vec3(0, 1, 0);
    v -= glm::dot(v, a) * a;
  }
  return glm::normalize(v);
}

glm::vec3 safe_normalize(const glm::vec3& v, const glm::vec3& fallback) {
  const float l = glm::length(v);
  return l > 1e-12f ? v / l : fallback;
}

}  // namespace

Camera::Camera() = default;

void Camera::set_viewport(int width, int height) {
  width_ = std::max(1, width);
  height_ = std::max(1, height);
}

void Camera::set_pose(const glm::vec3& target, float distance, const glm::quat& orientation) {
  target_ = target;
  distance_ = std::max(distance, 1e-4f);
  orientation_ = glm::normalize(orientation);
}

void Camera::set_scene_radius(float r) {
  scene_radius_ = std::max(r, 1e-4f);
}

glm::vec3 Camera::eye() const {
  return target_ - distance_ * forward();
}
glm::vec3 Camera::forward() const {
  return glm::normalize(orientation_ * glm::vec3(0, 0, -1));
}
glm::vec3 Camera::up() const {
  return glm::normalize(orientation_ * glm::vec3(0, 1, 0));
}
glm::vec3 Camera::right() const {
  return glm::normalize(orientation_ * glm::vec3(1, 0, 0));
}

glm::mat4 Camera::view_matrix() const {
  // world → camera is the inverse of (translate(eye) · rotate(orientation)).
  const glm::mat4 rot_inv = glm::mat4_cast(glm::conjugate(orientation_));
  return rot_inv * glm::translate(glm::mat4(1.0f), -eye());
}

float Camera::near_plane() const {
  // Everything of interest lies within scene_radius of the target (with a margin for edits).
  const float r = 2.0f * scene_radius_;
  return std::max(distance_ - r, std::max(distance_ * 1e-3f, 1e-3f));
}

float Camera::far_plane() const {
  return distance_ + 2.0f * scene_radius_ + 1.0f;
}

glm::mat4 Camera::projection_matrix() const {
  const float aspect = static_cast<float>(width_) / static_cast<float>(height_);
  if (projection_ == Projection::Perspective) {
    return glm::perspective(fov_y_, aspect, near_plane(), far_plane());
  }
  const float half_h = distance_ * std::tan(0.5f * fov_y_);
  const float half_w = half_h * aspect;
  // Orthographic: the eye may be moved back freely; keep the planes symmetric around the scene.
  return glm::ortho(-half_w, half_w, -half_h, half_h, near_plane(), far_plane());
}

float Camera::world_per_pixel() const {
  return 2.0f * distance_ * std::tan(0.5f * fov_y_) / static_cast<float>(height_);
}

float Camera::world_per_pixel_at(const glm::vec3& p) const {
  if (projection_ == Projection::Orthographic) return world_per_pixel();
  const float depth = std::max(glm::dot(p - eye(), forward()), 1e-4f);
  return 2.0f * depth * std::tan(0.5f * fov_y_) / static_cast<float>(height_);
}

Ray Camera::ray_from_pixel(float x, float y) const {
  const float nx = 2.0f * x / static_cast<float>(width_) - 1.0f;
  const float ny = 1.0f - 2.0f * y / static_cast<float>(height_);
  const glm::mat4 inv = glm::inverse(projection_matrix() * view_matrix());
  glm::vec4 a = inv * glm::vec4(nx, ny, -1.0f, 1.0f);
  glm::vec4 b = inv * glm::vec4(nx, ny, 1.0f, 1.0f);
  a /= a.w;
  b /= b.w;
  Ray ray;
  ray.origin = glm::vec3(a);
  ray.direction = safe_normalize(glm::vec3(b) - glm::vec3(a), forward());
  return ray;
}

glm::vec3 Camera::project(const glm::vec3& world) const {
  glm::vec4 c = projection_matrix() * view_matrix() * glm::vec4(world, 1.0f);
  if (std::abs(c.w) < 1e-12f) c.w = 1e-12f;
  const glm::vec3 ndc = glm::vec3(c) / c.w;
  return {(ndc.x + 1.0f) * 0.5f * static_cast<float>(width_), (1.0f - ndc.y) * 0.5f * static_cast<float>(height_),
          0.5f * (ndc.z + 1.0f)};
}

void Camera::orbit(float dx_pixels, float dy_pixels) {
  // Rotating the camera opposite to the drag turns the scene with the cursor.
  const glm::quat yaw = glm::angleAxis(-dx_pixels * rotate_speed_, up());
  const glm::quat pitch = glm::angleAxis(-dy_pixels * rotate_speed_, right());
  orientation_ = glm::normalize(yaw * pitch * orientation_);
}

void Camera::pan(float dx_pixels, float dy_pixels) {
  const float s = world_per_pixel();
  target_ += (-dx_pixels * s) * right() + (dy_pixels * s) * up();
}

float Camera::wheel_factor(float steps) {
  return std::pow(0.85f, steps);
}

void Camera::zoom_at(float x, float y, float factor) {
  if (!(factor > 0.0f) || !std::isfinite(factor)) return;
  const float min_d = 0.02f * scene_radius_;
  const float max_d = 50.0f * scene_radius_ + 10.0f;
  const float new_distance = std::clamp(distance_ * factor, min_d, max_d);
  const float f = new_distance / distance_;
  // The point under the cursor on the plane through the target facing the camera.
  const float s = world_per_pixel();
  const float ox = (x - 0.5f * static_cast<float>(width_)) * s;
  const float oy = (0.5f * static_cast<float>(height_) - y) * s;
  const glm::vec3 p = target_ + ox * right() + oy * up();
  // Scaling both the target's offset from p and the distance by f keeps p at the same pixel.
  target_ = p + (target_ - p) * f;
  distance_ = new_distance;
}

void Camera::fit(const glm::vec3& center, float radius) {
  radius = std::max(radius, 1e-3f);
  set_scene_radius(radius);
  target_ = center;
  const float aspect = static_cast<float>(width_) / static_cast<float>(height_);
  // The sphere must fit both vertically and horizontally.
  const float half = 0.5f * fov_y_;
  const float half_x = std::atan(std::tan(half) * aspect);
  const float limiting = std::min(half, half_x);
  distance_ = 1.05f * radius / std::sin(limiting);
}

glm::quat Camera::standard_orientation(StandardView view, const ViewFrame& frame) {
  const glm::vec3 occ = safe_normalize(frame.occlusal, glm::vec3(0, 0, 1));
  const glm::vec3 lin = orthogonalized(occ, frame.lingual);
  glm::vec3 dis = frame.distal - glm::dot(frame.distal, occ) * occ - glm::dot(frame.distal, lin) * lin;
  dis = safe_normalize(dis, glm::cross(occ, lin));
  glm::vec3 back;  // camera +Z: from the target toward the eye
  glm::vec3 up;
  switch (view) {
    case StandardView::Occlusal:
      back = occ;
      up = lin;
      break;
    case StandardView::Buccal:
      back = -lin;
      up = occ;
      break;
    case StandardView::Lingual:
      back = lin;
      up = occ;
      break;
    case StandardView::Mesial:
      back = -dis;
      up = occ;
      break;
    case StandardView::Distal:
      back = dis;
      up = occ;
      break;
    default:
      back = occ;
      up = lin;
      break;
  }
  up = orthogonalized(back, up);
  const glm::vec3 right = glm::normalize(glm::cross(up, back));
  return glm::normalize(glm::quat_cast(glm::mat3(right, up, back)));
}

void Camera::set_standard_view(StandardView view, const ViewFrame& frame) {
  orientation_ = standard_orientation(view, frame);
  target_ = frame.center;
}

const char* to_string(StandardView view) {
  switch (view) {
    case StandardView::Occlusal:
      return "Occlusal";
    case StandardView::Buccal:
      return "Buccal";
    case StandardView::Lingual:
      return "Lingual";
    case StandardView::Mesial:
      return "Mesial";
    case StandardView::Distal:
      return "Distal";
  }
  return "?";
}

}  // namespace crownlink::viewer
