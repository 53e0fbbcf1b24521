#pragma once
/// @file dmffd.h
/// Direct manipulation of free-form deformation (DMFFD, paper Sec. 4.1, Eq. 4.5; Hsu et al. 1992) by the
/// closed form of docs/algorithms/dmffd.md: dragging k handles (bound points) by ΔV_h moves the control
/// points by the minimum-norm least-squares ΔP = B_h⁺ ΔV_h = B_hᵀ (B_h B_hᵀ)⁺ ΔV_h, and every bound point by
/// B ΔP = Σ_q K(v, q) y_q with y = (B_h B_hᵀ)⁺ ΔV_h and the separable kernel
/// K(a, b) = Π_axis Σ_i b_i(s_a) b_i(s_b). No #V × #P matrix is ever formed. For up to 24 handles (a drag or
/// a brush) each factor Σ_i b_i(s_h) b_i(s) is a polynomial of degree l in s, evaluated by Horner's rule
/// from the point's s alone: about 33 multiply-adds per point and handle on a 10x10x10 lattice, reading 24
/// bytes per point instead of its 33 Bernstein values. Positions in world mm.
#include <crownlink/deform/bernstein_lattice.h>

#include <span>
#include <vector>

namespace crownlink {

/// Solver settings.
struct DmffdOptions {
  /// Relative rank threshold of the truncated pseudo-inverse. Eigenvalues λ of the Gram matrix
  /// (B_h B_hᵀ, or B_hᵀ B_h when there are more handles than control points) with
  /// λ <= max(regularization, dim·ε)·λ_max are treated as zero; λ = σ² for the singular values σ of B_h, so
  /// the default 1e-12 drops σ <= 1e-6·σ_max. This is what keeps identical or nearly identical handles
  /// stable: their shared direction is solved once, in the least-squares sense (the average target).
  /// In [0, 1).
  double regularization = 1e-12;
  /// Points outside the padded lattice box (parameters outside [0,1]^3 by more than 1e-9) throw an
  /// InputError at binding by default. With freeze_outside they are bound with zero weights instead: they
  /// never move, and as handles they cannot be satisfied (their error is reported).
  bool freeze_outside = false;
};

/// What a drag achieved.
struct DragResult {
  double max_handle_error = 0.0;  ///< mm, max_a |achieved − requested| displacement at the handles
  int rank = 0;                   ///< rank of the handle system after thresholding (<= min(k, #P))
  int handles = 0;                ///< k, the number of handles (duplicates counted)
};

/// DMFFD bound to a fixed set of points (e.g. the crown's vertices). The per-point Bernstein values are
/// computed once at binding, stored point by point (x, y, z values contiguous: (l+1)+(m+1)+(n+1) doubles).
class Dmffd {
 public:
  /// Binds `points` (world mm) to `lattice` (its current control points are kept).
  /// @throws InputError for bad options, or a point outside the lattice box unless options.freeze_outside.
  Dmffd(BernsteinLattice lattice, std::span<const Vec3> points, const DmffdOptions& options = {});

  /// Moves bound points handles[a] by displacements[a] (world mm) in the minimum-norm least-squares sense
  /// (Eq. 4.5): ΔP = B_h⁺ ΔV_h, P += ΔP, and every bound point moves by B ΔP, *added* to `points` (which may
  /// have been changed by others since binding: the update is incremental). Duplicate handles are allowed
  /// (their targets are averaged in the least-squares sense). An empty drag does nothing.
  /// Cost: O(k² (l+m+n) + k³ + k·#P) for the solve, then O(#V · min(k (l+m+n), #P)) for the points.
  /// @throws InputError when handles and displacements differ in size, a handle is out of range, a
  ///         displacement is not finite, or points.size() != num_points(). SolveError if the eigen
  ///         solve fails.
  DragResult drag(std::span<const int> handles, std::span<const Vec3> displacements, std::vector<Vec3>& points);

