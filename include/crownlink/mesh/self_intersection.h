#pragma once
/// @file self_intersection.h
/// Where a triangle mesh passes through itself. A milled abutment or a printed crown solid must not:
/// a surface that crosses itself has no well-defined inside, and the CAM software either rejects it or
/// mills the wrong side. The design report (design/design_report.h) counts them on every export.
#include <crownlink/core/json.h>
#include <crownlink/mesh/tri_mesh.h>

#include <memory>
#include <span>
#include <utility>
#include <vector>

namespace crownlink {

/// Options of find_self_intersections().
struct SelfIntersectionOptions {
  /// Stop listing pairs after this many (the search still finishes the cell it is in); >= 1.
  int max_pairs = 1'000'000;
  /// Two faces sharing an edge count as folded onto each other when their unit normals have a dot
  /// product below -this (1 - 1e-6: a dihedral fold within 0.08°, a flat fold-over).
  double fold_cosine = 1.0 - 1e-6;
};

/// The faces of a mesh that cross other faces of the same mesh.
struct SelfIntersections {
  /// Face pairs (f, g), f < g, that intersect anywhere except along the vertices or the edge they share:
  /// an edge of one properly crosses the other (touching within rounding is not counted). Sorted.
  std::vector<std::pair<int, int>> pairs;
  /// Edges whose two faces lie folded flat onto each other (see SelfIntersectionOptions::fold_cosine).
  int folded_edges = 0;
  /// Their face pairs (f, g), f < g, sorted (folded_edges of them).
  std::vector<std::pair<int, int>> folded_pairs;
  /// Every face in some pair or folded edge, sorted, each once.
  std::vector<int> faces;
  /// True when max_pairs stopped the listing (pairs.size() is then a lower bound).
  bool truncated = false;

  [[nodiscard]] bool none() const { return pairs.empty() && folded_edges == 0; }
};

/// Arrays the searches below can keep from call to call (a CrossingTracker keeps one): on a large mesh,
/// allocating them (#F entries, or one per grid cell) and touching them the first time cost more than a
/// search of a few moved faces. One search at a time per scratch; a copy starts empty.
class SelfIntersectionScratch {
 public:
  SelfIntersectionScratch();
  ~SelfIntersectionScratch();
  SelfIntersectionScratch(const SelfIntersectionScratch&);
  SelfIntersectionScratch& operator=(const SelfIntersectionScratch&);

  struct Buffers;  // self_intersection.cpp
  [[nodiscard]] Buffers& buffers() { return *buffers_; }

 private:
  std::unique_ptr<Buffers> buffers_;
};

/// Finds every pair of faces of `mesh` (#F triangles over #V vertices, mm) that cross each other.
/// Candidates come from a uniform grid over the face bounding boxes, so the cost is about linear in #F
/// for meshes of even edge length. Degenerate faces (a repeated corner) are skipped. Coplanar
/// overlapping faces that share no vertex are not detected (they do not occur on measured or designed
/// surfaces except through a flat fold, which `folded_edges` counts where the faces share an edge).
/// `scratch` (may be null): arrays kept from an earlier search.
SelfIntersections find_self_intersections(const TriMesh& mesh, const SelfIntersectionOptions& options = {},
                                          SelfIntersectionScratch* scratch = nullptr);

/// find_self_intersections() restricted to the pairs with at least one face f marked (`only[f]` != 0,
/// #F entries): what can change when the corners of the marked faces move (CrossingTracker). The
/// grid is laid over every face, but only the faces near a marked one are bucketed, into the cells a
/// marked face touches, and only those cells are searched: after a small move the cost is a pass over
/// the faces' boxes and the marked faces' neighbourhood.
/// @throws InputError as find_self_intersections(), or when `only` has not #F entries.
SelfIntersections find_self_intersections_touching(const TriMesh& mesh, std::span<const char> only,
                                                   const SelfIntersectionOptions& options = {},
                                                   SelfIntersectionScratch* scratch = nullptr);

/// find_self_intersections_touching(mesh, moved, options) after a small move, in time growing with the
/// moved faces rather than with #F: `moved` (#F entries) must mark every face with a corner moved since
/// the last search made with `scratch`, and the faces must be the same. That search's grid is kept
/// (when it searched the whole mesh) and only the moved faces are placed on it again; without one,
/// this is find_self_intersections_touching(). The same pairs and folds; a truncated answer may list
/// others (CrossingTracker searches again then).
/// @throws InputError as find_self_intersections_touching().
SelfIntersections find_self_intersections_moved(const TriMesh& mesh, std::span<const char> moved,
                                                const SelfIntersectionOptions& options,
                                                SelfIntersectionScratch& scratch);

/// {"crossing_face_pairs", "folded_edges", "faces", "truncated"}: the counts, for reports.
json::Value self_intersections_to_json(const SelfIntersections& s);

/// True when the open segment (p, q) crosses the interior of triangle (a, b, c): p and q strictly on
/// opposite sides of its plane and the crossing point strictly inside it. Exposed for the tests.
bool segment_crosses_triangle(const Vec3& p, const Vec3& q, const Vec3& a, const Vec3& b, const Vec3& c);

}  // namespace crownlink
