#pragma once
/// @file bench_rows.h
/// The performance rows of the paper's Table 1 (DESIGN.md "Performance"), measured on a designed tooth:
/// shared by `crownlink-cli bench` and the Google Benchmark suite (tests/bench). Wall-clock medians over
/// repeats, in ms. See docs/performance.md.
#include <crownlink/core/json.h>
#include <crownlink/design/design_session.h>
#include <crownlink/mesh/tri_mesh.h>

#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace crownlink::bench {

/// A tooth after load_tooth → auto_landmarks → generate_abutment, with what the rows need.
struct BenchTooth {
  std::string name;
  DesignSession session;
  TriMesh crown, abutment;        ///< copies of session.crown() / abutment() after generation
  int landmark_a = -1;            ///< crown vertex of landmark A
  Vec3 normal_a = Vec3::UnitZ();  ///< outward unit normal of the crown at landmark A
  double generate_ms = 0;         ///< wall time of generate_abutment (once, not a median)
};

/// Loads and designs a tooth. @throws whatever the session throws.
std::unique_ptr<BenchTooth> prepare_tooth(const std::string& path, const std::string& name);

/// A design of `refined_crown`, a refinement of base's crown (mesh/refinement.h, so base's landmark seeds
/// lie on it): landmarks picked from base's seeds (SEF on the refined crown), the abutment generated.
/// The scaling rows' design at that size. @throws whatever the session throws.
std::unique_ptr<BenchTooth> prepare_refined_tooth(const BenchTooth& base, TriMesh refined_crown);

/// One repeatable operation of a row: run() does the measured work once; setup() (untimed) restores
/// its inputs before each run.
struct RowOp {
  std::function<void()> setup;  ///< may be empty
  std::function<void()> run;
};

/// The operations measured (each owns its state; they must outlive no BenchTooth they reference).
/// crown DMFFD, 10x10x10 lattice, one handle (landmark A) dragged 0.3 mm along its normal (back and forth)
RowOp op_dmffd_crown(const BenchTooth& t);
/// the same on a given crown mesh (scaling rows): the handle is the vertex nearest `at`
RowOp op_dmffd_crown(const TriMesh& crown, const LocalFrame& frame, const Vec3& at);
/// the dense paper-faithful baseline (DmffdReference) for the same drag
RowOp op_dmffd_crown_baseline(const BenchTooth& t);
/// crown DMFFD for a 1.5 mm brush around landmark A (smooth falloff)
RowOp op_dmffd_crown_brush(const BenchTooth& t, int* handles_out = nullptr);
/// abutment DMFFD: 5x5x5 lattice over the abutment, the ~200 abutment vertices nearest landmark A as handles
RowOp op_dmffd_abutment(const BenchTooth& t, int* handles_out = nullptr);
/// thickness at all crown vertices to the abutment. PointToSurface: the thickness loop's case, the abutment
/// having just moved (alternately by a smooth 0-0.1 mm bump along its normals and back): a
/// CrownThicknessMeter's refit + all crown queries (hinted by the shared connectivity, warm-started at the
/// previous faces). NearestVertex: crown_thickness() against a prebuilt SurfaceDistance.
RowOp op_thickness(const TriMesh& crown, const TriMesh& abutment, ThicknessMethod method);
/// exact thickness through the one-shot API: crown_thickness() against a prebuilt SurfaceDistance (with the
/// exact nearest vertex, no warm start)
RowOp op_thickness_queries(const TriMesh& crown, const TriMesh& abutment);
/// SurfaceDistance::refit of the abutment after it moved (the part of op_thickness that is not queries)
RowOp op_thickness_refit(const TriMesh& abutment);
/// building the abutment's SurfaceDistance from scratch (its triangle hierarchy; once per connectivity)
RowOp op_thickness_index(const TriMesh& abutment);
/// one uniform (Eq. 3.3) smoothing pass over the abutment (topology prebuilt)
RowOp op_smoothing(const TriMesh& abutment);
/// the whole L-FFD update after one drag: update_drag + end_drag of 0.3 mm along the normal at landmark A;
/// undone (untimed) after each run. *iterations receives the thickness-loop iterations of the last run,
/// *timings (may be null) its DesignSession::last_timings(): where that update's time went.
RowOp op_lffd_update(BenchTooth& t, int* iterations, StageTimings* timings = nullptr);
/// The same update with the paper's loop (LoopVariant::Paper: Eq. 4.7 through the 5x5x5 lattice and a
/// smoothing pass per iteration, until nothing is out of range or max_iterations): `t`'s session is
/// switched to it first, which generates its abutment again with that loop (untimed; about 2 s on the
/// molar), so take this row after every other row of `t`. *iterations and *converged receive the last
/// run's.
RowOp op_lffd_update_paper(BenchTooth& t, int* iterations, bool* converged);

