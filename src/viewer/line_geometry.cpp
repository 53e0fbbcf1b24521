#include <crownlink/viewer/line_geometry.h>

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
