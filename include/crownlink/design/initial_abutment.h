#pragma once
/// @file initial_abutment.h
/// The initial abutment (paper Sec. 3): the crown's connectivity (C' = C), scaled about the frame origin
/// O (Eq. 3.1/3.2), then smoothed (Eq. 3.3) with the margin loop held fixed.
#include <crownlink/design/design_params.h>
#include <crownlink/frame/local_frame.h>
#include <crownlink/mesh/mesh_topology.h>
#include <crownlink/mesh/tri_mesh.h>

namespace crownlink {

/// Per-axis scale factors in the local frame: `positive` applies to local coordinates > 0 (the buccal,
/// mesial and occlusal sides of O), `negative` to those < 0. With InitialScaling::Paper both are the
/// paper's s = (l − D) / l (Eq. 3.1).
struct AbutmentScale {
  Vec3 positive = Vec3::Ones();
  Vec3 negative = Vec3::Ones();
  /// The paper's s_x, s_y, s_z (Eq. 3.1) — also the linkage ratio of Eq. 4.6.
  Vec3 paper = Vec3::Ones();
};

/// Scale factors for a crown whose local box is `box` (mm, in the frame of O).
/// @throws InputError when D is not smaller than a box extent (the abutment would vanish or invert).
AbutmentScale abutment_scale(const LocalBox& box, double d_axial, double d_occlusion, InitialScaling scaling);

/// Eq. 3.2: scales every vertex about O (piecewise per side for InitialScaling::PerSide; below O the
/// Z scale of PerSide is 1, so the abutment margin keeps the crown margin's height).
std::vector<Vec3> scale_about_origin(const std::vector<Vec3>& crown, const LocalFrame& frame,
                                     const AbutmentScale& scale);

/// Standard deviation (mm of arc length) of the smoothing of the abutment's margin line along the loop
/// (offset_abutment): removes the swallowtails of the inward offset where the crown's margin turns
/// tighter than the depth.
inline constexpr double kMarginLineSmoothing = 0.3;

/// InitialScaling::Offset: every crown vertex moved in along the smoothed normal field
/// (smoothed_normal_field) by D_axial or D_occlusion (ramping to the shared bound of the two ranges where
/// the regions meet) divided by the cosine between the field and the vertex normal, the depths smoothed
/// by `params.abutment_smoothing_iterations` passes of Eq. 3.3. The margin line (the longest boundary
/// loop) lies margin_line_depth() in along the field instead, smoothed along the loop by
/// kMarginLineSmoothing, at the depth the thickness solve gives the band above it. #V positions, mm.
std::vector<Vec3> offset_abutment(const TriMesh& crown, const MeshTopology& topology, const LocalFrame& frame,
                                  const LocalBox& box, const DesignParams& params);

/// The whole Sec. 3 step (Paper, PerSide): scale, then `params.abutment_smoothing_iterations` passes of uniform
/// Laplacian smoothing (Eq. 3.3) with the margin loop (the longest boundary loop) fixed, so the abutment's margin stays
/// a clean shoulder line under the crown's margin. Result has the crown's faces.
TriMesh initial_abutment(const TriMesh& crown, const MeshTopology& topology, const LocalFrame& frame,
                         const LocalBox& box, const DesignParams& params);

}  // namespace crownlink
