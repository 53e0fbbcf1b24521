#include <crownlink/viewer/picking.h>

#include <limits>

namespace crownlink::viewer {

std::optional<TriangleHit> intersect_triangle(const Ray& ray, const glm::vec3& a, const glm::vec3& b,
                                              const glm::vec3& c, float t_min) {
  const glm::vec3 e1 = b - a;
  const glm::vec3 e2 = c - a;
  const glm::vec3 p = glm::cross(ray.direction, e2);
  const float det = glm::dot(e1, p);
  const float scale = glm::dot(e1, e1) * glm::dot(e2, e2);
  if (det * det <= 1e-16f * scale || det == 0.0f) return std::nullopt;  // parallel or degenerate
  const float inv = 1.0f / det;
  const glm::vec3 s = ray.origin - a;
  const float u = glm::dot(s, p) * inv;
  if (u < 0.0f || u > 1.0f) return std::nullopt;
  const glm::vec3 q = glm::cross(s, e1);
  const float v = glm::dot(ray.direction, q) * inv;
  if (v < 0.0f || u + v > 1.0f) return std::nullopt;
  const float t = glm::dot(e2, q) * inv;
  if (!(t > t_min)) return std::nullopt;
  return TriangleHit{t, u, v};
}

std::optional<MeshHit> pick_mesh(const Ray& ray, std::span<const glm::vec3> positions,
                                 std::span<const std::uint32_t> indices, const std::optional<glm::vec4>& clip_plane) {
  const std::size_t n = positions.size();
  float best = std::numeric_limits<float>::infinity();
  MeshHit hit;
  for (std::size_t f = 0; f + 2 < indices.size(); f += 3) {
    const std::uint32_t i0 = indices[f], i1 = indices[f + 1], i2 = indices[f + 2];
    if (i0 >= n || i1 >= n || i2 >= n) continue;
    const auto h = intersect_triangle(ray, positions[i0], positions[i1], positions[i2]);
    if (h && h->t < best) {
      if (clip_plane && glm::dot(*clip_plane, glm::vec4(ray.at(h->t), 1.0f)) < 0.0f) continue;  // cut away
      best = h->t;
      hit.face = static_cast<int>(f / 3);
      hit.t = h->t;
      hit.barycentric = {1.0f - h->u - h->v, h->u, h->v};
    }
  }
  if (hit.face < 0) return std::nullopt;
  hit.point = ray.at(hit.t);
  const std::size_t f = static_cast<std::size_t>(hit.face) * 3;
  float best_d = std::numeric_limits<float>::infinity();
  for (int k = 0; k < 3; ++k) {
    const std::uint32_t vi = indices[f + static_cast<std::size_t>(k)];
    const glm::vec3 d = positions[vi] - hit.point;
    const float d2 = glm::dot(d, d);
    if (d2 < best_d) {
      best_d = d2;
      hit.nearest_vertex = static_cast<int>(vi);
    }
  }
  return hit;
}

int nearest_vertex(std::span<const glm::vec3> positions, const glm::vec3& p) {
  int best = -1;
  float best_d = std::numeric_limits<float>::infinity();
  for (std::size_t i = 0; i < positions.size(); ++i) {
    const glm::vec3 d = positions[i] - p;
    const float d2 = glm::dot(d, d);
    if (d2 < best_d) {
      best_d = d2;
      best = static_cast<int>(i);
    }
  }
  return best;
}

float interpolate_at(const MeshHit& hit, std::span<const float> values, std::span<const std::uint32_t> indices) {
  if (hit.face < 0) return std::numeric_limits<float>::quiet_NaN();
  const std::size_t f = static_cast<std::size_t>(hit.face) * 3;
  if (f + 2 >= indices.size()) return std::numeric_limits<float>::quiet_NaN();
  float sum = 0.0f;
  for (int k = 0; k < 3; ++k) {
    const std::uint32_t vi = indices[f + static_cast<std::size_t>(k)];
    if (vi >= values.size()) return std::numeric_limits<float>::quiet_NaN();
    sum += hit.barycentric[k] * values[vi];
  }
  return sum;
}

}  // namespace crownlink::viewer
