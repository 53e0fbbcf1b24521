#pragma once
/// @file refinement.h
/// Flat refinements of a triangle mesh (new vertices on the old edges, so the surface stays the same
/// polyhedron): the scaling rows of the benchmarks measure the bundled molar at 50k-250k vertices.
#include <crownlink/mesh/tri_mesh.h>

#include <array>
#include <vector>

namespace crownlink {

/// A refined mesh and where its new vertices came from.
struct Refinement {
  TriMesh mesh;  ///< the refined mesh: the input's #V vertices first, then the new ones
  /// for new vertex k (index #V_input + k): the two vertices of the edge it is the midpoint of
  std::vector<std::array<int, 2>> parents;
};

/// Longest-edge bisection until the mesh has at least `target_vertices` vertices: the longest edge
/// of the whole mesh is split at its midpoint, each face beside it into two (the edge is the longest
/// of those faces as well, so no face gets a worse angle than the longest-edge bisection of Rivara
/// allows). Each split adds one vertex; vertex i of the input stays vertex i, new vertices follow in
/// the order they are made. Ties of length go to the lower vertex pair, so the result is deterministic.
/// Needs a manifold mesh (every edge in one or two faces, consistently oriented).
/// @throws InputError when an edge is in more than two faces or two faces beside an edge disagree.
Refinement refine_longest_edges(const TriMesh& mesh, int target_vertices);

/// The same refinement applied to another mesh with the input's connectivity (the abutment shares the
/// crown's, C' = C): each new vertex at the midpoint of its parents in `companion`, the refined faces.
/// @throws InputError when `companion` has not the refinement input's vertex count.
TriMesh apply_refinement(const TriMesh& companion, const Refinement& refinement);

}  // namespace crownlink
