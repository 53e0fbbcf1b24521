// The benchmark's scaling plot: log-log axes, three series with their linear-growth references, a 5x7
// bitmap font for the labels (no font library in the core).
#include <crownlink/core/exceptions.h>
#include <crownlink/design/bench_plot.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <string>

namespace crownlink::bench {
namespace {

struct Colour {
  std::uint8_t r, g, b;
};
constexpr Colour kInk{40, 40, 40}, kGrid{225, 225, 225}, kReference{150, 150, 150};
constexpr Colour kDmffd{31, 119, 180}, kThickness{230, 110, 20}, kUpdate{44, 160, 44}, kTarget{214, 39, 40};
// The performance issue's target for the whole update at 250k vertices.
constexpr double kUpdateTargetVertices = 250000, kUpdateTargetMs = 300;

/// 5x7 glyphs, one byte per row, bit 4 = leftmost column.
const std::array<std::uint8_t, 7>* glyph(char c) {
  struct Entry {
    char c;
    std::array<std::uint8_t, 7> rows;
  };
  static const Entry kFont[] = {
      {'0', {0x0E, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0E}}, {'1', {0x04, 0x0C, 0x04, 0x04, 0x04, 0x04, 0x0E}},
      {'2', {0x0E, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1F}}, {'3', {0x1F, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0E}},
      {'4', {0x02, 0x06, 0x0A, 0x12, 0x1F, 0x02, 0x02}}, {'5', {0x1F, 0x10, 0x1E, 0x01, 0x01, 0x11, 0x0E}},
      {'6', {0x06, 0x08, 0x10, 0x1E, 0x11, 0x11, 0x0E}}, {'7', {0x1F, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08}},
      {'8', {0x0E, 0x11, 0x11, 0x0E, 0x11, 0x11, 0x0E}}, {'9', {0x0E, 0x11, 0x11, 0x0F, 0x01, 0x02, 0x0C}},
      {'A', {0x0E, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11}}, {'B', {0x1E, 0x11, 0x11, 0x1E, 0x11, 0x11, 0x1E}},
      {'C', {0x0E, 0x11, 0x10, 0x10, 0x10, 0x11, 0x0E}}, {'D', {0x1E, 0x11, 0x11, 0x11, 0x11, 0x11, 0x1E}},
      {'E', {0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x1F}}, {'F', {0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x10}},
      {'G', {0x0E, 0x11, 0x10, 0x17, 0x11, 0x11, 0x0F}}, {'H', {0x11, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11}},
      {'I', {0x0E, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0E}}, {'J', {0x07, 0x02, 0x02, 0x02, 0x02, 0x12, 0x0C}},
      {'K', {0x11, 0x12, 0x14, 0x18, 0x14, 0x12, 0x11}}, {'L', {0x10, 0x10, 0x10, 0x10, 0x10, 0x10, 0x1F}},
      {'M', {0x11, 0x1B, 0x15, 0x15, 0x11, 0x11, 0x11}}, {'N', {0x11, 0x11, 0x19, 0x15, 0x13, 0x11, 0x11}},
      {'O', {0x0E, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E}}, {'P', {0x1E, 0x11, 0x11, 0x1E, 0x10, 0x10, 0x10}},
      {'Q', {0x0E, 0x11, 0x11, 0x11, 0x15, 0x12, 0x0D}}, {'R', {0x1E, 0x11, 0x11, 0x1E, 0x14, 0x12, 0x11}},
      {'S', {0x0F, 0x10, 0x10, 0x0E, 0x01, 0x01, 0x1E}}, {'T', {0x1F, 0x04, 0x04, 0x04, 0x04, 0x04, 0x04}},
      {'U', {0x11, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E}}, {'V', {0x11, 0x11, 0x11, 0x11, 0x11, 0x0A, 0x04}},
      {'W', {0x11, 0x11, 0x11, 0x15, 0x15, 0x15, 0x0A}}, {'X', {0x11, 0x11, 0x0A, 0x04, 0x0A, 0x11, 0x11}},
      {'Y', {0x11, 0x11, 0x0A, 0x04, 0x04, 0x04, 0x04}}, {'Z', {0x1F, 0x01, 0x02, 0x04, 0x08, 0x10, 0x1F}},
      {'.', {0x00, 0x00, 0x00, 0x00, 0x00, 0x0C, 0x0C}}, {',', {0x00, 0x00, 0x00, 0x00, 0x0C, 0x04, 0x08}},
      {'(', {0x02, 0x04, 0x08, 0x08, 0x08, 0x04, 0x02}}, {')', {0x08, 0x04, 0x02, 0x02, 0x02, 0x04, 0x08}},
      {'-', {0x00, 0x00, 0x00, 0x1F, 0x00, 0x00, 0x00}}, {'/', {0x01, 0x02, 0x02, 0x04, 0x08, 0x08, 0x10}},
      {':', {0x00, 0x0C, 0x0C, 0x00, 0x0C, 0x0C, 0x00}}, {'=', {0x00, 0x00, 0x1F, 0x00, 0x1F, 0x00, 0x00}},
      {'+', {0x00, 0x04, 0x04, 0x1F, 0x04, 0x04, 0x00}}, {'%', {0x18, 0x19, 0x02, 0x04, 0x08, 0x13, 0x03}},
  };
  const char u = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  for (const Entry& e : kFont)
    if (e.c == u) return &e.rows;
  return nullptr;  // a space, or a character the font lacks: left blank
}

struct Canvas {
  RgbImage& img;

