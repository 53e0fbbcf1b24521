#include "mesh_checks.h"

#include <crownlink/mesh/mesh_topology.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <numbers>
#include <numeric>
#include <unordered_map>
#include <vector>

namespace crownlink::toothgen {

namespace {

int find_root(std::vector<int>& parent, int v) {
  while (parent[v] != v) v = parent[v] = parent[parent[v]];
  return v;
}

}  // namespace

MeshFacts measure(const TriMesh& mesh, const Vec3& star_centre) {
  MeshFacts facts;
  facts.vertices = mesh.num_vertices();
  facts.faces = mesh.num_faces();
  const auto& x = mesh.vertices;

  // Edges: count uses and directions.
  struct Use {
    int count = 0;
    int forward = 0;  // uses as (min -> max)
  };
  std::unordered_map<std::uint64_t, Use> edges;
  std::vector<int> parent(facts.vertices);
  std::iota(parent.begin(), parent.end(), 0);
  for (const Triangle& f : mesh.faces)
    for (int c = 0; c < 3; ++c) {
      const int a = f[c], b = f[(c + 1) % 3];
      const std::uint64_t k =
          (static_cast<std::uint64_t>(std::min(a, b)) << 32) | static_cast<std::uint32_t>(std::max(a, b));
      Use& u = edges[k];
      ++u.count;
      if (a < b) ++u.forward;
      parent[find_root(parent, a)] = find_root(parent, b);
    }
  facts.edges = static_cast<int>(edges.size());
  for (const auto& [k, u] : edges) {
    if (u.count > 2) ++facts.non_manifold_edges;
    if (u.count == 2 && u.forward != 1) ++facts.inconsistent_edges;
  }
  facts.euler = facts.vertices - facts.edges + facts.faces;
  for (int v = 0; v < facts.vertices; ++v)
    if (find_root(parent, v) == v) ++facts.components;

  const MeshTopology topology(mesh);
  facts.boundary_loops = static_cast<int>(topology.boundary_loops().size());
  Vec3 margin_centre = Vec3::Zero();
  if (facts.boundary_loops > 0) {
    const auto& loop = topology.boundary_loops().front();
    facts.margin_edges = static_cast<int>(loop.size());
    facts.margin_z_min = 1e9;
    facts.margin_z_max = -1e9;
    for (int v : loop) {
      margin_centre += x[v];
      facts.margin_z_min = std::min(facts.margin_z_min, x[v].z());
      facts.margin_z_max = std::max(facts.margin_z_max, x[v].z());
    }
    margin_centre /= static_cast<double>(loop.size());
  }

  facts.bbox_min = facts.bbox_max = x.front();
  for (const Vec3& p : x) {
    facts.bbox_min = facts.bbox_min.cwiseMin(p);
    facts.bbox_max = facts.bbox_max.cwiseMax(p);
  }

  double min_angle = std::numbers::pi, max_angle = 0.0, aspect_sum = 0.0;
  int below20 = 0, below30 = 0;
  for (const Triangle& f : mesh.faces) {
    const Vec3 &a = x[f[0]], &b = x[f[1]], &c = x[f[2]];
    const Vec3 n = (b - a).cross(c - a);
    const double area2 = n.norm();
    facts.area += 0.5 * area2;
    // With the margin centre as origin the fan that would close the margin adds no volume.
    facts.enclosed_volume += (a - margin_centre).dot((b - margin_centre).cross(c - margin_centre)) / 6.0;
    const Vec3 centroid = (a + b + c) / 3.0;
    if (n.dot(centroid - star_centre) <= 0.0) ++facts.inward_faces;
    const double la = (b - c).norm(), lb = (c - a).norm(), lc = (a - b).norm();
    const double angles[3] = {std::acos(std::clamp((lb * lb + lc * lc - la * la) / (2 * lb * lc), -1.0, 1.0)),
                              std::acos(std::clamp((la * la + lc * lc - lb * lb) / (2 * la * lc), -1.0, 1.0)),
                              std::acos(std::clamp((la * la + lb * lb - lc * lc) / (2 * la * lb), -1.0, 1.0))};
    const double lo = *std::min_element(angles, angles + 3), hi = *std::max_element(angles, angles + 3);
    min_angle = std::min(min_angle, lo);
    max_angle = std::max(max_angle, hi);
    if (lo < 20.0 * std::numbers::pi / 180.0) ++below20;
    if (lo < 30.0 * std::numbers::pi / 180.0) ++below30;
    const double inradius = area2 / (la + lb + lc);
    const double aspect = std::max({la, lb, lc}) / (2.0 * std::sqrt(3.0) * inradius);
    aspect_sum += aspect;
    facts.max_aspect = std::max(facts.max_aspect, aspect);
  }
  facts.min_angle_deg = min_angle * 180.0 / std::numbers::pi;
  facts.max_angle_deg = max_angle * 180.0 / std::numbers::pi;
  facts.frac_below_20 = static_cast<double>(below20) / facts.faces;
  facts.frac_below_30 = static_cast<double>(below30) / facts.faces;
  facts.mean_aspect = aspect_sum / facts.faces;

  double sum = 0.0, sum2 = 0.0;
  facts.edge_min = 1e9;
  for (const auto& [k, u] : edges) {
    const double l = (x[static_cast<int>(k >> 32)] - x[static_cast<int>(k & 0xffffffffu)]).norm();
    sum += l;
    sum2 += l * l;
    facts.edge_min = std::min(facts.edge_min, l);
    facts.edge_max = std::max(facts.edge_max, l);
  }
  facts.edge_mean = sum / facts.edges;
  facts.edge_cv = std::sqrt(std::max(0.0, sum2 / facts.edges - facts.edge_mean * facts.edge_mean)) / facts.edge_mean;
  return facts;
}

std::string describe(const MeshFacts& f) {
  char buf[2048];
  const Vec3 size = f.bbox_max - f.bbox_min;
  std::snprintf(buf, sizeof buf,
                "  vertices %d, triangles %d, edges %d, Euler characteristic %d\n"
                "  components %d, boundary loops %d (margin: %d edges), non-manifold edges %d, "
                "inconsistently oriented edges %d\n"
                "  faces facing the star centre %d (for information), enclosed volume %.1f mm^3 (positive: outward), "
                "area %.1f mm^2\n"
                "  size %.2f (buccolingual X) x %.2f (mesiodistal Y) x %.2f (height Z) mm, margin z in [%.2f, %.2f]\n"
                "  angles min %.1f deg, max %.1f deg; triangles with an angle < 20 deg: %d, < 30 deg: %d (%.3f %%)\n"
                "  aspect ratio mean %.3f, max %.3f; edge length mean %.3f mm, min %.3f, max %.3f, cv %.3f\n",
                f.vertices, f.faces, f.edges, f.euler, f.components, f.boundary_loops, f.margin_edges,
                f.non_manifold_edges, f.inconsistent_edges, f.inward_faces, f.enclosed_volume, f.area, size.x(),
                size.y(), size.z(), f.margin_z_min, f.margin_z_max, f.min_angle_deg, f.max_angle_deg,
                static_cast<int>(std::lround(f.frac_below_20 * f.faces)),
                static_cast<int>(std::lround(f.frac_below_30 * f.faces)), 100.0 * f.frac_below_30, f.mean_aspect,
                f.max_aspect, f.edge_mean, f.edge_min, f.edge_max, f.edge_cv);
  return buf;
}

}  // namespace crownlink::toothgen
