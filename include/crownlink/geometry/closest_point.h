#pragma once
/// @file closest_point.h
/// Exact closest points: on one triangle (Ericson, "Real-Time Collision Detection", Sec. 5.1.5) and on
/// a whole triangle mesh (SurfaceDistance), with the side of the surface the query lies on.
///
/// SurfaceDistance is exact, not approximate: the candidate triangles come from a radius search in the
/// vertex kd-tree whose radius is provably large enough (see docs/algorithms/thickness.md):
/// if x is the closest surface point, in triangle T, some vertex a of T has |a - x| <= h_T (the covering
/// radius of T by its corners: its circumradius when acute, always <= L_T/sqrt(3) for the longest edge
/// L_T), so |p - a| <= |p - x| + h_T <= d_best + h_T for any distance d_best already achieved. Vertices
/// whose 1-ring provably lies farther than d_best are skipped without testing their faces.
#include <crownlink/geometry/spatial_index.h>
#include <crownlink/mesh/mesh_topology.h>
#include <crownlink/mesh/tri_mesh.h>

#include <limits>
#include <vector>

namespace crownlink {

/// The closest point of a triangle (a, b, c) to a query point.
struct TrianglePoint {
  Vec3 point = Vec3::Zero();        ///< closest point on the closed triangle, mm
  Vec3 barycentric = Vec3::Zero();  ///< (u, v, w), u + v + w = 1, point = u a + v b + w c; a coordinate is
                                    ///< exactly 0 when the point lies on the opposite edge (two are 0 at a corner)
  double squared_distance = 0.0;    ///< |p - point|^2, mm^2
};

/// Exact closest point of p on the closed triangle (a, b, c) by Ericson's Voronoi-region test.
/// Degenerate (zero-area) triangles are handled as their longest segment.
[[nodiscard]] TrianglePoint closest_point_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c);

/// Covering radius of the triangle (a, b, c) by its corners, mm: the largest distance from a point of the
/// triangle to its nearest corner. Acute or right: the circumradius. Obtuse at C (longest edge c = AB): the
/// points of AB on the perpendicular bisectors of AC and BC, at b^2 c / (b^2 + c^2 - a^2) and
/// a^2 c / (a^2 + c^2 - b^2) from A and B. Always <= c / sqrt(3) (equilateral). Degenerate: c / 2 (an upper
/// bound). Returned with a relative margin of 1e-9.
[[nodiscard]] double triangle_covering_radius(const Vec3& a, const Vec3& b, const Vec3& c);

/// The closest point of a triangle mesh to a query point.
struct SurfaceHit {
  double distance = std::numeric_limits<double>::infinity();  ///< |p - point|, mm (unsigned)
  Vec3 point = Vec3::Zero();                                   ///< closest point on the surface, mm
  Vec3 barycentric = Vec3::Zero();                             ///< of `point` in `face`
  int face = -1;                                               ///< the face `point` lies on
  int nearest_vertex = -1;                                     ///< the mesh vertex nearest to p (exact)
  double nearest_vertex_distance = std::numeric_limits<double>::infinity();  ///< |p - that vertex|, mm
  /// True when p is on the outer side of the surface at `point`: (p - point) . n >= 0 with n the
  /// angle-weighted pseudonormal of the feature `point` lies on (the face normal inside a face, the sum
  /// of the two face normals on an edge, the angle-weighted vertex normal at a corner; Baerentzen &
  /// Aanaes 2005), which is exact for closed, consistently oriented meshes. p on the surface is outside.
  bool outside = true;

  /// distance when outside, -distance when inside.
  [[nodiscard]] double signed_distance() const { return outside ? distance : -distance; }
};

/// Options of a SurfaceDistance.
struct SurfaceDistanceOptions {
  /// Faces whose longest edge exceeds this multiple of the median face's longest edge are "long faces":
  /// they are tested on every query instead of widening every query's search radius (a few slivers
  /// from a scan would otherwise make all queries slow). Exactness does not depend on it; > 0.
  double long_face_factor = 4.0;
  PointIndexOptions index{};
};

/// Exact closest point on a fixed-connectivity triangle mesh whose vertices may move (update()).
/// Holds copies of positions, faces and topology; const queries are thread safe.
class SurfaceDistance {
 public:
  using Hit = SurfaceHit;

