// The Table 1 rows (see bench_rows.h and docs/performance.md).
#include <crownlink/core/exceptions.h>
#include <crownlink/deform/bernstein_lattice.h>
#include <crownlink/deform/dmffd.h>
#include <crownlink/deform/dmffd_reference.h>
#include <crownlink/design/bench_rows.h>
#include <crownlink/design/design_report.h>
#include <crownlink/design/thickness.h>
#include <crownlink/geometry/closest_point.h>
#include <crownlink/geometry/smoothing.h>
#include <crownlink/geometry/vertex_normals.h>
#include <crownlink/mesh/mesh_topology.h>
#include <crownlink/mesh/refinement.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <numeric>
#include <thread>
#include <utility>

namespace crownlink::bench {
namespace {

constexpr double kDragMm = 0.3;
constexpr double kBrushMm = 1.5;
constexpr int kAbutmentHandles = 200;

LocalBox local_box(const std::vector<Vec3>& points, const LocalFrame& frame) {
  LocalBox box;
  box.min = Vec3::Constant(std::numeric_limits<double>::infinity());
  box.max = -box.min;
  for (const Vec3& p : points) {
    const Vec3 l = frame.to_local(p);
    box.min = box.min.cwiseMin(l);
    box.max = box.max.cwiseMax(l);
  }
  return box;
}

int nearest_vertex(const std::vector<Vec3>& points, const Vec3& at) {
  int best = 0;
  double best_d = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < points.size(); ++i) {
    const double d = (points[i] - at).squaredNorm();
    if (d < best_d) best_d = d, best = static_cast<int>(i);
  }
  return best;
}

// A drag that alternates direction, so that repeated runs stay near the rest shape.
struct AlternatingDrag {
  std::vector<int> handles;
  std::vector<Vec3> displacements;
  int sign = 1;
  void flip() {
    sign = -sign;
    for (Vec3& d : displacements) d = -d;
  }
};

// A lattice of `cells` over the points' box in the frame (padding 0.5 mm, as the session).
BernsteinLattice crown_lattice(const std::vector<Vec3>& points, const LocalFrame& frame, std::array<int, 3> cells) {
  LatticeOptions lo;
  lo.cells = cells;
  return BernsteinLattice(frame, local_box(points, frame), lo);
}

/// A row that drags `drag` back and forth through a DMFFD of type D (Dmffd or the dense DmffdReference)
/// over `points` (#V, mm) with a lattice of `cells` over their box in `frame`: one run = one drag.
template <class D>
// Sink parameters, moved into the row's state (tidy misses the moves in this template).
// NOLINTBEGIN(performance-unnecessary-value-param)
RowOp alternating_drag(std::vector<Vec3> points, const LocalFrame& frame, std::array<int, 3> cells,
                       AlternatingDrag drag) {
  // NOLINTEND(performance-unnecessary-value-param)
  struct State {
    std::vector<Vec3> points;
    std::unique_ptr<D> dmffd;
    AlternatingDrag drag;
  };
  auto s = std::make_shared<State>();
  s->points = std::move(points);
  s->dmffd = std::make_unique<D>(crown_lattice(s->points, frame, cells), s->points);
  s->drag = std::move(drag);
  return {{}, [s] {
            s->dmffd->drag(s->drag.handles, s->drag.displacements, s->points);
            s->drag.flip();
          }};
}

}  // namespace

std::unique_ptr<BenchTooth> prepare_tooth(const std::string& path, const std::string& name) {
  auto t = std::make_unique<BenchTooth>();
  t->name = name;
  t->session.load_tooth(path);
  t->session.auto_landmarks();
  const auto t0 = std::chrono::steady_clock::now();
  t->session.generate_abutment();
  t->generate_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  t->crown = t->session.crown();
  t->abutment = t->session.abutment();
  Edit e;
  e.anchor = Edit::Anchor::Landmark;
  e.landmark = 'A';
  t->landmark_a = t->session.resolve_anchor(e);
  t->normal_a = vertex_normals(t->crown)[static_cast<size_t>(t->landmark_a)];
  return t;
}

