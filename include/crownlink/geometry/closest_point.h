#pragma once
/// @file closest_point.h
/// Exact closest points: on one triangle (Ericson, "Real-Time Collision Detection", Sec. 5.1.5) and on
/// a whole triangle mesh (SurfaceDistance), with the side of the surface the query lies on.
///
/// SurfaceDistance is exact, not approximate: a bounding-volume hierarchy over the triangles, refitted
/// when the vertices move, skips only what provably lies farther than a distance already achieved (see
/// docs/algorithms/thickness.md).
#include <crownlink/geometry/spatial_index.h>
#include <crownlink/mesh/mesh_topology.h>
#include <crownlink/mesh/tri_mesh.h>

#include <cstdint>
#include <limits>
#include <memory>
#include <span>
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

/// closest_point_on_triangle() for up to four triangles at once, without its branches: lane k of `out` (k <
/// `count`, 1 to 4) is exactly, bit for bit, closest_point_on_triangle(p, a, b, c) of the triangle whose corners
/// are `corners[k]` (nine doubles: a, b, c, mm), because every lane runs the scalar function's operations in its
/// order (the seven Voronoi regions' formulas side by side, the region picked by the same tests). A
/// degenerate triangle's lane is the scalar function's. SurfaceDistance tests a leaf's candidates this way.
void closest_points_on_triangles(const Vec3& p, const double* const corners[4], int count, TrianglePoint out[4]);

/// Covering radius of the triangle (a, b, c) by its corners, mm: the largest distance from a point of the
/// triangle to its nearest corner. Acute or right: the circumradius. Obtuse at C (longest edge c = AB): the
/// points of AB on the perpendicular bisectors of AC and BC, at b^2 c / (b^2 + c^2 - a^2) and
/// a^2 c / (a^2 + c^2 - b^2) from A and B. Always <= c / sqrt(3) (equilateral). Degenerate: c / 2 (an upper
/// bound). Returned with a relative margin of 1e-9.
[[nodiscard]] double triangle_covering_radius(const Vec3& a, const Vec3& b, const Vec3& c);

/// The closest point of a triangle mesh to a query point.
struct SurfaceHit {
  double distance = std::numeric_limits<double>::infinity();                 ///< |p - point|, mm (unsigned)
  Vec3 point = Vec3::Zero();                                                 ///< closest point on the surface, mm
  Vec3 barycentric = Vec3::Zero();                                           ///< of `point` in `face`
  int face = -1;                                                             ///< the face `point` lies on
  int nearest_vertex = -1;                                                   ///< the mesh vertex nearest to p (exact)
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
  /// Faces whose longest edge exceeds this multiple of the median face's longest edge are reported by
  /// long_faces() (a statistic of the mesh, e.g. slivers from a scan). The queries do not depend on it; > 0.
  double long_face_factor = 4.0;
  PointIndexOptions index{};  ///< of vertex_index() (built lazily)
};

/// What a batch query (SurfaceDistance::closest_all) starts from and computes.
struct ClosestQuery {
  /// Empty, or one per point: the search first tests the faces around this vertex (-1 = none). With a
  /// shared connectivity (crown vertex i lies near abutment vertex i) pass 0, 1, 2, ...
  std::span<const int> hint_vertices;
  /// Empty, or one per point: the search first tests this face (-1 = none), e.g. the previous answer's
  /// face after the surface moved a little (a warm start). When given, the hint vertex's faces are not
  /// tested first (the hint vertex still seeds the nearest vertex).
  std::span<const int> hint_faces;
  /// Also find SurfaceHit::nearest_vertex / nearest_vertex_distance exactly (about 1.2x the cost on the
  /// teeth); when false they are -1 / +inf.
  bool nearest_vertex = true;
  /// Threads to use: 0 = std::thread::hardware_concurrency() (at most 8), 1 = the calling thread only.
  /// Small batches run on the calling thread. The result does not depend on it.
  int max_threads = 0;
};

