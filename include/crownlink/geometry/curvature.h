#pragma once
/// @file curvature.h
/// Discrete Gaussian curvature per vertex (paper Eq. 2.1, read as in Meyer, Desbrun, Schröder and Barr
/// 2003, "Discrete differential-geometry operators for triangulated 2-manifolds"):
///
///     K(v) = (2π − Σ_j θ_j) / A_mixed(v)            interior vertex
///     K(v) = ( π − Σ_j θ_j) / A_mixed(v)            boundary vertex (geodesic curvature of the boundary)
///
/// θ_j are the corner angles at v of its incident triangles and A_mixed is the mixed Voronoi area (the
/// Voronoi cell clipped to the triangle; for an obtuse triangle, half its area at the obtuse corner and a
/// quarter at the other two). The angle defects alone satisfy discrete Gauss–Bonnet exactly:
/// Σ_v K(v)·A_mixed(v) = 2πχ. The paper prints Eq. 2.1 without the parentheses; that reading would make
/// K depend on 2π alone and is not what its Fig. 2 describes.
///
/// Real scans are noisy, so a smoothed field is also provided: the integrated curvature over a geodesic
/// disc divided by the disc's area (see smooth_vertex_field).
#include <crownlink/mesh/mesh_topology.h>
#include <crownlink/mesh/tri_mesh.h>

#include <vector>

namespace crownlink {

/// The per-vertex quantities of Eq. 2.1, all #V long.
struct GaussianCurvature {
  std::vector<double> angle_defect;  ///< 2π − Σθ (interior) or π − Σθ (boundary), radians
  std::vector<double> area;          ///< mixed Voronoi area A_mixed, mm²
  std::vector<double> k;             ///< angle_defect / area, 1/mm²; 0 where area is 0 (isolated vertex)
};

/// Mixed Voronoi area of every vertex (Meyer et al. 2003, Fig. 4), #V, mm². The areas sum to the mesh
/// area. Degenerate (zero-area) triangles contribute nothing.
[[nodiscard]] std::vector<double> mixed_voronoi_areas(const TriMesh& mesh);

/// Discrete Gaussian curvature of every vertex (Eq. 2.1). `topology` must be built from `mesh`.
[[nodiscard]] GaussianCurvature gaussian_curvature(const TriMesh& mesh, const MeshTopology& topology);

/// Options of smooth_vertex_field.
struct SmoothFieldOptions {
  double radius = 0.6;  ///< geodesic radius of the averaging disc, mm (Dijkstra along edges)
};

/// Area-weighted average of a per-vertex density over a geodesic disc around each vertex:
///     s(v) = Σ_{u : g(v,u) ≤ r} f(u)·A(u) / Σ_{u : g(v,u) ≤ r} A(u)
/// With f = K this is the integrated Gaussian curvature of the disc over its area, which is stable under
/// scanner noise where the single-vertex value is not. g is the Dijkstra distance along mesh edges (an
/// over-estimate of the true geodesic by a few percent on regular meshes).
/// @param field #V values; @param area #V weights (e.g. GaussianCurvature::area)
/// @param vertices the vertices to evaluate (others are left 0); empty = all
/// @return #V smoothed values
/// @throws InputError when field/area sizes differ from #V or the radius is not positive
[[nodiscard]] std::vector<double> smooth_vertex_field(const TriMesh& mesh, const MeshTopology& topology,
                                                      const std::vector<double>& field, const std::vector<double>& area,
                                                      const SmoothFieldOptions& options = {},
                                                      const std::vector<int>& vertices = {});

}  // namespace crownlink