std::unique_ptr<BenchTooth> prepare_refined_tooth(const BenchTooth& base, TriMesh refined_crown) {
  auto t = std::make_unique<BenchTooth>();
  t->name = base.name + "-" + std::to_string(refined_crown.num_vertices());
  t->session.set_tooth(std::move(refined_crown), t->name);
  for (const char id : {'A', 'B', 'C', 'D'}) t->session.set_landmark(id, base.session.landmark(id)->seed);
  const auto t0 = std::chrono::steady_clock::now();
  t->session.generate_abutment();
  t->generate_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  t->crown = t->session.crown();
  t->abutment = t->session.abutment();
  t->landmark_a = t->session.landmark('A')->vertex;
  t->normal_a = vertex_normals(t->crown)[static_cast<size_t>(t->landmark_a)];
  return t;
}

RowOp op_dmffd_crown(const TriMesh& crown, const LocalFrame& frame, const Vec3& at) {
  AlternatingDrag drag;
  const int h = nearest_vertex(crown.vertices, at);
  drag.handles = {h};
  drag.displacements = {kDragMm * vertex_normals(crown)[static_cast<size_t>(h)]};
  return alternating_drag<Dmffd>(crown.vertices, frame, {10, 10, 10}, std::move(drag));
}

RowOp op_dmffd_crown(const BenchTooth& t) {
  return op_dmffd_crown(t.crown, t.session.frame(), t.crown.vertices[static_cast<size_t>(t.landmark_a)]);
}

RowOp op_dmffd_crown_baseline(const BenchTooth& t) {
  AlternatingDrag drag;
  drag.handles = {t.landmark_a};
  drag.displacements = {kDragMm * t.normal_a};
  return alternating_drag<DmffdReference>(t.crown.vertices, t.session.frame(), {10, 10, 10}, std::move(drag));
}

RowOp op_dmffd_crown_brush(const BenchTooth& t, int* handles_out) {
  AlternatingDrag drag;
  const std::vector<Vec3>& points = t.crown.vertices;
  const Vec3& c = points[static_cast<size_t>(t.landmark_a)];
  for (size_t i = 0; i < points.size(); ++i) {
    const double d = (points[i] - c).norm();
    if (d > kBrushMm) continue;
    const double w = 1.0 - (d / kBrushMm) * (d / kBrushMm);
    drag.handles.push_back(static_cast<int>(i));
    drag.displacements.emplace_back(kDragMm * w * w * t.normal_a);
  }
  if (handles_out) *handles_out = static_cast<int>(drag.handles.size());
  return alternating_drag<Dmffd>(points, t.session.frame(), {10, 10, 10}, std::move(drag));
}

RowOp op_dmffd_abutment(const BenchTooth& t, int* handles_out) {
  const std::vector<Vec3>& points = t.abutment.vertices;
  const Vec3& c = t.crown.vertices[static_cast<size_t>(t.landmark_a)];
  std::vector<int> order(points.size());
  std::iota(order.begin(), order.end(), 0);
  const size_t k = std::min<size_t>(kAbutmentHandles, order.size());
  std::partial_sort(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(k), order.end(), [&](int a, int b) {
    return (points[static_cast<size_t>(a)] - c).squaredNorm() < (points[static_cast<size_t>(b)] - c).squaredNorm();
  });
  const std::vector<Vec3> normals = vertex_normals(t.abutment);
  AlternatingDrag drag;
  for (size_t i = 0; i < k; ++i) {
    drag.handles.push_back(order[i]);
    drag.displacements.emplace_back(0.1 * normals[static_cast<size_t>(order[i])]);
  }
  if (handles_out) *handles_out = static_cast<int>(k);
  return alternating_drag<Dmffd>(points, t.session.frame(), {5, 5, 5}, std::move(drag));
}

namespace {

/// The abutment after one loop iteration: every vertex retreated along its normal by a smooth 0-0.1 mm
/// bump (the loop moves at most 0.2 mm per iteration).
std::vector<Vec3> moved_abutment(const TriMesh& abutment) {
  const std::vector<Vec3> normals = vertex_normals(abutment);
  std::vector<Vec3> moved = abutment.vertices;
  for (size_t i = 0; i < moved.size(); ++i) {
    const Vec3& x = abutment.vertices[i];
    moved[i] -= 0.05 * (1.0 + std::sin(1.3 * x.x() + 0.7 * x.y() + 0.4 * x.z())) * normals[i];
  }
  return moved;
}

}  // namespace

