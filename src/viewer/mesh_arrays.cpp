#include <crownlink/viewer/mesh_arrays.h>

#include <limits>

namespace crownlink::viewer {

std::vector<glm::vec3> compute_vertex_normals(std::span<const glm::vec3> positions,
                                              std::span<const std::uint32_t> indices) {
  std::vector<glm::vec3> n(positions.size(), glm::vec3(0.0f));
  const std::size_t nv = positions.size();
  for (std::size_t f = 0; f + 2 < indices.size(); f += 3) {
    const std::uint32_t a = indices[f], b = indices[f + 1], c = indices[f + 2];
    if (a >= nv || b >= nv || c >= nv) continue;
    // The cross product's length is twice the area: area weighting for free.
    const glm::vec3 fn = glm::cross(positions[b] - positions[a], positions[c] - positions[a]);
    n[a] += fn;
    n[b] += fn;
    n[c] += fn;
  }
  for (auto& v : n) {
    const float l = glm::length(v);
    v = l > 0.0f ? v / l : glm::vec3(0.0f, 0.0f, 1.0f);
  }
  return n;
}

std::vector<glm::vec3> to_positions(const TriMesh& mesh) {
  std::vector<glm::vec3> p;
  p.reserve(mesh.vertices.size());
  for (const auto& v : mesh.vertices) p.push_back(to_glm(v));
  return p;
}

std::vector<std::uint32_t> to_indices(const TriMesh& mesh) {
  std::vector<std::uint32_t> idx;
  idx.reserve(mesh.faces.size() * 3);
  for (const auto& f : mesh.faces) {
    for (int k = 0; k < 3; ++k) idx.push_back(static_cast<std::uint32_t>(f[static_cast<std::size_t>(k)]));
  }
  return idx;
}

MeshArrays to_arrays(const TriMesh& mesh, const glm::vec4& color) {
  MeshArrays a;
  a.positions = to_positions(mesh);
  a.indices = to_indices(mesh);
  a.normals = compute_vertex_normals(a.positions, a.indices);
  a.colors.assign(a.positions.size(), color);
  return a;
}

Bounds bounds_of(std::span<const glm::vec3> positions) {
  Bounds b;
  if (positions.empty()) return b;
  b.min = glm::vec3(std::numeric_limits<float>::max());
  b.max = glm::vec3(std::numeric_limits<float>::lowest());
  for (const auto& p : positions) {
    b.min = glm::min(b.min, p);
    b.max = glm::max(b.max, p);
  }
  return b;
}

}  // namespace crownlink::viewer
