#include <crownlink/core/exceptions.h>
#include <crownlink/deform/bernstein_lattice.h>

#include <Eigen/Geometry>

#include <cassert>
#include <cmath>
#include <string>

namespace crownlink {

void bernstein_values(int degree, double s, double* out) {
  assert(degree >= 0);
  // de Casteljau: raise the degree one step at a time, b_i^(d) = (1-s) b_i^(d-1) + s b_(i-1)^(d-1).
  // Equals C(d,i) (1-s)^(d-i) s^i of Eq. 4.4 exactly in exact arithmetic.
  const double r = 1.0 - s;
  out[0] = 1.0;
  for (int d = 1; d <= degree; ++d) {
    out[d] = s * out[d - 1];
    for (int i = d - 1; i >= 1; --i) out[i] = r * out[i] + s * out[i - 1];
    out[0] *= r;
  }
}

namespace {

bool finite(const Vec3& v) {
  return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z());
}

const char* axis_name(int a) {
  return a == 0 ? "X" : (a == 1 ? "Y" : "Z");
}

}  // namespace

BernsteinLattice::BernsteinLattice(const LocalFrame& frame, const LocalBox& box, const LatticeOptions& options)
    : frame_(frame), cells_(options.cells) {
  for (int a = 0; a < 3; ++a)
    if (cells_[a] < 1 || cells_[a] > 64)
      throw InputError("lattice: cells along " + std::string(axis_name(a)) + " is " + std::to_string(cells_[a]) +
                       "; it must be between 1 and 64");
  if (!std::isfinite(options.padding) || options.padding < 0.0)
    throw InputError("lattice: padding must be a finite number of mm >= 0, got " + std::to_string(options.padding));
  if (!finite(box.min) || !finite(box.max)) throw InputError("lattice: the bounding box has a non-finite corner");
  for (int a = 0; a < 3; ++a)
    if (!(box.max[a] > box.min[a]))
      throw InputError("lattice: the bounding box has a zero or negative extent along " + std::string(axis_name(a)) +
                       " (" + std::to_string(box.max[a] - box.min[a]) + " mm)");
  if (!finite(frame.origin) || !finite(frame.x) || !finite(frame.y) || !finite(frame.z))
    throw InputError("lattice: the local frame is not finite");
  const Vec3* ax[3] = {&frame.x, &frame.y, &frame.z};
  for (int a = 0; a < 3; ++a) {
    if (std::abs(ax[a]->norm() - 1.0) > 1e-6)
      throw InputError("lattice: the frame's " + std::string(axis_name(a)) + " axis is not a unit vector");
    for (int b = a + 1; b < 3; ++b)
      if (std::abs(ax[a]->dot(*ax[b])) > 1e-6) throw InputError("lattice: the frame's axes are not orthogonal");
  }

  box_.min = box.min - Vec3::Constant(options.padding);
  box_.max = box.max + Vec3::Constant(options.padding);
  const Vec3 e = box_.extent();
  x0_ = frame_.to_world(box_.min);
  axes_ = {e.x() * frame_.x, e.y() * frame_.y, e.z() * frame_.z};
  // Eq. 4.2: s = (T x U).(V - X0) / ((T x U).S), t = (S x U).(V - X0) / ((S x U).T),
  // u = (S x T).(V - X0) / ((S x T).U). Precompute the three dual vectors.
  const Vec3& S = axes_[0];
  const Vec3& T = axes_[1];
  const Vec3& U = axes_[2];
  const Vec3 tu = T.cross(U), su = S.cross(U), st = S.cross(T);
  dual_ = {tu / tu.dot(S), su / su.dot(T), st / st.dot(U)};
  control_points_ = rest_control_points();
}

Vec3 BernsteinLattice::parameters(const Vec3& world) const {
  const Vec3 d = world - x0_;
  return {dual_[0].dot(d), dual_[1].dot(d), dual_[2].dot(d)};  // Eq. 4.2
}

std::vector<Vec3> BernsteinLattice::rest_control_points() const {
  const int l = cells_[0], m = cells_[1], n = cells_[2];
  std::vector<Vec3> p(static_cast<size_t>((l + 1) * (m + 1) * (n + 1)));
  for (int k = 0; k <= n; ++k)
    for (int j = 0; j <= m; ++j)
      for (int i = 0; i <= l; ++i)  // Eq. 4.3
        p[index(i, j, k)] = x0_ + (double(i) / l) * axes_[0] + (double(j) / m) * axes_[1] + (double(k) / n) * axes_[2];
  return p;
}

void BernsteinLattice::set_control_points(std::vector<Vec3> p) {
  if (p.size() != control_points_.size())
    throw InputError("lattice: expected " + std::to_string(control_points_.size()) + " control points, got " +
                     std::to_string(p.size()));
  for (const Vec3& q : p)
    if (!finite(q)) throw InputError("lattice: a control point is not finite");
  control_points_ = std::move(p);
}

void BernsteinLattice::add_to_control_points(std::span<const Vec3> dp) {
  assert(dp.size() == control_points_.size());
  for (size_t q = 0; q < dp.size(); ++q) control_points_[q] += dp[q];
}

void BernsteinLattice::reset() {
  control_points_ = rest_control_points();
}

Vec3 BernsteinLattice::evaluate(const Vec3& stu) const {
  const int l = cells_[0], m = cells_[1], n = cells_[2];
  double bs[65], bt[65], bu[65];
  bernstein_values(l, stu.x(), bs);
  bernstein_values(m, stu.y(), bt);
  bernstein_values(n, stu.z(), bu);
  // Eq. 4.4: V = sum_i b_i(s) [ sum_j b_j(t) [ sum_k b_k(u) P_ijk ] ], summed here innermost over i.
  Vec3 v = Vec3::Zero();
  const Vec3* p = control_points_.data();
  for (int k = 0; k <= n; ++k) {
    Vec3 vk = Vec3::Zero();
    for (int j = 0; j <= m; ++j) {
      Vec3 vj = Vec3::Zero();
      for (int i = 0; i <= l; ++i) vj += bs[i] * p[i];
      p += l + 1;
      vk += bt[j] * vj;
    }
    v += bu[k] * vk;
  }
  return v;
}

}  // namespace crownlink
