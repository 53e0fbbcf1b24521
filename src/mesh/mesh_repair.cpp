#include <crownlink/core/exceptions.h>
#include <crownlink/mesh/mesh_repair.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <numeric>
#include <span>
#include <string>
#include <unordered_map>
#include <unordered_set>
#include <utility>

namespace crownlink {
namespace {

std::uint64_t edge_key(int a, int b) {
  return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(std::min(a, b))) << 32) |
         static_cast<std::uint32_t>(std::max(a, b));
}

bool has_repeated_index(const Triangle& f) {
  return f[0] == f[1] || f[1] == f[2] || f[0] == f[2];
}

/// Union-find with path halving.
struct DisjointSets {
  std::vector<int> parent;
  explicit DisjointSets(int n) : parent(static_cast<size_t>(n)) { std::iota(parent.begin(), parent.end(), 0); }
  int find(int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  }
  void unite(int a, int b) {
    a = find(a);
    b = find(b);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  }
};

/// Vertex -> incident faces in CSR arrays.
struct VertexFaces {
  std::vector<int> offsets, faces;
  VertexFaces(const TriMesh& mesh, const std::vector<char>* alive = nullptr) {
    const int nv = mesh.num_vertices();
    offsets.assign(static_cast<size_t>(nv) + 1, 0);
    for (int fi = 0; fi < mesh.num_faces(); ++fi) {
      if (alive && !(*alive)[fi]) continue;
      for (int c : mesh.faces[fi]) ++offsets[c + 1];
    }
    for (int v = 0; v < nv; ++v) offsets[v + 1] += offsets[v];
    faces.resize(offsets[nv]);
    std::vector<int> fill(offsets.begin(), offsets.end() - 1);
    for (int fi = 0; fi < mesh.num_faces(); ++fi) {
      if (alive && !(*alive)[fi]) continue;
      for (int c : mesh.faces[fi]) faces[fill[c]++] = fi;
    }
  }
};

/// Number of undirected uses of every edge of the (alive) faces.
std::unordered_map<std::uint64_t, int> edge_use_counts(const TriMesh& mesh, const std::vector<char>& alive) {
  std::unordered_map<std::uint64_t, int> uses;
  uses.reserve(static_cast<size_t>(mesh.num_faces()) * 2);
  for (int fi = 0; fi < mesh.num_faces(); ++fi) {
    if (!alive[fi]) continue;
    const Triangle& f = mesh.faces[fi];
    for (int k = 0; k < 3; ++k) ++uses[edge_key(f[k], f[(k + 1) % 3])];
  }
  return uses;
}

/// The fans of vertex v: groups of its (alive) faces connected through edges at v used by exactly two
/// faces. Returns a fan id per entry of `star` (ids 0..n-1, the fan of star[0] first) and the fan count.
int vertex_fans(const TriMesh& mesh, int v, std::span<const int> star, std::vector<int>& fan_of) {
  const int n = static_cast<int>(star.size());
  fan_of.assign(static_cast<size_t>(n), 0);
  if (n <= 1) return n;
  // (other vertex of an edge at v, local face): consecutive equal "other" => the faces share that edge.
  std::vector<std::pair<int, int>> spokes;
  spokes.reserve(2 * static_cast<size_t>(n));
  for (int i = 0; i < n; ++i)
    for (int c : mesh.faces[star[i]])
      if (c != v) spokes.emplace_back(c, i);
  std::sort(spokes.begin(), spokes.end());
  DisjointSets sets(n);
  for (size_t i = 0; i < spokes.size();) {
    size_t j = i;
    while (j < spokes.size() && spokes[j].first == spokes[i].first) ++j;
    if (j - i == 2) sets.unite(spokes[i].second, spokes[i + 1].second);
    i = j;
  }
  std::vector<int> id(static_cast<size_t>(n), -1);
  int fans = 0;
  for (int i = 0; i < n; ++i) {
    const int r = sets.find(i);
    if (id[r] < 0) id[r] = fans++;
    fan_of[i] = id[r];
  }
  return fans;
}

