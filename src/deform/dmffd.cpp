#include <crownlink/core/exceptions.h>
#include <crownlink/core/parallel.h>
#include <crownlink/deform/dmffd.h>

#include <Eigen/Eigenvalues>
#include <Eigen/QR>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <string>

namespace crownlink {

namespace {

bool finite(const Vec3& v) {
  return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z());
}

// Dot product of two short arrays with four independent accumulators (keeps the FMA pipeline busy
// without -ffast-math reassociation).
inline double dot(const double* a, const double* b, int n) {
  double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0;
  int i = 0;
  for (; i + 4 <= n; i += 4) {
    s0 += a[i] * b[i];
    s1 += a[i + 1] * b[i + 1];
    s2 += a[i + 2] * b[i + 2];
    s3 += a[i + 3] * b[i + 3];
  }
  for (; i < n; ++i) s0 += a[i] * b[i];
  return (s0 + s1) + (s2 + s3);
}

// Truncated pseudo-inverse of a symmetric positive semi-definite matrix A (n×n) by a self-adjoint
// eigen-decomposition: eigenvalues λ <= max(reg, n·ε)·λ_max are dropped (treated as exact zeros).
struct TruncatedPinv {
  Eigen::MatrixXd v;    // n × rank kept eigenvectors
  Eigen::VectorXd inv;  // rank: 1/λ
  int rank = 0;

  TruncatedPinv(const Eigen::MatrixXd& a, double reg) {
    const Eigen::Index n = a.rows();
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(a);
    if (es.info() != Eigen::Success) throw SolveError("DMFFD: the eigen-decomposition of the handle system failed");
    const Eigen::VectorXd& lambda = es.eigenvalues();  // ascending
    const double lmax = lambda(n - 1);
    if (!std::isfinite(lmax)) throw SolveError("DMFFD: the handle system is not finite");
    if (!(lmax > 0.0)) return;
    const double thr = std::max(reg, static_cast<double>(n) * std::numeric_limits<double>::epsilon()) * lmax;
    Eigen::Index first = 0;
    while (first < n && !(lambda(first) > thr)) ++first;
    rank = static_cast<int>(n - first);
    v = es.eigenvectors().rightCols(rank);
    inv = lambda.tail(rank).cwiseInverse();
  }
  // A⁺ r (r: n × 3).
  [[nodiscard]] Eigen::MatrixXd solve(const Eigen::MatrixXd& r) const {
    if (rank == 0) return Eigen::MatrixXd::Zero(r.rows(), r.cols());
    return v * (inv.asDiagonal() * (v.transpose() * r));
  }
};

// Above this degree the power form loses digits: its coefficients grow like the binomials (measured: the
// kernel's error is 4e-16 at degree 10 and 1.4e-15 at 16, against de Casteljau's values).
constexpr int kMaxHornerDegree = 16;
// Points per group of the power form's loops: four AVX2 vectors of doubles, so that four Horner chains
// per axis overlap their latencies.
constexpr int kPowerLanes = 16;
// Handles the power form takes: the design session's largest brush (kMaxBrushHandles). Measured against
// the block products of the stored values: 8 handles 0.39 -> 0.24 ms on the molar, 24 handles 0.84 ->
// 0.70 ms (250k points: 22 -> 6.4 ms). Larger handle sets (the paper-style brush of the benchmark, a few
// hundred) keep the block products, not measured against the power form.
constexpr int kMaxPowerHandles = 24;

// Row i: the power coefficients in x of C(d, i) (1/2 + x)^i (1/2 − x)^(d−i), the Bernstein polynomial b_i
// at s = 1/2 + x ((d+1) × (d+1), row-major).
std::vector<double> centred_powers(int d) {
  std::vector<double> m(static_cast<size_t>((d + 1) * (d + 1)), 0.0);
  for (int i = 0; i <= d; ++i) {
    std::vector<double> p{1.0};       // the product so far, by powers of x
    auto times = [&p](double sign) {  // p ← p · (1/2 + sign·x)
      p.push_back(0.0);
      for (size_t e = p.size() - 1; e > 0; --e) p[e] = 0.5 * p[e] + sign * p[e - 1];
      p[0] *= 0.5;
    };
    for (int a = 0; a < i; ++a) times(1.0);
    for (int a = i; a < d; ++a) times(-1.0);
    double binomial = 1.0;
    for (int a = 0; a < i; ++a) binomial = binomial * (d - a) / (a + 1);
    const size_t row = static_cast<size_t>(i) * static_cast<size_t>(d + 1);
    for (int e = 0; e <= d; ++e) m[row + static_cast<size_t>(e)] = binomial * p[static_cast<size_t>(e)];
  }
  return m;
}

}  // namespace

