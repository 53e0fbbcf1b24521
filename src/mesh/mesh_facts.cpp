#include <crownlink/mesh/mesh_facts.h>
#include <crownlink/mesh/mesh_repair.h>
#include <crownlink/mesh/mesh_topology.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cassert>
#include <cstdint>
#include <limits>
#include <unordered_map>

namespace crownlink {

MeshFacts compute_facts(const TriMesh& mesh) {
  MeshFacts facts;
  facts.num_vertices = mesh.num_vertices();
  facts.num_faces = mesh.num_faces();
#ifndef NDEBUG
  for (const Triangle& f : mesh.faces)
    for (int c : f) assert(c >= 0 && c < mesh.num_vertices() && "face indexes a missing vertex");
#endif

  // Directed and undirected edge uses.
  std::unordered_map<std::uint64_t, int> directed, undirected;
  directed.reserve(mesh.faces.size() * 3);
  undirected.reserve(mesh.faces.size() * 2);
  std::vector<char> used(mesh.vertices.size(), 0);
  for (const Triangle& f : mesh.faces) {
    if (f[0] == f[1] || f[1] == f[2] || f[0] == f[2]) ++facts.degenerate_faces;
    for (int k = 0; k < 3; ++k) {
      const int a = f[k], b = f[(k + 1) % 3];
      used[a] = 1;
      if (a == b) continue;
      ++directed[(static_cast<std::uint64_t>(a) << 32) | static_cast<std::uint32_t>(b)];
      ++undirected[(static_cast<std::uint64_t>(std::min(a, b)) << 32) | static_cast<std::uint32_t>(std::max(a, b))];
    }
  }
  facts.unused_vertices = static_cast<int>(std::count(used.begin(), used.end(), 0));
  facts.num_edges = static_cast<int>(undirected.size());
  facts.euler_characteristic = facts.num_vertices - facts.num_edges + facts.num_faces;
  facts.orientation_consistent =
      std::all_of(directed.begin(), directed.end(), [](const auto& e) { return e.second == 1; });

  double sum = 0.0;
  double shortest = std::numeric_limits<double>::infinity(), longest = 0.0;
  for (const auto& [key, uses] : undirected) {
    if (uses == 1) ++facts.boundary_edges;
    const double len = (mesh.vertices[key >> 32] - mesh.vertices[key & 0xffffffffu]).norm();
    sum += len;
    shortest = std::min(shortest, len);
    longest = std::max(longest, len);
  }
  if (!undirected.empty()) {
    facts.mean_edge_length = sum / static_cast<double>(undirected.size());
    facts.shortest_edge_length = shortest;
    facts.longest_edge_length = longest;
  }

  const MeshTopology topology(mesh);
  for (const auto& loop : topology.boundary_loops()) {
    BoundaryLoopFacts l;
    l.vertex_count = static_cast<int>(loop.size());
    for (size_t i = 0; i < loop.size(); ++i)
      l.length += (mesh.vertices[loop[i]] - mesh.vertices[loop[(i + 1) % loop.size()]]).norm();
    facts.boundary_loops.push_back(l);
  }
  facts.components = static_cast<int>(component_face_counts(mesh).size());

  const NonManifoldCounts nm = count_non_manifold(mesh);
  facts.non_manifold_edges = nm.non_manifold_edges;
  facts.non_manifold_vertices = nm.non_manifold_vertices;
  facts.duplicate_faces = nm.duplicate_faces;
  facts.edge_manifold = nm.non_manifold_edges == 0;
  facts.vertex_manifold = nm.non_manifold_vertices == 0;
  facts.manifold = nm.manifold();
  facts.closed = !mesh.faces.empty() && facts.boundary_edges == 0;
  facts.watertight = facts.closed && facts.manifold && facts.orientation_consistent && facts.degenerate_faces == 0;

  if (!mesh.faces.empty()) {
    Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
    for (size_t v = 0; v < mesh.vertices.size(); ++v)
      if (used[v]) {
        lo = lo.cwiseMin(mesh.vertices[v]);
        hi = hi.cwiseMax(mesh.vertices[v]);
      }
    facts.bbox_min = lo;
    facts.bbox_max = hi;
    facts.bbox_size = hi - lo;
    facts.bbox_diagonal = facts.bbox_size.norm();
    // Volume by the divergence theorem, about the box centre to keep the sum well conditioned.
    const Vec3 centre = 0.5 * (lo + hi);
    double volume = 0.0;
    for (const Triangle& f : mesh.faces) {
      const Vec3 a = mesh.vertices[f[0]] - centre, b = mesh.vertices[f[1]] - centre, c = mesh.vertices[f[2]] - centre;
      facts.surface_area += 0.5 * (b - a).cross(c - a).norm();
      volume += a.dot(b.cross(c)) / 6.0;
    }
    if (facts.watertight) {
      facts.has_volume = true;
      facts.volume = volume;
    }
  }
  return facts;
}

json::Value facts_to_json(const MeshFacts& facts) {
  json::Value j = json::Value::object();
  j["vertices"] = facts.num_vertices;
  j["faces"] = facts.num_faces;
  j["edges"] = facts.num_edges;
  j["euler_characteristic"] = facts.euler_characteristic;
  j["unused_vertices"] = facts.unused_vertices;
  j["degenerate_faces"] = facts.degenerate_faces;
  json::Value loops = json::Value::array();
  for (const BoundaryLoopFacts& l : facts.boundary_loops) {
    json::Value loop = json::Value::object();
    loop["edges"] = l.vertex_count;
    loop["length_mm"] = l.length;
    loops.push_back(std::move(loop));
  }
  j["boundary_loops"] = std::move(loops);
  j["boundary_edges"] = facts.boundary_edges;
  j["components"] = facts.components;
  json::Value manifold = json::Value::object();
  manifold["edges"] = facts.edge_manifold;
  manifold["vertices"] = facts.vertex_manifold;
  manifold["non_manifold_edges"] = facts.non_manifold_edges;
  manifold["non_manifold_vertices"] = facts.non_manifold_vertices;
  manifold["duplicate_faces"] = facts.duplicate_faces;
  j["manifold"] = std::move(manifold);
  j["orientation_consistent"] = facts.orientation_consistent;
  j["closed"] = facts.closed;
  j["watertight"] = facts.watertight;
  json::Value bbox = json::Value::object();
  bbox["min"] = json::Value(facts.bbox_min);
  bbox["max"] = json::Value(facts.bbox_max);
  bbox["size"] = json::Value(facts.bbox_size);
  bbox["diagonal"] = facts.bbox_diagonal;
  j["bbox"] = std::move(bbox);
  j["surface_area_mm2"] = facts.surface_area;
  j["volume_mm3"] = facts.has_volume ? json::Value(facts.volume) : json::Value(nullptr);
  json::Value edges = json::Value::object();
  edges["mean"] = facts.mean_edge_length;
  edges["min"] = facts.shortest_edge_length;
  edges["max"] = facts.longest_edge_length;
  j["edge_length_mm"] = std::move(edges);
  return j;
}

}  // namespace crownlink
