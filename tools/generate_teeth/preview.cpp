#include "preview.h"

#include <crownlink/core/exceptions.h>

#include <Eigen/Geometry>

#define STB_IMAGE_WRITE_IMPLEMENTATION
#include <stb/stb_easy_font.h>
#include <stb/stb_image_write.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>

namespace crownlink::toothgen {

namespace {

constexpr int kSuper = 2;  // supersampling factor per axis

struct Rgb {
  float r, g, b;
};

const Rgb kBackground{0.23f, 0.25f, 0.29f};
const Rgb kEnamel{0.93f, 0.89f, 0.80f};
const Rgb kInside{0.55f, 0.42f, 0.40f};

struct Canvas {
  int w = 0, h = 0;
  std::vector<Rgb> pixels;
  Rgb& at(int x, int y) { return pixels[static_cast<size_t>(y) * w + x]; }
};

/// Renders one view into a (size x size) supersampled block of `canvas` at (ox, oy).
void render_view(const TriMesh& mesh, const std::vector<Vec3>& normals, const std::vector<double>& cavity,
                 const PreviewView& view, const Vec3& centre, double scale, int size, int ox, int oy, Canvas& canvas) {
  const Vec3 e = view.toward_camera.normalized();
  const Vec3 right = view.up.cross(e).normalized();
  const Vec3 up = e.cross(right);
  const int n = mesh.num_vertices();
  std::vector<Eigen::Vector3d> screen(n);
  for (int v = 0; v < n; ++v) {
    const Vec3 d = mesh.vertices[v] - centre;
    screen[v] = {size * 0.5 + d.dot(right) * scale, size * 0.5 - d.dot(up) * scale, d.dot(e)};
  }
  std::vector<double> depth(static_cast<size_t>(size) * size, -std::numeric_limits<double>::infinity());
  std::vector<Vec3> pixel_normal(depth.size(), Vec3::Zero());
  std::vector<double> pixel_cavity(depth.size(), 0.0);
  std::vector<char> inside(depth.size(), 0);
  for (const Triangle& f : mesh.faces) {
    const Eigen::Vector3d &a = screen[f[0]], &b = screen[f[1]], &c = screen[f[2]];
    const double area = (b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x());
    if (std::abs(area) < 1e-12) continue;
    // Screen y points down, so a face seen from its outside has negative signed area here.
    const bool back = area > 0.0;
    const int x0 = std::max(0, static_cast<int>(std::floor(std::min({a.x(), b.x(), c.x()}))));
    const int x1 = std::min(size - 1, static_cast<int>(std::ceil(std::max({a.x(), b.x(), c.x()}))));
    const int y0 = std::max(0, static_cast<int>(std::floor(std::min({a.y(), b.y(), c.y()}))));
    const int y1 = std::min(size - 1, static_cast<int>(std::ceil(std::max({a.y(), b.y(), c.y()}))));
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        const double px = x + 0.5, py = y + 0.5;
        const double w0 = ((b.x() - px) * (c.y() - py) - (b.y() - py) * (c.x() - px)) / area;
        const double w1 = ((c.x() - px) * (a.y() - py) - (c.y() - py) * (a.x() - px)) / area;
        const double w2 = 1.0 - w0 - w1;
        if (w0 < -1e-9 || w1 < -1e-9 || w2 < -1e-9) continue;
        const double z = w0 * a.z() + w1 * b.z() + w2 * c.z();
        const size_t i = static_cast<size_t>(y) * size + x;
        if (z <= depth[i]) continue;
        depth[i] = z;
        pixel_normal[i] = w0 * normals[f[0]] + w1 * normals[f[1]] + w2 * normals[f[2]];
        pixel_cavity[i] = w0 * cavity[f[0]] + w1 * cavity[f[1]] + w2 * cavity[f[2]];
        inside[i] = back ? 1 : 0;
      }
  }
  // Key light from the upper left in front, a weak fill from the right.
  const Vec3 key = (-0.45 * right + 0.6 * up + 0.75 * e).normalized();
  const Vec3 fill = (0.7 * right - 0.2 * up + 0.6 * e).normalized();
  const Vec3 half = (key + e).normalized();
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      const size_t i = static_cast<size_t>(y) * size + x;
      if (!std::isfinite(depth[i])) continue;
      Vec3 nrm = pixel_normal[i].normalized();
      if (inside[i]) nrm = -nrm;
      const double diffuse = 0.8 * std::max(0.0, nrm.dot(key)) + 0.2 * std::max(0.0, nrm.dot(fill));
      const double spec = inside[i] ? 0.0 : 0.28 * std::pow(std::max(0.0, nrm.dot(half)), 48.0);
      const Rgb base = inside[i] ? kInside : kEnamel;
      // Cavity shading: valleys (fissures, fossae) darker, crests a little brighter, like ambient occlusion.
      const double occlusion = inside[i] ? 1.0 : std::clamp(1.0 - 0.15 * pixel_cavity[i], 0.45, 1.1);
      const double light = (0.1 + diffuse) * occlusion;
      canvas.at(ox + x, oy + y) = {static_cast<float>(base.r * light + spec), static_cast<float>(base.g * light + spec),
                                   static_cast<float>(base.b * light + spec)};
    }
}

