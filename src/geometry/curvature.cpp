#include <crownlink/core/exceptions.h>
#include <crownlink/geometry/curvature.h>
#include <crownlink/geometry/edge_geodesic.h>

#include <Eigen/Geometry>

#include <cassert>
#include <cmath>
#include <numbers>
#include <string>

namespace crownlink {

namespace {

// Corner angle at p of the triangle (p, q, r), robust for tiny and obtuse angles.
double corner_angle(const Vec3& p, const Vec3& q, const Vec3& r) {
  const Vec3 a = q - p, b = r - p;
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

}  // namespace

std::vector<double> mixed_voronoi_areas(const TriMesh& mesh) {
  std::vector<double> area(static_cast<size_t>(mesh.num_vertices()), 0.0);
  for (const Triangle& f : mesh.faces) {
    const Vec3& p0 = mesh.vertices[f[0]];
    const Vec3& p1 = mesh.vertices[f[1]];
    const Vec3& p2 = mesh.vertices[f[2]];
    const double twice_area = (p1 - p0).cross(p2 - p0).norm();
    if (!(twice_area > 0.0)) continue;  // degenerate: no area to share
    const double tri_area = 0.5 * twice_area;
    const Vec3* p[3] = {&p0, &p1, &p2};
    double dot[3];  // dot of the two edges at each corner; < 0 means obtuse there
    for (int i = 0; i < 3; ++i) dot[i] = (*p[(i + 1) % 3] - *p[i]).dot(*p[(i + 2) % 3] - *p[i]);
    const int obtuse = dot[0] < 0 ? 0 : dot[1] < 0 ? 1 : dot[2] < 0 ? 2 : -1;
    if (obtuse < 0) {
      // Voronoi region of corner i: (|e_ij|² cot θ_k + |e_ik|² cot θ_j) / 8, cot θ = dot / |cross|.
      for (int i = 0; i < 3; ++i) {
        const int j = (i + 1) % 3, k = (i + 2) % 3;
        const double cot_j = dot[j] / twice_area, cot_k = dot[k] / twice_area;
        area[f[i]] += ((*p[i] - *p[k]).squaredNorm() * cot_j + (*p[i] - *p[j]).squaredNorm() * cot_k) / 8.0;
      }
    } else {
      // Obtuse triangle: the Voronoi cell leaves the triangle, so Meyer et al. split it 1/2, 1/4, 1/4.
      for (int i = 0; i < 3; ++i) area[f[i]] += (i == obtuse ? 0.5 : 0.25) * tri_area;
    }
  }
  return area;
}

GaussianCurvature gaussian_curvature(const TriMesh& mesh, const MeshTopology& topology) {
  const int nv = mesh.num_vertices();
  assert(topology.num_vertices() == nv);
  GaussianCurvature g;
  g.area = mixed_voronoi_areas(mesh);
  g.angle_defect.assign(static_cast<size_t>(nv), 0.0);
  std::vector<double> angle_sum(static_cast<size_t>(nv), 0.0);
  for (const Triangle& f : mesh.faces)
    for (int i = 0; i < 3; ++i)
      angle_sum[f[i]] +=
          corner_angle(mesh.vertices[f[i]], mesh.vertices[f[(i + 1) % 3]], mesh.vertices[f[(i + 2) % 3]]);
  g.k.assign(static_cast<size_t>(nv), 0.0);
  for (int v = 0; v < nv; ++v) {
    if (topology.vertex_faces(v).empty()) continue;  // isolated vertex: no curvature, no area
    // Eq. 2.1 with its parentheses; on the boundary the flat angle is π, not 2π.
    const double full = topology.is_boundary_vertex(v) ? std::numbers::pi : 2.0 * std::numbers::pi;
    g.angle_defect[v] = full - angle_sum[v];
    if (g.area[v] > 0.0) g.k[v] = g.angle_defect[v] / g.area[v];
  }
  return g;
}

std::vector<double> smooth_vertex_field(const TriMesh& mesh, const MeshTopology& topology,
                                        const std::vector<double>& field, const std::vector<double>& area,
                                        const SmoothFieldOptions& options, const std::vector<int>& vertices) {
  const int nv = mesh.num_vertices();
  if (static_cast<int>(field.size()) != nv || static_cast<int>(area.size()) != nv)
    throw InputError("smooth_vertex_field: field has " + std::to_string(field.size()) + " values and area " +
                     std::to_string(area.size()) + " for a mesh of " + std::to_string(nv) + " vertices");
  if (!(options.radius > 0.0) || !std::isfinite(options.radius))
    throw InputError("smooth_vertex_field: radius must be a positive number of mm, got " +
                     std::to_string(options.radius));
  std::vector<double> out(static_cast<size_t>(nv), 0.0);
  EdgeGeodesic geodesic(mesh, topology);
  auto evaluate = [&](int v) {
    double sum = 0.0, weight = 0.0;
    for (const auto& [u, d] : geodesic.ball({{v, 0.0}}, options.radius)) {
      sum += field[u] * area[u];
      weight += area[u];
    }
    out[v] = weight > 0.0 ? sum / weight : field[v];
  };
  if (vertices.empty()) {
    for (int v = 0; v < nv; ++v) evaluate(v);
  } else {
    for (int v : vertices) {
      if (v < 0 || v >= nv) throw InputError("smooth_vertex_field: vertex " + std::to_string(v) + " out of range");
      evaluate(v);
    }
  }
  return out;
}

}  // namespace crownlink
