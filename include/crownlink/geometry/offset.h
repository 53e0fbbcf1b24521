#pragma once
/// @file offset.h
/// Offset of a surface along its unit vertex normals (pipeline step 8: the inner crown is the abutment
/// offset outward by the cement gap, 0.05 mm). Same connectivity; positive distances move outward (along
/// the normals of counter-clockwise faces). For small distances compared with the curvature radius and
/// the edge lengths the result stays free of fold-overs; that is why |distance| is limited to 1 mm.
#include <crownlink/geometry/vertex_normals.h>
#include <crownlink/mesh/self_intersection.h>
#include <crownlink/mesh/tri_mesh.h>

#include <span>
#include <vector>

namespace crownlink {

/// Largest |distance| (mm) accepted by the offsets.
inline constexpr double kMaxOffsetDistance = 1.0;

/// The mesh with every vertex moved by distance·n(v) (mm); faces copied. A vertex without a normal (no
/// non-degenerate incident face) stays where it is.
/// @throws InputError when distance is not finite or |distance| > 1 mm, or a face index is out of range.
[[nodiscard]] TriMesh offset_along_normals(const TriMesh& mesh, double distance,
                                           NormalWeighting weighting = NormalWeighting::Angle);

/// The offset positions only (no TriMesh copy): positions[v] + distance·n(v).
/// @throws InputError as above.
[[nodiscard]] std::vector<Vec3> offset_along_normals(std::span<const Vec3> positions, std::span<const Triangle> faces,
                                                     double distance,
                                                     NormalWeighting weighting = NormalWeighting::Angle);

/// An offset that does not pass through itself where the input does not (see offset_without_crossings).
struct CrossingFreeOffset {
  TriMesh mesh;                 ///< the offset surface, same connectivity as the input
  int redirected = 0;           ///< vertices whose offset direction was smoothed
  int crossing_faces = 0;       ///< faces of `mesh` still crossing other faces (0 unless the input crosses itself)
  SelfIntersections crossings;  ///< find_self_intersections(mesh), from the search that ended the passes
};

/// offset_along_normals(), then, where the offset passes through itself (a concave crease of the input
/// sharper than |distance|, where the normals of its two sides point at each other), the offset
/// directions of the crossing faces' vertices, a ring wider each pass, are replaced by the mean of
/// their 1-ring's directions and those vertices offset again. Every vertex still moves exactly
/// |distance| (mm), along a unit direction within its faces' normals. At most `passes` passes.
/// `boundary_smoothing` > 0 (mm): the directions of boundary vertices are first smoothed along their
/// loops (smooth_along_closed_polyline, that standard deviation): a boundary vertex's normal comes from
/// one side only and scatters from vertex to vertex, so the offset loop zigzags, which a crown solid's
/// band joining it to the outer margin cannot follow without crossing the inner surface.
/// @throws InputError as offset_along_normals, or for a negative boundary_smoothing.
[[nodiscard]] CrossingFreeOffset offset_without_crossings(const TriMesh& mesh, double distance, int passes = 8,
                                                          NormalWeighting weighting = NormalWeighting::Angle,
                                                          double boundary_smoothing = 0.0);

}  // namespace crownlink
