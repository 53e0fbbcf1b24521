#pragma once
/// @file mesh_repair.h
/// The cleaning steps read_mesh applies after parsing, as separate functions. Each edits the mesh in
/// place and returns what it changed (counts), so callers can tell the user. All lengths in mm.
/// read_mesh's order: weld (STL) → drop degenerate faces → repair non-manifold → keep largest component
/// → orient consistently → drop unused vertices.
#include <crownlink/mesh/tri_mesh.h>

#include <vector>

namespace crownlink {

/// Result of weld_vertices.
struct WeldResult {
  int vertices_before = 0;
  int vertices_after = 0;
  [[nodiscard]] int merged() const { return vertices_before - vertices_after; }
};

/// Merges vertices closer than `tolerance` (mm; 0 = identical coordinates, +0 and -0 equal) into one,
/// keeping the first of each cluster, and re-indexes the faces. Unused vertices are kept.
/// A cluster is formed greedily: a vertex joins the first earlier kept vertex within `tolerance`.
/// @throws InputError when tolerance is negative or not finite.
WeldResult weld_vertices(TriMesh& mesh, double tolerance = 0.0);

/// Options of drop_degenerate_faces.
struct DegenerateOptions {
  /// A face is zero-area when its area <= relative_area_epsilon · (bbox diagonal)².
  double relative_area_epsilon = 1e-14;
};

/// Result of drop_degenerate_faces.
struct DegenerateResult {
  int repeated_index_faces = 0;  ///< faces using one vertex twice (e.g. collapsed by welding)
  int zero_area_faces = 0;       ///< faces with three distinct but collinear/coincident corners
  [[nodiscard]] int dropped() const { return repeated_index_faces + zero_area_faces; }
};

/// Drops faces with a repeated vertex index and faces of (numerically) zero area.
DegenerateResult drop_degenerate_faces(TriMesh& mesh, const DegenerateOptions& options = {});

/// Counts of non-manifold elements of a mesh (see count_non_manifold).
struct NonManifoldCounts {
  int duplicate_faces = 0;        ///< faces on the same three vertices as an earlier face (any order)
  int non_manifold_edges = 0;     ///< undirected edges used by more than two faces
  int non_manifold_vertices = 0;  ///< vertices whose faces form more than one fan (edge-connected group)
  [[nodiscard]] bool manifold() const {
    return duplicate_faces == 0 && non_manifold_edges == 0 && non_manifold_vertices == 0;
  }
};

/// Counts non-manifold elements without changing the mesh. A vertex counts only when its edges are
/// manifold (the fans around it are then well defined); faces with a repeated index are ignored.
NonManifoldCounts count_non_manifold(const TriMesh& mesh);

/// Result of repair_non_manifold.
struct NonManifoldRepair {
  NonManifoldCounts before;  ///< what was found
  int duplicate_faces_dropped = 0;
  int edge_faces_dropped = 0;  ///< extra faces dropped on edges used by more than two faces
  int vertices_split = 0;      ///< non-manifold vertices split (one copy per extra fan)
  int vertices_added = 0;      ///< new vertices created by the splits
  [[nodiscard]] int faces_dropped() const { return duplicate_faces_dropped + edge_faces_dropped; }
};

/// Makes the mesh manifold: drops duplicate faces; on each edge used by more than two faces keeps the
/// first face and the first later face that runs the edge the opposite way (else the second face) and
/// drops the others; then splits every vertex whose faces form several fans into one vertex per fan.
NonManifoldRepair repair_non_manifold(TriMesh& mesh);

/// Result of orient_consistently.
struct OrientResult {
  int faces_flipped = 0;              ///< faces flipped to agree with their neighbours (not counting
                                      ///< whole components turned outward)
  int components = 0;                 ///< edge-connected components visited
  int non_orientable_components = 0;  ///< components where no consistent orientation exists (left as is)
  int closed_components_flipped = 0;  ///< closed components turned outward (negative volume)
  int open_components_flipped = 0;    ///< open components turned outward (negative capped volume)
};

/// Options of orient_consistently.
struct OrientOptions {
  bool outward_closed = true;  ///< flip closed components whose signed volume is negative
  /// Flip an open component when its volume closed by a fan over each boundary loop is negative and
  /// larger in magnitude than `open_volume_fraction` of its bounding-box volume (a crown shell is a dome:
  /// its capped volume is large; a flat patch's is ~0 and is left alone).
  bool outward_open = true;
  double open_volume_fraction = 0.05;
};

/// Flips faces so that every manifold edge is run in opposite directions by its two faces (BFS per
/// edge-connected component; in each component the orientation held by most faces wins), then turns
/// closed (and clearly dome-like open) components outward. Requires a manifold mesh for a full result;
/// on non-manifold edges the BFS does not cross.
OrientResult orient_consistently(TriMesh& mesh, const OrientOptions& options = {});

/// Result of keep_largest_component.
struct ComponentResult {
  std::vector<int> component_faces;  ///< face counts of all components, largest first
  int faces_dropped = 0;
  [[nodiscard]] int components() const { return static_cast<int>(component_faces.size()); }
};

/// Face counts of the vertex-connected components, largest first (no change to the mesh).
std::vector<int> component_face_counts(const TriMesh& mesh);

/// Keeps only the vertex-connected component with the most faces (ties: the one with the lowest face
/// index). Unused vertices are kept (see drop_unused_vertices).
ComponentResult keep_largest_component(TriMesh& mesh);

/// Removes vertices no face uses and re-indexes the faces. Returns the number removed.
int drop_unused_vertices(TriMesh& mesh);

}  // namespace crownlink