RowOp op_thickness(const TriMesh& crown, const TriMesh& abutment, ThicknessMethod method) {
  if (method == ThicknessMethod::PointToSurface) {
    // The loop's case: the abutment moved (alternately to the bumped shape and back), then every crown
    // vertex is measured: the meter's refit + the batch of hinted, warm-started queries.
    struct State {
      std::vector<Vec3> crown;
      std::vector<Vec3> shapes[2];
      std::unique_ptr<CrownThicknessMeter> meter;
      int next = 1;
      double sink = 0;
    };
    auto s = std::make_shared<State>();
    s->crown = crown.vertices;
    s->shapes[0] = abutment.vertices;
    s->shapes[1] = moved_abutment(abutment);
    s->meter = std::make_unique<CrownThicknessMeter>(abutment.vertices, abutment.faces, MeshTopology(abutment));
    s->meter->measure(s->crown);  // as after the loop's first iteration: warm starts exist
    return {{}, [s] {
              const ThicknessField& f = s->meter->measure(s->crown, s->shapes[s->next]);
              s->next ^= 1;
              s->sink += f.value.empty() ? 0.0 : f.value[0];
            }};
  }
  struct State {
    std::vector<Vec3> crown;
    std::unique_ptr<SurfaceDistance> abutment;
    double sink = 0;
  };
  auto s = std::make_shared<State>();
  s->crown = crown.vertices;
  s->abutment = std::make_unique<SurfaceDistance>(abutment);
  (void)s->abutment->vertex_index();  // the kd-tree is built lazily: not part of the measured detection
  return {{}, [s, method] {
            const ThicknessField f = crown_thickness(s->crown, *s->abutment, method);
            s->sink += f.value.empty() ? 0.0 : f.value[0];
          }};
}

RowOp op_thickness_queries(const TriMesh& crown, const TriMesh& abutment) {
  struct State {
    std::vector<Vec3> crown;
    std::unique_ptr<SurfaceDistance> abutment;
    double sink = 0;
  };
  auto s = std::make_shared<State>();
  s->crown = crown.vertices;
  s->abutment = std::make_unique<SurfaceDistance>(abutment);
  return {{}, [s] {
            const ThicknessField f = crown_thickness(s->crown, *s->abutment, ThicknessMethod::PointToSurface);
            s->sink += f.value.empty() ? 0.0 : f.value[0];
          }};
}

RowOp op_thickness_refit(const TriMesh& abutment) {
  struct State {
    std::vector<Vec3> shapes[2];
    std::unique_ptr<SurfaceDistance> surface;
    int next = 1;
  };
  auto s = std::make_shared<State>();
  s->shapes[0] = abutment.vertices;
  s->shapes[1] = moved_abutment(abutment);
  s->surface = std::make_unique<SurfaceDistance>(abutment);
  return {{}, [s] {
            s->surface->refit(s->shapes[s->next]);
            s->next ^= 1;
          }};
}

RowOp op_thickness_index(const TriMesh& abutment) {
  auto mesh = std::make_shared<TriMesh>(abutment);
  return {{}, [mesh] {
            const SurfaceDistance d(*mesh);
            (void)d;
          }};
}

RowOp op_smoothing(const TriMesh& abutment) {
  struct State {
    std::vector<Vec3> rest, points;
    MeshTopology topology;
    SmoothOptions options;
  };
  auto s = std::make_shared<State>();
  s->rest = abutment.vertices;
  s->topology = MeshTopology(abutment);
  s->options.iterations = 1;
  return {[s] { s->points = s->rest; }, [s] { smooth(s->points, s->topology, s->options); }};
}

RowOp op_lffd_update(BenchTooth& t, int* iterations, StageTimings* timings) {
  BenchTooth* tp = &t;
  auto applied = std::make_shared<bool>(false);
  // setup (untimed): undo the previous run's drag, then begin_drag; run: update_drag + end_drag.
  return {[tp, applied] {
            if (*applied && tp->session.can_undo()) tp->session.undo();
            *applied = false;
            tp->session.begin_drag(tp->landmark_a, 0.0);
          },
          [tp, iterations, timings, applied] {
            tp->session.update_drag(kDragMm * tp->normal_a);
            tp->session.end_drag();
            *applied = true;
            if (iterations) *iterations = tp->session.last_timings().iterations;
            if (timings) *timings = tp->session.last_timings();
          }};
}

