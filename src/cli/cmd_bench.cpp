// crownlink-cli bench [--json] [--quick] [--plot PNG]: measures the rows of the paper's Table 1 on the bundled teeth
// (and the crowns in CROWNLINK_SHARED_DIR/teeth when present) plus the scaling rows on the refined molar, and prints
// them as a table or as the JSON of DESIGN.md. Progress goes to stderr. See docs/performance.md.
#include <crownlink/core/exceptions.h>
#include <crownlink/core/json.h>
#include <crownlink/core/png.h>
#include <crownlink/design/bench_plot.h>
#include <crownlink/design/bench_rows.h>

#include <cstdio>
#include <iostream>
#include <string>

#include "command_registry.h"
#include "output_paths.h"

namespace crownlink::cli {
namespace {

std::string fmt(double x, const char* f = "%.3f") {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, x);
  return buf;
}

void print_human(const bench::BenchReport& r, std::ostream& out) {
  out << "machine: " << r.cpu_model << ", " << r.nproc << " logical CPUs, built for " << r.simd
      << " (wall-clock medians, ms)\n"
      << "reference workload (the host's speed; compare runs only when these agree): "
      << fmt(r.reference_start_ms, "%.2f") << " ms at the start, " << fmt(r.reference_end_ms, "%.2f")
      << " ms at the end\n\n";
  for (const bench::ToothRow& t : r.teeth) {
    out << t.name << " (" << t.vertices << " vertices, " << t.triangles << " triangles)\n"
        << "  crown DMFFD, one vertex:        " << fmt(t.dmffd_crown_ms) << "  (dense baseline "
        << fmt(t.baseline_dmffd_crown_ms, "%.1f") << ", speedup " << fmt(t.speedup, "%.0f") << "x)\n"
        << "  crown DMFFD, 1.5 mm brush:      " << fmt(t.dmffd_crown_brush_ms) << "  (" << t.brush_handles
        << " handles)\n"
        << "  abutment DMFFD, 5x5x5:          " << fmt(t.dmffd_abutment_ms) << "  (" << t.abutment_handles
        << " handles)\n"
        << "  thickness, point-to-surface:    " << fmt(t.thickness_ms) << "  (abutment moved: refit "
        << fmt(t.thickness_refit_ms) << " + all crown queries; one-shot crown_thickness " << fmt(t.thickness_queries_ms)
        << ", index build " << fmt(t.thickness_index_ms) << ")\n"
        << "  thickness, nearest vertex:      " << fmt(t.thickness_nearest_ms) << "\n"
        << "  smoothing, one pass:            " << fmt(t.smoothing_ms) << "\n"
        << "  L-FFD update after one drag:    " << fmt(t.lffd_update_ms, "%.1f") << "  (" << t.iterations
        << (t.iterations == 1 ? " iteration)\n" : " iterations)\n");
    const StageTimings& u = t.lffd_update_parts;
    if (u.total_ms > 0) {
      const ErosionStageTimes& e = u.erosion;
      const double other = u.total_ms - u.dmffd_crown_ms - u.thickness_ms - u.smoothing_ms - e.sum();
      out << "    its last run (" << fmt(u.total_ms, "%.1f") << "): setup " << fmt(e.setup_ms, "%.1f") << ", placement "
          << fmt(e.placement_ms, "%.1f") << ", crossing repair " << fmt(e.crossing_repair_ms, "%.1f") << ", relaxation "
          << fmt(e.relaxation_ms, "%.1f") << ", corrections " << fmt(e.corrections_ms, "%.1f") << ", detection "
          << fmt(u.thickness_ms, "%.1f") << ", the rest " << fmt(other, "%.1f") << "\n";
    }
    if (t.paper_loop_update_ms >= 0 && t.paper_loop_iterations > 0)
      out << "  the same with the paper's loop: " << fmt(t.paper_loop_update_ms, "%.1f") << "  ("
          << t.paper_loop_iterations << (t.paper_loop_iterations == 1 ? " iteration, " : " iterations, ")
          << fmt(t.paper_loop_update_ms / t.paper_loop_iterations, "%.1f") << " per iteration"
          << (t.paper_loop_converged ? ")\n" : "; not converged)\n");
    out << "\n";
  }
  if (!r.scaling.empty()) {
    auto value = [](double ms, const char* f) { return ms >= 0 ? fmt(ms, f) : std::string("n/a"); };
    out << "scaling (refined molar): vertices, crown DMFFD ms, exact thickness ms, abutment generation ms, "
           "L-FFD update ms (iterations)\n";
    for (const bench::ScalingRow& s : r.scaling)
      out << "  " << s.vertices << "  " << fmt(s.dmffd_crown_ms) << "  " << value(s.thickness_ms, "%.3f") << "  "
          << value(s.generate_ms, "%.0f") << "  " << value(s.lffd_update_ms, "%.1f")
          << (s.lffd_update_ms >= 0 ? " (" + std::to_string(s.iterations) + ")" : std::string()) << "\n";
  }
  for (const std::string& n : r.notes) out << "note: " << n << "\n";
}

int run_bench(const std::vector<std::string>& args) {
  bool as_json = false;
  std::string plot;
  bench::BenchOptions options;
  const std::string usage = "(usage: crownlink-cli bench [--json] [--quick] [--plot PNG])";
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "--json") {
      as_json = true;
    } else if (a == "--quick") {
      options.quick = true;
    } else if (a == "--plot") {
      if (i + 1 >= args.size()) throw InputError("--plot needs a PNG file name " + usage);
      plot = args[++i];
      check_output_file(plot, "--plot", "scaling.png", "plot path");  // before minutes of measuring
    } else {
      throw InputError("unknown argument '" + a + "' " + usage);
    }
  }
  options.progress = [](const std::string& s) { std::cerr << "bench: " << s << "\n"; };
  const bench::BenchReport report = bench::run_bench(options);
  if (!plot.empty()) {
    make_parent_folder(plot);
    write_png(plot, bench::scaling_plot(report));  // IoError: reported like any other failure
    std::cerr << "bench: scaling plot written to " << plot << "\n";
  }
  if (as_json) {
    std::cout << json::dump(bench::to_json(report), 2) << "\n";
  } else {
    print_human(report, std::cout);
  }
  return std::cout.good() ? kOk : kFailure;
}

const RegisterCommand kRegisterBench{{"bench", "bench [--json] [--quick] [--plot PNG]",
                                      "measure the Table 1 rows (DMFFD, thickness, smoothing, L-FFD update)",
                                      run_bench}};

}  // namespace
}  // namespace crownlink::cli