  /// The displacement (mm) the current control points give bound point i relative to the rest lattice
  /// (Eq. 4.3): B_i (P − P_rest). Zero for a frozen point.
  [[nodiscard]] Vec3 displacement(int i) const;
  /// The lattice coordinates (s, t, u) of bound point i (Eq. 4.2), as computed at binding.
  [[nodiscard]] const Vec3& parameters(int i) const { return params_[static_cast<size_t>(i)]; }
  /// True when point i was outside the lattice and is frozen (only with options.freeze_outside).
  [[nodiscard]] bool frozen(int i) const { return frozen_[static_cast<size_t>(i)] != 0; }

  [[nodiscard]] const BernsteinLattice& lattice() const { return lattice_; }
  /// Mutable access (e.g. set_control_points for undo). Changing P does not move the bound points.
  [[nodiscard]] BernsteinLattice& lattice() { return lattice_; }
  [[nodiscard]] int num_points() const { return static_cast<int>(params_.size()); }
  [[nodiscard]] const DmffdOptions& options() const { return options_; }

 private:
  // ΔP = B_h⁺ ΔV_h (Eq. 4.5) for the k handles whose basis rows are in hbasis_ (ΔV_h: dv, k × 3): each
  // adds ΔP to dp_ (zero before) and sets result.rank and `achieved` (k × 3: B_h ΔP, what the handles reach).
  /// k <= #P: through G = B_h B_hᵀ from the separable kernel, y = G⁺ ΔV_h (kept in y_), ΔP = B_hᵀ y.
  void solve_by_kernel(int k, const Eigen::MatrixXd& dv, DragResult& result, Eigen::MatrixXd& achieved);
  /// k > #P: a Householder QR of B_h, then the complete orthogonal decomposition of its #P × #P factor.
  void solve_by_qr(int k, const Eigen::MatrixXd& dv, DragResult& result, Eigen::MatrixXd& achieved);
  // Every point moved by the solve (Eq. 4.4): by the kernel sum over the k handles (y_), through the power
  // form (k <= 24), one point at a time or in blocks of matrix products; or by ΔP itself (dp_).
  void drag_by_powers(int k, std::vector<Vec3>& points) const;
  void drag_by_kernel_pointwise(int k, std::vector<Vec3>& points) const;
  void drag_by_kernel_blocks(int k, std::vector<Vec3>& points);
  void drag_by_control_points(std::vector<Vec3>& points);

  BernsteinLattice lattice_;
  DmffdOptions options_;
  std::array<int, 3> deg_{};
  int stride_ = 0;             // (l+1)+(m+1)+(n+1)
  std::vector<double> basis_;  // #V × stride_: b_i(s_v), then b_j(t_v), then b_k(u_v)
  std::vector<Vec3> params_;   // #V (s,t,u)
  // The Horner route of drags with up to 24 handles (degrees up to kMaxHornerDegree): per axis the points'
  // parameter less 1/2 (#V each), and the (d+1) × (d+1) row-major matrix whose row i holds the power
  // coefficients in x = s − 1/2 of b_i(s) = C(d, i) (1/2 + x)^i (1/2 − x)^(d−i).
  std::array<std::vector<double>, 3> centred_;
  std::array<std::vector<double>, 3> to_powers_;
  std::vector<char> frozen_;  // #V
  std::vector<Vec3> rest_;    // Eq. 4.3 control points
  // Scratch reused across drags (sizes O(k) and O(#P), never O(#V)).
  std::vector<double> hbasis_, y_;
  std::vector<Vec3> dp_;
  Eigen::MatrixXd kx_, ky_, kz_, dv_block_;  // block × k, block × 3
  Eigen::MatrixXd bh_;      // k × #P rows of B for more handles than control points (factorized in place)
  Eigen::VectorXd column_;  // k: the y and z factors of one of bh_'s columns
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> dp_mat_, t_;  // (l+1) × 3(m+1)(n+1)
};

}  // namespace crownlink