/// Marks faces on the same vertex set as an earlier alive face; returns how many.
int mark_duplicate_faces(const TriMesh& mesh, std::vector<char>& alive) {
  struct Hash {
    size_t operator()(const std::array<int, 3>& t) const {
      std::uint64_t h = 1469598103934665603ull;
      for (int x : t) h = (h ^ static_cast<std::uint32_t>(x)) * 1099511628211ull;
      return static_cast<size_t>(h);
    }
  };
  std::unordered_set<std::array<int, 3>, Hash> seen;
  seen.reserve(static_cast<size_t>(mesh.num_faces()));
  int duplicates = 0;
  for (int fi = 0; fi < mesh.num_faces(); ++fi) {
    if (!alive[fi]) continue;
    std::array<int, 3> t = mesh.faces[fi];
    std::sort(t.begin(), t.end());
    if (!seen.insert(t).second) {
      alive[fi] = 0;
      ++duplicates;
    }
  }
  return duplicates;
}

void compact_faces(TriMesh& mesh, const std::vector<char>& alive) {
  size_t out = 0;
  for (size_t fi = 0; fi < mesh.faces.size(); ++fi)
    if (alive[fi]) mesh.faces[out++] = mesh.faces[fi];
  mesh.faces.resize(out);
}

/// Does face f run the directed edge a->b?
bool runs(const Triangle& f, int a, int b) {
  for (int k = 0; k < 3; ++k)
    if (f[k] == a && f[(k + 1) % 3] == b) return true;
  return false;
}

}  // namespace

WeldResult weld_vertices(TriMesh& mesh, double tolerance) {
  if (!(tolerance >= 0.0) || !std::isfinite(tolerance))
    throw InputError("weld tolerance must be a finite number of mm >= 0, not " + std::to_string(tolerance));
  WeldResult result;
  const int nv = mesh.num_vertices();
  result.vertices_before = nv;
  std::vector<int> remap(static_cast<size_t>(nv));
  std::vector<Vec3> kept;
  kept.reserve(static_cast<size_t>(nv));

  if (tolerance <= 0.0) {
    struct Hash {
      size_t operator()(const std::array<std::uint64_t, 3>& k) const {
        std::uint64_t h = 1469598103934665603ull;
        for (auto x : k) h = (h ^ x) * 1099511628211ull ^ (h >> 29);
        return static_cast<size_t>(h);
      }
    };
    std::unordered_map<std::array<std::uint64_t, 3>, int, Hash> index;
    index.reserve(static_cast<size_t>(nv));
    for (int v = 0; v < nv; ++v) {
      std::array<std::uint64_t, 3> key{};
      for (int a = 0; a < 3; ++a) {
        const double x = mesh.vertices[v][a] + 0.0;  // -0 + 0 = +0: both zeros weld
        std::memcpy(&key[a], &x, sizeof x);
      }
      const auto [it, inserted] = index.try_emplace(key, static_cast<int>(kept.size()));
      if (inserted) kept.push_back(mesh.vertices[v]);
      remap[v] = it->second;
    }
  } else {
    // Uniform grid of cell size `tolerance`: a vertex within tolerance lies in one of the 27 cells around.
    using Cell = std::array<std::int64_t, 3>;
    struct Hash {
      size_t operator()(const Cell& c) const {
        // Unsigned arithmetic: cells reach +-4e18 (a tiny tolerance), where signed products would overflow.
        return static_cast<size_t>(static_cast<std::uint64_t>(c[0]) * 73856093ull ^
                                   static_cast<std::uint64_t>(c[1]) * 19349663ull ^
                                   static_cast<std::uint64_t>(c[2]) * 83492791ull);
      }
    };
    auto cell_of = [&](const Vec3& p) {
      Cell c{};
      for (int a = 0; a < 3; ++a) {
        const double q = std::floor(p[a] / tolerance);
        c[a] = static_cast<std::int64_t>(std::clamp(q, -4.0e18, 4.0e18));
      }
      return c;
    };
    std::unordered_map<Cell, std::vector<int>, Hash> grid;
    grid.reserve(static_cast<size_t>(nv));
    const double tol2 = tolerance * tolerance;
    for (int v = 0; v < nv; ++v) {
      const Vec3& p = mesh.vertices[v];
      const Cell c = cell_of(p);
      int found = -1;
      for (int dx = -1; dx <= 1 && found < 0; ++dx)
        for (int dy = -1; dy <= 1 && found < 0; ++dy)
          for (int dz = -1; dz <= 1 && found < 0; ++dz) {
            const auto it = grid.find({c[0] + dx, c[1] + dy, c[2] + dz});
            if (it == grid.end()) continue;
            for (int k : it->second)
              if ((kept[k] - p).squaredNorm() <= tol2) {
                found = k;
                break;
              }
          }
      if (found < 0) {
        found = static_cast<int>(kept.size());
        kept.push_back(p);
        grid[c].push_back(found);
      }
      remap[v] = found;
    }
  }
  for (Triangle& f : mesh.faces)
    for (int& c : f) c = remap[c];
  mesh.vertices = std::move(kept);
  result.vertices_after = mesh.num_vertices();
  return result;
}

