#pragma once
/// @file thickness_solve.h
/// CrownLink's thickness loop (LoopVariant::CrownLink): the abutment that puts every crown vertex at its
/// target thickness, found by Gauss–Newton on the exact crown-side distance. See docs/algorithms/lffd.md.
///
/// The abutment is the crown's inner offset (its erosion): every abutment vertex sits where the ray from
/// its crown vertex along the smoothed normal field first reaches distance τ_i from the crown surface
/// (exact point-to-surface distance, found by Newton steps along the ray). Everything within τ of the
/// crown is ceramic, so each crown vertex's thickness is at least about τ; it exceeds τ only where the
/// crown bends faster than the ball of radius τ (sharp cusp tips, ridges). τ_i starts at the target
/// thickness t*_i (the middle of the region's range, ramping to the shared bound where the regions meet);
/// then crown-side exact detection finds the vertices still out of range and lowers (too thick) or raises
/// (too thin) τ of the abutment vertices under them, and those are projected again. Unlike smoothing the
/// abutment (Eq. 3.3), which fills fissures and leaves their floors thin, the offset keeps the anatomy
/// and is smooth at the scale of τ by construction.
#include <crownlink/design/design_params.h>
#include <crownlink/design/thickness.h>
#include <crownlink/frame/regions.h>
#include <crownlink/mesh/mesh_topology.h>

#include <functional>
#include <span>
#include <vector>

namespace crownlink {

/// Options of the thickness solve (defaults measured on the bundled and real teeth, docs/algorithms/lffd.md).
struct ThicknessSolveOptions {
  /// Width of the ramp of the target field at the occlusal/axial boundary, mm: the target is the
  /// common bound of the two ranges (1.5 mm by default) at the boundary and the middle of each range
  /// this far from it, so the abutment needs no step where the regions meet.
  double boundary_ramp = 0.8;
  /// Safety of the target at the boundary, mm: occlusal vertices aim this much above the occlusal
  /// minimum, axial ones `boundary_margin / 2` below the axial maximum.
  double boundary_margin = 0.04;
  double tolerance = 0.002;     ///< mm: bisection tolerance of a projection along its ray
  /// How far τ may go toward a range's bounds when correcting, mm inside the range.
  double tau_margin = 0.05;
  int fill_passes = 500;        ///< 1-ring averaging passes filling vertices whose ray never got τ deep
  int patience = 8;             ///< correction rounds without a better state before stopping
  int final_taubin = 3;         ///< Taubin λ|μ passes on the result (kept unless more vertices end too thin)
};

/// Per-vertex values by region (#V): `axial` and `occlusal` deep inside each region, `axial_edge` and
/// `occlusal_edge` at the occlusal/axial boundary, linear in between over `ramp` mm of edge-path distance
/// to the other region. Margin-band vertices get their region's value too.
[[nodiscard]] std::vector<double> ramped_region_field(const TriMesh& crown, const MeshTopology& topology,
                                                      const RegionLabels& labels, double axial, double occlusal,
                                                      double axial_edge, double occlusal_edge, double ramp);

/// The target thickness t*_j of every vertex (#V, mm): the middle of its region's range, ramping to the
/// common bound at the occlusal/axial boundary (ThicknessSolveOptions::boundary_ramp); NaN in the margin
/// band (not judged). When the ranges do not touch (axial hi < occlusal lo) each side ramps to its own bound.
/// `crown` gives the edge lengths of the ramp (distances along edges).
[[nodiscard]] std::vector<double> thickness_targets(const TriMesh& crown, const MeshTopology& topology,
                                                    const RegionLabels& labels, const ThicknessRanges& ranges,
                                                    const ThicknessSolveOptions& options = {});

/// What the solve needs besides the two surfaces (all #V, crown vertex i ↔ abutment vertex i).
struct ThicknessSolveInput {
  const MeshTopology* topology = nullptr;
  const std::vector<Triangle>* faces = nullptr;
  const RegionLabels* labels = nullptr;
  const ThicknessRanges* ranges = nullptr;
  std::span<const char> fixed;       ///< abutment vertices that never move (the margin loop)
  std::span<const Vec3> rays;        ///< unit u_i: the direction each abutment vertex moves along
  std::span<const double> targets;   ///< t*_j (thickness_targets); NaN = not judged
};

/// What one solve did.
struct ThicknessSolveResult {
  int iterations = 0;
  bool all_in_range = false;   ///< every judged crown vertex is within its region's range
  int below = 0, above = 0;    ///< judged crown vertices under / over their range at the end
  double rms_error = 0.0;      ///< mm, RMS of t − t* over the judged vertices at the end
  double thickness_ms = 0.0;   ///< crown-side detection
  double solve_ms = 0.0;       ///< projecting abutment vertices onto the offset
  int projected = 0;           ///< vertex projections done (all iterations)
};

/// Projects `abutment` (modified in place) onto the offset, then runs up to `max_iterations` rounds of
/// detection and τ correction, stopping when every judged vertex is in range.
/// `clamp` (may be empty) is called after each step to impose bounds on the abutment (the reduction limit).
/// Keeps the best state measured (fewest vertices below range, then fewest out of range, then RMS).
/// Throws InputError on inputs of the wrong size.
ThicknessSolveResult solve_thickness(const std::vector<Vec3>& crown, std::vector<Vec3>& abutment,
                                     const ThicknessSolveInput& input, int max_iterations,
                                     const ThicknessSolveOptions& options = {},
                                     const std::function<void(std::vector<Vec3>&)>& clamp = {});

}  // namespace crownlink