  void dot(int x, int y, Colour c, int size = 1) {
    for (int dy = 0; dy < size; ++dy)
      for (int dx = 0; dx < size; ++dx) img.set(x + dx - size / 2, y + dy - size / 2, c.r, c.g, c.b);
  }
  /// A line of `width` pixels; dashed (on 8, off 6 pixels) when asked.
  void line(double x0, double y0, double x1, double y1, Colour c, int width = 1, bool dashed = false) {
    const double len = std::hypot(x1 - x0, y1 - y0);
    const int steps = std::max(1, static_cast<int>(std::ceil(len)));
    for (int i = 0; i <= steps; ++i) {
      if (dashed && (i % 14) >= 8) continue;
      const double t = static_cast<double>(i) / steps;
      dot(static_cast<int>(std::lround(x0 + t * (x1 - x0))), static_cast<int>(std::lround(y0 + t * (y1 - y0))), c,
          width);
    }
  }
  void box(int x0, int y0, int x1, int y1, Colour c) {
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) img.set(x, y, c.r, c.g, c.b);
  }
  /// Text with its top-left corner at (x, y), glyphs `scale` pixels per font pixel, 6 columns apart.
  void text(int x, int y, const std::string& s, Colour c, int scale = 2) {
    for (size_t k = 0; k < s.size(); ++k) {
      const auto* g = glyph(s[k]);
      if (g == nullptr) continue;
      for (int row = 0; row < 7; ++row)
        for (int col = 0; col < 5; ++col)
          if ((*g)[static_cast<size_t>(row)] & (0x10 >> col))
            box(x + static_cast<int>(k) * 6 * scale + col * scale, y + row * scale,
                x + static_cast<int>(k) * 6 * scale + col * scale + scale - 1, y + row * scale + scale - 1, c);
    }
  }
  static int text_width(const std::string& s, int scale = 2) { return static_cast<int>(s.size()) * 6 * scale - scale; }
};

std::string vertices_label(double v) {
  char buf[32];
  if (v >= 1000.0)
    std::snprintf(buf, sizeof buf, "%gK", v / 1000.0);
  else
    std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

}  // namespace

RgbImage scaling_plot(const BenchReport& report, const ScalingPlotOptions& options) {
  if (options.width < 320 || options.height < 200)
    throw InputError("scaling plot: the image must be at least 320 x 200");
  struct Series {
    std::string name;
    Colour colour;
    std::vector<std::pair<double, double>> points;  // (vertices, ms)
  };
  Series series[3] = {{"crown DMFFD, one vertex", kDmffd, {}},
                      {"exact thickness, all vertices", kThickness, {}},
                      {"L-FFD update after one drag", kUpdate, {}}};
  for (const ScalingRow& r : report.scaling) {
    if (r.vertices <= 0) continue;
    if (r.dmffd_crown_ms > 0) series[0].points.emplace_back(r.vertices, r.dmffd_crown_ms);
    if (r.thickness_ms > 0) series[1].points.emplace_back(r.vertices, r.thickness_ms);
    if (r.lffd_update_ms > 0) series[2].points.emplace_back(r.vertices, r.lffd_update_ms);
  }
  if (std::none_of(std::begin(series), std::end(series), [](const Series& s) { return s.points.size() >= 2; }))
    throw InputError("scaling plot: the report has fewer than two measured scaling rows");
  const bool show_target = !series[2].points.empty();

  double vmin = 1e300, vmax = 0, tmin = 1e300, tmax = 0;
  for (const Series& s : series)
    for (const auto& [v, t] : s.points) {
      vmin = std::min(vmin, v);
      vmax = std::max(vmax, v);
      tmin = std::min(tmin, t);
      tmax = std::max(tmax, t);
    }
  if (show_target) {
    vmax = std::max(vmax, kUpdateTargetVertices);
    tmin = std::min(tmin, kUpdateTargetMs);
  }
  // Linear references reach (vmax, t0 * vmax / v0): include them in the range.
  for (const Series& s : series)
    if (!s.points.empty()) tmax = std::max(tmax, s.points.front().second * vmax / s.points.front().first);
  const double lx0 = std::log10(vmin) - 0.12, lx1 = std::log10(vmax) + 0.12;
  const double ly0 = std::floor(std::log10(tmin)), ly1 = std::ceil(std::log10(tmax));

  RgbImage img(options.width, options.height);
  Canvas cv{img};
  // The legend: two columns between the title and the plot, so that it never covers a series.
  const int legend_top = 78, legend_row = 24;
  const int legend_items = static_cast<int>(std::count_if(std::begin(series), std::end(series),
                                                          [](const Series& s) { return !s.points.empty(); })) +
                           1 + (show_target ? 1 : 0);
  const int left = 110, right = options.width - 30, bottom = options.height - 80;
  const int top = legend_top + (legend_items + 1) / 2 * legend_row + 16;
  auto px = [&](double v) { return left + (std::log10(v) - lx0) / (lx1 - lx0) * (right - left); };
  auto py = [&](double t) { return bottom - (std::log10(t) - ly0) / std::max(ly1 - ly0, 1.0) * (bottom - top); };

  // Grid and ticks: 1, 2, 5 x 10^k vertices; every decade of ms.
  for (int e = static_cast<int>(std::floor(lx0)); e <= static_cast<int>(std::ceil(lx1)); ++e)
    for (double m : {1.0, 2.0, 5.0}) {
      const double v = m * std::pow(10.0, e);
      if (std::log10(v) < lx0 || std::log10(v) > lx1) continue;
      const double x = px(v);
      cv.line(x, top, x, bottom, kGrid);
      const std::string label = vertices_label(v);
      cv.text(static_cast<int>(x) - Canvas::text_width(label) / 2, bottom + 10, label, kInk);
    }
  for (int e = static_cast<int>(ly0); e <= static_cast<int>(ly1); ++e) {
    const double t = std::pow(10.0, e);
    const double y = py(t);
    cv.line(left, y, right, y, kGrid);
    char buf[32];
    std::snprintf(buf, sizeof buf, t >= 1.0 ? "%.0f" : "%g", t);  // 1000000, not 1e+06
    cv.text(left - 10 - Canvas::text_width(buf), static_cast<int>(y) - 7, buf, kInk);
  }
  cv.line(left, bottom, right, bottom, kInk, 2);
  cv.line(left, top, left, bottom, kInk, 2);
  cv.text(left, 20, "scaling: the bundled molar refined by longest-edge bisection", kInk);
  std::string machine = std::to_string(report.nproc) + " cpus, " + report.cpu_model + ", median wall time";
  cv.text(left, 48, machine, kInk);
  cv.text((left + right) / 2 - Canvas::text_width("vertices") / 2, options.height - 38, "vertices", kInk);
  cv.text(20, top - 28, "ms", kInk);

  // Series with their linear references, then the legend.
  for (const Series& s : series) {
    if (s.points.empty()) continue;
    const auto [v0, t0] = s.points.front();
    cv.line(px(v0), py(t0), px(vmax), py(t0 * vmax / v0), kReference, 2, true);
    for (size_t i = 0; i + 1 < s.points.size(); ++i)
      cv.line(px(s.points[i].first), py(s.points[i].second), px(s.points[i + 1].first), py(s.points[i + 1].second),
              s.colour, 3);
    for (const auto& [v, t] : s.points) {
      const int x = static_cast<int>(px(v)), y = static_cast<int>(py(t));
      cv.box(x - 5, y - 5, x + 5, y + 5, s.colour);
    }
  }
  if (show_target) {  // a hollow square: where the update should be at 250k
    const int x = static_cast<int>(px(kUpdateTargetVertices)), y = static_cast<int>(py(kUpdateTargetMs));
    cv.box(x - 8, y - 8, x + 8, y - 5, kTarget);
    cv.box(x - 8, y + 5, x + 8, y + 8, kTarget);
    cv.box(x - 8, y - 8, x - 5, y + 8, kTarget);
    cv.box(x + 5, y - 8, x + 8, y + 8, kTarget);
  }
  int item = 0;
  auto legend_at = [&](int& x, int& y) {
    x = left + 20 + (item % 2) * ((right - left) / 2);
    y = legend_top + (item / 2) * legend_row;
    ++item;
  };
  int x = 0, y = 0;
  for (const Series& s : series) {
    if (s.points.empty()) continue;
    legend_at(x, y);
    cv.box(x, y, x + 20, y + 12, s.colour);
    cv.text(x + 32, y - 1, s.name, kInk);
  }
  legend_at(x, y);
  cv.line(x, y + 6, x + 20, y + 6, kReference, 2, true);
  cv.text(x + 32, y - 1, "linear growth", kInk);
  if (show_target) {
    legend_at(x, y);
    cv.box(x + 4, y + 2, x + 16, y + 10, kTarget);
    cv.text(x + 32, y - 1, "target: 300 ms at 250k", kInk);
  }
  return img;
}

}  // namespace crownlink::bench
