#pragma once
/// @file dmffd_reference.h
/// The paper-faithful DMFFD baseline (Sec. 4.1, Eq. 4.4–4.5), for tests and the benchmark: the dense
/// Bernstein matrix B (#V × #P) from Eq. 4.4 with binomial coefficients and powers, the handle rows' pseudo-
/// inverse by a JacobiSVD, P += B_h⁺ ΔV_h, then every point re-evaluated as V = B P. Same inputs and outputs
/// as Dmffd. Memory is #V·#P doubles (136 MB for 12,800 points on a 10x10x10 lattice): use it to compare.
#include <crownlink/deform/dmffd.h>

#include <Eigen/Core>

#include <span>
#include <vector>

namespace crownlink {

/// DMFFD the straightforward way (the baseline of Dmffd).
class DmffdReference {
 public:
  /// Binds `points` (world mm): builds B row by row from Eq. 4.2 and Eq. 4.4. Options as for Dmffd
  /// (the SVD drops singular values σ <= sqrt(max(regularization, dim·ε))·σ_max, the same truncation).
  /// @throws InputError as Dmffd's constructor.
  DmffdReference(BernsteinLattice lattice, std::span<const Vec3> points, const DmffdOptions& options = {});

  /// ΔP = B_h⁺ ΔV_h (Eq. 4.5, JacobiSVD of the k × #P handle rows), P = P + ΔP, and V = B P for every
  /// bound point (points are *overwritten*, as in the paper; frozen points are left as they are).
  /// @throws InputError as Dmffd::drag.
  DragResult drag(std::span<const int> handles, std::span<const Vec3> displacements, std::vector<Vec3>& points);

  /// B: #V × #P, row v = the Eq. 4.4 weights of point v (zero for a frozen point).
  [[nodiscard]] const Eigen::MatrixXd& basis_matrix() const { return b_; }
  [[nodiscard]] const BernsteinLattice& lattice() const { return lattice_; }
  [[nodiscard]] BernsteinLattice& lattice() { return lattice_; }
  [[nodiscard]] int num_points() const { return static_cast<int>(b_.rows()); }

 private:
  BernsteinLattice lattice_;
  DmffdOptions options_;
  Eigen::MatrixXd b_;
  std::vector<char> frozen_;
};

}  // namespace crownlink
