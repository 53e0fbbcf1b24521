#include <crownlink/core/exceptions.h>
#include <crownlink/geometry/offset.h>

#include <cmath>
#include <string>

namespace crownlink {

std::vector<Vec3> offset_along_normals(std::span<const Vec3> positions, std::span<const Triangle> faces,
                                       double distance, NormalWeighting weighting) {
  if (!std::isfinite(distance) || std::abs(distance) > kMaxOffsetDistance)
    throw InputError("offset: the distance must be a finite number of mm with |distance| <= 1, got " +
                     std::to_string(distance));
  const std::vector<Vec3> n = vertex_normals(positions, faces, weighting);
  std::vector<Vec3> out(positions.begin(), positions.end());
  for (size_t v = 0; v < out.size(); ++v) out[v] += distance * n[v];
  return out;
}

TriMesh offset_along_normals(const TriMesh& mesh, double distance, NormalWeighting weighting) {
  TriMesh out;
  out.vertices = offset_along_normals(std::span<const Vec3>(mesh.vertices), std::span<const Triangle>(mesh.faces),
                                      distance, weighting);
  out.faces = mesh.faces;
  return out;
}

}  // namespace crownlink
