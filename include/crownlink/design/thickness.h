#pragma once
/// @file thickness.h
/// Crown–abutment thickness (paper Sec. 4.2): per-vertex distance between the crown's outer surface and
/// the abutment, per-region ranges (Fig. 1) and per-region statistics. See docs/algorithms/thickness.md.
///
/// What a figure means: the distance between the designed (outer) crown surface and the abutment
/// surface. The ceramic itself is thinner by the cement gap (0.05 mm by default), because the inner crown
/// surface is the abutment offset outward by that gap. The clinical ranges are checked against this
/// crown–abutment distance, as in the paper.
#include <crownlink/core/json.h>
#include <crownlink/frame/regions.h>
#include <crownlink/geometry/closest_point.h>
#include <crownlink/mesh/mesh_topology.h>
#include <crownlink/mesh/tri_mesh.h>

#include <span>
#include <vector>

namespace crownlink {

/// How a thickness is measured.
enum class ThicknessMethod {
  PointToSurface,  ///< exact distance to the other surface (closest point on its triangles); reported
  NearestVertex,   ///< the paper's: distance to the nearest vertex of the other surface; over-estimates by
                   ///< at most the covering radius of a triangle (about 0.58 of its longest edge)
};

/// "point-to-surface" or "nearest-vertex" (the report's spelling).
[[nodiscard]] const char* to_string(ThicknessMethod method);

/// Thickness at every vertex of the measured mesh.
struct ThicknessField {
  /// #V of the measured mesh, mm: the distance to the other surface, negated when `inside` is 1.
  /// NaN at vertices that were not measured (a subset was asked for). Exception: the design session's
  /// field (measure_crown_thickness, thickness_loop.h) keeps the unsigned distance beside `inside`, since
  /// next to a ragged margin the open abutment's pseudonormal can give the wrong side.
  std::vector<double> value;
  std::vector<Vec3> closest;  ///< #V: the matching point on the other surface (a vertex for NearestVertex)
  /// #V: 1 when the vertex lies on the wrong side of the other surface (interpenetration): a crown vertex
  /// inside the abutment, or an abutment vertex outside the crown. `value` is then -distance (<= 0),
  /// except in the session's field (above).
  std::vector<char> inside;
  ThicknessMethod method = ThicknessMethod::PointToSurface;
};

/// Thickness at each crown vertex: its distance to the abutment surface (#V of crown). Builds a
/// SurfaceDistance of the abutment. Throws InputError when the abutment has no triangles or a coordinate
/// is not finite.
[[nodiscard]] ThicknessField crown_thickness(const TriMesh& crown, const TriMesh& abutment,
                                             ThicknessMethod method = ThicknessMethod::PointToSurface);
/// Thickness at each abutment vertex: its distance to the crown's outer surface (#V of abutment); what
/// the L-FFD loop uses (Eq. 4.7 moves abutment point r away from its crown point R).
[[nodiscard]] ThicknessField abutment_thickness(const TriMesh& abutment, const TriMesh& crown,
                                                ThicknessMethod method = ThicknessMethod::PointToSurface);

/// crown_thickness() with a prebuilt SurfaceDistance of the abutment. `subset`: the crown vertices to
/// measure (empty = all); the others get NaN / -1 / 0. When both meshes have the same vertex count (the
/// shared connectivity of crown and abutment) crown vertex i starts its search at abutment vertex i.
/// Throws InputError on a subset index out of range.
[[nodiscard]] ThicknessField crown_thickness(const std::vector<Vec3>& crown_vertices, const SurfaceDistance& abutment,
                                             ThicknessMethod method = ThicknessMethod::PointToSurface,
                                             std::span<const int> subset = {});
/// abutment_thickness() with a prebuilt SurfaceDistance of the crown; as above.
[[nodiscard]] ThicknessField abutment_thickness(const std::vector<Vec3>& abutment_vertices,
                                                const SurfaceDistance& crown,
                                                ThicknessMethod method = ThicknessMethod::PointToSurface,
                                                std::span<const int> subset = {});
/// Re-measures only `vertices` of an existing abutment field in place (after the loop moved them), with
/// field.method. The field must have #V = abutment_vertices.size() entries (InputError otherwise).
void update_abutment_thickness(ThicknessField& field, const std::vector<Vec3>& abutment_vertices,
                               const SurfaceDistance& crown, std::span<const int> vertices);

/// Options of a CrownThicknessMeter.
struct CrownThicknessMeterOptions {
  /// Fill SurfaceHit::nearest_vertex of hits() with the exact nearest abutment vertex; costs about 1.2x.
  /// When false it is -1.
  bool nearest_vertex = false;
  /// Also start each crown vertex's search at its previous closest face (after the first measure()).
  bool warm_start = true;
  /// Threads (0 = all hardware threads, at most 8; 1 = the calling thread only).
  int max_threads = 0;
};

/// Exact crown-side thickness for a fixed connectivity shared by crown and abutment (crown vertex i lies
/// near abutment vertex i), measured again and again while the abutment moves: what the thickness loop
/// calls every iteration. Owns the abutment's SurfaceDistance (its triangle hierarchy is built once here
/// and refitted in O(#V + #F) by measure()) and the output buffers (no allocation after the first call).
/// Every value equals crown_thickness() of the same meshes (the exact point-to-surface distance).
/// Not thread safe (one meter per thread); measure() itself runs on several threads.
class CrownThicknessMeter {
 public:
  /// `abutment_vertices` (#V, mm) with the shared `faces` and their `topology` (#V vertices). Throws
  /// InputError as SurfaceDistance does (no faces, an index out of range, a non-finite coordinate).
  CrownThicknessMeter(std::span<const Vec3> abutment_vertices, std::vector<Triangle> faces,
                      const MeshTopology& topology, const CrownThicknessMeterOptions& options = {});

