#pragma once
/// @file crossing_tracker.h
/// The self-intersections of a mesh whose vertices move between questions. The thickness solve
/// (design/thickness_solve.h) asks for the abutment's crossing faces about 13 times per solve; between
/// two questions its repairs move a few hundred of the 13k vertices, or none. Only the face pairs with a
/// face whose corner moved can change, so only those are searched again.
#include <crownlink/mesh/self_intersection.h>
#include <crownlink/mesh/tri_mesh.h>

#include <span>
#include <vector>

namespace crownlink {

/// Options of a CrossingTracker.
struct CrossingTrackerOptions {
  SelfIntersectionOptions search{};
  /// When more than this share of the faces has a moved corner, the whole mesh is searched again (the
  /// partial search then costs nearly as much and the merge adds to it).
  double full_search_share = 0.5;
};

/// Answers find_self_intersections() for the fixed `faces` at the positions given to each update(),
/// exactly (the same pairs, folded edges and faces): pairs whose faces did not move are kept from the
/// previous answer, the others are found by find_self_intersections_moved() on the grid of the last
/// whole-mesh search (only the moved faces are placed on it again). A truncated answer (more pairs than
/// options.search.max_pairs) comes from a whole-mesh search. Not thread safe.
class CrossingTracker {
 public:
  /// `faces` over `num_vertices` vertices. @throws InputError when a face indexes a missing vertex.
  CrossingTracker(std::vector<Triangle> faces, int num_vertices, const CrossingTrackerOptions& options = {});

  /// The self-intersections of the mesh with these vertex positions (#V, mm).
  /// @throws InputError when the vertex count differs from the constructor's.
  const SelfIntersections& update(std::span<const Vec3> vertices);

  /// The last update()'s answer.
  [[nodiscard]] const SelfIntersections& last() const { return last_; }
  /// How update() answered so far: whole-mesh searches, partial searches, and answers reused unchanged
  /// (no vertex moved).
  [[nodiscard]] int full_searches() const { return full_; }
  [[nodiscard]] int partial_searches() const { return partial_; }
  [[nodiscard]] int reused() const { return reused_; }

 private:
  TriMesh mesh_;  // the faces and the positions of the last update()
  CrossingTrackerOptions options_;
  std::vector<char> moved_vertex_, moved_face_;
  SelfIntersections last_;
  SelfIntersectionScratch scratch_;  // the searches' arrays, kept between updates
  bool valid_ = false;               // last_ answers mesh_.vertices
  int full_ = 0, partial_ = 0, reused_ = 0;
};

}  // namespace crownlink
