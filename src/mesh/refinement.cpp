// Flat refinement by longest-edge bisection (refinement.h).
#include <crownlink/core/exceptions.h>
#include <crownlink/mesh/refinement.h>

#include <algorithm>
#include <cassert>
#include <cstdint>
#include <queue>
#include <string>
#include <unordered_map>
#include <utility>

namespace crownlink {
namespace {

std::uint64_t edge_key(int a, int b) {
  return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(std::min(a, b))) << 32) |
         static_cast<std::uint32_t>(std::max(a, b));
}

// The vertex of `f` opposite the directed edge a -> b, or -1 when f does not hold a -> b.
int opposite(const Triangle& f, int a, int b) {
  for (int k = 0; k < 3; ++k)
    if (f[static_cast<size_t>(k)] == a && f[static_cast<size_t>((k + 1) % 3)] == b)
      return f[static_cast<size_t>((k + 2) % 3)];
  return -1;
}

// The (up to) two faces of an undirected edge.
struct EdgeFaces {
  int face[2] = {-1, -1};
  void replace(int from, int to) {
    for (int& f : face)
      if (f == from) {
        f = to;
        return;
      }
    assert(false && "edge does not know the face");
  }
};

}  // namespace

Refinement refine_longest_edges(const TriMesh& mesh, int target_vertices) {
  Refinement result;
  result.mesh = mesh;
  TriMesh& out = result.mesh;
  if (target_vertices <= out.num_vertices()) return result;
  const size_t extra = static_cast<size_t>(target_vertices - out.num_vertices());
  out.vertices.reserve(out.vertices.size() + extra);
  out.faces.reserve(out.faces.size() + 2 * extra);

  std::unordered_map<std::uint64_t, EdgeFaces> edges;
  edges.reserve(3 * (out.faces.size() + 2 * extra) / 2 + 16);
  for (int fi = 0; fi < out.num_faces(); ++fi) {
    const Triangle& f = out.faces[static_cast<size_t>(fi)];
    for (int k = 0; k < 3; ++k) {
      const int a = f[static_cast<size_t>(k)], b = f[static_cast<size_t>((k + 1) % 3)];
      EdgeFaces& e = edges[edge_key(a, b)];
      if (e.face[0] < 0) {
        e.face[0] = fi;
      } else if (e.face[1] < 0) {
        e.face[1] = fi;
      } else {
        throw InputError("refine_longest_edges: edge " + std::to_string(a) + "-" + std::to_string(b) +
                         " is in more than two faces (the mesh is not manifold)");
      }
    }
  }

  // Longest first; equal lengths by the lower key. Vertices never move and a split edge never comes
  // back, so a queued edge is current exactly when it is still in `edges`.
  struct Queued {
    double length2;
    std::uint64_t key;
    bool operator<(const Queued& o) const { return length2 < o.length2 || (length2 == o.length2 && key > o.key); }
  };
  std::priority_queue<Queued> queue;
  auto push = [&](int a, int b) {
    queue.push(
        {(out.vertices[static_cast<size_t>(a)] - out.vertices[static_cast<size_t>(b)]).squaredNorm(), edge_key(a, b)});
  };
  for (const auto& [key, faces] : edges) {
    (void)faces;
    push(static_cast<int>(key >> 32), static_cast<int>(key & 0xffffffffu));
  }

  while (out.num_vertices() < target_vertices && !queue.empty()) {
    const Queued top = queue.top();
    queue.pop();
    const auto it = edges.find(top.key);
    if (it == edges.end()) continue;
    const EdgeFaces faces = it->second;
    edges.erase(it);
    int a = static_cast<int>(top.key >> 32), b = static_cast<int>(top.key & 0xffffffffu);
    // Orient a -> b along faces.face[0].
    const int f1 = faces.face[0], f2 = faces.face[1];
    if (opposite(out.faces[static_cast<size_t>(f1)], a, b) < 0) std::swap(a, b);
    const int c = opposite(out.faces[static_cast<size_t>(f1)], a, b);
    const int d = f2 >= 0 ? opposite(out.faces[static_cast<size_t>(f2)], b, a) : -1;
    if (f2 >= 0 && d < 0)
      throw InputError("refine_longest_edges: the faces beside edge " + std::to_string(a) + "-" + std::to_string(b) +
                       " are oriented inconsistently");
    assert(c >= 0);

    const int m = out.num_vertices();
    result.parents.push_back({a, b});
    const Vec3 midpoint = 0.5 * (out.vertices[static_cast<size_t>(a)] + out.vertices[static_cast<size_t>(b)]);
    out.vertices.push_back(midpoint);  // a value: push_back may reallocate what the sum reads
    // Face f = (x, y, z) with m on its edge x -> y becomes (x, m, z), and a new face g = (m, y, z).
    auto split_face = [&](int f, int x, int y, int z) {
      const int g = out.num_faces();
      out.faces[static_cast<size_t>(f)] = {x, m, z};
      out.faces.push_back({m, y, z});
      edges[edge_key(y, z)].replace(f, g);
      EdgeFaces mz;
      mz.face[0] = f;
      mz.face[1] = g;
      edges[edge_key(m, z)] = mz;
      return g;
    };
    EdgeFaces am, mb;
    am.face[0] = f1;
    mb.face[0] = split_face(f1, a, b, c);
    if (f2 >= 0) {
      am.face[1] = split_face(f2, b, a, d);
      mb.face[1] = f2;
      push(m, d);
    }
    edges[edge_key(a, m)] = am;
    edges[edge_key(m, b)] = mb;
    push(a, m);
    push(m, b);
    push(m, c);
  }
  return result;
}

TriMesh apply_refinement(const TriMesh& companion, const Refinement& refinement) {
  const size_t input_vertices = refinement.mesh.vertices.size() - refinement.parents.size();
  if (companion.vertices.size() != input_vertices)
    throw InputError("apply_refinement: the mesh has " + std::to_string(companion.vertices.size()) +
                     " vertices, the refinement was made on " + std::to_string(input_vertices));
  TriMesh out;
  out.vertices = companion.vertices;
  out.vertices.reserve(refinement.mesh.vertices.size());
  for (const auto& [a, b] : refinement.parents) {
    const Vec3 midpoint = 0.5 * (out.vertices[static_cast<size_t>(a)] + out.vertices[static_cast<size_t>(b)]);
    out.vertices.push_back(midpoint);
  }
  out.faces = refinement.mesh.faces;
  return out;
}

}  // namespace crownlink