  /// Refits the abutment to `abutment_vertices` (#V, the same connectivity, mm) and measures every crown
  /// vertex (#V crown_vertices, mm): value = distance to the abutment surface, negated when the crown
  /// vertex is inside it (inside = 1), closest = the closest abutment point. Returns field(). Throws
  /// InputError on a size mismatch or a non-finite coordinate.
  const ThicknessField& measure(std::span<const Vec3> crown_vertices, std::span<const Vec3> abutment_vertices);
  /// measure() against the abutment as it is (constructed or last measured).
  const ThicknessField& measure(std::span<const Vec3> crown_vertices);

  /// Answers the next measure() may start from: hits[k] is the closest point of crown vertex
  /// vertices[k] at crown_vertices[vertices[k]] (#V, mm), found by `surface` at its generation
  /// `generation` (the thickness solve's last evaluation: ThicknessSolveResult). When `surface` is this
  /// meter's own abutment surface, the next measure() searches those crown vertices, where they have not
  /// moved, only against the abutment triangles that moved since (SurfaceDistance::closest_all_since),
  /// and the others in full: the same values. Seeds of another surface are ignored. Throws InputError
  /// when the sizes differ, a vertex or a hit's face is out of range, or the generation is later than
  /// the surface's.
  void seed(std::span<const int> vertices, std::span<const SurfaceHit> hits, std::span<const Vec3> crown_vertices,
            const SurfaceDistance* surface, std::uint64_t generation);

  /// The last measured field (#V; empty before the first measure()).
  [[nodiscard]] const ThicknessField& field() const { return field_; }
  /// The last measure()'s closest points (#V): distance, point, face, barycentric (in faces()[face]),
  /// outside (true = crown vertex outside the abutment, the right side).
  [[nodiscard]] const std::vector<SurfaceHit>& hits() const { return hits_; }
  /// The abutment surface as last refitted.
  [[nodiscard]] const SurfaceDistance& abutment() const { return surface_; }
  /// The same surface for a caller that refits it to positions of its own between measures (the thickness
  /// loop's solve): measure(crown, abutment) refits it again, and its answers do not depend on the
  /// positions it was built or last refitted at.
  [[nodiscard]] SurfaceDistance& abutment_surface() { return surface_; }
  /// Each crown vertex's closest abutment face at the last measure() (#V; empty before it): a warm start
  /// for other queries of the same crown vertices.
  [[nodiscard]] std::span<const int> last_faces() const { return previous_faces_; }
  [[nodiscard]] const std::vector<Triangle>& faces() const { return surface_.faces(); }

