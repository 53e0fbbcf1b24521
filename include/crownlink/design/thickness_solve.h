#pragma once
/// @file thickness_solve.h
/// CrownLink's thickness loop (LoopVariant::CrownLink): the abutment as the weighted erosion of the crown.
/// See docs/algorithms/lffd.md.
///
/// The requirement is a lower bound per crown vertex j (its thickness, the exact distance from c_j to
/// the abutment's triangles, at least lo_j) and an upper bound (at most hi_j). The lower bounds say
/// exactly that the abutment stays outside every ball B(c_j, lo_j), so every valid abutment lies inside
/// E = {x inside the crown : |x − c_j| ≥ r_j for all j} and no abutment brings c_j nearer than
/// d(c_j, E) (thickness_bound.h measures it). The solve builds the abutment on ∂E with r_j = lo_j plus
/// a small clearance: each abutment vertex along the ray from its crown vertex, at the first point of
/// the ray in no ball (from the exit of one ball B(c_j, r_j) to the next, exact), relaxed along ∂E
/// (1-ring centroid, projected back onto φ(x) = min_j |x − c_j| − r_j = 0) so the mesh does not fold
/// where rays converge; then rounds in which crown vertices still too thin
/// (chords of the triangles) get larger balls and crown vertices too thick pull the nearest abutment
/// vertex to their nearest point of ∂E. The abutment must not pass through itself (it could not be
/// milled): where rays from the two flanks of a cusp crossed before reaching ∂E, the crossing faces
/// and rings around them are filled again from the vertices around them (mesh/self_intersection.h
/// finds them), and a correction round's or the reduction limit's move that makes faces cross is
/// taken back where it does.
#include <crownlink/design/design_params.h>
#include <crownlink/design/thickness.h>
#include <crownlink/frame/regions.h>
#include <crownlink/mesh/mesh_topology.h>
#include <crownlink/mesh/self_intersection.h>

#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <vector>

