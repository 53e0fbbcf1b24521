#pragma once
/// @file bench_plot.h
/// The scaling plot of docs/performance.md, drawn from a benchmark run (crownlink-cli bench --plot).
#include <crownlink/core/png.h>
#include <crownlink/design/bench_rows.h>

namespace crownlink::bench {

/// Size of the scaling plot, pixels.
struct ScalingPlotOptions {
  int width = 960;
  int height = 600;
};

/// The scaling rows of `report` on log-log axes: vertices against the median wall time (ms) of the
/// one-vertex crown DMFFD, of the exact thickness of every crown vertex and of the whole L-FFD update
/// after one drag, each with a dashed line of linear growth from its smallest level (a series below its
/// line grows slower than linearly), and the update's target (300 ms at 250k vertices) as a hollow
/// square when the update was measured. Values not measured (<= 0) are left out. @throws InputError when fewer than two
/// rows have a value, or the size is below 320 × 200.
[[nodiscard]] RgbImage scaling_plot(const BenchReport& report, const ScalingPlotOptions& options = {});

}  // namespace crownlink::bench