/// Exact closest point on a fixed-connectivity triangle mesh whose vertices may move (update()).
/// Holds copies of positions, faces and topology; const queries are thread safe.
///
/// The search is a bounding-volume hierarchy over the triangles, built once per connectivity and refitted
/// in O(#V + #F) by update() / refit(): per node an axis-aligned box and a cylinder around its patch, per
/// triangle a cylinder around its plane (axis = face normal, half-height and radius from its corners), as
/// tight lower bounds of the distance (mm). At most 32 triangles per leaf. A query starts
/// with an achieved distance from its hints, then visits the tree (nearest child first when cold; in any
/// order from a hint face, which is mostly the answer already) and skips every box or triangle whose
/// lower bound exceeds the best distance achieved so far. Nothing that could hold the
/// closest point is skipped, so the result is the brute force over all triangles (ties aside). See
/// docs/algorithms/thickness.md.
class SurfaceDistance {
 public:
  using Hit = SurfaceHit;

  SurfaceDistance();
  /// Builds topology, normals and the triangle hierarchy of `mesh`. Throws InputError when the mesh has
  /// no face, a face index out of range, or a non-finite coordinate.
  explicit SurfaceDistance(const TriMesh& mesh, const SurfaceDistanceOptions& options = {});
  /// Same with a prebuilt topology of (positions, faces) (crown and abutment share one).
  SurfaceDistance(std::vector<Vec3> positions, std::vector<Triangle> faces, const MeshTopology& topology,
                  const SurfaceDistanceOptions& options = {});
  ~SurfaceDistance();
  SurfaceDistance(const SurfaceDistance& other);
  SurfaceDistance& operator=(const SurfaceDistance& other);
  SurfaceDistance(SurfaceDistance&& other) noexcept;
  SurfaceDistance& operator=(SurfaceDistance&& other) noexcept;

  /// New positions (#V, same connectivity) after the mesh deformed: refits the hierarchy and the face
  /// normals in O(#V + #F) (no rebuild; vertex normals, the kd-tree and the edge statistics are rebuilt
  /// lazily on first use). Throws InputError on a size mismatch or a non-finite coordinate (the surface
  /// then keeps its previous positions).
  void update(std::vector<Vec3> positions);
  /// update() from a view, reusing this object's storage (no allocation): what a loop calls every
  /// iteration. #V positions, mm.
  void refit(std::span<const Vec3> positions);

  /// Exact closest point of p on the surface, with the exact nearest vertex. Throws InputError on an
  /// empty SurfaceDistance.
  [[nodiscard]] Hit closest(const Vec3& p) const;
  /// Same result (same distance; the point may differ only on exact ties), with the search started at the
  /// faces around `hint_vertex`: a good hint gives a tight bound at once, so the hierarchy prunes almost
  /// everything; a bad one only costs time. Throws InputError on a hint out of range.
  [[nodiscard]] Hit closest_from_hint(const Vec3& p, int hint_vertex) const;
  /// closest_from_hint(p, hint_vertex).signed_distance() without the nearest vertex (which widens the
  /// search): what a side test ("is p inside?") needs, mm. Throws as closest_from_hint.
  [[nodiscard]] double signed_distance_from_hint(const Vec3& p, int hint_vertex) const;
  /// closest() for many points at once, on up to query.max_threads threads: out[i] = the exact closest
  /// point of points[i] (out is resized to #points; no allocation when it already has that size).
  /// Throws InputError on an empty surface, a hint span of the wrong size, a hint out of range or a
  /// non-finite point.
  void closest_all(std::span<const Vec3> points, std::vector<SurfaceHit>& out, const ClosestQuery& query) const;
  /// closest_all() with hint_vertices = `hints` (empty = none) and the nearest vertex.
  void closest_all(std::span<const Vec3> points, std::span<const int> hints, std::vector<SurfaceHit>& out) const;
  /// closest_all() again after the surface moved, from the answers it gave before: `out` (#points) holds
  /// this object's closest_all() (or closest_all_since()) answers for the same points at generation
  /// `since`, with the same query.nearest_vertex. A point flagged in `redo` (empty = none; e.g. one that
  /// moved itself), or whose closest face (or nearest vertex) has a corner that moved since, is searched
  /// again in full, starting at its old face; every other one only against the triangles that moved since,
  /// which cannot have come nearer elsewhere. Each answer is again exactly closest_all()'s (the same ties,
  /// the side from the current pseudonormals). Costs next to nothing where little moved. Throws
  /// InputError as closest_all() does, when out or redo is not #points long, when `since` is later than
  /// generation(), or when an old answer's face is out of range.
  void closest_all_since(std::span<const Vec3> points, std::vector<SurfaceHit>& out, std::uint64_t since,
                         const ClosestQuery& query, std::span<const char> redo = {}) const;
  /// How many update() / refit() calls this surface (or the one it was copied from) has had: answers
  /// computed now belong to this generation (closest_all_since()).
  [[nodiscard]] std::uint64_t generation() const { return generation_; }

