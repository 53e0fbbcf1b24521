#pragma once
/// @file thickness_bound.h
/// How thin any valid abutment can make the crown at a vertex. The minima alone say that the abutment
/// stays outside every ball B(c_k, lo_k) around the judged crown vertices, so no abutment comes closer
/// to crown vertex c_j than the nearest point inside the crown that lies in none of the balls. Where that
/// distance exceeds the region's maximum, being too thick at c_j is forced: no abutment that meets the
/// minima elsewhere puts c_j in range. See docs/algorithms/lffd.md "Status".
#include <crownlink/core/json.h>
#include <crownlink/design/thickness.h>
#include <crownlink/frame/regions.h>
#include <crownlink/geometry/ball_field.h>
#include <crownlink/geometry/closest_point.h>
#include <crownlink/geometry/side_cache.h>
#include <crownlink/mesh/mesh_topology.h>

#include <limits>
#include <span>
#include <vector>

namespace crownlink {

/// Options of the estimate.
struct ThicknessBoundOptions {
  int directions = 96;        ///< rays per vertex, spread over the inward hemisphere (and a little beyond)
  int refine_levels = 6;      ///< halvings of the angular step of the local search around the best ray
  double initial_step = 0.0;  ///< rad, first step of that search; 0 = twice the spacing of `directions`
  int rounds_per_level = 4;   ///< moves per step size while they improve
  /// Non-zero: least_possible_thickness() also searches the columns along this axis
  /// (least_insertable_thickness() with no taper) and keeps the nearer answer. A point whose downward ray
  /// meets no ball is clear of the balls, and the column search finds the nearest of those where the
  /// rays' local search can miss a nearer clear point (by up to 0.94 mm on the bundled incisor).
  Vec3 columns_axis = Vec3::Zero();
  /// Non-zero: the abutment must be seatable along this axis (DesignParams::path_of_insertion), and the
  /// least thickness is least_insertable_thickness() with seat_taper_deg alone (the rays' clear points
  /// need not be seatable).
  Vec3 seat_axis = Vec3::Zero();
  double seat_taper_deg = 0.0;  ///< with seat_axis: the walls' convergence, degrees
};

/// `n` unit directions spread evenly over the sphere (a Fibonacci lattice).
[[nodiscard]] std::vector<Vec3> sphere_directions(int n);

/// The nearest point to c inside the crown (`crown_surface`, negative signed distance) that lies in no
/// ball of `balls`, searched along `directions` (those within about 107° of `inward`) and refined
/// locally; `hint_vertex` is c's vertex on the crown (a warm start for the inside test). Along each ray
/// the first clear point is exact (from one ball's exit to the next, to 1e-9 mm).
struct ClearPoint {
  double distance = std::numeric_limits<double>::infinity();  ///< mm; +inf when no ray found one
  Vec3 point = Vec3::Zero();
};
/// `sides` (may be null): a SideCache of `crown_surface` whose slot `hint_vertex` this call may use (no
/// other thread at the same time), so that the inside tests of nearby clear points need no query: the
/// same answers.
[[nodiscard]] ClearPoint nearest_clear_point(const BallField& balls, const SurfaceDistance& crown_surface,
                                             const Vec3& c, int hint_vertex, const Vec3& inward,
                                             const std::vector<Vec3>& directions,
                                             const ThicknessBoundOptions& options = {}, SideCache* sides = nullptr);

/// For each vertex j in `vertices`: the distance from c_j to the nearest point inside the crown outside
/// every ball B(c_k, lower[k]) (k with a finite lower bound), mm; +inf when no ray finds one. It is found
/// along `directions` rays from c_j (each exact, nearest_clear_point) plus a local search around the best,
/// and with options.columns_axis also on columns, so it is an upper bound of the true least thickness
/// that is tight when a search finds the nearest point (docs/algorithms/lffd.md). `inward` (#V, unit) is
/// the inward direction the rays are spread about. Throws InputError on sizes that do not match, or as
/// least_insertable_thickness() on a non-finite axis.
[[nodiscard]] std::vector<double> least_possible_thickness(const TriMesh& crown, const MeshTopology& topology,
                                                           std::span<const double> lower, std::span<const Vec3> inward,
                                                           std::span<const int> vertices,
                                                           const ThicknessBoundOptions& options = {});

/// Judged crown vertices too thick in `field` whose least possible thickness also exceeds their
/// region's maximum (by more than 0.005 mm), per region.
struct ForcedTooThick {
  int axial = 0, occlusal = 0;
  int axial_checked = 0, occlusal_checked = 0;  ///< too-thick vertices examined
};

/// Counts ForcedTooThick for the vertices of `field` above their range (margin band excluded; a
/// transition-band vertex keeps its minimum as a ball but is not counted).
/// `inward` as above (#V). The design session sets options.columns_axis to the frame's Z.
[[nodiscard]] ForcedTooThick forced_too_thick(const TriMesh& crown, const MeshTopology& topology,
                                              const RegionLabels& labels, const ThicknessRanges& ranges,
                                              const ThicknessField& field, std::span<const Vec3> inward,
                                              const ThicknessBoundOptions& options = {});

/// {"axial", "occlusal", "axial_checked", "occlusal_checked", "meaning"}: as report.json writes it.
[[nodiscard]] json::Value forced_to_json(const ForcedTooThick& forced);

}  // namespace crownlink
