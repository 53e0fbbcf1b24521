// The scaling plot: both series and the linear references drawn in their colours, points where the
// log-log axes put them, bad reports rejected.
#include <crownlink/core/exceptions.h>
#include <crownlink/design/bench_plot.h>

#include <gtest/gtest.h>

#include <cstdlib>

using namespace crownlink;

namespace {

int count_colour(const RgbImage& img, int r, int g, int b) {
  int n = 0;
  for (size_t i = 0; i < img.rgb.size(); i += 3)
    if (img.rgb[i] == r && img.rgb[i + 1] == g && img.rgb[i + 2] == b) ++n;
  return n;
}

bench::BenchReport report() {
  bench::BenchReport r;
  r.nproc = 2;
  r.cpu_model = "AMD EPYC";
  r.scaling = {{.vertices = 12958, .dmffd_crown_ms = 0.13, .thickness_ms = 12.7, .lffd_update_ms = 1800},
               {.vertices = 50000, .dmffd_crown_ms = 0.56, .thickness_ms = 62.2, .lffd_update_ms = 14000},
               {.vertices = 250000, .dmffd_crown_ms = 3.0, .thickness_ms = 307.5}};
  return r;
}

}  // namespace

TEST(ScalingPlot, DrawsTheThreeSeriesTheirLinearReferencesAndTheUpdateTarget) {
  const RgbImage img = bench::scaling_plot(report());
  EXPECT_EQ(img.width, 960);
  EXPECT_EQ(img.height, 600);
  EXPECT_GT(count_colour(img, 31, 119, 180), 500);                               // crown DMFFD
  EXPECT_GT(count_colour(img, 230, 110, 20), 500);                               // exact thickness
  EXPECT_GT(count_colour(img, 44, 160, 44), 300);                                // L-FFD update
  EXPECT_GT(count_colour(img, 214, 39, 40), 150);                                // its target
  EXPECT_GT(count_colour(img, 150, 150, 150), 300);                              // dashed references
  EXPECT_GT(count_colour(img, 40, 40, 40), 2000);                                // axes and labels
  if (const char* out = std::getenv("CROWNLINK_PLOT_OUT")) write_png(out, img);  // to look at it
}

TEST(ScalingPlot, ALargerValueIsDrawnHigher) {
  // One series only: its marker moves up when its value grows.
  auto marker_top = [](double ms) {
    bench::BenchReport r;
    r.scaling = {{.vertices = 10000, .thickness_ms = 1.0}, {.vertices = 40000, .thickness_ms = ms}};
    const RgbImage img = bench::scaling_plot(r);
    for (int y = 0; y < img.height; ++y)
      for (int x = img.width / 2; x < img.width; ++x) {
        const size_t i = 3 * (static_cast<size_t>(y) * img.width + x);
        if (img.rgb[i] == 230 && img.rgb[i + 1] == 110 && img.rgb[i + 2] == 20) return y;
      }
    return -1;
  };
  EXPECT_LT(marker_top(100.0), marker_top(4.0));
}

TEST(ScalingPlot, TooFewRowsOrATinyImageAreInputErrors) {
  bench::BenchReport r;
  r.scaling = {{.vertices = 12958, .dmffd_crown_ms = 0.13, .thickness_ms = 12.7, .lffd_update_ms = 1800}};
  EXPECT_THROW((void)bench::scaling_plot(r), InputError);
  EXPECT_THROW((void)bench::scaling_plot(report(), {100, 100}), InputError);
}
