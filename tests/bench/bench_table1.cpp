// Google Benchmark suite of the paper's Table 1 rows (DESIGN.md "Performance"): every row on the bundled
// incisor and molar and on the crowns in CROWNLINK_SHARED_DIR/teeth when present, plus the scaling rows on
// the refined molar; the same operations as `crownlink-cli bench` (crownlink/design/bench_rows.h). Run:
//   build/tests/crownlink-bench --benchmark_min_time=0.2
//   build/tests/crownlink-bench --benchmark_filter='molar_16$'      # one tooth
// Benchmark names are <row>/<tooth> (tooth names with '-' as '_'). RowOp::setup is untimed
// (PauseTiming/ResumeTiming). A tooth is designed the first time one of its rows runs. Two rows beyond the
// table time the undercut measurement (Undercuts, LeastUndercutAxis).
#include <crownlink/core/allocator.h>
#include <crownlink/design/bench_rows.h>
#include <crownlink/geometry/undercut.h>
#include <crownlink/mesh/refinement.h>

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace {

using crownlink::ThicknessMethod;
using crownlink::bench::BenchTooth;
using crownlink::bench::RowOp;

/// Tooth name -> file, filled in main() before the benchmarks run.
std::map<std::string, std::string>& tooth_files() {
  static std::map<std::string, std::string> files;
  return files;
}

BenchTooth& tooth(const std::string& name) {
  static std::map<std::string, std::unique_ptr<BenchTooth>> cache;
  auto it = cache.find(name);
  if (it == cache.end()) it = cache.emplace(name, crownlink::bench::prepare_tooth(tooth_files().at(name), name)).first;
  return *it->second;
}

/// A second design of the tooth for the paper's loop (op_lffd_update_paper switches its session to that
/// loop, so it must not be tooth()'s, which the other rows share), with its op, made once.
struct PaperLoopTooth {
  std::unique_ptr<BenchTooth> tooth;
  RowOp op;
  int iterations = 0;
  bool converged = false;
};
PaperLoopTooth& paper_loop_tooth(const std::string& name) {
  static std::map<std::string, PaperLoopTooth> cache;  // map nodes do not move: the op may point into them
  auto it = cache.find(name);
  if (it == cache.end()) {
    it = cache.emplace(name, PaperLoopTooth{}).first;
    PaperLoopTooth& e = it->second;
    e.tooth = crownlink::bench::prepare_tooth(tooth_files().at(name), name);
    e.op = crownlink::bench::op_lffd_update_paper(*e.tooth, &e.iterations, &e.converged);
  }
  return it->second;
}

void run(benchmark::State& state, const RowOp& op) {
  for (auto _ : state) {  // NOLINT(clang-analyzer-deadcode.DeadStores): Google Benchmark's loop variable
    if (op.setup) {
      state.PauseTiming();
      op.setup();
      state.ResumeTiming();
    }
    op.run();
  }
}

/// The molar refined to `vertices` (longest-edge bisection) and its abutment refined alike, cached.
const std::pair<crownlink::TriMesh, crownlink::TriMesh>& refined_molar(int vertices) {
  static std::map<int, std::pair<crownlink::TriMesh, crownlink::TriMesh>> cache;
  auto it = cache.find(vertices);
  if (it == cache.end()) {
    BenchTooth& t = tooth("molar-16");
    const crownlink::Refinement r = crownlink::refine_longest_edges(t.crown, vertices);
    it = cache.emplace(vertices, std::make_pair(r.mesh, crownlink::apply_refinement(t.abutment, r))).first;
  }
  return it->second;
}

/// The rows measured on every tooth (the Table 1 rows and the baseline).
const std::vector<std::pair<std::string, std::function<void(benchmark::State&, BenchTooth&)>>>& tooth_rows() {
  namespace b = crownlink::bench;
  static const std::vector<std::pair<std::string, std::function<void(benchmark::State&, BenchTooth&)>>> rows{
      {"DmffdCrown", [](benchmark::State& s, BenchTooth& t) { run(s, b::op_dmffd_crown(t)); }},
      {"DmffdCrownBaseline", [](benchmark::State& s, BenchTooth& t) { run(s, b::op_dmffd_crown_baseline(t)); }},
      {"DmffdCrownBrush",
       [](benchmark::State& s, BenchTooth& t) {
         int handles = 0;
         run(s, b::op_dmffd_crown_brush(t, &handles));
         s.counters["handles"] = handles;
       }},
      {"DmffdAbutment",
       [](benchmark::State& s, BenchTooth& t) {
         int handles = 0;
         run(s, b::op_dmffd_abutment(t, &handles));
         s.counters["handles"] = handles;
       }},
      {"ThicknessExact",
       [](benchmark::State& s, BenchTooth& t) {
         run(s, b::op_thickness(t.crown, t.abutment, ThicknessMethod::PointToSurface));
       }},
      {"ThicknessQueries",
       [](benchmark::State& s, BenchTooth& t) { run(s, b::op_thickness_queries(t.crown, t.abutment)); }},
      {"ThicknessRefit", [](benchmark::State& s, BenchTooth& t) { run(s, b::op_thickness_refit(t.abutment)); }},
      {"ThicknessIndexBuild", [](benchmark::State& s, BenchTooth& t) { run(s, b::op_thickness_index(t.abutment)); }},
      {"ThicknessNearest",
       [](benchmark::State& s, BenchTooth& t) {
         run(s, b::op_thickness(t.crown, t.abutment, ThicknessMethod::NearestVertex));
       }},
      {"Smoothing", [](benchmark::State& s, BenchTooth& t) { run(s, b::op_smoothing(t.abutment)); }},
      // Not Table 1's: the abutment's undercuts along the frame's z (report.json "undercuts", the GUI's I).
      {"Undercuts",
       [](benchmark::State& s, BenchTooth& t) {
         const crownlink::Vec3 z = t.session.frame().z;
         run(s, {{}, [&t, z] { benchmark::DoNotOptimize(crownlink::find_undercuts(t.abutment, z)); }});
       }},
      {"LeastUndercutAxis",
       [](benchmark::State& s, BenchTooth& t) {
         const crownlink::Vec3 z = t.session.frame().z;
         run(s, {{}, [&t, z] { benchmark::DoNotOptimize(crownlink::least_undercut_axis(t.abutment, z)); }});
       }},
      {"LffdUpdate",
       [](benchmark::State& s, BenchTooth& t) {
         int iterations = 0;
         run(s, b::op_lffd_update(t, &iterations));
         s.counters["iterations"] = iterations;
       }},
  };
  return rows;
}

std::string benchmark_name(std::string tooth_name) {
  std::replace(tooth_name.begin(), tooth_name.end(), '-', '_');
  return tooth_name;
}

void register_benchmarks() {
  namespace fs = std::filesystem;
  auto& files = tooth_files();
  std::vector<std::string> order;
  for (const char* name : {"incisor-11", "molar-16"}) {
    files[name] = std::string(CROWNLINK_ASSET_DIR) + "/teeth/" + name + ".stl";
    order.emplace_back(name);
  }
  std::error_code ec;
  const fs::path shared = fs::path(CROWNLINK_SHARED_DIR) / "teeth";
  std::vector<fs::path> found;
  if (fs::is_directory(shared, ec))
    for (const auto& e : fs::directory_iterator(shared, ec)) {
      const std::string ext = e.path().extension().string();
      if (e.is_regular_file() && (ext == ".stl" || ext == ".ply" || ext == ".obj")) found.push_back(e.path());
    }
  std::sort(found.begin(), found.end());
  for (const fs::path& f : found) {
    files[f.stem().string()] = f.string();
    order.push_back(f.stem().string());
  }
  // Each row: every tooth, the row's benchmarks together.
  for (const auto& [row, body] : tooth_rows())
    for (const std::string& name : order)
      benchmark::RegisterBenchmark((row + "/" + benchmark_name(name)).c_str(),
                                   [body = body, name](benchmark::State& s) { body(s, tooth(name)); })
          ->Unit(benchmark::kMillisecond)
          ->UseRealTime();
  // Not a row of Table 1's but its "per iteration": the same update with the paper's loop.
  for (const std::string& name : order)
    benchmark::RegisterBenchmark(("LffdUpdatePaperLoop/" + benchmark_name(name)).c_str(),
                                 [name](benchmark::State& s) {
                                   PaperLoopTooth& p = paper_loop_tooth(name);
                                   run(s, p.op);
                                   s.counters["iterations"] = p.iterations;
                                   s.counters["converged"] = p.converged ? 1 : 0;
                                 })
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
  // Scaling: the molar refined to about 50k, 100k and 250k vertices (the whole update at these sizes
  // takes minutes: crownlink-cli bench measures it once per size).
  for (const int vertices : {50000, 100000, 250000}) {
    const std::string size = std::to_string(vertices / 1000) + "k";
    benchmark::RegisterBenchmark(
        ("DmffdCrownRefined/molar_16_" + size).c_str(),
        [vertices](benchmark::State& s) {
          const auto& [crown, abutment] = refined_molar(vertices);
          BenchTooth& t = tooth("molar-16");
          s.counters["vertices"] = crown.num_vertices();
          run(s, crownlink::bench::op_dmffd_crown(crown, t.session.frame(),
                                                  t.crown.vertices[static_cast<size_t>(t.landmark_a)]));
        })
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
    benchmark::RegisterBenchmark(
        ("ThicknessExactRefined/molar_16_" + size).c_str(),
        [vertices](benchmark::State& s) {
          const auto& [crown, abutment] = refined_molar(vertices);
          s.counters["vertices"] = crown.num_vertices();
          run(s, crownlink::bench::op_thickness(crown, abutment, ThicknessMethod::PointToSurface));
        })
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
  }
}

}  // namespace

int main(int argc, char** argv) {
  crownlink::keep_freed_memory();  // as crownlink-cli and the app run
  register_benchmarks();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  const size_t ran = benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  if (ran == 0) {
    std::fprintf(stderr, "crownlink-bench: no benchmark matches the filter\n");
    return 1;  // so a smoke test with a stale filter fails instead of passing empty
  }
  return 0;
}