DegenerateResult drop_degenerate_faces(TriMesh& mesh, const DegenerateOptions& options) {
  DegenerateResult result;
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity());
  Vec3 hi = -lo;
  for (const Triangle& f : mesh.faces)
    for (int c : f) {
      lo = lo.cwiseMin(mesh.vertices[c]);
      hi = hi.cwiseMax(mesh.vertices[c]);
    }
  const double diag2 = mesh.faces.empty() ? 0.0 : (hi - lo).squaredNorm();
  const double min_area = options.relative_area_epsilon * diag2;
  std::vector<char> alive(mesh.faces.size(), 1);
  for (size_t fi = 0; fi < mesh.faces.size(); ++fi) {
    const Triangle& f = mesh.faces[fi];
    if (has_repeated_index(f)) {
      alive[fi] = 0;
      ++result.repeated_index_faces;
      continue;
    }
    const Vec3& a = mesh.vertices[f[0]];
    const double area = 0.5 * (mesh.vertices[f[1]] - a).cross(mesh.vertices[f[2]] - a).norm();
    if (!(area > min_area)) {
      alive[fi] = 0;
      ++result.zero_area_faces;
    }
  }
  compact_faces(mesh, alive);
  return result;
}

NonManifoldCounts count_non_manifold(const TriMesh& mesh) {
  NonManifoldCounts counts;
  std::vector<char> alive(mesh.faces.size(), 1);
  for (size_t fi = 0; fi < mesh.faces.size(); ++fi)
    if (has_repeated_index(mesh.faces[fi])) alive[fi] = 0;
  counts.duplicate_faces = mark_duplicate_faces(mesh, alive);
  const auto uses = edge_use_counts(mesh, alive);
  std::vector<char> touches_bad_edge(mesh.vertices.size(), 0);
  for (const auto& [key, n] : uses) {
    if (n <= 2) continue;
    ++counts.non_manifold_edges;
    touches_bad_edge[key >> 32] = 1;
    touches_bad_edge[key & 0xffffffffu] = 1;
  }
  const VertexFaces vf(mesh, &alive);
  std::vector<int> fan_of;
  for (int v = 0; v < mesh.num_vertices(); ++v) {
    if (touches_bad_edge[v]) continue;
    const std::span<const int> star(vf.faces.data() + vf.offsets[v], vf.faces.data() + vf.offsets[v + 1]);
    if (vertex_fans(mesh, v, star, fan_of) > 1) ++counts.non_manifold_vertices;
  }
  return counts;
}

