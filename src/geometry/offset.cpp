#include <crownlink/core/exceptions.h>
#include <crownlink/geometry/offset.h>
#include <crownlink/geometry/smoothing.h>
#include <crownlink/mesh/mesh_topology.h>
#include <crownlink/mesh/self_intersection.h>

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

CrossingFreeOffset offset_without_crossings(const TriMesh& mesh, double distance, int passes, NormalWeighting weighting,
                                            double boundary_smoothing) {
  if (!(boundary_smoothing >= 0.0) || !std::isfinite(boundary_smoothing))
    throw InputError("offset: the boundary smoothing must be a non-negative number of mm");
  CrossingFreeOffset result;
  result.mesh = offset_along_normals(mesh, distance, weighting);
  const MeshTopology topology(mesh);
  std::vector<Vec3> direction =
      vertex_normals(std::span<const Vec3>(mesh.vertices), std::span<const Triangle>(mesh.faces), weighting);
  const int nv = mesh.num_vertices();
  if (boundary_smoothing > 0.0) {
    for (const std::vector<int>& loop : topology.boundary_loops()) {
      std::vector<Vec3> points(loop.size()), values(loop.size());
      for (size_t k = 0; k < loop.size(); ++k) {
        points[k] = mesh.vertices[loop[k]];
        values[k] = direction[loop[k]];
      }
      smooth_along_closed_polyline(points, values, boundary_smoothing);
      for (size_t k = 0; k < loop.size(); ++k)
        if (values[k].norm() > 1e-12) {
          direction[loop[k]] = values[k].normalized();
          result.mesh.vertices[loop[k]] = mesh.vertices[loop[k]] + distance * direction[loop[k]];
        }
    }
  }
  SelfIntersections crossings = find_self_intersections(result.mesh);
  if (crossings.none()) {
    result.crossings = std::move(crossings);
    return result;
  }
  std::vector<char> redirected(nv, 0);
  for (int pass = 0; pass < passes && !crossings.none(); ++pass) {
    std::vector<char> patch(nv, 0);
    for (int f : crossings.faces)
      for (int c = 0; c < 3; ++c) patch[mesh.faces[f][c]] = 1;
    topology.grow_by_rings(patch, 1 + pass);
    // Jacobi averaging of the directions inside the patch, a few sweeps, the rest held.
    for (int sweep = 0; sweep < 4; ++sweep) {
      std::vector<Vec3> next = direction;
      for (int v = 0; v < nv; ++v) {
        if (!patch[v]) continue;
        Vec3 sum = direction[v];
        for (int w : topology.neighbors(v)) sum += direction[w];
        if (sum.norm() > 1e-12) next[v] = sum.normalized();
      }
      direction.swap(next);
    }
    for (int v = 0; v < nv; ++v)
      if (patch[v]) {
        result.mesh.vertices[v] = mesh.vertices[v] + distance * direction[v];
        redirected[v] = 1;
      }
    crossings = find_self_intersections(result.mesh);
  }
  for (char r : redirected) result.redirected += r;
  result.crossing_faces = static_cast<int>(crossings.faces.size());
  result.crossings = std::move(crossings);
  return result;
}

}  // namespace crownlink
