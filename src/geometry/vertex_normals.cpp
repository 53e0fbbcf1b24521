#include <crownlink/core/exceptions.h>
#include <crownlink/geometry/vertex_normals.h>

#include <Eigen/Geometry>

#include <cassert>
#include <cmath>
#include <string>

namespace crownlink {

namespace {

// The weighted unit face normal contributed by face f to its corner c (0..2); zero for a degenerate face.
inline Vec3 corner_contribution(std::span<const Vec3> p, const Triangle& f, int c, NormalWeighting w) {
  const Vec3& a = p[static_cast<size_t>(f[0])];
  const Vec3& b = p[static_cast<size_t>(f[1])];
  const Vec3& d = p[static_cast<size_t>(f[2])];
  Vec3 cr = (b - a).cross(d - a);             // 2·area·unit normal
  if (w == NormalWeighting::Area) return cr;  // area weight (factor 2 irrelevant after normalizing)
  const double len = cr.norm();
  if (!(len > 0.0)) return Vec3::Zero();
  const Vec3& o = p[static_cast<size_t>(f[c])];
  const Vec3 e1 = p[static_cast<size_t>(f[(c + 1) % 3])] - o;
  const Vec3 e2 = p[static_cast<size_t>(f[(c + 2) % 3])] - o;
  const double angle = std::atan2(e1.cross(e2).norm(), e1.dot(e2));  // interior angle at the corner
  return (angle / len) * cr;
}

inline Vec3 unit_or_zero(const Vec3& n) {
  const double len = n.norm();
  return len > 0.0 ? Vec3(n / len) : Vec3::Zero();
}

}  // namespace

std::vector<Vec3> vertex_normals(const TriMesh& mesh, NormalWeighting weighting) {
  return vertex_normals(std::span<const Vec3>(mesh.vertices), std::span<const Triangle>(mesh.faces), weighting);
}

std::vector<Vec3> vertex_normals(std::span<const Vec3> positions, std::span<const Triangle> faces,
                                 NormalWeighting weighting) {
  const int nv = static_cast<int>(positions.size());
  std::vector<Vec3> n(positions.size(), Vec3::Zero());
  for (size_t fi = 0; fi < faces.size(); ++fi) {
    const Triangle& f = faces[fi];
    for (int c : f)
      if (c < 0 || c >= nv)
        throw InputError("vertex normals: face " + std::to_string(fi) + " uses vertex " + std::to_string(c) +
                         ", the mesh has " + std::to_string(nv));
    if (weighting == NormalWeighting::Area) {
      const Vec3 cr = corner_contribution(positions, f, 0, weighting);
      for (int c : f) n[static_cast<size_t>(c)] += cr;
    } else {
      for (int c = 0; c < 3; ++c) n[static_cast<size_t>(f[c])] += corner_contribution(positions, f, c, weighting);
    }
  }
  for (Vec3& v : n) v = unit_or_zero(v);
  return n;
}

Vec3 vertex_normal(std::span<const Vec3> positions, std::span<const Triangle> faces, const MeshTopology& topology,
                   int v, NormalWeighting weighting) {
  assert(v >= 0 && v < topology.num_vertices());
  Vec3 n = Vec3::Zero();
  for (int fi : topology.vertex_faces(v)) {
    const Triangle& f = faces[static_cast<size_t>(fi)];
    const int c = f[0] == v ? 0 : (f[1] == v ? 1 : 2);
    n += corner_contribution(positions, f, c, weighting);
  }
  return unit_or_zero(n);
}

std::vector<Vec3> vertex_normals(std::span<const Vec3> positions, std::span<const Triangle> faces,
                                 const MeshTopology& topology, NormalWeighting weighting) {
  if (static_cast<int>(positions.size()) != topology.num_vertices())
    throw InputError("vertex normals: " + std::to_string(positions.size()) + " positions for a topology of " +
                     std::to_string(topology.num_vertices()) + " vertices");
  std::vector<Vec3> n(positions.size());
  for (int v = 0; v < topology.num_vertices(); ++v)
    n[static_cast<size_t>(v)] = vertex_normal(positions, faces, topology, v, weighting);
  return n;
}

}  // namespace crownlink