  SurfaceDistance() = default;
  /// Builds topology, normals and the vertex kd-tree of `mesh`. Throws InputError when the mesh has no
  /// face, a face index out of range, or a non-finite coordinate.
  explicit SurfaceDistance(const TriMesh& mesh, const SurfaceDistanceOptions& options = {});
  /// Same with a prebuilt topology of (positions, faces) (crown and abutment share one).
  SurfaceDistance(std::vector<Vec3> positions, std::vector<Triangle> faces, const MeshTopology& topology,
                  const SurfaceDistanceOptions& options = {});

  /// New positions (#V, same connectivity) after the mesh deformed: rebuilds the kd-tree, normals and edge
  /// lengths. Throws InputError on a size mismatch or a non-finite coordinate.
  void update(std::vector<Vec3> positions);

  /// Exact closest point of p on the surface. Throws InputError on an empty SurfaceDistance.
  [[nodiscard]] Hit closest(const Vec3& p) const;
  /// Same result (same distance; the point may differ only on exact ties), found by walking the mesh from
  /// `hint_vertex` first: greedy descent over vertices, then over faces, which gives a tight upper bound
  /// d; a kd-tree radius query of d + search_allowance() then certifies it, testing only the faces of
  /// vertices whose 1-ring could beat d (and replacing the walk's answer when it was a local minimum
  /// only). Skips the nearest-vertex query; the certification costs the same as in closest(), so the
  /// saving is small (~5-10% on real teeth). Throws InputError on a hint out of range.
  [[nodiscard]] Hit closest_from_hint(const Vec3& p, int hint_vertex) const;
  /// The mesh vertex nearest to p (exact, kd-tree).
  [[nodiscard]] Neighbor nearest_vertex(const Vec3& p) const { return index_.nearest(p); }
  /// True when p is on the outer side of the surface at vertex v (angle-weighted vertex pseudonormal).
  [[nodiscard]] bool outside_of_vertex(const Vec3& p, int v) const;

  [[nodiscard]] bool empty() const { return faces_.empty(); }
  [[nodiscard]] int num_vertices() const { return static_cast<int>(positions_.size()); }
  [[nodiscard]] const std::vector<Vec3>& positions() const { return positions_; }
  [[nodiscard]] const std::vector<Triangle>& faces() const { return faces_; }
  [[nodiscard]] const MeshTopology& topology() const { return topology_; }
  /// Unit face normals (#F; zero for degenerate faces).
  [[nodiscard]] const std::vector<Vec3>& face_normals() const { return face_normals_; }
  /// Angle-weighted unit vertex pseudonormals (#V; zero for unreferenced vertices).
  [[nodiscard]] const std::vector<Vec3>& vertex_normals() const { return vertex_normals_; }
  /// Longest edge of the mesh, mm.
  [[nodiscard]] double longest_edge() const { return longest_edge_; }
  /// The search-radius allowance: the largest covering radius h_T among the faces that are not long
  /// faces, mm (<= 0.58 of their longest edge).
  [[nodiscard]] double search_allowance() const { return allowance_; }
  /// Faces tested on every query (see SurfaceDistanceOptions::long_face_factor).
  [[nodiscard]] const std::vector<int>& long_faces() const { return long_faces_; }
  [[nodiscard]] const PointIndex& vertex_index() const { return index_; }

 private:
  void rebuild_geometry();
  [[nodiscard]] Hit solve(const Vec3& p, int start_vertex, bool start_is_nearest) const;
  [[nodiscard]] Vec3 pseudonormal(int face, const Vec3& barycentric) const;
  /// True when the star (non-long faces) of v provably lies farther than `limit` from p: the distance
  /// from p to the star's cylinder exceeds it.
  [[nodiscard]] bool star_farther_than(const Vec3& p, int v, double limit) const;

  std::vector<Vec3> positions_;
  std::vector<Triangle> faces_;
  MeshTopology topology_;
  SurfaceDistanceOptions options_;
  PointIndex index_;
  std::vector<Vec3> face_normals_, vertex_normals_;
  std::vector<double> face_longest_edge_;    ///< #F
  /// A cylinder around a vertex containing its 1-ring (its non-long faces): axis = its pseudonormal (x when
  /// that is zero), half-height along the axis and radius across it, mm.
  struct Star {
    Vec3 axis = Vec3::UnitX();
    double height = 0.0, radius = 0.0;
  };
  std::vector<Star> stars_;  ///< #V
  std::vector<char> is_long_face_;           ///< #F
  std::vector<int> long_faces_;
  double longest_edge_ = 0.0, allowance_ = 0.0;
};

}  // namespace crownlink
