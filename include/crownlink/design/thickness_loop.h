#pragma once
/// @file thickness_loop.h
/// The abutment half of L-FFD (paper Sec. 4.2, Fig. 7): thickness detection → local adjustment →
/// smoothing, repeated until every thickness outside the margin band is in range.
///
/// Two variants (LoopVariant):
/// - Paper: abutment-side detection (each abutment vertex r to its closest crown point R); every
///   out-of-range r moves along unit(r − R) by 1.5·(D_demand − |r − R|) (Eq. 4.7 with its sign corrected)
///   through one DMFFD on the local lattice (5×5×5); then uniform Laplacian smoothing (Eq. 3.3).
/// - CrownLink: crown-side exact detection (what the technician is shown and what is judged); each
///   out-of-range crown vertex asks the abutment triangle under it to move so its thickness becomes
///   D_demand; the requests are spread over a few rings with decay (a smooth correction bump), then one
///   Taubin λ|μ pass (no shrinkage). The margin loop stays fixed throughout.
/// Both keep the abutment within `max_abutment_reduction` of the reference (initial) abutment.
#include <crownlink/deform/dmffd.h>
#include <crownlink/design/design_params.h>
#include <crownlink/design/thickness.h>
#include <crownlink/design/thickness_solve.h>
#include <crownlink/frame/regions.h>
#include <crownlink/mesh/mesh_topology.h>

#include <memory>
#include <span>
#include <vector>

namespace crownlink {

/// What the loop needs besides the two surfaces.
struct LoopContext {
  const MeshTopology* topology = nullptr;        ///< shared by crown and abutment
  const std::vector<Triangle>* faces = nullptr;  ///< shared faces
  const RegionLabels* labels = nullptr;          ///< per vertex (crown vertex i ↔ abutment vertex i)
  const DesignParams* params = nullptr;
  std::span<const char> fixed;              ///< #V, abutment vertices that never move (margin loop)
  std::span<const Vec3> reference;          ///< #V, the initial abutment (for the reduction limit)
  std::span<const Vec3> reference_normals;  ///< #V, its unit outward normals
  Vec3 origin = Vec3::Zero();               ///< the frame origin O: corrections move along rays from O
  /// #V unit directions the CrownLink variant moves abutment vertices along (the smoothed normal field
  /// of the tooth); empty = rays from `origin` through the reference abutment.
  std::span<const Vec3> directions;
  ThicknessSolveOptions solve_options{};  ///< the CrownLink variant's solver settings
  /// Optional: a crown meter on these faces (the design session's). The CrownLink variant's solve then
  /// refits its abutment surface instead of building one and starts from its last closest faces, and
  /// measure_crown_thickness() measures with it. The answers are the same without it.
  CrownThicknessMeter* meter = nullptr;
  /// Optional: a surface on these faces that the CrownLink variant's solve refits to the crown instead of
  /// building one (the design session's). The answers are the same without it.
  SurfaceDistance* crown_surface = nullptr;
};

/// What one run of the loop did.
struct LoopResult {
  int iterations = 0;
  bool converged = false;    ///< the variant's own criterion was met
  int limited_vertices = 0;  ///< abutment vertices held at max_abutment_reduction
  double thickness_ms = 0, dmffd_ms = 0, smoothing_ms = 0;
  ErosionStageTimes erosion{};  ///< the CrownLink variant's dmffd_ms by stage (zero for the paper's)
};

/// Target thickness of a region: the middle of its range (DESIGN.md: D_demand).
double demand_thickness(const ThicknessRange& range);

/// Runs up to `max_iterations` iterations on `abutment` (#V positions, modified in place).
/// `local_dmffd` is the abutment's local lattice bound to its vertices (used by the Paper variant).
LoopResult run_thickness_loop(const std::vector<Vec3>& crown, std::vector<Vec3>& abutment, Dmffd& local_dmffd,
                              const LoopContext& context, int max_iterations);

/// run_thickness_loop() that can pause between iterations and go on later (the live drag shows the
/// abutment after a few; releasing the mouse finishes the same loop). Run to its end in one or several
/// run() calls, it ends exactly where run_thickness_loop() ends (both variants). `crown`, `abutment`,
/// `local_dmffd` and what `context` points to must outlive it and not be changed by others between
/// run() calls.
class ThicknessLoop {
 public:
  ThicknessLoop(const std::vector<Vec3>& crown, std::vector<Vec3>& abutment, Dmffd& local_dmffd,
                const LoopContext& context, int max_iterations);
  ~ThicknessLoop();
  ThicknessLoop(ThicknessLoop&&) noexcept;
  ThicknessLoop& operator=(ThicknessLoop&&) noexcept;

  /// Goes on for up to `iterations` more iterations; returns finished(). `abutment` then holds the
  /// loop's result as it would be had the loop ended here.
  bool run(int iterations);
  [[nodiscard]] bool finished() const;
  /// What the iterations so far did (timings summed over the run() calls).
  [[nodiscard]] LoopResult result() const;
  /// The CrownLink variant's solve result (its judged vertices' closest points among it); null for the
  /// paper's variant.
  [[nodiscard]] const ThicknessSolveResult* solve_result() const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

/// Crown-side exact thickness of every crown vertex (point to abutment surface), with the crown vertex i
/// → abutment vertex i hint (shared connectivity).
/// `value` is the unsigned distance and `inside` the side (the crown vertex inside the abutment), as the
/// session shows and reports them. With context.meter its surface is refitted and each query
/// warm-started at the crown vertex's last closest face instead of a hierarchy built for the call: the
/// same values.
ThicknessField measure_crown_thickness(const std::vector<Vec3>& crown, const std::vector<Vec3>& abutment,
                                       const LoopContext& context);

/// Holds every abutment vertex within `max_reduction` mm inside its reference position (along the
/// reference normal). Returns how many were held.
int limit_reduction(std::vector<Vec3>& abutment, std::span<const Vec3> reference,
                    std::span<const Vec3> reference_normals, double max_reduction);

}  // namespace crownlink