Dmffd::Dmffd(BernsteinLattice lattice, std::span<const Vec3> points, const DmffdOptions& options)
    : lattice_(std::move(lattice)), options_(options) {
  if (!std::isfinite(options.regularization) || options.regularization < 0.0 || options.regularization >= 1.0)
    throw InputError("DMFFD: regularization must be in [0, 1), got " + std::to_string(options.regularization));
  deg_ = lattice_.cells();
  stride_ = deg_[0] + deg_[1] + deg_[2] + 3;
  const size_t n = points.size();
  params_.resize(n);
  constexpr double tol = 1e-9;
  auto outside = [&](size_t v) { return (params_[v].array() < -tol).any() || (params_[v].array() > 1.0 + tol).any(); };
  for (size_t v = 0; v < n; ++v) {
    if (!finite(points[v])) throw InputError("DMFFD: point " + std::to_string(v) + " is not finite");
    params_[v] = lattice_.parameters(points[v]);  // Eq. 4.2
    if (!options.freeze_outside && outside(v))
      throw InputError("DMFFD: point " + std::to_string(v) +
                       " lies outside the lattice box; enlarge the box or its padding");
  }
  // The Bernstein values per point (independent: on every core).
  basis_.assign(n * static_cast<size_t>(stride_), 0.0);
  frozen_.assign(n, 0);
  parallel_for(
      static_cast<int>(n),
      [&](int i) {
        const auto v = static_cast<size_t>(i);
        if (outside(v)) {
          frozen_[v] = 1;
          return;  // zero weights: never moves
        }
        const Vec3& stu = params_[v];
        double* b = basis_.data() + v * static_cast<size_t>(stride_);
        bernstein_values(deg_[0], stu.x(), b);
        bernstein_values(deg_[1], stu.y(), b + deg_[0] + 1);
        bernstein_values(deg_[2], stu.z(), b + deg_[0] + deg_[1] + 2);
      },
      4096);
  rest_ = lattice_.rest_control_points();
  if (std::max({deg_[0], deg_[1], deg_[2]}) <= kMaxHornerDegree) {
    for (int a = 0; a < 3; ++a) {
      to_powers_[a] = centred_powers(deg_[a]);
      centred_[a].assign(n + kPowerLanes, 0.0);  // padded: a group of lanes past the end reads zeros
      for (size_t v = 0; v < n; ++v) centred_[a][v] = params_[v][a] - 0.5;
    }
  }
}

