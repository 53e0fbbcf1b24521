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
  o.paper_loop = false;          // its generation with the paper's loop takes long: the next test, one tooth
  const bench::BenchReport r = bench::run_bench(o);
  ASSERT_EQ(r.teeth.size(), 2u);
  for (const bench::ToothRow& t : r.teeth) {
    EXPECT_GT(t.dmffd_crown_ms, 0) << t.name;
    EXPECT_GT(t.baseline_dmffd_crown_ms, 0) << t.name;
    EXPECT_GT(t.thickness_ms, 0) << t.name;
    EXPECT_GT(t.lffd_update_ms, 0) << t.name;
    EXPECT_LT(t.paper_loop_update_ms, 0) << t.name;  // not asked for (its own test below)
    // The last run's parts: the solve's stages, all of them at work in a drag's update, within the update.
    const StageTimings& u = t.lffd_update_parts;
    EXPECT_GT(u.erosion.placement_ms, 0) << t.name;
    EXPECT_GT(u.erosion.relaxation_ms, 0) << t.name;
    EXPECT_GT(u.thickness_ms, 0) << t.name;
    EXPECT_LE(u.dmffd_crown_ms + u.erosion.sum() + u.thickness_ms, u.total_ms) << t.name;
    EXPECT_NEAR(u.erosion.sum(), u.dmffd_abutment_ms, 0.05 * u.dmffd_abutment_ms) << t.name;  // + the linkage's DMFFD
  }
  const json::Value j = bench::to_json(r);
  for (const json::Value& t : j.at("teeth").as_array()) {
    for (const char* key :
         {"paper_loop_update_ms", "paper_loop_iterations", "paper_loop_converged", "paper_loop_iteration_ms"})
      EXPECT_TRUE(t.at(key).is_null()) << key;
    const json::Value& parts = t.at("lffd_update_parts_ms");
    EXPECT_GT(parts.at("total").as_number(), 0);
    EXPECT_GT(parts.at("erosion_stages").at("placement").as_number(), 0);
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
  EXPECT_GT(s.lffd_update_parts.erosion.placement_ms, 0);  // its last run by part, as the teeth's
  const json::Value& row = j.at("scaling").as_array()[1];
  for (const char* key : {"vertices", "triangles", "dmffd_crown_ms", "thickness_ms", "generate_ms", "lffd_update_ms"})
    EXPECT_TRUE(row.at(key).is_number()) << key;
  EXPECT_GT(row.at("lffd_update_parts_ms").at("erosion_stages").at("placement").as_number(), 0);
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

TEST(BenchRows, ThePaperLoopRowRunsTheSameDragWithThePapersLoop) {
  if (!std::filesystem::exists(test::asset_dir() + "/teeth/incisor-11.stl")) GTEST_SKIP() << "no bundled incisor";
  auto t = bench::prepare_tooth(test::asset_dir() + "/teeth/incisor-11.stl", "incisor-11");
  int iterations = 0;
  bool converged = true;
  const bench::RowOp op = bench::op_lffd_update_paper(*t, &iterations, &converged);
  EXPECT_EQ(t->session.params().loop, LoopVariant::Paper);
  const double ms = bench::median_ms(op, 1);
  EXPECT_GT(ms, 0);
  // The paper's loop runs to its iteration cap and leaves the crown out of range (lffd.md).
  EXPECT_EQ(iterations, DesignParams{}.max_iterations);
  EXPECT_FALSE(converged);
  // In the JSON: the update, its iterations, and the update per iteration (Table 1's figure).
  bench::BenchReport r;
  bench::ToothRow row;
  row.name = "incisor-11";
  row.paper_loop_update_ms = ms;
  row.paper_loop_iterations = iterations;
  r.teeth.push_back(row);
  const json::Value j = bench::to_json(r).at("teeth").as_array()[0];
  EXPECT_EQ(j.at("paper_loop_update_ms").as_number(), ms);
  EXPECT_EQ(j.at("paper_loop_iterations").as_int(), iterations);
  EXPECT_FALSE(j.at("paper_loop_converged").as_bool());
  EXPECT_DOUBLE_EQ(j.at("paper_loop_iteration_ms").as_number(), ms / iterations);
}

TEST(BenchRows, TheReferenceWorkloadNeedsARunAndIsNotOptimizedAway) {
  EXPECT_THROW((void)bench::reference_workload_ms(0), InputError);
  // 10^6 dependent square roots and 2^19 dependent loads take well over a millisecond on any host.
  EXPECT_GT(bench::reference_workload_ms(1), 1.0);
}
