#include <crownlink/mesh/mesh_topology.h>

#include <algorithm>
#include <cassert>
#include <cstdint>
#include <unordered_map>
#include <utility>

namespace crownlink {

MeshTopology::MeshTopology(const TriMesh& mesh) {
  const int nv = mesh.num_vertices();
  const int nf = mesh.num_faces();

  // Vertex -> faces (CSR).
  face_offsets_.assign(nv + 1, 0);
  for (const Triangle& f : mesh.faces)
    for (int c : f) ++face_offsets_[c + 1];
  for (int v = 0; v < nv; ++v) face_offsets_[v + 1] += face_offsets_[v];
  vertex_faces_.resize(face_offsets_[nv]);
  {
    std::vector<int> fill(face_offsets_.begin(), face_offsets_.end() - 1);
    for (int fi = 0; fi < nf; ++fi)
      for (int c : mesh.faces[fi]) vertex_faces_[fill[c]++] = fi;
  }

  // Directed edges: count how often each undirected edge is used and in which direction.
  // Key = (min, max); value = (uses, last directed edge seen).
  auto key = [](int a, int b) {
    return (static_cast<std::uint64_t>(std::min(a, b)) << 32) | static_cast<std::uint32_t>(std::max(a, b));
  };
  std::unordered_map<std::uint64_t, std::pair<int, std::pair<int, int>>> edges;
  edges.reserve(static_cast<size_t>(nf) * 2);
  for (const Triangle& f : mesh.faces) {
    for (int k = 0; k < 3; ++k) {
      const int a = f[k], b = f[(k + 1) % 3];
      auto& e = edges[key(a, b)];
      ++e.first;
      e.second = {a, b};
    }
  }
  num_edges_ = static_cast<int>(edges.size());

  // Neighbours (CSR) from the undirected edges.
  neighbor_offsets_.assign(nv + 1, 0);
  for (const auto& [k, e] : edges) {
    ++neighbor_offsets_[static_cast<int>(k >> 32) + 1];
    ++neighbor_offsets_[static_cast<int>(k & 0xffffffffu) + 1];
  }
  for (int v = 0; v < nv; ++v) neighbor_offsets_[v + 1] += neighbor_offsets_[v];
  neighbors_.resize(neighbor_offsets_[nv]);
  {
    std::vector<int> fill(neighbor_offsets_.begin(), neighbor_offsets_.end() - 1);
    for (const auto& [k, e] : edges) {
      const int a = static_cast<int>(k >> 32), b = static_cast<int>(k & 0xffffffffu);
      neighbors_[fill[a]++] = b;
      neighbors_[fill[b]++] = a;
    }
  }
  for (int v = 0; v < nv; ++v)
    std::sort(neighbors_.begin() + neighbor_offsets_[v], neighbors_.begin() + neighbor_offsets_[v + 1]);

  // Boundary edges (used once), oriented as in their face; trace loops.
  is_boundary_.assign(nv, 0);
  std::vector<int> next(nv, -1), out_count(nv, 0), in_count(nv, 0);
  for (const auto& [k, e] : edges) {
    if (e.first != 1) continue;
    const auto [a, b] = e.second;
    is_boundary_[a] = is_boundary_[b] = 1;
    next[a] = b;
    ++out_count[a];
    ++in_count[b];
  }
  std::vector<char> visited(nv, 0);
  for (int start = 0; start < nv; ++start) {
    if (next[start] < 0 || visited[start] || out_count[start] != 1 || in_count[start] != 1) continue;
    std::vector<int> loop;
    int v = start;
    bool closed = false;
    while (v >= 0 && !visited[v] && out_count[v] == 1 && in_count[v] == 1) {
      visited[v] = 1;
      loop.push_back(v);
      v = next[v];
      if (v == start) {
        closed = true;
        break;
      }
    }
    if (closed) loops_.push_back(std::move(loop));
  }
  std::stable_sort(loops_.begin(), loops_.end(), [](const auto& a, const auto& b) { return a.size() > b.size(); });
}

void MeshTopology::grow_by_rings(std::vector<char>& mask, int rings) const {
  assert(static_cast<int>(mask.size()) == num_vertices());
  std::vector<char> grown;
  for (int r = 0; r < rings; ++r) {
    grown = mask;
    for (int v = 0; v < num_vertices(); ++v)
      if (mask[v])
        for (int w : neighbors(v)) grown[w] = 1;
    mask.swap(grown);
  }
}

}  // namespace crownlink