NonManifoldRepair repair_non_manifold(TriMesh& mesh) {
  NonManifoldRepair result;
  result.before = count_non_manifold(mesh);

  std::vector<char> alive(mesh.faces.size(), 1);
  for (size_t fi = 0; fi < mesh.faces.size(); ++fi)
    if (has_repeated_index(mesh.faces[fi])) alive[fi] = 0;  // left for drop_degenerate_faces to count
  result.duplicate_faces_dropped = mark_duplicate_faces(mesh, alive);

  // Edges used by more than two faces, processed in key order so the result does not depend on hashing.
  std::unordered_map<std::uint64_t, std::vector<int>> edge_faces;
  edge_faces.reserve(static_cast<size_t>(mesh.num_faces()) * 2);
  for (int fi = 0; fi < mesh.num_faces(); ++fi) {
    if (!alive[fi]) continue;
    const Triangle& f = mesh.faces[fi];
    for (int k = 0; k < 3; ++k) edge_faces[edge_key(f[k], f[(k + 1) % 3])].push_back(fi);
  }
  std::vector<std::uint64_t> bad_edges;
  for (const auto& [key, faces] : edge_faces)
    if (faces.size() > 2) bad_edges.push_back(key);
  std::sort(bad_edges.begin(), bad_edges.end());
  for (const std::uint64_t key : bad_edges) {
    std::vector<int> live;
    for (int fi : edge_faces[key])
      if (alive[fi]) live.push_back(fi);
    if (live.size() <= 2) continue;
    const int a = static_cast<int>(key >> 32), b = static_cast<int>(key & 0xffffffffu);
    const int first = live[0];
    const bool first_ab = runs(mesh.faces[first], a, b);
    // Prefer a partner running the edge the other way: the pair then bounds a consistently oriented sheet.
    int partner = live[1];
    for (size_t i = 1; i < live.size(); ++i)
      if (runs(mesh.faces[live[i]], a, b) != first_ab) {
        partner = live[i];
        break;
      }
    for (int fi : live)
      if (fi != first && fi != partner) {
        alive[fi] = 0;
        ++result.edge_faces_dropped;
      }
  }

  // Split vertices whose faces form several fans; splitting v never separates faces sharing an edge at v.
  const VertexFaces vf(mesh, &alive);
  std::vector<int> fan_of;
  const int nv = mesh.num_vertices();
  for (int v = 0; v < nv; ++v) {
    const std::span<const int> star(vf.faces.data() + vf.offsets[v], vf.faces.data() + vf.offsets[v + 1]);
    const int fans = vertex_fans(mesh, v, star, fan_of);
    if (fans <= 1) continue;
    ++result.vertices_split;
    std::vector<int> copy(static_cast<size_t>(fans), v);
    for (int k = 1; k < fans; ++k) {
      copy[k] = mesh.num_vertices();
      mesh.vertices.push_back(mesh.vertices[v]);
      ++result.vertices_added;
    }
    for (size_t i = 0; i < star.size(); ++i)
      for (int& c : mesh.faces[star[i]])
        if (c == v) c = copy[fan_of[i]];
  }
  // Keep faces with a repeated index: they are drop_degenerate_faces' to count.
  for (size_t fi = 0; fi < mesh.faces.size(); ++fi)
    if (has_repeated_index(mesh.faces[fi])) alive[fi] = 1;
  compact_faces(mesh, alive);
  return result;
}

