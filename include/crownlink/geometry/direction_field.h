#pragma once
/// @file direction_field.h
/// A smooth unit vector field over a mesh: its vertex normals diffused along the surface. The abutment
/// moves along it (docs/algorithms/lffd.md): unlike the raw normals it does not converge inside fissures
/// (offsets along raw normals cross there), and unlike rays from the frame origin it exists where the
/// crown is not star-shaped about O (molars with a waist).
#include <crownlink/mesh/mesh_topology.h>
#include <crownlink/mesh/tri_mesh.h>

#include <vector>

namespace crownlink {

/// Options of smoothed_normal_field().
struct DirectionFieldOptions {
  /// Smoothing length, mm: features narrower than this (fissures, cusp tips) do not show in the field.
  /// 4 mm measured best on the bundled molar (2 mm: rays cross under the marginal ridges).
  double length = 4.0;
  /// Most diffusion passes (each one uniform 1-ring average) on the mesh itself. A mesh fine enough to
  /// need more (about 50k vertices on a molar) is diffused on clusters of its vertices instead.
  int max_passes = 2000;
};

/// #V unit vectors: the angle-weighted vertex normals of `mesh`, averaged over 1-rings
/// (length / mean edge)² times so they diffuse about `length` mm. Zero-normal vertices take their
/// neighbours' direction. When that is more than `max_passes` (the cost grows as #V²), the normals are
/// summed over clusters (the vertices of a grid cell of length / sqrt(max_passes / 2) mm joined by mesh
/// edges inside it, so the two sides of a thin wall stay apart), diffused over the clusters' adjacency
/// (length / cluster spacing)² times, given back to their vertices and smoothed by (cluster spacing /
/// mean edge)² fine passes: the same length at any resolution, in linear time. Throws InputError on an
/// empty mesh or a non-positive length.
[[nodiscard]] std::vector<Vec3> smoothed_normal_field(const TriMesh& mesh, const MeshTopology& topology,
                                                      const DirectionFieldOptions& options = {});

}  // namespace crownlink