RowOp op_lffd_update_paper(BenchTooth& t, int* iterations, bool* converged) {
  DesignParams p = t.session.params();
  p.loop = LoopVariant::Paper;
  t.session.set_params(p);  // generates the abutment again, with the paper's loop
  RowOp op = op_lffd_update(t, iterations);
  BenchTooth* tp = &t;
  return {op.setup, [run = op.run, tp, converged] {
            run();
            if (converged) *converged = tp->session.last_timings().converged;
          }};
}

double median_ms(const RowOp& op, int repeats, double budget_ms) {
  using clock = std::chrono::steady_clock;
  auto once = [&op] {
    if (op.setup) op.setup();
    const auto t0 = clock::now();
    op.run();
    return std::chrono::duration<double, std::milli>(clock::now() - t0).count();
  };
  std::vector<double> ms;
  const double warm = once();  // warm-up; kept as a sample when it is long (caches no longer matter)
  if (warm > 500.0) ms.push_back(warm);
  const size_t want = static_cast<size_t>(std::max(1, repeats));
  const size_t at_least = std::min<size_t>(want, warm > budget_ms ? 1 : 3);
  double total = ms.empty() ? 0.0 : warm;
  while (ms.size() < want && (ms.size() < at_least || total < budget_ms)) {
    ms.push_back(once());
    total += ms.back();
  }
  std::nth_element(ms.begin(), ms.begin() + static_cast<std::ptrdiff_t>(ms.size() / 2), ms.end());
  return ms[ms.size() / 2];
}

namespace {

std::string cpu_model() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("model name", 0) == 0) {
      const auto colon = line.find(':');
      if (colon != std::string::npos) {
        std::string m = line.substr(colon + 1);
        m.erase(0, m.find_first_not_of(" \t"));
        return m;
      }
    }
  }
  return "unknown";
}

}  // namespace

