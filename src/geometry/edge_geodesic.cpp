#include <crownlink/geometry/edge_geodesic.h>

#include <cassert>
#include <functional>
#include <limits>
#include <queue>

namespace crownlink {

EdgeGeodesic::EdgeGeodesic(const TriMesh& mesh, const MeshTopology& topology)
    : mesh_(&mesh),
      topology_(&topology),
      dist_(static_cast<size_t>(mesh.num_vertices()), std::numeric_limits<double>::infinity()) {
  assert(topology.num_vertices() == mesh.num_vertices());
}

std::vector<std::pair<int, double>> EdgeGeodesic::ball(const std::vector<std::pair<int, double>>& sources,
                                                       double radius) {
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> queue;
  std::vector<int> touched;
  for (const auto& [v, d] : sources) {
    assert(v >= 0 && v < mesh_->num_vertices());
    if (d <= radius && d < dist_[v]) {
      if (dist_[v] == std::numeric_limits<double>::infinity()) touched.push_back(v);
      dist_[v] = d;
      queue.push({d, v});
    }
  }
  std::vector<std::pair<int, double>> result;
  while (!queue.empty()) {
    const auto [d, v] = queue.top();
    queue.pop();
    if (d > dist_[v]) continue;  // stale entry
    result.emplace_back(v, d);
    for (int u : topology_->neighbors(v)) {
      const double du = d + (mesh_->vertices[u] - mesh_->vertices[v]).norm();
      if (du <= radius && du < dist_[u]) {
        if (dist_[u] == std::numeric_limits<double>::infinity()) touched.push_back(u);
        dist_[u] = du;
        queue.push({du, u});
      }
    }
  }
  for (int v : touched) dist_[v] = std::numeric_limits<double>::infinity();
  return result;
}

}  // namespace crownlink