/// Draws text with stb_easy_font (its quads are axis-aligned rectangles) at (x, y), magnified.
void draw_text(Canvas& canvas, int x, int y, const std::string& text, int magnify) {
  static char buffer[99999];
  std::string copy = text;
  const int quads = stb_easy_font_print(0.0f, 0.0f, copy.data(), nullptr, buffer, sizeof buffer);
  for (int q = 0; q < quads; ++q) {
    const float* v = reinterpret_cast<const float*>(buffer + static_cast<std::ptrdiff_t>(q) * 4 * 16);
    float minx = v[0], maxx = v[0], miny = v[1], maxy = v[1];
    for (size_t k = 1; k < 4; ++k) {
      minx = std::min(minx, v[k * 4]);
      maxx = std::max(maxx, v[k * 4]);
      miny = std::min(miny, v[k * 4 + 1]);
      maxy = std::max(maxy, v[k * 4 + 1]);
    }
    for (int py = static_cast<int>(miny * magnify); py < static_cast<int>(maxy * magnify); ++py)
      for (int px = static_cast<int>(minx * magnify); px < static_cast<int>(maxx * magnify); ++px) {
        const int cx = x + px, cy = y + py;
        if (cx >= 0 && cy >= 0 && cx < canvas.w && cy < canvas.h) canvas.at(cx, cy) = {0.9f, 0.9f, 0.9f};
      }
  }
}

}  // namespace

std::vector<PreviewView> standard_views() {
  return {
      {"occlusal (buccal up, mesial left)", Vec3::UnitZ(), Vec3::UnitX()},
      {"buccal (occlusal up, mesial right)", Vec3::UnitX(), Vec3::UnitZ()},
      {"lingual (occlusal up, mesial left)", -Vec3::UnitX(), Vec3::UnitZ()},
      {"mesial (occlusal up, buccal left)", Vec3::UnitY(), Vec3::UnitZ()},
      {"isometric (buccal-mesial-occlusal)", Vec3(1.0, 0.8, 0.9), Vec3::UnitZ()},
      {"isometric (lingual-distal-occlusal)", Vec3(-1.0, -0.8, 1.1), Vec3::UnitZ()},
  };
}

void render_preview(const TriMesh& mesh, const std::vector<PreviewView>& views, int view_px, const std::string& title,
                    const std::string& png_path) {
  const int cols = 3, rows = (static_cast<int>(views.size()) + cols - 1) / cols;
  const int title_px = 28;
  const int cell = view_px * kSuper;
  Canvas canvas;
  canvas.w = cols * cell;
  canvas.h = rows * cell + title_px * kSuper;
  canvas.pixels.assign(static_cast<size_t>(canvas.w) * canvas.h, kBackground);

  std::vector<Vec3> normals(mesh.num_vertices(), Vec3::Zero());
  for (const Triangle& f : mesh.faces) {
    const Vec3 nrm = (mesh.vertices[f[1]] - mesh.vertices[f[0]]).cross(mesh.vertices[f[2]] - mesh.vertices[f[0]]);
    for (int c : f) normals[c] += nrm;
  }
  // Concavity per vertex: 2 (height of the 1-ring centroid above the vertex along its normal) / edge^2,
  // about 1 / (radius of curvature) in 1/mm whatever the mesh resolution; > 0 in valleys.
  std::vector<Vec3> ring_sum(mesh.num_vertices(), Vec3::Zero());
  std::vector<double> ring_length(mesh.num_vertices(), 0.0);
  std::vector<int> ring_count(mesh.num_vertices(), 0);
  for (const Triangle& f : mesh.faces)
    for (int c = 0; c < 3; ++c)
      for (int k = 1; k <= 2; ++k) {
        const Vec3& other = mesh.vertices[f[(c + k) % 3]];
        ring_sum[f[c]] += other;
        ring_length[f[c]] += (other - mesh.vertices[f[c]]).norm();
        ++ring_count[f[c]];
      }
  std::vector<double> cavity(mesh.num_vertices(), 0.0);
  for (int v = 0; v < mesh.num_vertices(); ++v) {
    if (ring_count[v] == 0) continue;
    const Vec3 d = ring_sum[v] / ring_count[v] - mesh.vertices[v];
    const double edge = ring_length[v] / ring_count[v];
    cavity[v] = 2.0 * d.dot(normals[v].normalized()) / (edge * edge);
  }
  Vec3 lo = mesh.vertices.front(), hi = lo;
  for (const Vec3& p : mesh.vertices) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const Vec3 centre = 0.5 * (lo + hi);
  double radius = 0.0;
  for (const Vec3& p : mesh.vertices) radius = std::max(radius, (p - centre).norm());
  const double scale = cell * 0.44 / radius;

  for (size_t i = 0; i < views.size(); ++i) {
    const int ox = static_cast<int>(i % cols) * cell, oy = title_px * kSuper + static_cast<int>(i / cols) * cell;
    render_view(mesh, normals, cavity, views[i], centre, scale, cell, ox, oy, canvas);
    draw_text(canvas, ox + 8 * kSuper, oy + 6 * kSuper, views[i].label, kSuper);
  }
  draw_text(canvas, 8 * kSuper, 8 * kSuper, title, 2 * kSuper);

  // Box-filter down to the output size.
  const int w = canvas.w / kSuper, h = canvas.h / kSuper;
  std::vector<std::uint8_t> rgb(static_cast<size_t>(w) * h * 3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      float sum[3] = {0, 0, 0};
      for (int sy = 0; sy < kSuper; ++sy)
        for (int sx = 0; sx < kSuper; ++sx) {
          const Rgb& p = canvas.at(x * kSuper + sx, y * kSuper + sy);
          sum[0] += p.r;
          sum[1] += p.g;
          sum[2] += p.b;
        }
      for (int c = 0; c < 3; ++c) {
        const float v = std::clamp(sum[c] / (kSuper * kSuper), 0.0f, 1.0f);
        rgb[(static_cast<size_t>(y) * w + x) * 3 + c] = static_cast<std::uint8_t>(std::lround(v * 255.0f));
      }
    }
  if (!stbi_write_png(png_path.c_str(), w, h, 3, rgb.data(), w * 3))
    throw IoError("cannot write preview image " + png_path);
}

}  // namespace crownlink::toothgen