double reference_workload_ms(int runs) {
  if (runs < 1) throw InputError("reference_workload_ms: runs must be at least 1");
  // Sattolo's shuffle with a fixed LCG: next[] is one cycle through every slot, the same on every host.
  constexpr std::uint32_t kSlots = 1u << 21;
  std::vector<std::uint32_t> next(kSlots);
  std::iota(next.begin(), next.end(), 0u);
  std::uint64_t lcg = 0x9E3779B97F4A7C15ull;
  for (std::uint32_t i = kSlots - 1; i > 0; --i) {
    lcg = lcg * 6364136223846793005ull + 1442695040888963407ull;
    std::swap(next[i], next[static_cast<std::uint32_t>((lcg >> 33) % i)]);
  }
  // On every hardware thread at once (the rows run on all of them): one copy of the work each, from its
  // own start on the cycle. The time of the batch.
  const int threads = std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  std::vector<double> results(static_cast<size_t>(threads));
  auto work = [&](int t) {
    double x = 1.0 + t;
    for (int i = 0; i < 1000000; ++i) x = std::sqrt(x + 2.0) / 1.0000001;
    std::uint32_t k = static_cast<std::uint32_t>(t) * (kSlots / static_cast<std::uint32_t>(threads));
    for (int i = 0; i < (1 << 19); ++i) k = next[k];
    results[static_cast<size_t>(t)] = x + k;
  };
  volatile double sink = 0;  // the results are used: nothing is optimized away
  double best = std::numeric_limits<double>::infinity();
  for (int r = 0; r < runs; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<std::thread> others;
    for (int t = 1; t < threads; ++t) others.emplace_back(work, t);
    work(0);
    for (std::thread& th : others) th.join();
    best = std::min(best, std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    for (double v : results) sink = sink + v;
  }
  return best;
}

namespace {

/// The bundled incisor and molar, then (unless quick or not wanted) the crowns in ../shared/teeth, by
/// file name; a note when that folder is missing.
std::vector<std::pair<std::string, std::string>> bench_teeth(const BenchOptions& options, BenchReport& report) {
  namespace fs = std::filesystem;
  std::vector<std::pair<std::string, std::string>> teeth{
      {"incisor-11", std::string(CROWNLINK_ASSET_DIR) + "/teeth/incisor-11.stl"},
      {"molar-16", std::string(CROWNLINK_ASSET_DIR) + "/teeth/molar-16.stl"}};
  if (!options.shared_teeth || options.quick) return teeth;
  const fs::path dir = fs::path(CROWNLINK_SHARED_DIR) / "teeth";
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) {
    report.notes.push_back("no shared teeth at " + dir.string() + ": bundled teeth only");
    return teeth;
  }
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string ext = e.path().extension().string();
    if (e.is_regular_file() && (ext == ".stl" || ext == ".ply" || ext == ".obj")) files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  for (const fs::path& f : files) teeth.emplace_back(f.stem().string(), f.string());
  return teeth;
}

/// The per-tooth rows (Table 1's rows and ours), each a median of `repeats` runs within `budget` ms.
ToothRow measure_tooth(BenchTooth& t, const std::string& name, const BenchOptions& options, int repeats, double budget,
                       const std::function<void(const std::string&)>& say) {
  ToothRow row;
  row.name = name;
  row.vertices = t.crown.num_vertices();
  row.triangles = t.crown.num_faces();
  say("  " + name + ": DMFFD rows");
  row.dmffd_crown_ms = median_ms(op_dmffd_crown(t), repeats * 3, budget);
  row.dmffd_crown_brush_ms = median_ms(op_dmffd_crown_brush(t, &row.brush_handles), repeats, budget);
  row.dmffd_abutment_ms = median_ms(op_dmffd_abutment(t, &row.abutment_handles), repeats, budget);
  say("  " + name + ": dense baseline");
  row.baseline_dmffd_crown_ms = median_ms(op_dmffd_crown_baseline(t), std::max(3, repeats / 2), budget);
  row.speedup = row.dmffd_crown_ms > 0 ? row.baseline_dmffd_crown_ms / row.dmffd_crown_ms : 0.0;
  say("  " + name + ": thickness and smoothing");
  row.thickness_ms = median_ms(op_thickness(t.crown, t.abutment, ThicknessMethod::PointToSurface), repeats, budget);
  row.thickness_nearest_ms =
      median_ms(op_thickness(t.crown, t.abutment, ThicknessMethod::NearestVertex), repeats, budget);
  row.thickness_queries_ms = median_ms(op_thickness_queries(t.crown, t.abutment), repeats, budget);
  row.thickness_refit_ms = median_ms(op_thickness_refit(t.abutment), repeats * 3, budget);
  row.thickness_index_ms = median_ms(op_thickness_index(t.abutment), repeats);
  row.smoothing_ms = median_ms(op_smoothing(t.abutment), repeats);
  say("  " + name + ": L-FFD update");
  row.lffd_update_ms =
      median_ms(op_lffd_update(t, &row.iterations, &row.lffd_update_parts), std::max(3, repeats / 2), budget);
  if (options.paper_loop && !options.quick) {  // last: it switches the session to the paper's loop
    say("  " + name + ": L-FFD update with the paper's loop");
    row.paper_loop_update_ms =
        median_ms(op_lffd_update_paper(t, &row.paper_loop_iterations, &row.paper_loop_converged), 3, budget);
  }
  return row;
}

/// The scaling rows: the molar itself (its tooth row's figures), then refined to each of
/// options.scaling_vertices (one level when quick). A level whose exact thickness or design the previous
/// level predicts beyond the options' limits is left out with a note.
void measure_scaling(const BenchTooth& m, const ToothRow& row, const BenchOptions& options, int repeats, double budget,
                     const std::function<void(const std::string&)>& say, BenchReport& report) {
  ScalingRow base;
  base.vertices = row.vertices;
  base.triangles = row.triangles;
  base.dmffd_crown_ms = row.dmffd_crown_ms;
  base.thickness_ms = row.thickness_ms;
  base.generate_ms = m.generate_ms;
  base.lffd_update_ms = row.lffd_update_ms;
  base.iterations = row.iterations;
  base.lffd_update_parts = row.lffd_update_parts;
  report.scaling.push_back(base);
  const Vec3 at = m.crown.vertices[static_cast<size_t>(m.landmark_a)];
  const ScalingRow* previous = &report.scaling.back();
  double previous_design_ms = m.generate_ms + row.lffd_update_ms;
  int previous_design_vertices = row.vertices;
  const std::vector<int>& sizes = options.scaling_vertices;
  const size_t levels = options.quick ? std::min<size_t>(1, sizes.size()) : sizes.size();
  for (size_t level = 0; level < levels; ++level) {
    const int target = sizes[level];
    // The crown refined, the molar's abutment refined alike (vertex i stays under vertex i).
    const Refinement refined = refine_longest_edges(m.crown, target);
    const TriMesh& crown = refined.mesh;
    const TriMesh abutment = apply_refinement(m.abutment, refined);
    say("scaling: " + std::to_string(crown.num_vertices()) + " vertices");
    ScalingRow s;
    s.vertices = crown.num_vertices();
    s.triangles = crown.num_faces();
    const int r = std::max(3, repeats / (2 * static_cast<int>(level + 1)));
    s.dmffd_crown_ms = median_ms(op_dmffd_crown(crown, m.session.frame(), at), r, budget);
    const double growth = static_cast<double>(s.vertices) / previous->vertices;
    const double predicted = previous->thickness_ms * 2.0 * growth;  // a deeper tree, cache misses: generous
    if (previous->thickness_ms < 0 || predicted > options.max_scaling_thickness_ms) {
      s.thickness_ms = -1;
      report.notes.push_back("scaling: exact thickness at " + std::to_string(s.vertices) +
                             " vertices not measured (predicted " + std::to_string(static_cast<int>(predicted / 1000)) +
                             " s per run from the previous level)");
    } else {
      s.thickness_ms = median_ms(op_thickness(crown, abutment, ThicknessMethod::PointToSurface), r, budget);
    }
    if (options.scaling_update && !options.quick) {
      const double predicted_design_ms =
          previous_design_ms * std::pow(static_cast<double>(s.vertices) / previous_design_vertices, 1.5);
      if (previous_design_ms < 0 || predicted_design_ms > 1000.0 * options.max_scaling_design_s) {
        report.notes.push_back("scaling: the design at " + std::to_string(s.vertices) +
                               " vertices not measured (predicted " +
                               std::to_string(static_cast<int>(predicted_design_ms / 1000)) + " s, limit " +
                               std::to_string(static_cast<int>(options.max_scaling_design_s)) + " s)");
        previous_design_ms = -1;
      } else {
        say("scaling: designing the molar at " + std::to_string(s.vertices) + " vertices");
        try {
          auto t = prepare_refined_tooth(m, crown);
          s.generate_ms = t->generate_ms;
          say("scaling: L-FFD update at " + std::to_string(s.vertices) + " vertices");
          s.lffd_update_ms = median_ms(op_lffd_update(*t, &s.iterations, &s.lffd_update_parts), 3, budget);
          previous_design_ms = s.generate_ms + s.lffd_update_ms;
          previous_design_vertices = s.vertices;
        } catch (const std::exception& e) {
          report.notes.push_back("scaling: the design at " + std::to_string(s.vertices) +
                                 " vertices failed: " + e.what());
          previous_design_ms = -1;
        }
      }
    }
    report.scaling.push_back(s);
    previous = &report.scaling.back();
  }
}

}  // namespace

