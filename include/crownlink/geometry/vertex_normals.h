#pragma once
/// @file vertex_normals.h
/// Unit vertex normals of a triangle mesh: the sum of the incident faces' unit normals weighted by face
/// area or by the interior angle at the vertex (Thürmer & Wüthrich), normalized. Faces are counter-
/// clockwise seen from outside, so normals point outward. A vertex with no non-degenerate incident face
/// gets the zero vector.
#include <crownlink/mesh/mesh_topology.h>
#include <crownlink/mesh/tri_mesh.h>

#include <span>
#include <vector>

namespace crownlink {

/// How the incident faces are weighted.
enum class NormalWeighting {
  Area,  ///< by face area (cheapest; biased toward large triangles)
  Angle  ///< by the interior angle at the vertex (independent of how the 1-ring is triangulated)
};

/// #V unit normals.
/// @throws InputError when a face index is outside [0, #V).
[[nodiscard]] std::vector<Vec3> vertex_normals(const TriMesh& mesh, NormalWeighting weighting = NormalWeighting::Angle);

/// #V unit normals from separate arrays (no TriMesh copy, e.g. the crown's positions during a drag); one
/// pass over the faces.
/// @throws InputError when a face index is outside [0, positions.size()).
[[nodiscard]] std::vector<Vec3> vertex_normals(std::span<const Vec3> positions, std::span<const Triangle> faces,
                                               NormalWeighting weighting = NormalWeighting::Angle);

/// #V unit normals gathered vertex by vertex through the topology's vertex→face lists (same values as
/// above up to rounding; each vertex's sum in a fixed order).
/// @throws InputError when positions.size() != topology.num_vertices().
[[nodiscard]] std::vector<Vec3> vertex_normals(std::span<const Vec3> positions, std::span<const Triangle> faces,
                                               const MeshTopology& topology,
                                               NormalWeighting weighting = NormalWeighting::Angle);

/// The unit normal of one vertex v (cost: its incident faces only), e.g. for a drag along the normal.
/// `v` must be a vertex of the topology (asserted).
[[nodiscard]] Vec3 vertex_normal(std::span<const Vec3> positions, std::span<const Triangle> faces,
                                 const MeshTopology& topology, int v,
                                 NormalWeighting weighting = NormalWeighting::Angle);

}  // namespace crownlink
