#include <crownlink/viewer/line_geometry.h>

#include <cassert>
#include <utility>

namespace crownlink::viewer {

void append_segment(std::vector<LineVertex>& out, const glm::vec3& a, const glm::vec3& b, const glm::vec4& color) {
  out.push_back({a, color});
  out.push_back({b, color});
}

void append_axes(std::vector<LineVertex>& out, const FrameAxes& f, float length) {
  append_segment(out, f.origin, f.origin + length * f.x, {0.90f, 0.15f, 0.15f, 1.0f});
  append_segment(out, f.origin, f.origin + length * f.y, {0.15f, 0.75f, 0.20f, 1.0f});
  append_segment(out, f.origin, f.origin + length * f.z, {0.20f, 0.35f, 0.95f, 1.0f});
}

void append_box(std::vector<LineVertex>& out, const FrameAxes& f, const glm::vec3& lo, const glm::vec3& hi,
                const glm::vec4& color) {
  auto corner = [&](int i) {
    return f.to_world({(i & 1) ? hi.x : lo.x, (i & 2) ? hi.y : lo.y, (i & 4) ? hi.z : lo.z});
  };
  for (int i = 0; i < 8; ++i) {
    for (int bit : {1, 2, 4}) {
      if ((i & bit) == 0) append_segment(out, corner(i), corner(i | bit), color);
    }
  }
}

int append_plane_section(std::vector<LineVertex>& out, std::span<const glm::vec3> positions,
                         std::span<const std::uint32_t> indices, const glm::vec3& point, const glm::vec3& normal,
                         std::span<const glm::vec4> colors, const glm::vec4& color) {
  const std::size_t n = positions.size();
  const bool colored = colors.size() >= n;
  auto side = [&](std::uint32_t i) { return glm::dot(positions[i] - point, normal); };
  // The crossing on edge (i, j), from the lower index to the higher: the same bits from both triangles.
  auto crossing = [&](std::uint32_t i, std::uint32_t j) {
    if (j < i) std::swap(i, j);
    const float di = side(i), dj = side(j);
    const float s = di / (di - dj);
    const glm::vec4 c = colored ? glm::mix(colors[i], colors[j], s) : color;
    return LineVertex{glm::mix(positions[i], positions[j], s), c};
  };
  int segments = 0;
  for (std::size_t f = 0; f + 2 < indices.size(); f += 3) {
    const std::uint32_t v[3] = {indices[f], indices[f + 1], indices[f + 2]};
    if (v[0] >= n || v[1] >= n || v[2] >= n) continue;
    const bool up[3] = {side(v[0]) >= 0.0f, side(v[1]) >= 0.0f, side(v[2]) >= 0.0f};
    if (up[0] == up[1] && up[1] == up[2]) continue;
    int ends = 0;
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t a = v[k], b = v[(k + 1) % 3];
      if (up[k] != up[(k + 1) % 3]) {
        out.push_back(crossing(a, b));
        ++ends;
      }
    }
    assert(ends == 2);  // a plane crosses two edges of a triangle with corners on both sides
    ++segments;
  }
  return segments;
}

void append_lattice(std::vector<LineVertex>& out, std::span<const glm::vec3> p, int nx, int ny, int nz,
                    const glm::vec4& color) {
  if (nx < 0 || ny < 0 || nz < 0) return;
  const std::size_t row = static_cast<std::size_t>(nx) + 1, slab = row * (static_cast<std::size_t>(ny) + 1);
  const auto idx = [&](int i, int j, int k) {
    return static_cast<std::size_t>(i) + row * static_cast<std::size_t>(j) + slab * static_cast<std::size_t>(k);
  };
  const std::size_t need = idx(nx, ny, nz) + 1;
  if (p.size() < need) return;
  for (int k = 0; k <= nz; ++k) {
    for (int j = 0; j <= ny; ++j) {
      for (int i = 0; i <= nx; ++i) {
        if (i < nx) append_segment(out, p[idx(i, j, k)], p[idx(i + 1, j, k)], color);
        if (j < ny) append_segment(out, p[idx(i, j, k)], p[idx(i, j + 1, k)], color);
        if (k < nz) append_segment(out, p[idx(i, j, k)], p[idx(i, j, k + 1)], color);
      }
    }
  }
}

std::vector<glm::vec3> regular_lattice(const FrameAxes& f, const glm::vec3& lo, const glm::vec3& hi, int nx, int ny,
                                       int nz) {
  std::vector<glm::vec3> p;
  if (nx < 1 || ny < 1 || nz < 1) return p;
  p.reserve((static_cast<std::size_t>(nx) + 1) * (static_cast<std::size_t>(ny) + 1) *
            (static_cast<std::size_t>(nz) + 1));
  for (int k = 0; k <= nz; ++k) {
    for (int j = 0; j <= ny; ++j) {
      for (int i = 0; i <= nx; ++i) {
        const glm::vec3 s{static_cast<float>(i) / static_cast<float>(nx),
                          static_cast<float>(j) / static_cast<float>(ny),
                          static_cast<float>(k) / static_cast<float>(nz)};
        p.push_back(f.to_world(lo + s * (hi - lo)));
      }
    }
  }
  return p;
}

}  // namespace crownlink::viewer