DragResult Dmffd::drag(std::span<const int> handles, std::span<const Vec3> displacements, std::vector<Vec3>& points) {
  if (handles.size() != displacements.size())
    throw InputError("DMFFD: " + std::to_string(handles.size()) + " handles but " +
                     std::to_string(displacements.size()) + " displacements");
  if (points.size() != params_.size())
    throw InputError("DMFFD: " + std::to_string(points.size()) + " points passed, " + std::to_string(params_.size()) +
                     " bound");
  const int nv = num_points();
  for (size_t a = 0; a < handles.size(); ++a) {
    if (handles[a] < 0 || handles[a] >= nv)
      throw InputError("DMFFD: handle " + std::to_string(handles[a]) + " is not a bound point (0.." +
                       std::to_string(nv - 1) + ")");
    if (!finite(displacements[a]))
      throw InputError("DMFFD: the displacement of handle " + std::to_string(a) + " is not finite");
  }
  DragResult result;
  const int k = static_cast<int>(handles.size());
  result.handles = k;
  if (k == 0) return result;

  const int st = stride_;
  const int np = lattice_.num_control_points();
  hbasis_.resize(static_cast<size_t>(k) * st);
  for (int a = 0; a < k; ++a)
    std::copy_n(basis_.data() + static_cast<size_t>(handles[a]) * st, st, hbasis_.data() + static_cast<size_t>(a) * st);

  Eigen::MatrixXd dv(k, 3);
  for (int a = 0; a < k; ++a) dv.row(a) = displacements[a].transpose();

  dp_.assign(static_cast<size_t>(np), Vec3::Zero());
  Eigen::MatrixXd achieved;
  if (k <= np)
    solve_by_kernel(k, dv, result, achieved);
  else
    solve_by_qr(k, dv, result, achieved);
  for (int a = 0; a < k; ++a)
    result.max_handle_error = std::max(result.max_handle_error, (achieved.row(a) - dv.row(a)).norm());
  lattice_.add_to_control_points(dp_);  // P = P + ΔP
  if (result.rank == 0) return result;

  // Points: the kernel route costs ~k·(stride+8) per point, the ΔP route ~3·#P.
  const int sy = deg_[1] + 1, sz = deg_[2] + 1;
  const bool kernel_route = k <= np && static_cast<long>(k) * (st + 8) <= 3L * (np + sy * sz + sz);
  if (kernel_route && k <= kMaxPowerHandles && !centred_[0].empty())
    drag_by_powers(k, points);
  else if (kernel_route && k <= 2)
    drag_by_kernel_pointwise(k, points);
  else if (kernel_route)
    drag_by_kernel_blocks(k, points);
  else
    drag_by_control_points(points);
  return result;
}

void Dmffd::solve_by_kernel(int k, const Eigen::MatrixXd& dv, DragResult& result, Eigen::MatrixXd& achieved) {
  const int sx = deg_[0] + 1, sy = deg_[1] + 1, sz = deg_[2] + 1, st = stride_;
  const double* hb = hbasis_.data();
  // G = B_h B_hᵀ from the separable kernel K(a,b) = Π_axis Σ_i b_i(s_a) b_i(s_b).
  Eigen::MatrixXd g(k, k);
  for (int a = 0; a < k; ++a) {
    const double* ha = hb + static_cast<size_t>(a) * st;
    for (int b = 0; b <= a; ++b) {
      const double* hq = hb + static_cast<size_t>(b) * st;
      g(a, b) = g(b, a) = dot(ha, hq, sx) * dot(ha + sx, hq + sx, sy) * dot(ha + sx + sy, hq + sx + sy, sz);
    }
  }
  const TruncatedPinv gp(g, options_.regularization);
  result.rank = gp.rank;
  Eigen::MatrixXd y = gp.solve(dv);  // y = G⁺ ΔV_h
  y += gp.solve(dv - g * y);         // one step of iterative refinement
  achieved = g * y;
  y_.resize(static_cast<size_t>(k) * 3);
  for (int a = 0; a < k; ++a)
    for (int c = 0; c < 3; ++c) y_[static_cast<size_t>(a) * 3 + c] = y(a, c);
  // ΔP = B_hᵀ y (Eq. 4.5 through the closed form).
  for (int a = 0; a < k; ++a) {
    const double* h = hb + static_cast<size_t>(a) * st;
    const Vec3 ya(y(a, 0), y(a, 1), y(a, 2));
    Vec3* d = dp_.data();
    for (int kk = 0; kk < sz; ++kk)
      for (int j = 0; j < sy; ++j) {
        const Vec3 w = (h[sx + sy + kk] * h[sx + j]) * ya;
        for (int i = 0; i < sx; ++i) *d++ += h[i] * w;
      }
  }
}

