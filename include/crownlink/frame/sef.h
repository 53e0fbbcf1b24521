#pragma once
/// @file sef.h
/// Semi-interactive extraction of feature points (SEF, paper Sec. 2): the user clicks near a feature and
/// the program takes the most salient vertex within a fuzzy region of 2 mm around the click.
///
/// The fuzzy region is the geodesic disc (Dijkstra along edges, see edge_geodesic.h) of `radius` mm
/// around the foot of the seed, the closest point of the surface to the seed; boundary vertices are kept
/// out. Three saliency criteria (SefCriterion):
///  - RawGaussian: the paper's, the largest |K| of Eq. 2.1 at a single vertex;
///  - SmoothedGaussian: the largest |K| averaged over a small geodesic disc (curvature.h);
///  - NormalPeak: the vertex that sticks out most along the region's mean normal.
/// The default is the one that landed best on the real scans (docs/algorithms/frame.md).
#include <crownlink/geometry/curvature.h>
#include <crownlink/mesh/mesh_topology.h>
#include <crownlink/mesh/tri_mesh.h>

#include <string>

namespace crownlink {

/// What makes a vertex the feature of its fuzzy region.
enum class SefCriterion {
  RawGaussian,       ///< max |K(v)| (paper Eq. 2.1 as printed)
  SmoothedGaussian,  ///< max |K̄(v)|, K averaged over a geodesic disc of smoothing_radius
  NormalPeak,        ///< max (v − foot)·n̄, n̄ the area-weighted mean normal of the region
};

/// Name of a criterion ("raw-gaussian", "smoothed-gaussian", "normal-peak").
[[nodiscard]] const char* to_string(SefCriterion criterion);

/// Options of pick_feature.
struct SefOptions {
  double radius = 2.0;                                ///< fuzzy region radius, mm (paper: 2 mm)
  SefCriterion criterion = SefCriterion::NormalPeak;  ///< measured best on the real scans (docs)
  double smoothing_radius = 0.6;                      ///< SmoothedGaussian disc radius, mm
  std::string label = "the seed";                     ///< names the seed in messages ("seed for A")
};

/// The picked feature.
struct SefResult {
  int vertex = -1;                ///< picked vertex index
  Vec3 point = Vec3::Zero();      ///< its position, mm
  double gaussian_curvature = 0;  ///< raw K (Eq. 2.1) at the picked vertex, 1/mm²
  double score = 0;               ///< the criterion's value at the pick (1/mm² or mm)
  SefCriterion criterion = SefCriterion::NormalPeak;
  Vec3 seed = Vec3::Zero();  ///< the seed as given
  Vec3 foot = Vec3::Zero();  ///< closest surface point to the seed
  double seed_distance = 0;  ///< |seed − foot|, mm
  int region_vertices = 0;   ///< interior vertices in the fuzzy region
  std::string reason;        ///< one line: why this vertex
};

/// Picks the feature near `seed` (a clicked surface point or a 3-D point near the surface).
/// @throws InputError when the mesh is empty, the seed is not finite, the seed is farther than
///         options.radius from the surface ("the seed for A is 5.2 mm from the surface; click within
///         2 mm"), or the region holds no interior vertex
[[nodiscard]] SefResult pick_feature(const TriMesh& mesh, const MeshTopology& topology, const Vec3& seed,
                                     const SefOptions& options = {});

/// Same, with the curvature of `mesh` computed once by the caller (several picks on one mesh).
[[nodiscard]] SefResult pick_feature(const TriMesh& mesh, const MeshTopology& topology,
                                     const GaussianCurvature& curvature, const Vec3& seed,
                                     const SefOptions& options = {});

/// Closest point of the surface to `p`: (point, face index). Brute force over faces, O(#F).
/// @throws InputError when the mesh has no faces
[[nodiscard]] std::pair<Vec3, int> closest_surface_point(const TriMesh& mesh, const Vec3& p);

}  // namespace crownlink