BenchReport run_bench(const BenchOptions& options) {
  BenchReport report;
  report.nproc = static_cast<int>(std::thread::hardware_concurrency());
  report.cpu_model = cpu_model();
  report.simd = CROWNLINK_SIMD_NAME;
  report.reference_start_ms = reference_workload_ms();
  const int repeats = options.quick ? 3 : std::max(1, options.repeats);
  const std::function<void(const std::string&)> say = [&](const std::string& s) {
    if (options.progress) options.progress(s);
  };
  const double budget = options.quick ? 1500.0 : 4000.0;
  const std::vector<std::pair<std::string, std::string>> teeth = bench_teeth(options, report);
  const auto start = std::chrono::steady_clock::now();
  std::unique_ptr<BenchTooth> molar;
  for (size_t ti = 0; ti < teeth.size(); ++ti) {
    const auto& [name, path] = teeth[ti];
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (ti >= 2 && elapsed > options.shared_budget_s) {
      report.notes.push_back(name + " skipped: time budget (" + std::to_string(static_cast<int>(elapsed)) +
                             " s elapsed > " + std::to_string(static_cast<int>(options.shared_budget_s)) + " s)");
      continue;
    }
    say("designing " + name);
    std::unique_ptr<BenchTooth> t;
    try {
      t = prepare_tooth(path, name);
    } catch (const std::exception& e) {
      report.notes.push_back(name + " skipped: " + e.what());
      continue;
    }
    report.teeth.push_back(measure_tooth(*t, name, options, repeats, budget, say));
    if (name == "molar-16") molar = std::move(t);  // its scaling rows come last: the shared teeth's time budget
  }
  if (molar) {
    const auto it =
        std::find_if(report.teeth.begin(), report.teeth.end(), [](const ToothRow& r) { return r.name == "molar-16"; });
    measure_scaling(*molar, *it, options, repeats, budget, say, report);
  }
  report.reference_end_ms = reference_workload_ms();
  return report;
}

