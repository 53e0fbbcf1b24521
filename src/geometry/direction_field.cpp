// Smoothed vertex normal field. See direction_field.h.
#include <crownlink/core/exceptions.h>
#include <crownlink/geometry/direction_field.h>
#include <crownlink/geometry/vertex_normals.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <unordered_map>

namespace crownlink {
namespace {

double mean_edge_length(const std::vector<Vec3>& x, const MeshTopology& topology, double fallback) {
  double sum = 0;
  long edges = 0;
  for (int v = 0; v < static_cast<int>(x.size()); ++v)
    for (int w : topology.neighbors(v)) {
      sum += (x[static_cast<size_t>(v)] - x[static_cast<size_t>(w)]).norm();
      ++edges;
    }
  return edges > 0 ? sum / static_cast<double>(edges) : fallback;
}

// `passes` 1-ring averages (each vertex: itself plus its neighbours, renormalized) over a graph given as
// CSR (offsets, neighbours): a random walk of k steps spreads about sqrt(k) edges.
void diffuse(std::vector<Vec3>& field, const std::vector<int>& offsets, const std::vector<int>& neighbours,
             int passes) {
  const size_t n = field.size();
  std::vector<Vec3> next(n);
  for (int pass = 0; pass < passes; ++pass) {
    for (size_t v = 0; v < n; ++v) {
      Vec3 sum = field[v];
      for (int k = offsets[v]; k < offsets[v + 1]; ++k)
        sum += field[static_cast<size_t>(neighbours[static_cast<size_t>(k)])];
      next[v] = sum;
    }
    for (size_t v = 0; v < n; ++v) {
      const double len = next[v].norm();
      field[v] = len > 1e-300 ? Vec3(next[v] / len) : Vec3::Zero();
    }
  }
}

int find_root(std::vector<int>& parent, int v) {
  while (parent[static_cast<size_t>(v)] != v) {
    parent[static_cast<size_t>(v)] = parent[static_cast<size_t>(parent[static_cast<size_t>(v)])];
    v = parent[static_cast<size_t>(v)];
  }
  return v;
}

}  // namespace

std::vector<Vec3> smoothed_normal_field(const TriMesh& mesh, const MeshTopology& topology,
                                        const DirectionFieldOptions& options) {
  if (mesh.vertices.empty() || mesh.faces.empty()) throw InputError("direction field: the mesh is empty");
  if (!(options.length > 0)) throw InputError("direction field: the smoothing length must be positive");
  const int nv = static_cast<int>(mesh.vertices.size());
  const double mean_edge = mean_edge_length(mesh.vertices, topology, options.length);
  const int max_passes = std::max(options.max_passes, 1);
  const double ratio = options.length / std::max(mean_edge, 1e-12);
  const double wanted = std::ceil(ratio * ratio);

  std::vector<int> offsets(static_cast<size_t>(nv) + 1, 0), neighbours;
  for (int v = 0; v < nv; ++v)
    offsets[static_cast<size_t>(v) + 1] =
        offsets[static_cast<size_t>(v)] + static_cast<int>(topology.neighbors(v).size());
  neighbours.reserve(static_cast<size_t>(offsets.back()));
  for (int v = 0; v < nv; ++v)
    for (int w : topology.neighbors(v)) neighbours.push_back(w);

  std::vector<Vec3> field = vertex_normals(mesh);
  if (wanted <= max_passes) {
    diffuse(field, offsets, neighbours, std::max(1, static_cast<int>(wanted)));
  } else {
    // A fine mesh: the passes grow as (length / edge)^2, so the cost as #V^2. Diffuse on clusters
    // instead: the vertices of each cell of a grid (cell = length / sqrt(max_passes / 2)) that are joined by
    // mesh edges inside the cell (so the two sides of a wall thinner than a cell stay apart), the
    // clusters adjacent where a mesh edge joins them. Then a few fine passes smooth the cluster steps.
    const double cell = options.length / std::sqrt(0.5 * max_passes);
    auto cell_key = [&](const Vec3& p) {
      const auto q = [&](double c) { return static_cast<std::int64_t>(std::floor(c / cell)) & 0x1fffff; };
      return (q(p.x()) << 42) | (q(p.y()) << 21) | q(p.z());
    };
    std::vector<std::int64_t> key(static_cast<size_t>(nv));
    for (int v = 0; v < nv; ++v) key[static_cast<size_t>(v)] = cell_key(mesh.vertices[static_cast<size_t>(v)]);
    std::vector<int> parent(static_cast<size_t>(nv));
    std::iota(parent.begin(), parent.end(), 0);
    for (int v = 0; v < nv; ++v)
      for (int w : topology.neighbors(v))
        if (key[static_cast<size_t>(v)] == key[static_cast<size_t>(w)]) {
          const int a = find_root(parent, v), b = find_root(parent, w);
          if (a != b) parent[static_cast<size_t>(std::max(a, b))] = std::min(a, b);
        }
    std::vector<int> cluster(static_cast<size_t>(nv), -1), root_cluster(static_cast<size_t>(nv), -1);
    int nc = 0;
    for (int v = 0; v < nv; ++v) {
      const int r = find_root(parent, v);
      if (root_cluster[static_cast<size_t>(r)] < 0) root_cluster[static_cast<size_t>(r)] = nc++;
      cluster[static_cast<size_t>(v)] = root_cluster[static_cast<size_t>(r)];
    }
    // Cluster values (sums of their vertices' normals), centroids and adjacency (CSR, sorted, unique).
    std::vector<Vec3> coarse(static_cast<size_t>(nc), Vec3::Zero()), centroid(static_cast<size_t>(nc), Vec3::Zero());
    std::vector<int> members(static_cast<size_t>(nc), 0);
    for (int v = 0; v < nv; ++v) {
      const size_t c = static_cast<size_t>(cluster[static_cast<size_t>(v)]);
      coarse[c] += field[static_cast<size_t>(v)];
      centroid[c] += mesh.vertices[static_cast<size_t>(v)];
      ++members[c];
    }
    for (int c = 0; c < nc; ++c) {
      centroid[static_cast<size_t>(c)] /= members[static_cast<size_t>(c)];
      const double len = coarse[static_cast<size_t>(c)].norm();
      coarse[static_cast<size_t>(c)] = len > 1e-300 ? Vec3(coarse[static_cast<size_t>(c)] / len) : Vec3::Zero();
    }
    std::vector<std::vector<int>> adjacent(static_cast<size_t>(nc));
    for (int v = 0; v < nv; ++v)
      for (int w : topology.neighbors(v)) {
        const int a = cluster[static_cast<size_t>(v)], b = cluster[static_cast<size_t>(w)];
        if (a != b) adjacent[static_cast<size_t>(a)].push_back(b);
      }
    std::vector<int> coarse_offsets(static_cast<size_t>(nc) + 1, 0), coarse_neighbours;
    double spacing_sum = 0;
    long spacing_count = 0;
    for (int c = 0; c < nc; ++c) {
      auto& list = adjacent[static_cast<size_t>(c)];
      std::sort(list.begin(), list.end());
      list.erase(std::unique(list.begin(), list.end()), list.end());
      for (int d : list) {
        coarse_neighbours.push_back(d);
        spacing_sum += (centroid[static_cast<size_t>(c)] - centroid[static_cast<size_t>(d)]).norm();
        ++spacing_count;
      }
      coarse_offsets[static_cast<size_t>(c) + 1] = static_cast<int>(coarse_neighbours.size());
    }
    const double spacing = spacing_count > 0 ? spacing_sum / static_cast<double>(spacing_count) : cell;
    const double coarse_ratio = options.length / std::max(spacing, 1e-12);
    diffuse(coarse, coarse_offsets, coarse_neighbours,
            std::clamp(static_cast<int>(std::ceil(coarse_ratio * coarse_ratio)), 1, max_passes));
    for (int v = 0; v < nv; ++v)
      field[static_cast<size_t>(v)] = coarse[static_cast<size_t>(cluster[static_cast<size_t>(v)])];
    const double fine_ratio = spacing / std::max(mean_edge, 1e-12);
    diffuse(field, offsets, neighbours,
            std::clamp(static_cast<int>(std::ceil(fine_ratio * fine_ratio)), 1, max_passes));
  }
  for (Vec3& d : field)
    if (d.squaredNorm() == 0.0) d = Vec3::UnitZ();  // an isolated vertex with no normal: any unit vector
  return field;
}

}  // namespace crownlink