  /// The mesh vertex nearest to p (exact; through the triangle hierarchy, plus any unreferenced vertex).
  [[nodiscard]] Neighbor nearest_vertex(const Vec3& p) const;
  /// True when p is on the outer side of the surface at vertex v (angle-weighted vertex pseudonormal).
  [[nodiscard]] bool outside_of_vertex(const Vec3& p, int v) const;

  [[nodiscard]] bool empty() const { return faces_.empty(); }
  [[nodiscard]] int num_vertices() const { return static_cast<int>(positions_.size()); }
  [[nodiscard]] const std::vector<Vec3>& positions() const { return positions_; }
  [[nodiscard]] const std::vector<Triangle>& faces() const { return faces_; }
  [[nodiscard]] const MeshTopology& topology() const { return topology_; }
  /// Unit face normals (#F; zero for degenerate faces).
  [[nodiscard]] const std::vector<Vec3>& face_normals() const { return face_normals_; }
  /// Angle-weighted unit vertex pseudonormals (#V; zero for unreferenced vertices). Computed on first use
  /// after construction or update() (thread safe).
  [[nodiscard]] const std::vector<Vec3>& vertex_normals() const;
  /// Longest edge of the mesh, mm (lazy, as vertex_normals()).
  [[nodiscard]] double longest_edge() const;
  /// The largest covering radius h_T among the faces that are not long faces, mm (<= 0.58 of their longest
  /// edge; lazy). A statistic: the queries do not use it.
  [[nodiscard]] double search_allowance() const;
  /// Faces whose longest edge exceeds long_face_factor x the median (lazy; see SurfaceDistanceOptions).
  [[nodiscard]] const std::vector<int>& long_faces() const;
  /// A kd-tree over the vertices (built lazily on first use after construction or update()).
  [[nodiscard]] const PointIndex& vertex_index() const;

 private:
  struct Accel;  // the triangle hierarchy and the lazy caches (closest_point.cpp)
  struct AccelDeleter {
    void operator()(Accel* a) const;
  };

  struct MovedSince;  // closest_all_since()'s marks of what moved (closest_point.cpp)

  /// The tree's bounds and the face normals from positions_; with only_moved, just those of the
  /// triangles whose corners moved in the last mark_moved() (when few did).
  void refit_geometry(bool only_moved = false);
  /// Records which positions differ from `next` (changed_at_), bumps the generation.
  void mark_moved(std::span<const Vec3> next);
  /// The exact closest point of p; with `moved`, hit already holds the answer of an earlier generation
  /// and only the moved triangles (and vertices) are tested against it.
  void solve(const Vec3& p, int hint_vertex, int hint_face, bool want_nearest, Hit& hit,
             const MovedSince* moved = nullptr) const;
  [[nodiscard]] Vec3 pseudonormal(int face, const Vec3& barycentric) const;
  [[nodiscard]] Vec3 vertex_pseudonormal(int v) const;
  /// SurfaceHit::outside of p at its closest point on `face`: (p − point) · pseudonormal(face,
  /// barycentric) >= 0, at a corner decided from the faces around it when they all agree.
  [[nodiscard]] bool outside_at(const Vec3& p, const Vec3& point, int face, const Vec3& barycentric) const;

  std::vector<Vec3> positions_;
  std::vector<Triangle> faces_;
  MeshTopology topology_;
  SurfaceDistanceOptions options_;
  std::vector<Vec3> face_normals_;
  std::uint64_t generation_ = 0;
  std::vector<std::uint64_t> changed_at_;  // per vertex: the generation of its last change (0 = never)
  std::unique_ptr<Accel, AccelDeleter> accel_;
};

}  // namespace crownlink
