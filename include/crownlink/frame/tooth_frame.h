#pragma once
/// @file tooth_frame.h
/// The tooth's local coordinate system from the four landmarks (paper Sec. 2, steps 2–4):
///
///     Z = normalize(AB × CD), oriented occlusal     (AB = B − A, CD = D − C)
///     X = normalize(AB)                              (AB × CD ⟂ AB, so X ⟂ Z exactly)
///     Y = Z × X                                      (right-handed, orthonormal)
///     O = the intersection of line AB with the projection of line CD into the plane through AB with
///         normal Z (equivalently the point of line AB closest to line CD)
///
/// and the box of all vertices in (X, Y, Z) about O. Z's sign: on an open crown Z points from the margin
/// loop toward the crown's bulk (the paper's "gingival to occlusion direction"); on a closed mesh it
/// follows the pick order (AB × CD). `flip_z` reverses the result in both cases; flipping Z also flips
/// Y so that the frame stays right-handed (X stays along AB).
#include <crownlink/frame/landmarks.h>
#include <crownlink/frame/local_frame.h>
#include <crownlink/mesh/mesh_topology.h>
#include <crownlink/mesh/tri_mesh.h>

#include <string>

namespace crownlink {

/// How Z's sign is chosen.
enum class ZOrientation {
  Auto,       ///< open crown: away from the margin loop toward the bulk; closed mesh: pick order
  PickOrder,  ///< always AB × CD as picked
};

/// Options of build_frame.
struct FrameOptions {
  ZOrientation orientation = ZOrientation::Auto;
  bool flip_z = false;                 ///< reverse Z (and Y) after orientation; the user's override
  double min_landmark_distance = 0.1;  ///< mm; closer landmarks are "coincident"
  double min_angle_deg = 5.0;          ///< AB and CD closer to parallel than this are degenerate
};

/// The frame, its box and how Z was oriented.
struct ToothFrame {
  LocalFrame frame;            ///< origin O and axes X, Y, Z (world)
  LocalBox box;                ///< box of all vertices in local coordinates, mm
  bool z_flipped = false;      ///< Z is −normalize(AB × CD)
  std::string z_reason;        ///< one line: why Z points the way it does
  double ab_cd_angle_deg = 0;  ///< angle between lines AB and CD, degrees in [0, 90]
  double line_gap = 0;         ///< |distance along Z between line AB and line CD|, mm
  bool origin_in_box = true;   ///< O lies inside the box (false only for inconsistent picks)
};

/// Builds the frame from the landmark points (usually SEF picks).
/// @throws InputError for a mesh without vertices, non-finite landmarks, two landmarks closer than
///         min_landmark_distance ("A and B coincide (0.02 mm apart)"), or AB and CD within min_angle_deg
///         of parallel
[[nodiscard]] ToothFrame build_frame(const TriMesh& mesh, const MeshTopology& topology, const Landmarks& points,
                                     const FrameOptions& options = {});

/// The box of all vertices in the frame's local coordinates. @throws InputError for an empty mesh
[[nodiscard]] LocalBox local_bounding_box(const TriMesh& mesh, const LocalFrame& frame);

/// Area-weighted centroid of the surface, mm (the crown's "bulk" for orienting Z); the vertex centroid
/// when the mesh has no area. @throws InputError for a mesh without vertices
[[nodiscard]] Vec3 surface_centroid(const TriMesh& mesh);

/// Length-weighted centroid of the longest boundary loop (the cervical margin), mm.
/// @pre topology.boundary_loops() is not empty
[[nodiscard]] Vec3 margin_centroid(const TriMesh& mesh, const MeshTopology& topology);

}  // namespace crownlink
