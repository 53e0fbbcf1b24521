// The benchmark rows (design/bench_rows.h): a run measures every row of both bundled teeth and, at a
// scaling size, designs the refined molar and measures its whole update; the JSON has every key.
#include <crownlink/core/exceptions.h>
#include <crownlink/core/json.h>
#include <crownlink/design/bench_rows.h>

#include <gtest/gtest.h>

#include <filesystem>

#include "test_helpers.h"

using namespace crownlink;

TEST(BenchRows, ARunMeasuresEveryRowAndTheUpdateAtAScalingSize) {
  if (!std::filesystem::exists(test::asset_dir() + "/teeth/molar-16.stl")) GTEST_SKIP() << "no bundled molar";
  bench::BenchOptions o;
  o.repeats = 1;
  o.shared_teeth = false;
  o.scaling_vertices = {16000};  // small, so the test stays short; the CLI uses 50k-250k
  const bench::BenchReport r = bench::run_bench(o);
  ASSERT_EQ(r.teeth.size(), 2u);
  for (const bench::ToothRow& t : r.teeth) {
    EXPECT_GT(t.dmffd_crown_ms, 0) << t.name;
    EXPECT_GT(t.baseline_dmffd_crown_ms, 0) << t.name;
    EXPECT_GT(t.thickness_ms, 0) << t.name;
    EXPECT_GT(t.lffd_update_ms, 0) << t.name;
    // The paper's loop for the same drag: it runs to its iteration cap on both teeth (lffd.md).
    EXPECT_GT(t.paper_loop_update_ms, 0) << t.name;
    EXPECT_EQ(t.paper_loop_iterations, DesignParams{}.max_iterations) << t.name;
    EXPECT_FALSE(t.paper_loop_converged) << t.name;
  }
  const json::Value j_teeth = bench::to_json(r).at("teeth");
  for (const json::Value& t : j_teeth.as_array()) {
    const double update = t.at("paper_loop_update_ms").as_number();
    EXPECT_EQ(t.at("paper_loop_iterations").as_int(), DesignParams{}.max_iterations);
    EXPECT_FALSE(t.at("paper_loop_converged").as_bool());
    EXPECT_DOUBLE_EQ(t.at("paper_loop_iteration_ms").as_number(), update / DesignParams{}.max_iterations);
  }
  ASSERT_EQ(r.scaling.size(), 2u);  // the molar itself, then the refined one
  EXPECT_EQ(r.scaling[0].vertices, r.teeth[1].vertices);
  const bench::ScalingRow& s = r.scaling[1];
  EXPECT_EQ(s.vertices, 16000);
  EXPECT_GT(s.triangles, r.scaling[0].triangles);
  EXPECT_GT(s.dmffd_crown_ms, 0);
  EXPECT_GT(s.thickness_ms, 0);
  EXPECT_GT(s.generate_ms, 0);  // designed at this size
  EXPECT_GT(s.lffd_update_ms, 0);
  EXPECT_GE(s.iterations, 0);
  const json::Value j = bench::to_json(r);
  const json::Value& row = j.at("scaling").as_array()[1];
  for (const char* key : {"vertices", "triangles", "dmffd_crown_ms", "thickness_ms", "generate_ms", "lffd_update_ms"})
    EXPECT_TRUE(row.at(key).is_number()) << key;
  EXPECT_TRUE(r.notes.empty()) << r.notes.front();
  // The host's speed before and after the rows, in the JSON's machine object.
  EXPECT_GT(r.reference_start_ms, 0);
  EXPECT_GT(r.reference_end_ms, 0);
  const json::Value& reference = j.at("machine").at("reference_workload");
  EXPECT_EQ(reference.at("start_ms").as_number(), r.reference_start_ms);
  EXPECT_EQ(reference.at("end_ms").as_number(), r.reference_end_ms);
  // What the build targets (CROWNLINK_HOST_SIMD), so that two runs' rows are compared knowingly.
  EXPECT_TRUE(r.simd == "avx2" || r.simd == "baseline") << r.simd;
  EXPECT_EQ(j.at("machine").at("simd").as_string(), r.simd);
}

TEST(BenchRows, TheReferenceWorkloadNeedsARunAndIsNotOptimizedAway) {
  EXPECT_THROW((void)bench::reference_workload_ms(0), InputError);
  // 10^6 dependent square roots and 2^19 dependent loads take well over a millisecond on any host.
  EXPECT_GT(bench::reference_workload_ms(1), 1.0);
}
