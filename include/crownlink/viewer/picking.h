#pragma once
/// @file picking.h
/// Ray–mesh picking on plain arrays (positions and triangle indices), as the renderer draws them.
/// Brute force over all triangles (Möller–Trumbore, both sides): about a millisecond for a 50k-triangle
/// tooth, which is well inside a frame.
#include <crownlink/viewer/camera.h>

#include <glm/glm.hpp>

#include <cstdint>
#include <optional>
#include <span>

namespace crownlink::viewer {

/// Where a ray meets a mesh.
struct MeshHit {
  int face = -1;                ///< the triangle hit (index into the triangle list)
  glm::vec3 barycentric{0.0f};  ///< weights of the triangle's corners 0, 1, 2 (sum 1)
  float t = 0.0f;               ///< ray parameter: point = origin + t·direction
  glm::vec3 point{0.0f};        ///< the hit point (world)
  int nearest_vertex = -1;      ///< the triangle's corner closest to the hit point (vertex index)
};

/// Intersects a ray with one triangle (both sides). Returns t and the barycentrics (u, v for corners 1
/// and 2) when the ray hits it at t > t_min.
struct TriangleHit {
  float t = 0.0f;
  float u = 0.0f;
  float v = 0.0f;
};
std::optional<TriangleHit> intersect_triangle(const Ray& ray, const glm::vec3& a, const glm::vec3& b,
                                              const glm::vec3& c, float t_min = 0.0f);

/// The nearest hit of a ray with a triangle mesh; `indices` holds 3 vertex indices per triangle.
/// Triangles with an out-of-range index are skipped. With `clip_plane` (a, b, c, d), hits at points p
/// with a·p.x + b·p.y + c·p.z + d < 0 are ignored: the part MeshStyle::clip_plane cuts away (a section
/// view), so the ray passes on to what is drawn behind it. Returns nothing when the ray misses.
std::optional<MeshHit> pick_mesh(const Ray& ray, std::span<const glm::vec3> positions,
                                 std::span<const std::uint32_t> indices,
                                 const std::optional<glm::vec4>& clip_plane = std::nullopt);

/// The vertex of `positions` closest to a point (−1 when empty).
int nearest_vertex(std::span<const glm::vec3> positions, const glm::vec3& p);

/// Interpolates a per-vertex scalar at a hit (e.g. the thickness under the cursor).
float interpolate_at(const MeshHit& hit, std::span<const float> values, std::span<const std::uint32_t> indices);

}  // namespace crownlink::viewer