 private:
  void measure_from_seeds(std::span<const Vec3> crown_vertices, const ClosestQuery& query);

  SurfaceDistance surface_;
  CrownThicknessMeterOptions options_;
  std::vector<int> identity_, previous_faces_;
  std::vector<SurfaceHit> hits_;
  ThicknessField field_;
  // Seeds for the next measure(): per crown vertex a flag, the point its hit answers; their generation.
  std::vector<char> seeded_;
  std::vector<Vec3> seed_points_;
  std::uint64_t seed_generation_ = 0;
  bool has_seeds_ = false;
  // Scratch of a seeded measure(): the two groups' crown vertices, points, hints and answers.
  std::vector<int> group_[2], group_hints_, group_faces_;
  std::vector<Vec3> group_points_;
  std::vector<SurfaceHit> group_hits_;
};

/// A closed thickness interval, mm.
struct ThicknessRange {
  double lo = 0.0, hi = 0.0;
  [[nodiscard]] bool contains(double t) const { return t >= lo && t <= hi; }
};

/// The clinical ranges per region (paper Fig. 1), mm.
struct ThicknessRanges {
  ThicknessRange axial{1.0, 1.5};
  ThicknessRange occlusal{1.5, 2.0};
  /// The range of a region.
  [[nodiscard]] const ThicknessRange& of(Region region) const;
  /// Throws InputError when a bound is not finite or negative, or lo > hi.
  void validate() const;
};

/// Statistics of one region's measured vertices (unmeasured NaN entries are skipped).
struct RegionStats {
  int count = 0;                            ///< measured vertices
  double min = 0.0, max = 0.0, mean = 0.0;  ///< mm; 0 when count is 0
  double in_range_fraction = 1.0;           ///< in [0, 1]; 1 when count is 0 (nothing is out of range)
  int below = 0, above = 0;                 ///< vertices under lo / over hi
  std::vector<int> worst;                   ///< up to worst_count out-of-range vertices, most out of range first
};

/// The thickness summary of a design.
struct ThicknessReport {
  RegionStats axial, occlusal;
  /// Margin-band vertices (either region), each judged against its own region's range for the in-range
  /// fraction, below/above and worst; not part of all_in_range.
  RegionStats margin;
  int margin_excluded = 0;  ///< = margin.count
  /// Transition-band vertices (RegionLabels::in_transition_band, outside the margin band), reported apart:
  /// they must not be thinner than their region's minimum but may be thicker than its maximum (the line
  /// angle between the occlusal and axial walls); count 0 when the labels have no transition band.
  RegionStats transition;
  /// Every measured axial and occlusal vertex outside both bands is in range, and no transition-band
  /// vertex is below its minimum.
  bool all_in_range = true;
  ThicknessMethod method = ThicknessMethod::PointToSurface;
};

/// Summarizes a field by region. `labels` must have #V entries (in_margin_band and in_transition_band may
/// be empty = no band);
/// throws InputError on a size mismatch, a bad range (ranges.validate()) or worst_count < 0.
[[nodiscard]] ThicknessReport summarize(const ThicknessField& field, const RegionLabels& labels,
                                        const ThicknessRanges& ranges = {}, int worst_count = 10);

/// {"count", "min", "max", "mean", "in_range_fraction", "below", "above", "worst_vertices"}: the per-region
/// statistics as report.json (CLI and GUI) write them.
[[nodiscard]] json::Value stats_to_json(const RegionStats& stats);

}  // namespace crownlink
