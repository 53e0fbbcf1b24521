// Google Benchmark suite of the paper's Table 1 rows (DESIGN.md "Performance"), on the bundled teeth; the
// same operations as `crownlink-cli bench` (crownlink/design/bench_rows.h). Run:
//   build/tests/crownlink-bench --benchmark_min_time=0.2
// RowOp::setup is untimed (PauseTiming/ResumeTiming).
#include <crownlink/design/bench_rows.h>
#include <crownlink/mesh/refinement.h>

#include <benchmark/benchmark.h>

#include <map>
#include <memory>
#include <string>
#include <utility>

namespace {

using crownlink::ThicknessMethod;
using crownlink::bench::BenchTooth;
using crownlink::bench::RowOp;

BenchTooth& tooth(const std::string& name) {
  static std::map<std::string, std::unique_ptr<BenchTooth>> cache;
  auto it = cache.find(name);
  if (it == cache.end())
    it = cache
             .emplace(name, crownlink::bench::prepare_tooth(
                                std::string(CROWNLINK_ASSET_DIR) + "/teeth/" + name + ".stl", name))
             .first;
  return *it->second;
}

void run(benchmark::State& state, const RowOp& op) {
  for (auto _ : state) {
    if (op.setup) {
      state.PauseTiming();
      op.setup();
      state.ResumeTiming();
    }
    op.run();
  }
}

void BM_DmffdCrown(benchmark::State& s, const std::string& name) {
  run(s, crownlink::bench::op_dmffd_crown(tooth(name)));
}
void BM_DmffdCrownBaseline(benchmark::State& s, const std::string& name) {
  run(s, crownlink::bench::op_dmffd_crown_baseline(tooth(name)));
}
void BM_DmffdCrownBrush(benchmark::State& s, const std::string& name) {
  run(s, crownlink::bench::op_dmffd_crown_brush(tooth(name)));
}
void BM_DmffdAbutment(benchmark::State& s, const std::string& name) {
  run(s, crownlink::bench::op_dmffd_abutment(tooth(name)));
}
void BM_ThicknessExact(benchmark::State& s, const std::string& name) {
  BenchTooth& t = tooth(name);
  run(s, crownlink::bench::op_thickness(t.crown, t.abutment, ThicknessMethod::PointToSurface));
}
void BM_ThicknessQueries(benchmark::State& s, const std::string& name) {
  BenchTooth& t = tooth(name);
  run(s, crownlink::bench::op_thickness_queries(t.crown, t.abutment));
}
void BM_ThicknessRefit(benchmark::State& s, const std::string& name) {
  run(s, crownlink::bench::op_thickness_refit(tooth(name).abutment));
}
void BM_ThicknessIndexBuild(benchmark::State& s, const std::string& name) {
  run(s, crownlink::bench::op_thickness_index(tooth(name).abutment));
}
/// Exact thickness (abutment moved + all crown queries) on the molar refined to `vertices` by longest-edge
/// bisection, its abutment refined alike (the scaling rows of crownlink-cli bench).
void BM_ThicknessExactRefined(benchmark::State& s, int vertices) {
  static std::map<int, std::pair<crownlink::TriMesh, crownlink::TriMesh>> cache;
  auto it = cache.find(vertices);
  if (it == cache.end()) {
    BenchTooth& t = tooth("molar-16");
    const crownlink::Refinement r = crownlink::refine_longest_edges(t.crown, vertices);
    it = cache.emplace(vertices, std::make_pair(r.mesh, crownlink::apply_refinement(t.abutment, r))).first;
  }
  s.counters["vertices"] = it->second.first.num_vertices();
  run(s, crownlink::bench::op_thickness(it->second.first, it->second.second, ThicknessMethod::PointToSurface));
}
void BM_ThicknessNearest(benchmark::State& s, const std::string& name) {
  BenchTooth& t = tooth(name);
  run(s, crownlink::bench::op_thickness(t.crown, t.abutment, ThicknessMethod::NearestVertex));
}
void BM_Smoothing(benchmark::State& s, const std::string& name) {
  run(s, crownlink::bench::op_smoothing(tooth(name).abutment));
}
void BM_LffdUpdate(benchmark::State& s, const std::string& name) {
  int iterations = 0;
  run(s, crownlink::bench::op_lffd_update(tooth(name), &iterations));
  s.counters["iterations"] = iterations;
}

#define CROWNLINK_TOOTH_BENCH(fn)                                                              \
  BENCHMARK_CAPTURE(fn, incisor_11, std::string("incisor-11"))->Unit(benchmark::kMillisecond); \
  BENCHMARK_CAPTURE(fn, molar_16, std::string("molar-16"))->Unit(benchmark::kMillisecond)

CROWNLINK_TOOTH_BENCH(BM_DmffdCrown);
CROWNLINK_TOOTH_BENCH(BM_DmffdCrownBaseline);
CROWNLINK_TOOTH_BENCH(BM_DmffdCrownBrush);
CROWNLINK_TOOTH_BENCH(BM_DmffdAbutment);
CROWNLINK_TOOTH_BENCH(BM_ThicknessExact);
CROWNLINK_TOOTH_BENCH(BM_ThicknessQueries);
CROWNLINK_TOOTH_BENCH(BM_ThicknessRefit);
CROWNLINK_TOOTH_BENCH(BM_ThicknessIndexBuild);
BENCHMARK_CAPTURE(BM_ThicknessExactRefined, molar_16_50k, 50000)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_ThicknessExactRefined, molar_16_100k, 100000)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_ThicknessExactRefined, molar_16_250k, 250000)->Unit(benchmark::kMillisecond)->UseRealTime();
CROWNLINK_TOOTH_BENCH(BM_ThicknessNearest);
CROWNLINK_TOOTH_BENCH(BM_Smoothing);
CROWNLINK_TOOTH_BENCH(BM_LffdUpdate);

}  // namespace

BENCHMARK_MAIN();
