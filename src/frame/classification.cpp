#include <crownlink/core/exceptions.h>
#include <crownlink/frame/classification.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <string>

namespace crownlink {

Region classify_local_point(const Vec3& p, const LocalBox& box) {
  if (p.norm() < 1e-9) return Region::Axial;  // at O: the ray is undefined (see header)
  constexpr double inf = std::numeric_limits<double>::infinity();
  double t[3];
  for (int i = 0; i < 3; ++i) t[i] = p[i] > 0 ? box.max[i] / p[i] : p[i] < 0 ? box.min[i] / p[i] : inf;
  if (!(p.z() > 0)) return Region::Axial;  // a ray not rising never reaches the top face
  const double tz = t[2];
  const double t_other = std::min(t[0], t[1]);
  // The top face owns its rim: ties within a relative 1e-12 go to it.
  return tz <= t_other * (1.0 + 1e-12) ? Region::Occlusal : Region::Axial;
}

std::vector<double> distance_to_margin(const TriMesh& mesh, const MeshTopology& topology) {
  const int nv = mesh.num_vertices();
  std::vector<double> dist(static_cast<size_t>(nv), std::numeric_limits<double>::infinity());
  if (topology.boundary_loops().empty()) return dist;
  const auto& loop = topology.boundary_loops().front();
  const size_t n = loop.size();
  for (int v = 0; v < nv; ++v) {
    const Vec3& p = mesh.vertices[v];
    double best = std::numeric_limits<double>::infinity();
    for (size_t i = 0; i < n; ++i) {
      const Vec3& a = mesh.vertices[loop[i]];
      const Vec3& b = mesh.vertices[loop[(i + 1) % n]];
      const Vec3 ab = b - a;
      const double len2 = ab.squaredNorm();
      const double s = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
      best = std::min(best, (p - (a + s * ab)).squaredNorm());
    }
    dist[v] = std::sqrt(best);
  }
  return dist;
}

RegionLabels classify_regions(const TriMesh& mesh, const MeshTopology& topology, const LocalFrame& frame,
                              const LocalBox& box, const ClassifyOptions& options) {
  if (topology.num_vertices() != mesh.num_vertices())
    throw InputError("classify_regions: the topology has " + std::to_string(topology.num_vertices()) +
                     " vertices but the mesh " + std::to_string(mesh.num_vertices()));
  if (!(options.margin_band >= 0) || !std::isfinite(options.margin_band))
    throw InputError("margin_band must be a non-negative number of mm");
  static const char* axis_names[3] = {"x", "y", "z"};
  for (int i = 0; i < 3; ++i)
    if (!(box.max[i] - box.min[i] >= 1e-6) || !std::isfinite(box.max[i] - box.min[i]))
      throw InputError(std::string("the frame's bounding box has no extent along ") + axis_names[i] +
                       ": the mesh is flat there, so its vertices cannot be classified occlusal or axial");
  RegionLabels labels;
  const int nv = mesh.num_vertices();
  labels.region.resize(static_cast<size_t>(nv));
  for (int v = 0; v < nv; ++v) labels.region[v] = classify_local_point(frame.to_local(mesh.vertices[v]), box);
  labels.in_margin_band.assign(static_cast<size_t>(nv), 0);
  if (!topology.boundary_loops().empty()) {
    const auto dist = distance_to_margin(mesh, topology);
    for (int v = 0; v < nv; ++v) labels.in_margin_band[v] = dist[v] <= options.margin_band ? 1 : 0;
  }
  return labels;
}

RegionCounts count_regions(const RegionLabels& labels) {
  RegionCounts c;
  for (Region r : labels.region) (r == Region::Occlusal ? c.occlusal : c.axial)++;
  for (char m : labels.in_margin_band) c.margin += m ? 1 : 0;
  return c;
}

}  // namespace crownlink