namespace crownlink {

/// Options of the thickness solve (defaults measured on the bundled and real teeth, docs/algorithms/lffd.md).
struct ThicknessSolveOptions {
  /// mm above its region's minimum that each crown vertex keeps clear (its ball radius r_j = lo_j +
  /// clearance), so the triangles of the abutment, which cut chords into the balls, stay outside lo_j.
  double clearance = 0.05;
  /// The clearance at the occlusal/axial boundary, mm: smaller, because the occlusal balls there set
  /// the thickness of the axial vertices next to them, which must stay under the axial maximum.
  double boundary_clearance = 0.02;
  /// Width of the ramp from `boundary_clearance` to `clearance`, mm of edge-path distance to the other
  /// region (also the ramp of the initial abutment's depth field).
  double boundary_ramp = 0.8;
  double tolerance = 0.002;  ///< mm: how near ∂E a projection onto it ends (a ray's point is exact)
  int relax_passes = 4;      ///< relaxations of the abutment along ∂E after the first projection
  int untangle_passes = 30;  ///< at most this many more, on faces turned over against their crown face
  /// Untangling stops after this many passes in a row without fewer turned faces than its best so far,
  /// and returns to its best pass: a pass can turn more faces over than it turns back (the correction
  /// rounds' untangling mostly did; docs/algorithms/lffd.md). <= 0: every pass, kept as it comes.
  int untangle_patience = 3;
  double relax_weight = 0.5;  ///< how far a relaxation moves a vertex toward its 1-ring centroid
  int fill_passes = 500;      ///< 1-ring averaging passes filling vertices no ray placed
  int patience = 3;           ///< correction rounds without a better state before stopping
  /// Rounds in which a too-thick crown vertex may pull the abutment vertex nearest to its nearest point
  /// of ∂E there (thickness_bound.h); several crown vertices often want the same abutment vertex.
  int snap_attempts = 1;
  /// Where several snaps want the same abutment vertex, it takes the asked-for point that leaves the
  /// worst of those crown vertices least above its maximum (false: the nearest claim's point).
  bool snap_compromise = true;
  /// Rounds of re-filling the faces where the abutment passes through itself (and 2 + round/2 rings
  /// around them) from the vertices around them, after the first placement and after relaxing (half as
  /// many after each correction round); 0 = never (the abutment may then cross itself under cusps).
  int crossing_repair_rounds = 8;
  /// Relaxation passes along ∂E over each re-filled patch. 2 was measured worse on four of six teeth
  /// (library molar 254 -> 642 crossing face pairs, scan 95.8 -> 93.4 % axial in range): off.
  int repair_relax_passes = 0;
  /// Where a re-fill does not lower the number of crossing faces: this many relaxation passes of the
  /// patch along ∂E instead, each keeping a centroid that lies in E (library molar: 289 -> 0 pairs).
  int repair_untangle_passes = 10;
  /// Give the margin band's vertices (all but the margin line, which is fixed) their region's target
  /// too, so the abutment keeps the crown at its minimum down to the margin line. The report still
  /// judges the band apart. false: no balls there, and the crown thins to 0.2-0.5 mm next to the margin
  /// while the margin line sits deeper, so the abutment's first rows fold outward (crown solids crossing
  /// themselves on the technician's crown; docs/algorithms/lffd.md).
  bool margin_band_targets = true;
  /// Beyond the paper: a path of insertion. Non-zero (unit): the abutment is kept where the crown can be
  /// seated on it along −seat_axis, with walls converging by seat_taper_deg. A point p of such an
  /// abutment sees no ball in the downward cone below it (insertion_bound.h), so every ball gets its
  /// shadow as more balls: a chain above it along the axis, a tenth of its radius apart, each wider by
  /// sin(taper) per mm of height (their union is the ball's shadow to about 0.1 % of its radius), up to
  /// the crown's top; each fixed (margin) vertex casts one as wide as its abutment vertex lies inside the
  /// crown's across the axis. Zero: no path of insertion (the paper's abutment, the default).
  Vec3 seat_axis = Vec3::Zero();
  double seat_taper_deg = 0.0;  ///< degrees per wall, in [0, 15]
};

/// Per-vertex values by region (#V): `axial` and `occlusal` deep inside each region, `axial_edge` and
/// `occlusal_edge` at the occlusal/axial boundary, linear in between over `ramp` mm of edge-path distance
/// to the other region. Margin-band vertices get their region's value too.
[[nodiscard]] std::vector<double> ramped_region_field(const TriMesh& crown, const MeshTopology& topology,
                                                      const RegionLabels& labels, double axial, double occlusal,
                                                      double axial_edge, double occlusal_edge, double ramp);

/// The thickness every crown vertex is given, t*_j = r_j (#V, mm): its region's minimum plus the
/// clearance (ThicknessSolveOptions::clearance, ramping to boundary_clearance at the occlusal/axial
/// boundary), never more than a quarter of the range above the minimum; NaN on the crown's boundary (the
/// margin line, held fixed) and, unless ThicknessSolveOptions::margin_band_targets, in the margin band.
/// `crown` gives the edge lengths of the ramp (distances along edges).
[[nodiscard]] std::vector<double> thickness_targets(const TriMesh& crown, const MeshTopology& topology,
                                                    const RegionLabels& labels, const ThicknessRanges& ranges,
                                                    const ThicknessSolveOptions& options = {});

/// How deep the abutment's margin line lies under the crown's margin, mm: the axial target of
/// thickness_targets (the axial minimum plus the clearance, capped alike), so that the margin line and
/// the band above it, which the solve places at that target, are at one depth.
[[nodiscard]] double margin_line_depth(const ThicknessRanges& ranges, const ThicknessSolveOptions& options = {});

/// Faces turned over against their crown face: face f of `faces` whose normal on `abutment` (#V, mm)
/// does not point to the side of its normal on `crown` (#V, mm; dot product <= 0, so a degenerate face
/// counts too). These are the folds the solve's untangling works on (ThicknessSolveOptions::untangle_passes).
/// Throws InputError when the sizes differ or a face indexes beyond them.
[[nodiscard]] int count_turned_faces(std::span<const Vec3> crown, std::span<const Vec3> abutment,
                                     std::span<const Triangle> faces);

/// What the solve needs besides the two surfaces (all #V, crown vertex i ↔ abutment vertex i).
struct ThicknessSolveInput {
  const MeshTopology* topology = nullptr;
  const std::vector<Triangle>* faces = nullptr;
  const RegionLabels* labels = nullptr;
  const ThicknessRanges* ranges = nullptr;
  std::span<const char> fixed;  ///< abutment vertices that never move (the margin loop)
  std::span<const Vec3> rays;   ///< unit u_i, outward: abutment vertex i lies on c_i − h·u_i, h > 0
  /// t*_j = r_j (thickness_targets); NaN = no ball. Vertices in the labels' margin band only place the
  /// abutment (their balls hold it off them): the result's counts judge the others.
  std::span<const double> targets;
  /// A point inside the tooth (the frame origin O): vertices whose own ray leaves the crown before it
  /// reaches ∂E (a wall thinner than 2 r) try the ray toward it. Unset: the crown's vertex centroid.
  std::optional<Vec3> center;
  /// Optional: a surface on these faces (at any positions) that the solve refits to its abutment before
  /// each detection instead of building its own, e.g. CrownThicknessMeter::abutment_surface(); others may
  /// refit it between run() calls. The answers are the same (closest-point ties go to the lower face).
  SurfaceDistance* abutment_surface = nullptr;
  /// Optional: a surface on these faces (at any positions) that the solve refits to the crown instead of
  /// building its own (e.g. the design session's, kept from one drag to the next); refitted again after
  /// each pause, so others may refit it between run() calls. The answers are the same.
  SurfaceDistance* crown_surface = nullptr;
  /// Empty, or #V of the crown: each crown vertex's last known closest abutment face, the first
  /// detection's warm start (CrownThicknessMeter::last_faces()); read by the first run().
  std::span<const int> warm_faces;
};

/// Where an erosion solve's time went, ms: ThicknessSolveResult::solve_ms by stage (the crown-side
/// detection is ThicknessSolveResult::thickness_ms). docs/algorithms/lffd.md gives the stages.
struct ErosionStageTimes {
  double setup_ms = 0;            ///< the crown's surface built or refitted, the balls and their tree built
  double placement_ms = 0;        ///< every free vertex along its ray onto ∂E, a membrane over the rest
  double crossing_repair_ms = 0;  ///< re-filling where the abutment crosses itself, and the reduction limit
  double relaxation_ms = 0;       ///< relaxing along ∂E and untangling, after the placement
  double corrections_ms = 0;      ///< the rounds: larger balls, snaps, their untangling, new crossings undone
  [[nodiscard]] double sum() const {
    return setup_ms + placement_ms + crossing_repair_ms + relaxation_ms + corrections_ms;
  }
  ErosionStageTimes& operator+=(const ErosionStageTimes& o) {
    setup_ms += o.setup_ms;
    placement_ms += o.placement_ms;
    crossing_repair_ms += o.crossing_repair_ms;
    relaxation_ms += o.relaxation_ms;
    corrections_ms += o.corrections_ms;
    return *this;
  }
  friend ErosionStageTimes operator-(ErosionStageTimes a, const ErosionStageTimes& b) {
    a.setup_ms -= b.setup_ms;
    a.placement_ms -= b.placement_ms;
    a.crossing_repair_ms -= b.crossing_repair_ms;
    a.relaxation_ms -= b.relaxation_ms;
    a.corrections_ms -= b.corrections_ms;
    return a;
  }
};

/// What one solve did.
struct ThicknessSolveResult {
  int iterations = 0;
  bool all_in_range = false;   ///< every judged crown vertex is within its region's range
  int below = 0, above = 0;    ///< judged crown vertices under / over their range at the end
  double rms_error = 0.0;      ///< mm, RMS of t − t* over the judged vertices at the end
  double thickness_ms = 0.0;   ///< crown-side detection
  double solve_ms = 0.0;       ///< everything but the detection: stages.sum()
  ErosionStageTimes stages{};  ///< solve_ms by stage
  int projected = 0;           ///< vertex projections done (all iterations)
  int unplaced = 0;            ///< free vertices no ray placed on ∂E (filled from their neighbours)
  int refilled = 0;            ///< vertex re-fills around faces that crossed other faces (all rounds)
  int crossing_faces = 0;      ///< abutment faces still crossing other abutment faces at the end
  /// The judged crown vertices' closest abutment points as last measured: judged_hits[k] is crown vertex
  /// judged_vertices[k]'s, on `hits_surface` at its generation `hits_generation` (the state last
  /// evaluated; a CrownThicknessMeter on that surface starts from them: CrownThicknessMeter::seed()).
  /// hits_surface is input.abutment_surface (null without one: the solve's own surface is gone).
  std::vector<int> judged_vertices;
  std::vector<SurfaceHit> judged_hits;
  const SurfaceDistance* hits_surface = nullptr;
  std::uint64_t hits_generation = 0;
  /// find_self_intersections() of the abutment as the solve left it (at the end, or paused), from the
  /// solve's own incremental search: the same pairs, folded edges and faces, without a search of the
  /// whole mesh.
  SelfIntersections crossings;
};

/// A solve_thickness() that can pause between correction rounds and go on later: the GUI's live drag
/// shows the state after a few rounds, and releasing the mouse finishes the same solve instead of
/// starting again. Run to its end in one or several run() calls, it ends exactly where
/// solve_thickness() ends. `crown`, `abutment` and what `input` points to must outlive it and must not
/// be changed by others between run() calls (`abutment` is written by each).
class ThicknessSolve {
 public:
  /// Nothing runs yet. Throws InputError on inputs of the wrong size (as solve_thickness()).
  ThicknessSolve(const std::vector<Vec3>& crown, std::vector<Vec3>& abutment, const ThicknessSolveInput& input,
                 int max_iterations, const ThicknessSolveOptions& options = {},
                 std::function<void(std::vector<Vec3>&)> clamp = {});
  ~ThicknessSolve();
  ThicknessSolve(ThicknessSolve&&) noexcept;
  ThicknessSolve& operator=(ThicknessSolve&&) noexcept;

