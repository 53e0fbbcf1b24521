#pragma once
/// @file mesh_checks.h
/// Facts about a generated crown: topology (manifold, components, boundary loops, orientation) and
/// triangle quality (angles, aspect ratios, edge lengths), printed by the generator and the docs.
#include <crownlink/mesh/tri_mesh.h>

#include <string>

namespace crownlink::toothgen {

struct MeshFacts {
  int vertices = 0, faces = 0, edges = 0;
  int euler = 0;  ///< V - E + F (1 for a disk)
  int components = 0;
  int boundary_loops = 0;        ///< from MeshTopology
  int margin_edges = 0;          ///< edges of the longest boundary loop
  int non_manifold_edges = 0;    ///< edges with more than two faces
  int inconsistent_edges = 0;    ///< interior edges whose two faces traverse them the same way
  int inward_faces = 0;          ///< faces whose normal points toward the star centre
  double enclosed_volume = 0.0;  ///< mm^3, the shell closed by a fan over the margin (> 0: outward)
  double area = 0.0;             ///< mm^2
  Vec3 bbox_min = Vec3::Zero(), bbox_max = Vec3::Zero();
  double margin_z_min = 0.0, margin_z_max = 0.0;
  // Quality.
  double min_angle_deg = 0.0, max_angle_deg = 0.0;
  double frac_below_20 = 0.0, frac_below_30 = 0.0;  ///< fraction of triangles with an angle below
  double max_aspect = 0.0, mean_aspect = 0.0;       ///< longest edge / (2 sqrt(3) inradius), 1 = equilateral
  double edge_min = 0.0, edge_max = 0.0, edge_mean = 0.0, edge_cv = 0.0;  ///< cv = std / mean
};

/// Measures everything above. `star_centre` is the point the surface is star-shaped about.
MeshFacts measure(const TriMesh& mesh, const Vec3& star_centre);

/// Multi-line human-readable summary.
std::string describe(const MeshFacts& facts);

}  // namespace crownlink::toothgen
