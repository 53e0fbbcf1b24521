#include <crownlink/core/exceptions.h>
#include <crownlink/deform/dmffd_reference.h>

#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace crownlink {

namespace {

bool finite(const Vec3& v) {
  return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z());
}

double binomial(int n, int i) {
  double c = 1.0;
  for (int r = 1; r <= i; ++r) c = c * (n - i + r) / r;
  return c;
}

// C(n,i) (1-s)^(n-i) s^i, the factors of Eq. 4.4, literally.
double bernstein(int n, int i, double s) {
  return binomial(n, i) * std::pow(1.0 - s, n - i) * std::pow(s, i);
}

}  // namespace

DmffdReference::DmffdReference(BernsteinLattice lattice, std::span<const Vec3> points, const DmffdOptions& options)
    : lattice_(std::move(lattice)), options_(options) {
  if (!std::isfinite(options.regularization) || options.regularization < 0.0 || options.regularization >= 1.0)
    throw InputError("DMFFD: regularization must be in [0, 1), got " + std::to_string(options.regularization));
  const auto [l, m, n] = lattice_.cells();
  const Eigen::Index nv = static_cast<Eigen::Index>(points.size());
  b_.setZero(nv, lattice_.num_control_points());
  frozen_.assign(points.size(), 0);
  constexpr double tol = 1e-9;
  for (Eigen::Index v = 0; v < nv; ++v) {
    const Vec3& p = points[static_cast<size_t>(v)];
    if (!finite(p)) throw InputError("DMFFD: point " + std::to_string(v) + " is not finite");
    const Vec3 stu = lattice_.parameters(p);  // Eq. 4.2
    if ((stu.array() < -tol).any() || (stu.array() > 1.0 + tol).any()) {
      if (!options.freeze_outside)
        throw InputError("DMFFD: point " + std::to_string(v) +
                         " lies outside the lattice box; enlarge the box or its padding");
      frozen_[static_cast<size_t>(v)] = 1;
      continue;
    }
    double bs[65] = {}, bt[65] = {}, bu[65] = {};  // the binomial factors of Eq. 4.4, per axis
    for (int i = 0; i <= l; ++i) bs[i] = bernstein(l, i, stu.x());
    for (int j = 0; j <= m; ++j) bt[j] = bernstein(m, j, stu.y());
    for (int k = 0; k <= n; ++k) bu[k] = bernstein(n, k, stu.z());
    for (int k = 0; k <= n; ++k)
      for (int j = 0; j <= m; ++j)
        for (int i = 0; i <= l; ++i)  // Eq. 4.4
          b_(v, lattice_.index(i, j, k)) = bs[i] * bt[j] * bu[k];
  }
}

DragResult DmffdReference::drag(std::span<const int> handles, std::span<const Vec3> displacements,
                                std::vector<Vec3>& points) {
  if (handles.size() != displacements.size())
    throw InputError("DMFFD: " + std::to_string(handles.size()) + " handles but " +
                     std::to_string(displacements.size()) + " displacements");
  if (points.size() != static_cast<size_t>(b_.rows()))
    throw InputError("DMFFD: " + std::to_string(points.size()) + " points passed, " + std::to_string(b_.rows()) +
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
  const Eigen::Index k = static_cast<Eigen::Index>(handles.size());
  result.handles = static_cast<int>(k);
  if (k == 0) return result;
  const Eigen::Index np = b_.cols();

  Eigen::MatrixXd bh(k, np), dv(k, 3);
  for (Eigen::Index a = 0; a < k; ++a) {
    bh.row(a) = b_.row(handles[static_cast<size_t>(a)]);
    dv.row(a) = displacements[static_cast<size_t>(a)].transpose();
  }
  // Eq. 4.5: ΔP = B_h⁺ ΔV_h, B_h⁺ from the SVD with the truncation of DmffdOptions::regularization.
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(bh, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const double dim = static_cast<double>(std::min(k, np));
  svd.setThreshold(std::sqrt(std::max(options_.regularization, dim * std::numeric_limits<double>::epsilon())));
  result.rank = static_cast<int>(svd.rank());
  Eigen::MatrixXd dp = Eigen::MatrixXd::Zero(np, 3);
  if (result.rank > 0) dp = svd.solve(dv);
  const Eigen::MatrixXd achieved = bh * dp;
  for (Eigen::Index a = 0; a < k; ++a)
    result.max_handle_error = std::max(result.max_handle_error, (achieved.row(a) - dv.row(a)).norm());

  // P = P + ΔP, then V = B P for every point (Eq. 4.4 in matrix form).
  std::vector<Vec3> p = lattice_.control_points();
  Eigen::MatrixXd pm(np, 3);
  for (Eigen::Index q = 0; q < np; ++q) {
    p[static_cast<size_t>(q)] += dp.row(q).transpose();
    pm.row(q) = p[static_cast<size_t>(q)].transpose();
  }
  lattice_.set_control_points(std::move(p));
  const Eigen::MatrixXd v = b_ * pm;
  for (int i = 0; i < nv; ++i)
    if (!frozen_[static_cast<size_t>(i)]) points[static_cast<size_t>(i)] = v.row(i).transpose();
  return result;
}

}  // namespace crownlink