OrientResult orient_consistently(TriMesh& mesh, const OrientOptions& options) {
  OrientResult result;
  const int nf = mesh.num_faces();
  // Face adjacency across manifold edges (exactly two faces); -1 on boundary or non-manifold edges.
  std::unordered_map<std::uint64_t, std::array<int, 3>> edges;  // (first face, second face, uses)
  edges.reserve(static_cast<size_t>(nf) * 2);
  for (int fi = 0; fi < nf; ++fi) {
    const Triangle& f = mesh.faces[fi];
    for (int k = 0; k < 3; ++k) {
      auto [it, inserted] = edges.try_emplace(edge_key(f[k], f[(k + 1) % 3]), std::array<int, 3>{fi, -1, 0});
      auto& e = it->second;
      if (!inserted && e[2] == 1) e[1] = fi;
      ++e[2];
    }
  }
  std::vector<std::array<int, 3>> adjacent(static_cast<size_t>(nf), {-1, -1, -1});
  std::vector<char> fully_manifold_edges(static_cast<size_t>(nf), 1);  // every edge has exactly two faces
  for (int fi = 0; fi < nf; ++fi) {
    const Triangle& f = mesh.faces[fi];
    for (int k = 0; k < 3; ++k) {
      const auto& e = edges.at(edge_key(f[k], f[(k + 1) % 3]));
      if (e[2] == 2)
        adjacent[fi][k] = e[0] == fi ? e[1] : e[0];
      else
        fully_manifold_edges[fi] = 0;
    }
  }

  std::vector<signed char> flip(static_cast<size_t>(nf), -1);
  std::vector<int> queue;
  queue.reserve(static_cast<size_t>(nf));
  for (int seed = 0; seed < nf; ++seed) {
    if (flip[seed] >= 0) continue;
    ++result.components;
    queue.clear();
    queue.push_back(seed);
    flip[seed] = 0;
    bool conflict = false;
    bool closed = true;
    for (size_t head = 0; head < queue.size(); ++head) {
      const int fi = queue[head];
      const Triangle& f = mesh.faces[fi];
      if (!fully_manifold_edges[fi]) closed = false;
      for (int k = 0; k < 3; ++k) {
        const int g = adjacent[fi][k];
        if (g < 0) continue;
        // Original directions: g agrees with f when it runs f's edge a->b the other way (b->a).
        const bool same = runs(mesh.faces[g], f[k], f[(k + 1) % 3]);
        const signed char want = static_cast<signed char>(flip[fi] ^ (same ? 1 : 0));
        if (flip[g] < 0) {
          flip[g] = want;
          queue.push_back(g);
        } else if (flip[g] != want) {
          conflict = true;
        }
      }
    }
    if (conflict) {
      // Möbius-like: no consistent orientation exists; leave the faces as they are.
      ++result.non_orientable_components;
      continue;
    }
    const size_t flips =
        static_cast<size_t>(std::count_if(queue.begin(), queue.end(), [&](int fi) { return flip[fi] == 1; }));
    const bool invert = 2 * flips > queue.size();  // the orientation most faces already have wins
    for (int fi : queue) {
      if ((flip[fi] == 1) != invert) {
        std::swap(mesh.faces[fi][1], mesh.faces[fi][2]);
        ++result.faces_flipped;
      }
    }

    // Outward: signed volume about the component's centroid (divergence theorem).
    Vec3 centre = Vec3::Zero();
    Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
    for (int fi : queue)
      for (int c : mesh.faces[fi]) {
        centre += mesh.vertices[c];
        lo = lo.cwiseMin(mesh.vertices[c]);
        hi = hi.cwiseMax(mesh.vertices[c]);
      }
    centre /= 3.0 * static_cast<double>(queue.size());
    double volume = 0.0;
    std::vector<std::pair<int, int>> boundary;  // directed boundary edges as run by their face
    for (int fi : queue) {
      const Triangle& f = mesh.faces[fi];
      const Vec3 a = mesh.vertices[f[0]] - centre, b = mesh.vertices[f[1]] - centre, c = mesh.vertices[f[2]] - centre;
      volume += a.dot(b.cross(c)) / 6.0;
      for (int k = 0; k < 3; ++k)
        if (adjacent[fi][k] < 0) boundary.emplace_back(f[k], f[(k + 1) % 3]);
    }
    bool turn = false;
    if (closed) {
      turn = options.outward_closed && volume < 0.0;
      if (turn) ++result.closed_components_flipped;
    } else if (options.outward_open && !boundary.empty()) {
      // Close every hole with a cone to the mean boundary point; the cone runs each boundary edge b->a.
      Vec3 apex = Vec3::Zero();
      for (const auto& [a, b] : boundary) apex += mesh.vertices[a];
      apex /= static_cast<double>(boundary.size());
      const Vec3 p = apex - centre;
      double capped = volume;
      for (const auto& [a, b] : boundary)
        capped += (mesh.vertices[b] - centre).dot((mesh.vertices[a] - centre).cross(p)) / 6.0;
      const Vec3 size = hi - lo;
      const double box_volume = size.x() * size.y() * size.z();
      turn = capped < -options.open_volume_fraction * box_volume && box_volume > 0.0;
      if (turn) ++result.open_components_flipped;
    }
    if (turn)
      for (int fi : queue) std::swap(mesh.faces[fi][1], mesh.faces[fi][2]);
  }
  return result;
}

