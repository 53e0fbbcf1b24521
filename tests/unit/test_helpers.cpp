#include "test_helpers.h"

#include <cmath>
#include <filesystem>
#include <map>
#include <random>

namespace crownlink::test {

TriMesh icosphere(double r, int subdivisions, const Vec3& c) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  TriMesh m;
  m.vertices = {{-1, t, 0},  {1, t, 0},  {-1, -t, 0}, {1, -t, 0}, {0, -1, t},  {0, 1, t},
                {0, -1, -t}, {0, 1, -t}, {t, 0, -1},  {t, 0, 1},  {-t, 0, -1}, {-t, 0, 1}};
  m.faces = {{0, 11, 5},  {0, 5, 1},  {0, 1, 7},  {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
             {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
             {3, 8, 9},   {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  for (auto& v : m.vertices) v.normalize();
  for (int s = 0; s < subdivisions; ++s) {
    std::map<std::pair<int, int>, int> mid;
    auto midpoint = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      m.vertices.push_back((m.vertices[a] + m.vertices[b]).normalized());
      const int idx = m.num_vertices() - 1;
      mid[key] = idx;
      return idx;
    };
    std::vector<Triangle> faces;
    faces.reserve(m.faces.size() * 4);
    for (const auto& f : m.faces) {
      const int a = midpoint(f[0], f[1]), b = midpoint(f[1], f[2]), cc = midpoint(f[2], f[0]);
      faces.push_back({f[0], a, cc});
      faces.push_back({f[1], b, a});
      faces.push_back({f[2], cc, b});
      faces.push_back({a, b, cc});
    }
    m.faces = std::move(faces);
  }
  for (auto& v : m.vertices) v = c + r * v;
  return m;
}

TriMesh hemisphere(double r, int rings, int segments) {
  TriMesh m;
  m.vertices.emplace_back(0, 0, r);  // pole
  for (int i = 1; i <= rings; ++i) {
    const double theta = (M_PI / 2.0) * i / rings;  // from the pole
    for (int j = 0; j < segments; ++j) {
      const double phi = 2.0 * M_PI * j / segments;
      m.vertices.emplace_back(r * std::sin(theta) * std::cos(phi), r * std::sin(theta) * std::sin(phi),
                              r * std::cos(theta));
    }
  }
  auto ring = [&](int i, int j) { return 1 + (i - 1) * segments + (j % segments); };
  for (int j = 0; j < segments; ++j) m.faces.push_back({0, ring(1, j), ring(1, j + 1)});
  for (int i = 1; i < rings; ++i)
    for (int j = 0; j < segments; ++j) {
      m.faces.push_back({ring(i, j), ring(i + 1, j), ring(i + 1, j + 1)});
      m.faces.push_back({ring(i, j), ring(i + 1, j + 1), ring(i, j + 1)});
    }
  return m;
}

TriMesh jagged_rim_hemisphere(double r, int rings, int segments, double amplitude) {
  TriMesh m = hemisphere(r, rings, segments);
  for (int j = 0; j < segments; ++j)
    m.vertices[1 + (rings - 1) * segments + j].z() = j % 2 == 0 ? amplitude : -amplitude;
  return m;
}

TriMesh box(const Vec3& mn, const Vec3& mx, int n) {
  TriMesh m;
  std::map<std::tuple<long, long, long>, int> index;
  auto vertex = [&](const Vec3& p) {
    const auto key = std::make_tuple(std::lround(p.x() * 1e6), std::lround(p.y() * 1e6), std::lround(p.z() * 1e6));
    auto it = index.find(key);
    if (it != index.end()) return it->second;
    m.vertices.push_back(p);
    return index[key] = m.num_vertices() - 1;
  };
  // Each face: origin corner o, in-plane axes u, v with u x v pointing outward.
  const Vec3 e = mx - mn;
  struct Side {
    Vec3 o, u, v;
  };
  const Side sides[6] = {
      {mn, {0, e.y(), 0}, {e.x(), 0, 0}},                        // z = min, normal -z
      {{mn.x(), mn.y(), mx.z()}, {e.x(), 0, 0}, {0, e.y(), 0}},  // z = max, +z
      {mn, {e.x(), 0, 0}, {0, 0, e.z()}},                        // y = min, -y
      {{mn.x(), mx.y(), mn.z()}, {0, 0, e.z()}, {e.x(), 0, 0}},  // y = max, +y
      {mn, {0, 0, e.z()}, {0, e.y(), 0}},                        // x = min, -x
      {{mx.x(), mn.y(), mn.z()}, {0, e.y(), 0}, {0, 0, e.z()}},  // x = max, +x
  };
  for (const Side& s : sides)
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) {
        auto p = [&](int a, int b) { return vertex(s.o + s.u * (double(a) / n) + s.v * (double(b) / n)); };
        const int v00 = p(i, j), v10 = p(i + 1, j), v11 = p(i + 1, j + 1), v01 = p(i, j + 1);
        m.faces.push_back({v00, v10, v11});
        m.faces.push_back({v00, v11, v01});
      }
  return m;
}

TriMesh grid(double size, int n) {
  TriMesh m;
  for (int i = 0; i <= n; ++i)
    for (int j = 0; j <= n; ++j) m.vertices.emplace_back(size * j / n, size * i / n, 0.0);
  auto id = [n](int i, int j) { return i * (n + 1) + j; };
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      m.faces.push_back({id(i, j), id(i, j + 1), id(i + 1, j + 1)});
      m.faces.push_back({id(i, j), id(i + 1, j + 1), id(i + 1, j)});
    }
  return m;
}

TriMesh concatenate(const TriMesh& a, const TriMesh& b) {
  TriMesh m = a;
  const int off = a.num_vertices();
  m.vertices.insert(m.vertices.end(), b.vertices.begin(), b.vertices.end());
  for (auto f : b.faces) m.faces.push_back({f[0] + off, f[1] + off, f[2] + off});
  return m;
}

std::string asset_dir() {
  return CROWNLINK_ASSET_DIR;
}

std::string shared_teeth_dir() {
  const std::filesystem::path p = std::filesystem::path(CROWNLINK_SHARED_DIR) / "teeth";
  std::error_code ec;
  return std::filesystem::is_directory(p, ec) ? p.lexically_normal().string() : std::string();
}

std::string temp_dir() {
  static std::mt19937_64 rng(std::random_device{}());
  const auto p = std::filesystem::temp_directory_path() / ("crownlink-test-" + std::to_string(rng()));
  std::filesystem::create_directories(p);
  return p.string();
}

ConcentricShells concentric_shells(double crown_r, double abutment_r, double occlusal_above_z) {
  ConcentricShells s;
  s.crown = hemisphere(crown_r, 24, 96);
  s.abutment = s.crown;
  for (auto& v : s.abutment.vertices) v *= abutment_r / crown_r;
  s.topology = MeshTopology(s.crown);
  const int nv = s.crown.num_vertices();
  s.labels.region.assign(nv, Region::Axial);
  s.labels.in_margin_band.assign(nv, 0);
  s.fixed.assign(nv, 0);
  for (int i = 0; i < nv; ++i) {
    if (s.crown.vertices[i].z() < 1.0) s.labels.in_margin_band[i] = 1;
    if (s.crown.vertices[i].z() > occlusal_above_z) s.labels.region[i] = Region::Occlusal;
  }
  for (int v : s.topology.boundary_loops().front()) s.fixed[v] = 1;
  return s;
}

SelfIntersections poisoned_crossings() {
  SelfIntersections s;
  s.pairs = {{-1, -1}};
  s.faces = {-1};
  s.truncated = true;
  return s;
}

bool same_crossings(const SelfIntersections& a, const SelfIntersections& b) {
  return a.pairs == b.pairs && a.folded_edges == b.folded_edges && a.folded_pairs == b.folded_pairs &&
         a.faces == b.faces && a.truncated == b.truncated;
}

}  // namespace crownlink::test
