#include <crownlink/core/exceptions.h>
#include <crownlink/core/parallel.h>
#include <crownlink/frame/classification.h>
#include <crownlink/geometry/spatial_index.h>
#include <crownlink/geometry/vertex_normals.h>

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
  // Every vertex against every margin segment (a few hundred): independent, on every core.
  parallel_for(
      nv,
      [&](int v) {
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
      },
      256);
  return dist;
}

RegionLabels classify_regions(const TriMesh& mesh, const MeshTopology& topology, const LocalFrame& frame,
                              const LocalBox& box, const ClassifyOptions& options) {
  if (topology.num_vertices() != mesh.num_vertices())
    throw InputError("classify_regions: the topology has " + std::to_string(topology.num_vertices()) +
                     " vertices but the mesh " + std::to_string(mesh.num_vertices()));
  if (!(options.margin_band >= 0) || !std::isfinite(options.margin_band))
    throw InputError("margin_band must be a non-negative number of mm");
  if (!(options.transition_band >= 0) || !std::isfinite(options.transition_band))
    throw InputError("transition_band must be a non-negative number of mm");
  if (!(options.steep_occlusal_angle > 0 && options.steep_occlusal_angle <= 180))
    throw InputError("steep_occlusal_angle must be in (0, 180] degrees");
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
  if (options.steep_occlusal_angle < 180) {
    const std::vector<Vec3> normals = vertex_normals(mesh);
    const Vec3 z = frame.dir_to_world(Vec3::UnitZ());
    const double cos_max = std::cos(options.steep_occlusal_angle * M_PI / 180.0);
    for (int v = 0; v < nv; ++v)
      if (labels.region[v] == Region::Occlusal && normals[v].dot(z) < cos_max) labels.region[v] = Region::Axial;
  }
  if (options.transition_band > 0) {
    // Judged vertices (outside the margin band) of each region, and for each the nearest of the other's.
    std::vector<Vec3> points[2];
    for (int v = 0; v < nv; ++v)
      if (!labels.in_margin_band[v]) points[labels.region[v] == Region::Occlusal].push_back(mesh.vertices[v]);
    labels.in_transition_band.assign(static_cast<size_t>(nv), 0);
    if (!points[0].empty() && !points[1].empty()) {
      const PointIndex index[2] = {PointIndex(points[0]), PointIndex(points[1])};
      for (int v = 0; v < nv; ++v) {
        if (labels.in_margin_band[v]) continue;
        const int other = labels.region[v] == Region::Occlusal ? 0 : 1;
        labels.in_transition_band[v] = index[other].nearest(mesh.vertices[v]).distance <= options.transition_band;
      }
    }
  }
  return labels;
}

RegionCounts count_regions(const RegionLabels& labels) {
  RegionCounts c;
  for (Region r : labels.region) (r == Region::Occlusal ? c.occlusal : c.axial)++;
  for (char m : labels.in_margin_band) c.margin += m ? 1 : 0;
  for (char m : labels.in_transition_band) c.transition += m ? 1 : 0;
  return c;
}

}  // namespace crownlink
