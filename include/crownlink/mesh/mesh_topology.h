#pragma once
/// @file mesh_topology.h
/// Vertex adjacency of a TriMesh in compressed (CSR) arrays: 1-ring neighbours, incident faces, the
/// boundary edges and boundary loops. Built once per connectivity; crown and abutment share one.
#include <crownlink/mesh/tri_mesh.h>

#include <span>
#include <vector>

namespace crownlink {

/// Adjacency of a triangle mesh. Valid for any mesh; boundary loops are traced only through vertices
/// with exactly one outgoing and one incoming boundary edge (always true on a manifold mesh).
class MeshTopology {
 public:
  MeshTopology() = default;
  explicit MeshTopology(const TriMesh& mesh);

  [[nodiscard]] int num_vertices() const { return static_cast<int>(neighbor_offsets_.size()) - 1; }

  /// The distinct 1-ring neighbours of vertex v (unordered).
  [[nodiscard]] std::span<const int> neighbors(int v) const {
    return {neighbors_.data() + neighbor_offsets_[v], neighbors_.data() + neighbor_offsets_[v + 1]};
  }
  /// The faces incident to vertex v.
  [[nodiscard]] std::span<const int> vertex_faces(int v) const {
    return {vertex_faces_.data() + face_offsets_[v], vertex_faces_.data() + face_offsets_[v + 1]};
  }
  /// True when v lies on a boundary edge (an edge used by exactly one face).
  [[nodiscard]] bool is_boundary_vertex(int v) const { return is_boundary_[v] != 0; }
  /// Boundary loops as ordered vertex lists (each loop listed once, not closed: last connects to first),
  /// longest first. On an open crown the longest is the cervical margin.
  [[nodiscard]] const std::vector<std::vector<int>>& boundary_loops() const { return loops_; }
  /// Number of undirected edges.
  [[nodiscard]] int num_edges() const { return num_edges_; }
  /// Adds to `mask` (#V, nonzero = in) every vertex within `rings` edges of a vertex in it.
  void grow_by_rings(std::vector<char>& mask, int rings) const;

 private:
  std::vector<int> neighbor_offsets_{0}, neighbors_;
  std::vector<int> face_offsets_{0}, vertex_faces_;
  std::vector<char> is_boundary_;
  std::vector<std::vector<int>> loops_;
  int num_edges_ = 0;
};

}  // namespace crownlink