void Dmffd::solve_by_qr(int k, const Eigen::MatrixXd& dv, DragResult& result, Eigen::MatrixXd& achieved) {
  const int sx = deg_[0] + 1, sy = deg_[1] + 1, sz = deg_[2] + 1, st = stride_;
  const int np = lattice_.num_control_points();
  const double* hb = hbasis_.data();
  // More handles than control points: ΔP = B_h⁺ ΔV_h = (B_hᵀ B_h)⁺ B_hᵀ ΔV_h, the #P-sized side.
  // B_h (k x #P, column-major, kept between drags) is filled a column at a time: column (i, j, kk) is
  // b_i(s_a) b_j(t_a) b_kk(u_a) over the handles a, so the writes run along memory.
  bh_.resize(k, np);
  column_.resize(k);
  int q = 0;
  for (int kk = 0; kk < sz; ++kk)
    for (int j = 0; j < sy; ++j) {
      for (int a = 0; a < k; ++a) {
        const double* h = hb + static_cast<size_t>(a) * st;
        column_[a] = h[sx + sy + kk] * h[sx + j];
      }
      for (int i = 0; i < sx; ++i, ++q) {
        double* out = bh_.col(q).data();
        for (int a = 0; a < k; ++a) out[a] = hb[static_cast<size_t>(a) * st + i] * column_[a];
      }
    }
  // B_h = Q R by blocked Householder QR in place (no pivoting, so matrix-matrix speed on the tall
  // matrix), then the rank-revealing complete orthogonal decomposition of the #P x #P factor R: Q's
  // columns span B_h's range, so min |B_h x - dV| is min |R x - Q^T dV|, and R has B_h's column norms at
  // every pivoting step and its singular values, so the minimum-norm solution and the truncation are
  // B_h's (never B_h^T B_h, which would square its condition number). Pivots |R_ii| <= sqrt(thr)·|R_00|
  // are treated as zero (the same truncation as σ <= sqrt(thr)·σ_max up to the pivoting's factor).
  const double dim = static_cast<double>(np);
  const Eigen::HouseholderQR<Eigen::Ref<Eigen::MatrixXd>> qr(bh_);
  const Eigen::MatrixXd r = qr.matrixQR().topRows(np).triangularView<Eigen::Upper>();
  const Eigen::MatrixXd qt_dv = (qr.householderQ().adjoint() * dv).topRows(np);
  Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> cod;
  cod.setThreshold(std::sqrt(std::max(options_.regularization, dim * std::numeric_limits<double>::epsilon())));
  cod.compute(r);
  result.rank = static_cast<int>(cod.rank());
  const Eigen::MatrixXd x = result.rank > 0 ? Eigen::MatrixXd(cod.solve(qt_dv)) : Eigen::MatrixXd::Zero(np, 3);
  if (!x.allFinite()) throw SolveError("DMFFD: the least-squares solve of the handle system is not finite");
  // What the handles reach, B_h x = Q [R x; 0] (B_h itself now holds the factorization).
  Eigen::MatrixXd reached = Eigen::MatrixXd::Zero(k, 3);
  reached.topRows(np) = r * x;
  achieved = qr.householderQ() * reached;
  for (int p = 0; p < np; ++p) dp_[static_cast<size_t>(p)] = x.row(p).transpose();
}

namespace {
using RowMat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using StridedMap = Eigen::Map<const RowMat, 0, Eigen::OuterStride<>>;
constexpr int kBlock = 256;  // points per block: the block's scratch stays in L2
}  // namespace

void Dmffd::drag_by_kernel_pointwise(int k, std::vector<Vec3>& points) const {
  const int sx = deg_[0] + 1, sy = deg_[1] + 1, sz = deg_[2] + 1, st = stride_;
  const double* basis = basis_.data();
  const double* hb = hbasis_.data();
  // ΔV(v) = Σ_q K(v, q) y_q, point by point (one or two handles: the interactive drag).
  const double* yv = y_.data();
  for (int v = 0; v < num_points(); ++v) {
    const double* b = basis + static_cast<size_t>(v) * st;
    double d0 = 0.0, d1 = 0.0, d2 = 0.0;
    for (int a = 0; a < k; ++a) {
      const double* h = hb + static_cast<size_t>(a) * st;
      const double w = dot(b, h, sx) * dot(b + sx, h + sx, sy) * dot(b + sx + sy, h + sx + sy, sz);
      d0 += w * yv[3 * static_cast<size_t>(a)];
      d1 += w * yv[3 * static_cast<size_t>(a) + 1];
      d2 += w * yv[3 * static_cast<size_t>(a) + 2];
    }
    points[static_cast<size_t>(v)] += Vec3(d0, d1, d2);  // frozen points have zero weights
  }
}

