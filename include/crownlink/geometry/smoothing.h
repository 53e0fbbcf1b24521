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
  int iterations = 10;          ///< passes (Taubin: λ|μ pairs); >= 0
  double lambda = 1.0;          ///< Uniform step, in (0, 1]; Eq. 3.3 is lambda = 1
  double taubin_lambda = 0.5;   ///< Taubin's positive step, in (0, 1]
  double taubin_mu = -0.53;     ///< Taubin's negative step, in [−1, −taubin_lambda)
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

}  // namespace crownlink
