// Smoothed vertex normal field. See direction_field.h.
#include <crownlink/core/exceptions.h>
#include <crownlink/geometry/direction_field.h>
#include <crownlink/geometry/vertex_normals.h>

#include <algorithm>
#include <cmath>

namespace crownlink {

std::vector<Vec3> smoothed_normal_field(const TriMesh& mesh, const MeshTopology& topology,
                                        const DirectionFieldOptions& options) {
  if (mesh.vertices.empty() || mesh.faces.empty()) throw InputError("direction field: the mesh is empty");
  if (!(options.length > 0)) throw InputError("direction field: the smoothing length must be positive");
  const int nv = static_cast<int>(mesh.vertices.size());
  double edge_sum = 0;
  long edges = 0;
  for (int v = 0; v < nv; ++v)
    for (int w : topology.neighbors(v)) {
      edge_sum += (mesh.vertices[v] - mesh.vertices[w]).norm();
      ++edges;
    }
  const double mean_edge = edges > 0 ? edge_sum / static_cast<double>(edges) : options.length;
  // A random walk of k 1-ring steps spreads about sqrt(k) edges.
  const double ratio = options.length / std::max(mean_edge, 1e-12);
  const int passes = std::clamp(static_cast<int>(std::ceil(ratio * ratio)), 1, std::max(options.max_passes, 1));
  std::vector<Vec3> field = vertex_normals(mesh), next(nv);
  for (int pass = 0; pass < passes; ++pass) {
    for (int v = 0; v < nv; ++v) {
      Vec3 sum = field[v];
      for (int w : topology.neighbors(v)) sum += field[w];
      next[v] = sum;
    }
    for (int v = 0; v < nv; ++v) {
      const double len = next[v].norm();
      field[v] = len > 1e-300 ? Vec3(next[v] / len) : Vec3::Zero();
    }
  }
  for (Vec3& d : field)
    if (d.squaredNorm() == 0.0) d = Vec3::UnitZ();  // an isolated vertex with no normal: any unit vector
  return field;
}

}  // namespace crownlink