json::Value to_json(const BenchReport& report) {
  json::Value j = json::Value::object();
  json::Value machine = json::Value::object();
  machine["nproc"] = report.nproc;
  machine["cpu_model"] = report.cpu_model;
  machine["simd"] = report.simd;
  machine["timing"] = "wall-clock median, ms";
  // The host's speed at the start and the end (bench::reference_workload_ms): rows of two runs compare
  // only when these agree.
  json::Value reference = json::Value::object();
  reference["start_ms"] = report.reference_start_ms;
  reference["end_ms"] = report.reference_end_ms;
  machine["reference_workload"] = std::move(reference);
  j["machine"] = std::move(machine);
  json::Value teeth = json::Value::array();
  for (const ToothRow& r : report.teeth) {
    json::Value t = json::Value::object();
    t["name"] = r.name;
    t["vertices"] = r.vertices;
    t["triangles"] = r.triangles;
    t["dmffd_crown_ms"] = r.dmffd_crown_ms;
    t["dmffd_crown_brush_ms"] = r.dmffd_crown_brush_ms;
    t["brush_handles"] = r.brush_handles;
    t["dmffd_abutment_ms"] = r.dmffd_abutment_ms;
    t["abutment_handles"] = r.abutment_handles;
    t["thickness_ms"] = r.thickness_ms;
    t["thickness_nearest_ms"] = r.thickness_nearest_ms;
    t["thickness_index_ms"] = r.thickness_index_ms;
    t["thickness_queries_ms"] = r.thickness_queries_ms;
    t["thickness_refit_ms"] = r.thickness_refit_ms;
    t["smoothing_ms"] = r.smoothing_ms;
    t["iterations"] = r.iterations;
    t["lffd_update_ms"] = r.lffd_update_ms;
    t["lffd_update_parts_ms"] = timings_to_json(r.lffd_update_parts);  // the last run's, as in report.json
    t["baseline_dmffd_crown_ms"] = r.baseline_dmffd_crown_ms;
    t["speedup"] = r.speedup;
    // The paper's loop for the same drag (null in quick runs): the whole update, its iterations, and the
    // update per iteration, the figure Table 1 gives per iteration.
    const bool paper = r.paper_loop_update_ms >= 0;
    t["paper_loop_update_ms"] = paper ? json::Value(r.paper_loop_update_ms) : json::Value(nullptr);
    t["paper_loop_iterations"] = paper ? json::Value(r.paper_loop_iterations) : json::Value(nullptr);
    t["paper_loop_converged"] = paper ? json::Value(r.paper_loop_converged) : json::Value(nullptr);
    t["paper_loop_iteration_ms"] = paper && r.paper_loop_iterations > 0
                                       ? json::Value(r.paper_loop_update_ms / r.paper_loop_iterations)
                                       : json::Value(nullptr);
    teeth.push_back(std::move(t));
  }
  j["teeth"] = std::move(teeth);
  json::Value scaling = json::Value::array();
  for (const ScalingRow& s : report.scaling) {
    json::Value o = json::Value::object();
    auto measured = [](double ms) { return ms >= 0 ? json::Value(ms) : json::Value(nullptr); };  // null: see notes
    o["vertices"] = s.vertices;
    o["triangles"] = s.triangles;
    o["dmffd_crown_ms"] = s.dmffd_crown_ms;
    o["thickness_ms"] = measured(s.thickness_ms);
    o["generate_ms"] = measured(s.generate_ms);
    o["lffd_update_ms"] = measured(s.lffd_update_ms);
    if (s.lffd_update_ms >= 0) {
      o["iterations"] = s.iterations;
      o["lffd_update_parts_ms"] = timings_to_json(s.lffd_update_parts);
    }
    scaling.push_back(std::move(o));
  }
  j["scaling"] = std::move(scaling);
  json::Value notes = json::Value::array();
  for (const std::string& n : report.notes) notes.push_back(n);
  j["notes"] = std::move(notes);
  return j;
}

}  // namespace crownlink::bench
