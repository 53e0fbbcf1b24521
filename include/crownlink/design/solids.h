#pragma once
/// @file solids.h
/// The watertight exports: the abutment closed at its base, and the crown solid (outer surface, inner
/// surface facing the abutment, and the band joining their margin loops, which the shared connectivity
/// makes direct: margin vertex i of the crown pairs with margin vertex i of the inner surface).
#include <crownlink/frame/local_frame.h>
#include <crownlink/mesh/self_intersection.h>
#include <crownlink/mesh/tri_mesh.h>

#include <string>
#include <vector>

namespace crownlink {

/// Closes an open surface at its boundary loop `loop` (ordered as MeshTopology gives it) with a cap
/// triangulated by ear clipping in the plane normal to `axis`. Where the loop is not simple seen along
/// `axis` (a jagged margin folding over itself; ear clipping finds no ear), the cap is a fan around a new
/// vertex at the loop's centroid instead. Either cap continues the surface's orientation.
/// @throws InputError when the loop has fewer than 3 vertices.
TriMesh close_loop(const TriMesh& open, const std::vector<int>& loop, const Vec3& axis);

/// Options of close_loop_without_crossings.
struct CapOptions {
  /// How far below the lowest loop vertex (along -axis) the skirt's flat base lies, mm; > 0.
  double skirt_depth = 0.2;
};

/// close_loop(), unless its cap passes through the surface (a scalloped margin whose cap spans under a
/// wall pressed inward): then the loop is closed by a skirt instead, straight walls from each loop vertex
/// along -axis down to a plane `skirt_depth` below the lowest loop vertex, and a flat cap there. The
/// skirt cannot cross a surface that lies on the +axis side of its loop. Of the two, the one with fewer
/// crossing face pairs is returned (the cap on a tie). `crossings` (may be null) receives
/// find_self_intersections() of the returned mesh, from the search that chose it. @throws InputError as
/// close_loop.
TriMesh close_loop_without_crossings(const TriMesh& open, const std::vector<int>& loop, const Vec3& axis,
                                     const CapOptions& options = {}, SelfIntersections* crossings = nullptr);

/// Outer crown + inner crown (reversed, so its normals face the abutment) + the margin band.
/// `outer` and `inner` share connectivity; `margin` is their common margin loop. Where the band crosses
/// the solid at an ear of a ragged margin (a margin vertex in one face only, whose inner triangle the
/// smoothed inner margin flattened or turned over), that inner triangle is left out and the band joins
/// the ear to its neighbour's inner vertex, while that lowers the crossings; elsewhere the solid holds
/// every inner face. `crossings` (may be null) receives find_self_intersections() of the returned solid,
/// from the search that checked it.
TriMesh crown_solid(const TriMesh& outer, const TriMesh& inner, const std::vector<int>& margin,
                    SelfIntersections* crossings = nullptr);

/// What check_watertight found.
struct WatertightReport {
  bool watertight = false;     ///< every edge in exactly two faces, consistently oriented
  bool outward = false;        ///< positive signed volume
  int boundary_edges = 0;      ///< edges in one face
  int non_manifold_edges = 0;  ///< edges in more than two faces
  int inconsistent_edges = 0;  ///< edges used twice in the same direction
  int degenerate_faces = 0;    ///< area below 1e-12 mm²
  double volume = 0;           ///< mm³
  [[nodiscard]] bool ok() const { return watertight && outward && degenerate_faces == 0; }
  [[nodiscard]] std::string describe() const;
};
WatertightReport check_watertight(const TriMesh& mesh);

}  // namespace crownlink
