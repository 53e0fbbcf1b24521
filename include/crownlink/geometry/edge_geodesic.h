#pragma once
/// @file edge_geodesic.h
/// Geodesic balls by Dijkstra along mesh edges: every vertex whose edge-path distance from a set of
/// sources is at most a radius. Edge paths over-estimate the true geodesic distance (by a few percent on
/// regular triangulations, never under-estimate it), so a ball is slightly smaller than the true disc.
#include <crownlink/mesh/mesh_topology.h>
#include <crownlink/mesh/tri_mesh.h>

#include <utility>
#include <vector>

namespace crownlink {

/// A reusable Dijkstra workspace (one per thread): repeated queries on one mesh cost only what they
/// visit, not #V.
class EdgeGeodesic {
 public:
  /// `mesh` and `topology` must outlive this object.
  EdgeGeodesic(const TriMesh& mesh, const MeshTopology& topology);

  /// Vertices within `radius` mm of the sources, each with its distance, in order of distance.
  /// @param sources (vertex, initial distance) pairs, e.g. the corners of the triangle under a click
  ///        with their distances to the click point
  [[nodiscard]] std::vector<std::pair<int, double>> ball(const std::vector<std::pair<int, double>>& sources,
                                                         double radius);

 private:
  const TriMesh* mesh_;
  const MeshTopology* topology_;
  std::vector<double> dist_;  // #V, +inf between queries
};

}  // namespace crownlink
