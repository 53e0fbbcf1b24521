#pragma once
/// @file crown_mesher.h
/// Meshes an analytic crown (ToothShape) as an open shell: a polar ring mesh around the occlusal pole,
/// rings spaced evenly in arc length down to the cervical margin (the single boundary loop), adjacent
/// rings stitched by a merge walk, then Delaunay edge flips and tangential relaxation on the surface.
#include <crownlink/mesh/tri_mesh.h>

#include "tooth_shape.h"

namespace crownlink::toothgen {

/// Projection onto the zero set of a star-shaped ToothShape along rays from its star centre.
class CrownSurface {
 public:
  explicit CrownSurface(const ToothShape& shape) : shape_(shape), centre_(shape.star_centre()) {}

  /// The surface point on the ray from the star centre in direction `dir` (unit); `guess` is a distance
  /// near the answer (speeds up the bracket).
  [[nodiscard]] Vec3 on_ray(const Vec3& dir, double guess) const;
  /// Central projection of p onto the surface.
  [[nodiscard]] Vec3 project(const Vec3& p) const;
  /// Closest-point projection of p (near the surface) by Newton steps along the field gradient; unlike
  /// the central projection it needs no star shape, so steep fissure walls do not fold the mesh.
  [[nodiscard]] Vec3 project_along_gradient(const Vec3& p) const;
  /// Field gradient by central differences.
  [[nodiscard]] Vec3 gradient(const Vec3& p) const;
  /// The margin point at azimuth theta: the surface point at height margin_height(theta).
  [[nodiscard]] Vec3 margin_point(double theta) const;
  /// The first surface point on the ray origin + r * dir, r >= 0 (origin inside the crown).
  [[nodiscard]] Vec3 hit(const Vec3& origin, const Vec3& dir, double guess) const {
    return origin + ray_root(origin, dir, guess) * dir;
  }
  /// Polar angle (from +Z, seen from the star centre) of the margin at azimuth theta.
  [[nodiscard]] double margin_polar_angle(double theta) const;
  /// Unit direction from the star centre with polar angle psi and azimuth theta.
  [[nodiscard]] static Vec3 direction(double psi, double theta);

  [[nodiscard]] const Vec3& centre() const { return centre_; }
  [[nodiscard]] const ToothShape& shape() const { return shape_; }

 private:
  /// Root of g on the ray origin + r * dir (first sign change from inside to outside) near guess.
  [[nodiscard]] double ray_root(const Vec3& origin, const Vec3& dir, double guess) const;

  const ToothShape& shape_;
  Vec3 centre_;
};

/// True when the triangle (corners on the surface) faces against the mean outward surface normal of
/// its corners.
bool is_folded(const CrownSurface& surface, const Vec3& a, const Vec3& b, const Vec3& c);

struct MesherOptions {
  int target_vertices = 9000;  ///< the ring spacing is chosen to land within about 1 % of this
  int relax_rounds = 5;        ///< rounds of (Delaunay flips + relaxation sweeps)
  int sweeps_per_round = 5;    ///< tangential relaxation sweeps per round
  double relax_step = 0.5;     ///< fraction of the move to the neighbour centroid per sweep
};

/// What the mesher did (printed by the generator).
struct MesherReport {
  double target_edge = 0.0;  ///< mm
  int rings = 0;
  int flips = 0;
  int unfold_iterations = 0;  ///< rounds of local re-relaxation needed to remove folds (0 = none)
};

/// Meshes the crown. Deterministic: no randomness, a fixed order of operations.
TriMesh mesh_crown(const ToothShape& shape, const MesherOptions& options, MesherReport* report = nullptr);

}  // namespace crownlink::toothgen
