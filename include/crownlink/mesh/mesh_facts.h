#pragma once
/// @file mesh_facts.h
/// Facts about a triangle mesh for `crownlink-cli info` and for checks in tests: counts, boundary loops
/// (the cervical margin of an open crown), components, manifoldness, orientation, bounding box, area,
/// volume, edge lengths. All lengths in mm, areas in mm², volumes in mm³.
#include <crownlink/core/json.h>
#include <crownlink/mesh/tri_mesh.h>

#include <vector>

namespace crownlink {

/// One boundary loop: a closed chain of edges each used by one face.
struct BoundaryLoopFacts {
  int vertex_count = 0;  ///< = its number of edges
  double length = 0.0;   ///< mm, the sum of its edge lengths
};

/// Facts about a mesh (see compute_facts).
struct MeshFacts {
  int num_vertices = 0;
  int num_faces = 0;
  int num_edges = 0;             ///< undirected edges
  int euler_characteristic = 0;  ///< V - E + F (2 for a closed sphere-like mesh, 1 for a disc)
  int unused_vertices = 0;       ///< vertices no face uses
  int degenerate_faces = 0;      ///< faces with a repeated corner

  std::vector<BoundaryLoopFacts> boundary_loops;  ///< longest (most edges) first
  int boundary_edges = 0;                         ///< edges used by exactly one face
  int components = 0;                             ///< vertex-connected components with faces

  int non_manifold_edges = 0;          ///< edges used by more than two faces
  int non_manifold_vertices = 0;       ///< vertices whose faces form more than one fan
  int duplicate_faces = 0;             ///< faces on the same three vertices as an earlier face
  bool edge_manifold = true;           ///< no edge used by more than two faces
  bool vertex_manifold = true;         ///< no vertex joining separate fans
  bool manifold = true;                ///< edge_manifold && vertex_manifold && no duplicate faces
  bool orientation_consistent = true;  ///< no directed edge is run by two faces
  bool closed = false;                 ///< no boundary edges (and at least one face)
  bool watertight = false;             ///< closed && manifold && orientation_consistent, no degenerate face

  Vec3 bbox_min = Vec3::Zero();  ///< mm (of the vertices used by faces)
  Vec3 bbox_max = Vec3::Zero();
  Vec3 bbox_size = Vec3::Zero();
  double bbox_diagonal = 0.0;

  double surface_area = 0.0;  ///< mm²
  bool has_volume = false;    ///< volume is meaningful: the mesh is watertight
  double volume = 0.0;        ///< mm³, signed (positive = outward-facing), when has_volume

  double mean_edge_length = 0.0;  ///< mm, over undirected edges
  double shortest_edge_length = 0.0;
  double longest_edge_length = 0.0;
};

/// Computes the facts of a mesh. Faces must index existing vertices (asserted).
/// Cost O(F log F).
MeshFacts compute_facts(const TriMesh& mesh);

/// The facts as a JSON object: {"vertices", "faces", "edges", "euler_characteristic", "unused_vertices",
/// "degenerate_faces", "boundary_loops": [{"edges", "length_mm"}], "boundary_edges", "components",
/// "manifold": {"edges", "vertices", "non_manifold_edges", "non_manifold_vertices", "duplicate_faces"},
/// "orientation_consistent", "closed", "watertight", "bbox": {"min", "max", "size", "diagonal"},
/// "surface_area_mm2", "volume_mm3" (null unless watertight), "edge_length_mm": {"mean", "min", "max"}}.
json::Value facts_to_json(const MeshFacts& facts);

}  // namespace crownlink
