#pragma once
/// @file undercut.h
/// Undercuts of a surface along a path of insertion: where a part seated along −axis (the crown onto its
/// abutment) could not pass. A face is undercut when its outward normal points below the plane normal to
/// the axis. A vertex's undercut depth is how far the surface above it overhangs it, measured across the
/// axis along the vertex's outward normal: the blockout a part seated along the axis would need there
/// (the horizontal distance a dental surveyor's undercut gauge measures). Measurement only: nothing here
/// changes a design.
#include <crownlink/mesh/tri_mesh.h>

#include <vector>

namespace crownlink {

/// Options of find_undercuts().
struct UndercutOptions {
  /// A face is undercut when its unit normal n has n·axis < −sin(tolerance_deg) − 1e-9 (the 1e-9 keeps
  /// exactly vertical walls out). Degrees, in [0, 90).
  double tolerance_deg = 0.0;
};

/// Undercuts of a mesh along one axis.
struct Undercuts {
  Vec3 axis = Vec3::UnitZ();        ///< unit path of insertion: the part moves along −axis to seat
  double area = 0.0;                ///< mm², every face
  double undercut_area = 0.0;       ///< mm², the undercut faces
  std::vector<char> face_undercut;  ///< #F, 1 where the face is undercut
  /// #V, mm: for a vertex whose normal points below the plane normal to the axis (by more than the
  /// tolerance), the length of the segment from it along its normal's component across the axis that
  /// lies, seen along the axis, under the part of the surface at or above its height, up to where the
  /// segment meets the surface again. Measured on walls facing away from the mesh's axis (its projected
  /// centre), as an abutment's do: a vertex whose normal turns toward it (inside a hollow; an ear of a
  /// ragged margin turned in) gets 0, as does every vertex not undercut.
  std::vector<double> depth;
  double max_depth = 0.0;   ///< mm, the largest depth
  int deepest_vertex = -1;  ///< where it is; −1 when no vertex is undercut
};

/// The undercuts of `mesh` along `axis` (any length > 0; normalized). Faces are counter-clockwise seen
/// from outside. Degenerate faces count toward nothing. Cost: one pass over the faces, and per undercut
/// vertex a walk along its ray through a 2-D grid of the faces projected along the axis (the molar's
/// abutment, 12,958 vertices: about 15 ms on two cores; crownlink-bench row Undercuts).
/// @throws InputError when the axis is zero or not finite, the tolerance is outside [0, 90), a vertex is
/// not finite, or a face index is outside [0, #V).
[[nodiscard]] Undercuts find_undercuts(const TriMesh& mesh, const Vec3& axis, const UndercutOptions& options = {});

/// Options of least_undercut_axis().
struct InsertionSearchOptions {
  double max_tilt_deg = 20.0;  ///< the search cone's half angle around the reference, degrees, in [0, 90)
  double step_deg = 1.0;       ///< spacing of the directions tried, degrees, in (0, 10]
  double tolerance_deg = 0.0;  ///< as UndercutOptions::tolerance_deg
};

/// A path of insertion and its undercut area.
struct InsertionAxis {
  Vec3 axis = Vec3::UnitZ();   ///< unit
  double tilt_deg = 0.0;       ///< angle from the reference axis, degrees
  double undercut_area = 0.0;  ///< mm², as Undercuts::undercut_area along `axis`
};

/// The direction within `max_tilt_deg` of `reference` along which the fewest mm² of `mesh` are undercut
/// (faces only, not depths). Tried: the reference, then rings `step_deg` apart in tilt, each with
/// directions about `step_deg` apart around it. On a tie the smaller tilt wins, so a mesh with no
/// undercut along the reference keeps it. Cost: one pass over the faces per direction (the default cone
/// tries about 1,300; the molar's abutment: about 12 ms on two cores; row LeastUndercutAxis).
/// @throws InputError as find_undercuts(), or when the cone or the step is outside its range.
[[nodiscard]] InsertionAxis least_undercut_axis(const TriMesh& mesh, const Vec3& reference,
                                                const InsertionSearchOptions& options = {});

}  // namespace crownlink
