#pragma once
/// @file classification.h
/// Occlusal/axial classification of the crown's vertices (paper Sec. 2, last step) and the margin band.
///
/// In local coordinates (O at 0) the ray from O through vertex p is r(t) = t·p. Per axis i it meets the
/// box's far plane at t_i = max_i / p_i (p_i > 0) or min_i / p_i (p_i < 0), never when p_i = 0. The ray
/// leaves the box through the face of the smallest t_i; the vertex is occlusal when that is the top face
/// (z = max_z), axial otherwise. Decisions made here:
///  - ties (a ray through an edge or corner of the top face) count as occlusal: the top face owns its rim;
///    ties are within a relative 1e-12;
///  - a vertex at O (|p| < 1e-9 mm) is axial: O lies at the height of the A–B bumps, on the axial walls;
///  - O outside the box (inconsistent picks) uses the same rule: the box is the bounding box of the
///    vertices, so the ray enters it before reaching the vertex and leaves it after, through the face of
///    the smallest far-plane t, i.e. the first exit beyond the vertex;
///  - a box thinner than 1e-6 mm along an axis is an InputError (a flat mesh has no occlusal side).
/// Margin band: a vertex whose Euclidean distance to the margin polyline (the longest boundary loop) is at
/// most margin_band; a closed mesh has no margin and no band.
///
/// Two options beyond the paper, both off by default (docs/algorithms/lffd.md, "Can the requirement be
/// met at all?", says why they exist and what they change):
///  - steep_occlusal_angle: a box-occlusal vertex whose outward (angle-weighted) normal is more than this
///    many degrees from Z becomes axial (an incisor's labial and lingual incisal third, whose reduction a
///    technician measures as axial reduction). 180 = the box alone.
///  - transition_band: a vertex outside the margin band within this Euclidean distance (mm) of a vertex
///    of the other region (also outside the margin band) is flagged in_transition_band and judged apart,
///    as the margin band is: the rounded line angle between the occlusal and axial walls. 0 = none.
#include <crownlink/frame/local_frame.h>
#include <crownlink/frame/regions.h>
#include <crownlink/mesh/mesh_topology.h>
#include <crownlink/mesh/tri_mesh.h>

#include <vector>

namespace crownlink {

/// Options of classify_regions.
struct ClassifyOptions {
  double margin_band = 1.0;             ///< mm from the margin loop (0 keeps only the loop's own vertices)
  double steep_occlusal_angle = 180.0;  ///< degrees in (0, 180]; 180 = the paper's box classification alone
  double transition_band = 0.0;         ///< mm, >= 0; 0 = no vertex judged apart at the region boundary
};

/// Region of every vertex, the margin band and the transition band. @throws InputError for a box of (near)
/// zero extent, a negative or non-finite margin_band or transition_band, a steep_occlusal_angle outside
/// (0, 180], or a topology of another mesh
[[nodiscard]] RegionLabels classify_regions(const TriMesh& mesh, const MeshTopology& topology, const LocalFrame& frame,
                                            const LocalBox& box, const ClassifyOptions& options = {});

/// The region of one point given in local coordinates (the rule above).
[[nodiscard]] Region classify_local_point(const Vec3& local, const LocalBox& box);

/// Euclidean distance of every vertex to the margin polyline (the longest boundary loop, closed), mm;
/// +inf for all vertices of a closed mesh. #V
[[nodiscard]] std::vector<double> distance_to_margin(const TriMesh& mesh, const MeshTopology& topology);

/// Per vertex 1 when distance_to_margin() <= radius (mm, >= 0), else 0: the same flags, without the
/// distances (a vertex far from the margin is decided near the root of the segments' tree). All 0 for a
/// closed mesh. #V
[[nodiscard]] std::vector<char> within_margin(const TriMesh& mesh, const MeshTopology& topology, double radius);

/// Counts of a labelling: occlusal, axial (they sum to #V), margin-band and transition-band vertices.
struct RegionCounts {
  int occlusal = 0, axial = 0, margin = 0, transition = 0;
};
[[nodiscard]] RegionCounts count_regions(const RegionLabels& labels);

}  // namespace crownlink