/// Median wall-clock ms of up to `repeats` runs after a warm-up run: at least 3 runs (1 when the warm-up
/// took longer than budget_ms), then more only while the total stays under budget_ms. A warm-up longer
/// than 500 ms counts as a run.
double median_ms(const RowOp& op, int repeats, double budget_ms = 4000.0);

struct ToothRow {
  std::string name;
  int vertices = 0, triangles = 0;
  double dmffd_crown_ms = 0, dmffd_crown_brush_ms = 0, dmffd_abutment_ms = 0;
  double thickness_ms = 0, thickness_nearest_ms = 0, thickness_index_ms = 0, smoothing_ms = 0;
  double thickness_queries_ms = 0, thickness_refit_ms = 0;
  int iterations = 0;
  double lffd_update_ms = 0, baseline_dmffd_crown_ms = 0, speedup = 0;
  /// The last run of op_lffd_update by part: the crown's DMFFD, the solve by stage, the detection.
  StageTimings lffd_update_parts{};
  /// op_lffd_update_paper: the whole update with the paper's loop, its iterations and whether it converged
  /// (-1 ms: not measured, quick runs)
  double paper_loop_update_ms = -1;
  int paper_loop_iterations = 0;
  bool paper_loop_converged = false;
  int brush_handles = 0, abutment_handles = 0;
};

/// One size of the scaling rows: the molar refined to about 50k, 100k, 250k vertices. A value < 0 is not
/// measured (see the notes).
struct ScalingRow {
  int vertices = 0, triangles = 0;
  /// crown DMFFD and exact thickness on the refined crown and the molar's abutment refined alike
  double dmffd_crown_ms = 0, thickness_ms = 0;
  /// the design at this size (prepare_refined_tooth): generating its abutment (once) and the whole
  /// L-FFD update after one drag (op_lffd_update)
  double generate_ms = -1, lffd_update_ms = -1;
  int iterations = 0;
  StageTimings lffd_update_parts{};  ///< the last run's parts (as ToothRow's), when the update was measured
};

struct BenchReport {
  int nproc = 0;
  std::string cpu_model;
  /// The instruction set the build targets: "avx2" (CROWNLINK_HOST_SIMD on a host that runs it) or
  /// "baseline" (the compiler's default target: SSE2 on x86-64); the same values either way, not the same
  /// speed.
  std::string simd;
  /// reference_workload_ms() at the start and at the end of the run (ms; -1: not measured). The host's
  /// speed, not the code's: compare two runs' rows only when these agree (docs/performance.md).
  double reference_start_ms = -1, reference_end_ms = -1;
  std::vector<ToothRow> teeth;
  std::vector<ScalingRow> scaling;
  std::vector<std::string> notes;  ///< skipped teeth and the like
};

struct BenchOptions {
  bool quick = false;        ///< fewer repeats, no shared teeth, smaller scaling, no paper's loop (tests)
  int repeats = 15;          ///< per row (quick: 3)
  bool shared_teeth = true;  ///< also the crowns in CROWNLINK_SHARED_DIR/teeth when present
  /// a shared tooth is skipped (with a note) once the run has taken longer than this (s)
  double shared_budget_s = 130.0;
  /// scaling sizes (vertices) beyond the molar's own; quick: the first only
  std::vector<int> scaling_vertices{50000, 100000, 250000};
  /// the exact thickness of a scaling level is skipped when predicted (8x per 4x vertices) above this
  double max_scaling_thickness_ms = 20000.0;
  /// design the refined molars and measure their L-FFD update (minutes at 250k; off in quick runs)
  bool scaling_update = true;
  /// the same drag with the paper's loop on every tooth (op_lffd_update_paper; off in quick runs)
  bool paper_loop = true;
  /// a level's design (generation + one update) is skipped when predicted above this, from the previous
  /// level growing as vertices^1.5 (what 13k -> 50k measured)
  double max_scaling_design_s = 900.0;
  /// progress lines (to stderr in the CLI); may be empty
  std::function<void(const std::string&)> progress;
};

/// A fixed workload none of CrownLink's code is in, so that its time measures the host and not a commit:
/// on every hardware thread at once (as the rows run), a dependent chain of 10^6 square roots and
/// divisions, then 2^19 steps of a walk through a random cycle over 2^21 ints (8 MB, shared: cache
/// misses). Best of `runs`, ms (about 20 each here).
/// @throws InputError when runs < 1.
[[nodiscard]] double reference_workload_ms(int runs = 5);

/// Measures every row, with the reference workload before and after. Teeth that fail to design are
/// skipped with a note.
BenchReport run_bench(const BenchOptions& options);

/// The JSON of DESIGN.md: {"machine": {...}, "teeth": [...], "scaling": [...]}.
json::Value to_json(const BenchReport& report);

}  // namespace crownlink::bench
