#pragma once
/// @file smoothing.h
/// Umbrella-operator mesh smoothing: the paper's uniform Laplacian of Eq. 3.3 (each vertex replaced by the
/// average of its 1-ring, P = (1/n) Σ Q_i(P)) and Taubin's shrink-free λ|μ variant. Updates are simultaneous
/// (Jacobi): every vertex of one pass reads the previous pass's positions, so the result does not depend on
/// vertex order. Positions in mm; connectivity from a MeshTopology.
#include <crownlink/mesh/mesh_topology.h>
#include <crownlink/mesh/tri_mesh.h>

#include <span>
#include <vector>

namespace crownlink {

/// Smoothing settings.
struct SmoothOptions {
  enum class Method {
    Uniform,  ///< Eq. 3.3 relaxed: p += lambda (avg − p); lambda = 1 is Eq. 3.3 exactly. Shrinks.
    Taubin    ///< one pass = a taubin_lambda step then a taubin_mu step (mu < −lambda): shrink-free.
  };
  Method method = Method::Uniform;
  int iterations = 10;         ///< passes (Taubin: λ|μ pairs); >= 0
  double lambda = 1.0;         ///< Uniform step, in (0, 1]; Eq. 3.3 is lambda = 1
  double taubin_lambda = 0.5;  ///< Taubin's positive step, in (0, 1]
  double taubin_mu = -0.53;    ///< Taubin's negative step, in [−1, −taubin_lambda)
};

/// Smooths all vertices except those with fixed[v] != 0 (e.g. the margin loop). Vertices without
/// neighbours do not move. `fixed` is empty (nothing fixed) or has #V entries.
/// @throws InputError when positions.size() != topology.num_vertices(), fixed has the wrong size, or the
///         options are out of range.
void smooth(std::vector<Vec3>& positions, const MeshTopology& topology, const SmoothOptions& options,
            std::span<const char> fixed = {});

/// Smooths only the vertices listed in `active` (duplicates ignored); all others stay put but are read as
/// neighbours (the local loop). Cost per pass is proportional to the active vertices and their 1-rings.
/// @throws InputError as above, or for an index outside [0, #V).
void smooth(std::vector<Vec3>& positions, const MeshTopology& topology, const SmoothOptions& options,
            std::span<const int> active);

/// Smooths per-point values along a closed polyline like a Gaussian of standard deviation `sigma` mm of
/// arc length: passes of the umbrella operator on `values`, neighbours weighted by the inverse lengths of
/// the polyline's segments (a discrete curve Laplacian), 2 (sigma / mean segment)^2 passes at half step.
/// `points` (#P, mm; the last connects to the first) give the weights; `values` (#P) may be a copy of
/// them (the polyline itself smoothed: a circle of radius R shrinks by about sigma^2 / (2 R)) or, e.g.,
/// directions. sigma = 0 or fewer than 3 points leave the values unchanged.
/// @throws InputError when sigma is negative or not finite, or the sizes differ.
void smooth_along_closed_polyline(std::span<const Vec3> points, std::vector<Vec3>& values, double sigma);

}  // namespace crownlink