  /// Goes on until the solve ends or `rounds` more correction rounds have started (the first call also
  /// places and relaxes the abutment). Returns finished(). Either way `abutment` then holds what
  /// solve_thickness() would return had it ended here (the best state measured, repaired) and result()
  /// describes it. Rethrows what the solve throws.
  bool run(int rounds);
  [[nodiscard]] bool finished() const;
  [[nodiscard]] const ThicknessSolveResult& result() const;

  struct State;  ///< what the solve's coroutine keeps between run() calls (thickness_solve.cpp)

 private:
  std::unique_ptr<State> state_;
};

/// Places `abutment` (modified in place) on ∂E and relaxes it there, then runs up to `max_iterations`
/// rounds of detection and radius correction (r_j grows where c_j is still thinner than t*_j), stopping
/// when no judged vertex is too thin (too-thick ones cannot be helped: see the file comment).
/// `clamp` (may be empty) is called after each step to impose bounds on the abutment (the reduction limit).
/// Keeps the best state measured (fewest vertices below range, then fewest faces crossing other faces,
/// then fewest out of range, then RMS).
/// Throws InputError on inputs of the wrong size.
ThicknessSolveResult solve_thickness(const std::vector<Vec3>& crown, std::vector<Vec3>& abutment,
                                     const ThicknessSolveInput& input, int max_iterations,
                                     const ThicknessSolveOptions& options = {},
                                     const std::function<void(std::vector<Vec3>&)>& clamp = {});

}  // namespace crownlink
