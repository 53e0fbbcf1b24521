#pragma once
/// @file mesh_arrays.h
/// The plain arrays the renderer draws (positions, normals, per-vertex colours, triangle indices) and
/// conversions from the core's TriMesh. Nothing here knows about design algorithms.
#include <crownlink/mesh/tri_mesh.h>

#include <glm/glm.hpp>

#include <cstdint>
#include <span>
#include <vector>

namespace crownlink::viewer {

/// A drawable triangle mesh: float positions and normals, RGBA colours, 3 indices per triangle.
struct MeshArrays {
  std::vector<glm::vec3> positions;
  std::vector<glm::vec3> normals;
  std::vector<glm::vec4> colors;
  std::vector<std::uint32_t> indices;
};

/// Area-weighted vertex normals (unit length; (0,0,1) for isolated vertices).
std::vector<glm::vec3> compute_vertex_normals(std::span<const glm::vec3> positions,
                                              std::span<const std::uint32_t> indices);

/// Converts positions (double → float).
std::vector<glm::vec3> to_positions(const TriMesh& mesh);
/// The triangle indices of a mesh, 3 per face.
std::vector<std::uint32_t> to_indices(const TriMesh& mesh);
/// Positions, normals, a uniform colour and indices of a mesh.
MeshArrays to_arrays(const TriMesh& mesh, const glm::vec4& color);

/// Axis-aligned bounds of a point set.
struct Bounds {
  glm::vec3 min{0.0f};
  glm::vec3 max{0.0f};
  [[nodiscard]] glm::vec3 center() const { return 0.5f * (min + max); }
  [[nodiscard]] float radius() const { return 0.5f * glm::length(max - min); }
};
/// Bounds of positions (zero box when empty).
Bounds bounds_of(std::span<const glm::vec3> positions);

/// Converts an Eigen vector to GLM.
inline glm::vec3 to_glm(const Vec3& v) {
  return {static_cast<float>(v.x()), static_cast<float>(v.y()), static_cast<float>(v.z())};
}

}  // namespace crownlink::viewer
