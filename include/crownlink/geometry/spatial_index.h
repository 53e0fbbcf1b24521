#pragma once
/// @file spatial_index.h
/// A static 3-D point kd-tree (nearest, k-nearest and radius queries) over a copy of a point array.
/// The kd-tree library (nanoflann) stays inside spatial_index.cpp behind a pimpl, after
/// geometry-central's knn.cpp: nothing of it leaks into this header.
#include <crownlink/mesh/tri_mesh.h>

#include <limits>
#include <memory>
#include <vector>

namespace crownlink {

/// One query result: the index of a point of the index and its Euclidean distance (mm) to the query.
struct Neighbor {
  int index = -1;                                             ///< into PointIndex::points(), -1 = none
  double distance = std::numeric_limits<double>::infinity();  ///< mm, Euclidean (not squared)
};

/// Options of a PointIndex.
struct PointIndexOptions {
  int leaf_size = 10;  ///< points per kd-tree leaf (build speed vs. query speed); >= 1
};

/// Exact nearest-neighbour queries over #N points in R^3 (mm). The index owns a copy of the points; a
/// change of positions needs rebuild(). Const queries are safe to run from several threads at once.
/// Ties between equidistant points are broken arbitrarily.
class PointIndex {
 public:
  /// An empty index: every query returns nothing (nearest() returns index -1, distance +inf).
  PointIndex();
  /// Builds over `points` (#N x 3, mm). Throws InputError when a coordinate is not finite.
  explicit PointIndex(std::vector<Vec3> points, const PointIndexOptions& options = {});
  ~PointIndex();
  PointIndex(const PointIndex& other);
  PointIndex& operator=(const PointIndex& other);
  PointIndex(PointIndex&& other) noexcept;
  PointIndex& operator=(PointIndex&& other) noexcept;

  /// Replaces the points and rebuilds the tree, O(N log N). Throws InputError on a non-finite coordinate
  /// (the index is then left empty).
  void rebuild(std::vector<Vec3> points);

  /// The indexed points, #N.
  [[nodiscard]] const std::vector<Vec3>& points() const;
  [[nodiscard]] int size() const;
  [[nodiscard]] bool empty() const { return size() == 0; }

  /// The point nearest to p; {-1, +inf} on an empty index.
  [[nodiscard]] Neighbor nearest(const Vec3& p) const;
  /// The min(k, N) points nearest to p, by ascending distance. k <= 0 gives an empty list.
  [[nodiscard]] std::vector<Neighbor> k_nearest(const Vec3& p, int k) const;
  /// Indices of every point with |x - p| <= r (closed ball), by ascending distance. r < 0 gives none.
  [[nodiscard]] std::vector<int> radius_search(const Vec3& p, double r) const;
  /// Like radius_search() with the distances, into a caller-owned buffer (cleared first) so a hot loop
  /// allocates nothing; unsorted unless `sorted`.
  void radius_neighbors(const Vec3& p, double r, std::vector<Neighbor>& out, bool sorted = true) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  PointIndexOptions options_;
};

}  // namespace crownlink