std::vector<int> component_face_counts(const TriMesh& mesh) {
  DisjointSets sets(mesh.num_vertices());
  for (const Triangle& f : mesh.faces) {
    sets.unite(f[0], f[1]);
    sets.unite(f[1], f[2]);
  }
  std::unordered_map<int, int> count;
  for (const Triangle& f : mesh.faces) ++count[sets.find(f[0])];
  std::vector<int> counts;
  counts.reserve(count.size());
  for (const auto& [root, n] : count) counts.push_back(n);
  std::sort(counts.begin(), counts.end(), std::greater<>());
  return counts;
}

ComponentResult keep_largest_component(TriMesh& mesh) {
  ComponentResult result;
  if (mesh.faces.empty()) return result;
  DisjointSets sets(mesh.num_vertices());
  for (const Triangle& f : mesh.faces) {
    sets.unite(f[0], f[1]);
    sets.unite(f[1], f[2]);
  }
  std::unordered_map<int, std::pair<int, int>> count;  // root -> (faces, first face)
  for (int fi = 0; fi < mesh.num_faces(); ++fi) {
    auto [it, inserted] = count.try_emplace(sets.find(mesh.faces[fi][0]), std::pair<int, int>{0, fi});
    ++it->second.first;
  }
  int best_root = -1;
  std::pair<int, int> best{-1, 0};
  for (const auto& [root, c] : count) {
    result.component_faces.push_back(c.first);
    if (c.first > best.first || (c.first == best.first && c.second < best.second)) {
      best = c;
      best_root = root;
    }
  }
  std::sort(result.component_faces.begin(), result.component_faces.end(), std::greater<>());
  std::vector<char> alive(mesh.faces.size());
  for (size_t fi = 0; fi < mesh.faces.size(); ++fi) alive[fi] = sets.find(mesh.faces[fi][0]) == best_root;
  const size_t before = mesh.faces.size();
  compact_faces(mesh, alive);
  result.faces_dropped = static_cast<int>(before - mesh.faces.size());
  return result;
}

int drop_unused_vertices(TriMesh& mesh) {
  std::vector<int> remap(mesh.vertices.size(), -1);
  for (const Triangle& f : mesh.faces)
    for (int c : f) remap[c] = 0;
  int next = 0;
  for (size_t v = 0; v < remap.size(); ++v)
    if (remap[v] == 0) {
      mesh.vertices[next] = mesh.vertices[v];
      remap[v] = next++;
    }
  const int removed = mesh.num_vertices() - next;
  mesh.vertices.resize(static_cast<size_t>(next));
  for (Triangle& f : mesh.faces)
    for (int& c : f) c = remap[c];
  return removed;
}

}  // namespace crownlink
