#pragma once
/// @file bernstein_lattice.h
/// The free-form deformation lattice of the paper's Sec. 4.1 (Eq. 4.1–4.4): a trivariate Bernstein
/// (Bézier) volume of degree (l, m, n) = cells, aligned with the tooth's local frame over its bounding box
/// padded by `padding` mm on every side. At rest (Eq. 4.3 control points) the lattice reproduces every
/// point exactly (linear precision of the Bernstein basis). All positions are world coordinates in mm.
#include <crownlink/frame/local_frame.h>
#include <crownlink/mesh/tri_mesh.h>

#include <array>
#include <span>
#include <vector>

namespace crownlink {

/// Lattice resolution and placement.
struct LatticeOptions {
  /// Number of lattice cells (l, m, n) along the frame's X, Y, Z: the Bernstein degree per axis.
  /// Each in [1, 64]. The paper uses 10x10x10 for the crown, 5x5x5 for the local abutment adjustment.
  std::array<int, 3> cells{10, 10, 10};
  /// mm added on every side of the box, so that no vertex sits on the lattice boundary. >= 0.
  double padding = 0.5;
};

/// The Bernstein basis of degree `degree` at s: out[i] = C(degree, i) (1-s)^(degree-i) s^i, i = 0..degree
/// (the factors of Eq. 4.4). Computed by the de Casteljau recurrence (no binomials, no pow), so the values
/// sum to 1 to rounding for any s. `out` has degree + 1 entries. Valid for any real s (extrapolates).
void bernstein_values(int degree, double s, double* out);

/// A trivariate Bernstein FFD lattice (Sec. 4.1). Axes S, T, U are the frame's X, Y, Z scaled by the padded
/// box's extents; X0 is the padded box's min corner (Eq. 4.1). Control point P_ijk (i < l+1, j < m+1,
/// k < n+1) has the flat index i + (l+1)*(j + (m+1)*k).
class BernsteinLattice {
 public:
  /// A lattice at rest over `box` (local coordinates of `frame`, mm) padded by options.padding.
  /// @throws InputError when a cell count is < 1 or > 64, the padding is negative or not finite, the box
  ///         has a zero, negative or non-finite extent on some axis, or the frame's axes are not
  ///         orthonormal (within 1e-6) or not finite.
  BernsteinLattice(const LocalFrame& frame, const LocalBox& box, const LatticeOptions& options = {});

  /// Lattice coordinates (s, t, u) of a world point, Eq. 4.2; in (0,1)^3 inside the padded box, outside
  /// (0,1) beyond it (the Bernstein volume then extrapolates).
  [[nodiscard]] Vec3 parameters(const Vec3& world) const;
  /// The lattice point at (s, t, u) with the current control points, Eq. 4.4 (world mm).
  [[nodiscard]] Vec3 evaluate(const Vec3& stu) const;

  /// (l+1)(m+1)(n+1).
  [[nodiscard]] int num_control_points() const { return static_cast<int>(control_points_.size()); }
  /// Flat index of P_ijk: i + (l+1)*(j + (m+1)*k).
  [[nodiscard]] int index(int i, int j, int k) const { return i + (cells_[0] + 1) * (j + (cells_[1] + 1) * k); }
  /// The current control points P (world mm), flat-indexed as index(i, j, k).
  [[nodiscard]] const std::vector<Vec3>& control_points() const { return control_points_; }
  /// The rest control points of Eq. 4.3: P_ijk = X0 + (i/l) S + (j/m) T + (k/n) U (world mm).
  [[nodiscard]] std::vector<Vec3> rest_control_points() const;
  /// Replaces P (sessions, undo).
  /// @throws InputError when p.size() != num_control_points() or a point is not finite.
  void set_control_points(std::vector<Vec3> p);
  /// Adds dp[q] to P[q] for every control point (the DMFFD update P = P + ΔP after Eq. 4.5). The size is
  /// asserted.
  void add_to_control_points(std::span<const Vec3> dp);
  /// Puts P back to the rest grid (Eq. 4.3).
  void reset();

  /// (l, m, n): cells per axis (= Bernstein degrees).
  [[nodiscard]] std::array<int, 3> cells() const { return cells_; }
  /// The frame the lattice is aligned with.
  [[nodiscard]] const LocalFrame& frame() const { return frame_; }
  /// The padded box in local coordinates (mm): the lattice spans exactly this box at rest.
  [[nodiscard]] LocalBox padded_box() const { return box_; }
  /// X0 of Eq. 4.1: the padded box's min corner in world coordinates.
  [[nodiscard]] const Vec3& corner() const { return x0_; }
  /// S, T, U of Eq. 4.1 (world vectors, lengths = padded extents in mm), as axis(0), axis(1), axis(2).
  [[nodiscard]] const Vec3& axis(int a) const { return axes_[a]; }

 private:
  LocalFrame frame_;
  LocalBox box_;  // padded, local mm
  std::array<int, 3> cells_{};
  Vec3 x0_ = Vec3::Zero();    // Eq. 4.1 origin (world)
  std::array<Vec3, 3> axes_;  // S, T, U (world)
  std::array<Vec3, 3> dual_;  // (T x U)/((T x U).S), ... : parameters = dual . (V - X0), Eq. 4.2
  std::vector<Vec3> control_points_;
};

}  // namespace crownlink