void Dmffd::drag_by_kernel_blocks(int k, std::vector<Vec3>& points) {
  const int sx = deg_[0] + 1, sy = deg_[1] + 1, sz = deg_[2] + 1, st = stride_, nv = num_points();
  const double* basis = basis_.data();
  const double* hb = hbasis_.data();
  // The same sum by blocks of points as matrix products: K_axis = B_axis,block H_axisᵀ (block × k),
  // W = K_x ∘ K_y ∘ K_z, ΔV_block = W y.
  const StridedMap hx(hb, k, sx, Eigen::OuterStride<>(st));
  const StridedMap hy(hb + sx, k, sy, Eigen::OuterStride<>(st));
  const StridedMap hz(hb + sx + sy, k, sz, Eigen::OuterStride<>(st));
  const Eigen::Map<const RowMat> yv(y_.data(), k, 3);
  for (int v0 = 0; v0 < nv; v0 += kBlock) {
    const int c = std::min(kBlock, nv - v0);
    const double* b = basis + static_cast<size_t>(v0) * st;
    kx_.noalias() = StridedMap(b, c, sx, Eigen::OuterStride<>(st)) * hx.transpose();
    ky_.noalias() = StridedMap(b + sx, c, sy, Eigen::OuterStride<>(st)) * hy.transpose();
    kz_.noalias() = StridedMap(b + sx + sy, c, sz, Eigen::OuterStride<>(st)) * hz.transpose();
    kx_.array() *= ky_.array() * kz_.array();
    dv_block_.noalias() = kx_ * yv;
    for (int r = 0; r < c; ++r) points[static_cast<size_t>(v0) + r] += dv_block_.row(r).transpose();
  }
}

void Dmffd::drag_by_control_points(std::vector<Vec3>& points) {
  const int sx = deg_[0] + 1, sy = deg_[1] + 1, sz = deg_[2] + 1, st = stride_, nv = num_points();
  const double* basis = basis_.data();
  const std::vector<Vec3>& dp = dp_;
  // ΔV(v) = B_v ΔP, Eq. 4.4 applied to ΔP: the x contraction for a block of points as one matrix product
  // T = B_x,block · ΔP(i; j, k, xyz), then the y and z contractions point by point.
  dp_mat_.resize(sx, static_cast<Eigen::Index>(sy) * sz * 3);
  size_t p = 0;  // dp's flat index i + sx * (j + sy * kk): this loop runs in that order
  for (int kk = 0; kk < sz; ++kk)
    for (int j = 0; j < sy; ++j)
      for (int i = 0; i < sx; ++i, ++p)
        for (int cc = 0; cc < 3; ++cc) dp_mat_(i, (j + sy * kk) * 3 + cc) = dp[p][cc];
  for (int v0 = 0; v0 < nv; v0 += kBlock) {
    const int c = std::min(kBlock, nv - v0);
    const double* b = basis + static_cast<size_t>(v0) * st;
    t_.noalias() = StridedMap(b, c, sx, Eigen::OuterStride<>(st)) * dp_mat_;
    for (int r = 0; r < c; ++r) {
      const double* by = b + static_cast<size_t>(r) * st + sx;
      const double* bz = by + sy;
      const double* t = t_.data() + static_cast<size_t>(r) * t_.cols();
      double a0 = 0.0, a1 = 0.0, a2 = 0.0;
      for (int kk = 0; kk < sz; ++kk) {
        double c0 = 0.0, c1 = 0.0, c2 = 0.0;
        for (int j = 0; j < sy; ++j, t += 3) {
          c0 += by[j] * t[0];
          c1 += by[j] * t[1];
          c2 += by[j] * t[2];
        }
        a0 += bz[kk] * c0;
        a1 += bz[kk] * c1;
        a2 += bz[kk] * c2;
      }
      points[static_cast<size_t>(v0) + r] += Vec3(a0, a1, a2);
    }
  }
}

void Dmffd::drag_by_powers(int k, std::vector<Vec3>& points) const {
  assert(k >= 1 && k <= kMaxPowerHandles && !centred_[0].empty());
  // Each handle's kernel factor per axis, K_a(x) = Σ_i b_i(s_h) b_i(1/2 + x), in powers of x.
  constexpr int kMaxTerms = kMaxHornerDegree + 1;
  double coefficients[kMaxPowerHandles][3][kMaxTerms] = {};
  for (int h = 0; h < k; ++h) {
    const double* b = hbasis_.data() + static_cast<size_t>(h) * stride_;
    for (int a = 0, offset = 0; a < 3; offset += deg_[a] + 1, ++a) {
      const int d = deg_[a];
      for (int i = 0; i <= d; ++i) {
        const double* powers = to_powers_[a].data() + static_cast<size_t>(i) * static_cast<size_t>(d + 1);
        for (int e = 0; e <= d; ++e) coefficients[h][a][e] += b[offset + i] * powers[e];
      }
    }
  }
  const double* yv = y_.data();
  // kPowerLanes points at a time as fixed-size Eigen arrays (vectorized), on every core for a large mesh.
  using Lanes = Eigen::Array<double, kPowerLanes, 1>;
  const int nv = num_points();
  auto run = [&](int begin, int end) {
    for (int v0 = begin; v0 < end; v0 += kPowerLanes) {
      Lanes x[3], d[3];
      for (int a = 0; a < 3; ++a) {
        x[a] = Eigen::Map<const Lanes>(centred_[a].data() + v0);
        d[a].setZero();
      }
      for (int h = 0; h < k; ++h) {
        Lanes w = Lanes::Ones();
        for (int a = 0; a < 3; ++a) {
          const double* c = coefficients[h][a];
          Lanes acc = Lanes::Constant(c[deg_[a]]);
          for (int e = deg_[a] - 1; e >= 0; --e) acc = acc * x[a] + c[e];  // Horner
          w *= acc;
        }
        for (int a = 0; a < 3; ++a) d[a] += w * yv[3 * h + a];
      }
      for (int l = 0, lanes = std::min(kPowerLanes, end - v0); l < lanes; ++l) {
        const size_t v = static_cast<size_t>(v0) + l;
        if (!frozen_[v]) points[v] += Vec3(d[0][l], d[1][l], d[2][l]);
      }
    }
  };
  ChunkOptions chunks;
  chunks.chunk = 4096;  // a multiple of kPowerLanes
  // Two threads from about 33k points: measured, they took 50k points from 0.18 to 0.13 ms and gave the
  // molar's 13k (0.055 ms) nothing.
  chunks.min_per_thread = 16384;
  parallel_chunks(nv, run, chunks);
}

Vec3 Dmffd::displacement(int i) const {
  assert(i >= 0 && i < num_points());
  if (frozen_[static_cast<size_t>(i)]) return Vec3::Zero();
  const int sx = deg_[0] + 1, sy = deg_[1] + 1, sz = deg_[2] + 1;
  const double* bx = basis_.data() + static_cast<size_t>(i) * stride_;
  const double* by = bx + sx;
  const double* bz = by + sy;
  const std::vector<Vec3>& p = lattice_.control_points();
  Vec3 out = Vec3::Zero();
  size_t q = 0;
  for (int kk = 0; kk < sz; ++kk)
    for (int j = 0; j < sy; ++j)
      for (int ii = 0; ii < sx; ++ii, ++q) out += (bx[ii] * by[j] * bz[kk]) * (p[q] - rest_[q]);
  return out;
}

}  // namespace crownlink
