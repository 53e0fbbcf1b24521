// The distance field of a union of balls. See ball_field.h.
#include <crownlink/core/exceptions.h>
#include <crownlink/geometry/ball_field.h>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <string>
#include <thread>
#include <utility>

#include "wide_tree.h"

namespace crownlink {
namespace {

// Balls per leaf: 16 measured 4-5 % faster updates than 8 on the bundled teeth and the technician's crown
// (fewer wide nodes per query near ∂E, where a leaf's balls are near-ties), the same on the others; 32 slower.
constexpr int kLeafSize = 16;
constexpr int kMaxDepth = 64;

}  // namespace

BallField::BallField(std::vector<Vec3> centres, std::vector<double> radii)
    : radii_(std::move(radii)), centres_(std::move(centres)) {
  if (centres_.size() != radii_.size())
    throw InputError("ball field: " + std::to_string(centres_.size()) + " centres but " +
                     std::to_string(radii_.size()) + " radii");
  for (double r : radii_)
    if (!std::isfinite(r) || r < 0) throw InputError("ball field: a radius is negative or not finite");
  for (const Vec3& c : centres_)
    if (!c.allFinite()) throw InputError("ball field: a centre is not finite");

  // Median split along the box's widest axis, preorder nodes (the left child follows its parent). Below
  // the root the two halves are built on two threads into node lists of their own, the right one
  // appended after the left: the same tree as one thread builds.
  slot_ball_.resize(centres_.size());
  std::iota(slot_ball_.begin(), slot_ball_.end(), 0);
  struct Builder {
    BallField& f;
    std::vector<Node>& nodes;
    // Axis: the centres' direction of least spread (the surface normal of a patch of crown vertices).
    void fit_cylinder(Node& n, int begin, int end, const Vec3& centre) {
      Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
      for (int s = begin; s < end; ++s) {
        const Vec3 e = f.centres_[f.slot_ball_[s]] - centre;
        cov += e * e.transpose();
      }
      Vec3 axis = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(cov).eigenvectors().col(0);
      if (!axis.allFinite() || !(axis.norm() > 0.5)) axis = Vec3::UnitX();  // any unit axis is valid
      axis.normalize();
      wide_tree::CylinderFit fit(centre, axis);
      for (int s = begin; s < end; ++s) fit.add(f.centres_[f.slot_ball_[s]]);
      fit.store(n);
    }
    // Appends the node of slots [begin, end) (box and cylinder); returns its index and the middle of
    // its split (-1 for a leaf, whose count is then set).
    std::pair<int, int> make(int begin, int end, int depth) {
      const int id = static_cast<int>(nodes.size());
      nodes.push_back(Node{{0, 0, 0}, {0, 0, 0}, {0, 0, 0}, {1, 0, 0}, 0.0, 0.0, 0.0, begin, 0, -1});
      Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
      for (int s = begin; s < end; ++s) {
        lo = lo.cwiseMin(f.centres_[f.slot_ball_[s]]);
        hi = hi.cwiseMax(f.centres_[f.slot_ball_[s]]);
      }
      for (int k = 0; k < 3; ++k) {
        nodes[id].lo[k] = lo[k];
        nodes[id].hi[k] = hi[k];
      }
      fit_cylinder(nodes[id], begin, end, 0.5 * (lo + hi));
      if (end - begin <= kLeafSize || depth + 1 >= kMaxDepth) {
        nodes[id].count = end - begin;
        return {id, -1};
      }
      int axis = 0;
      (hi - lo).maxCoeff(&axis);
      const int mid = begin + (end - begin) / 2;
      std::nth_element(f.slot_ball_.begin() + begin, f.slot_ball_.begin() + mid, f.slot_ball_.begin() + end,
                       [&](int a, int b) { return f.centres_[a][axis] < f.centres_[b][axis]; });
      return {id, mid};
    }
    void build(int begin, int end, int depth) {
      const auto [id, mid] = make(begin, end, depth);
      if (mid < 0) return;
      build(begin, mid, depth + 1);
      nodes[id].right = static_cast<int>(nodes.size());
      build(mid, end, depth + 1);
    }
  };
  const int n = static_cast<int>(centres_.size());
  if (n > 0) {
    Builder root{*this, nodes_};
    const auto [id, mid] = n < 4096 || std::thread::hardware_concurrency() < 2 ? std::pair{-1, -1} : root.make(0, n, 0);
    if (id < 0) {
      root.build(0, n, 0);
    } else if (mid >= 0) {  // the halves write disjoint slot ranges
      wide_tree::build_halves_on_two_threads(
          nodes_, [&, mid = mid](std::vector<Node>&) { root.build(0, mid, 1); },
          [&, mid = mid](std::vector<Node>& right) {
            Builder{*this, right}.build(mid, n, 1);
          });
    }
  }
  ball_slot_.resize(slot_ball_.size());
  for (size_t s = 0; s < slot_ball_.size(); ++s) ball_slot_[static_cast<size_t>(slot_ball_[s])] = static_cast<int>(s);
  slot_xyzr_.resize(4 * centres_.size());
  for (size_t s = 0; s < slot_ball_.size(); ++s)
    for (int k = 0; k < 3; ++k) slot_xyzr_[4 * s + k] = centres_[slot_ball_[s]][k];
  for (const Vec3& c : centres_) magnitude_ = std::max(magnitude_, c.cwiseAbs().maxCoeff());
  build_wide();
  update_max();
}

void BallField::build_wide() {
  wide_.clear();
  wide_source_.clear();
  if (nodes_.empty() || nodes_[0].count > 0) return;  // one leaf: the balls are tested one by one
  // Each wide node takes its binary node's grandchildren (a child that is a leaf stays one child).
  struct Builder {
    BallField& f;
    int make(int b) {
      const int w = static_cast<int>(f.wide_.size());
      f.wide_.emplace_back();
      f.wide_source_.resize(4 * f.wide_.size(), -1);
      int kids[4];
      const int k = wide_tree::wide_children(f.nodes_, b, kids);
      for (int i = 0; i < 4; ++i) {
        WideNode& wn = f.wide_[static_cast<size_t>(w)];
        wn.child[i] = -1;
        wn.first[i] = wn.count[i] = 0;
        for (int a = 0; a < 3; ++a) {
          wn.lo[a][i] = wn.hi[a][i] = std::numeric_limits<float>::infinity();
          wn.c[a][i] = wn.n[a][i] = 0.0f;
        }
        wn.r_max[i] = wn.tau[i] = wn.rho[i] = 0.0f;
      }
      for (int i = 0; i < k; ++i) {
        f.wide_source_[4 * static_cast<size_t>(w) + static_cast<size_t>(i)] = kids[i];
        const Node& n = f.nodes_[static_cast<size_t>(kids[i])];
        {  // the centres do not move: the cylinders are set once (update_wide() refreshes the radii)
          WideNode& wn = f.wide_[static_cast<size_t>(w)];
          float fc[3], fn[3];
          wide_tree::float_cylinder(n.c, n.n, n.tau, n.rho, fc, fn, wn.tau[i], wn.rho[i]);
          for (int a = 0; a < 3; ++a) {
            wn.c[a][i] = fc[a];
            wn.n[a][i] = fn[a];
          }
        }
        if (n.count > 0) {
          f.wide_[static_cast<size_t>(w)].first[i] = n.first;
          f.wide_[static_cast<size_t>(w)].count[i] = n.count;
        } else {
          const int cw = make(kids[i]);
          f.wide_[static_cast<size_t>(w)].child[i] = cw;
        }
      }
      return w;
    }
  };
  Builder{*this}.make(0);
}

void BallField::update_wide() {
  for (size_t w = 0; w < wide_.size(); ++w) {
    WideNode& wn = wide_[w];
    for (int i = 0; i < 4; ++i) {
      const int b = wide_source_[4 * w + static_cast<size_t>(i)];
      if (b < 0) continue;
      const Node& n = nodes_[static_cast<size_t>(b)];
      for (int k = 0; k < 3; ++k) {
        wn.lo[k][i] = wide_tree::round_down(n.lo[k]);
        wn.hi[k][i] = wide_tree::round_up(n.hi[k]);
      }
      wn.r_max[i] = wide_tree::round_up(n.r_max);
    }
  }
}

void BallField::update_max() {
  for (size_t s = 0; s < slot_ball_.size(); ++s) slot_xyzr_[4 * s + 3] = radii_[slot_ball_[s]];
  // Children follow their parent in preorder: bottom-up is back to front.
  for (int i = static_cast<int>(nodes_.size()) - 1; i >= 0; --i) {
    Node& n = nodes_[i];
    if (n.count > 0) {
      n.r_max = 0.0;
      for (int s = n.first; s < n.first + n.count; ++s) n.r_max = std::max(n.r_max, slot_xyzr_[4 * s + 3]);
    } else {
      n.r_max = std::max(nodes_[i + 1].r_max, nodes_[n.right].r_max);
    }
  }
  update_wide();
}

namespace {
/// φ of the ball c = (x, y, z, r) at p when it may be at most `best` (else +inf): the one formula every
/// query uses, so that a hinted test and the tree's decide alike. The test on squares turns a ball away
/// only beyond a relative margin far above its rounding: a ball whose φ equals `best` (a tie, which the
/// lower index wins) always gets its exact φ.
inline double ball_phi_below(const double* c, const Vec3& p, double best) {
  const double reach = best + c[3];
  if (reach < 0.0) return std::numeric_limits<double>::infinity();
  const double dx = p[0] - c[0], dy = p[1] - c[1], dz = p[2] - c[2];
  const double d2 = dx * dx + dy * dy + dz * dz;
  if (d2 > reach * reach * (1.0 + 1e-12)) return std::numeric_limits<double>::infinity();
  return std::sqrt(d2) - c[3];
}
/// True when a child at squared distance d2 (float, the larger of the distances to its box and to its
/// cylinder) with largest radius r_max may hold a ball with φ below keep_below: d − r_max < keep_below,
/// tested as d2 < (keep_below + r_max)^2 without a square root (whose latency the search waited on).
inline bool may_hold_below(float d2, float r_max, float keep_below) {
  const float t = keep_below + r_max;
  return (t > 0.0f) & (d2 < t * t);
}
/// Pushes onto `stack` every non-empty child of the wide node `w`, each with its squared distance bound
/// and largest radius; the search tests the bound (may_hold_below) when it pops the entry. Testing it
/// before pushing, without a branch, made the stack's top, and so the next pop's loads, wait for the
/// four bounds (square roots); testing it after, with the limit as it is then, expands the same nodes (a
/// child that fails when pushed fails when popped: the limit only falls). Unsorted: with a good hint the
/// search mostly proves the best ball it has, in any order.
template <class WideNode, class Stack>
[[gnu::always_inline]] inline void push_children(const WideNode& w, float px, float py, float pz, Stack& stack) {
  float d2[4];
  for (int i = 0; i < 4; ++i) d2[i] = wide_tree::box_cylinder_bound2(w, i, px, py, pz);  // vectorizes
  for (int i = 0; i < 4; ++i) {
    const bool keep = (w.child[i] >= 0) | (w.count[i] > 0);  // not an empty slot
    stack.push_if(keep, w.child[i] >= 0 ? w.child[i] : w.first[i], w.child[i] >= 0 ? 0 : w.count[i], d2[i], w.r_max[i]);
  }
}
}  // namespace

bool BallField::inside(const Vec3& x, int& hint) const {
  if (hint >= 0 && hint < size() &&
      ball_phi_below(&slot_xyzr_[4 * static_cast<size_t>(ball_slot_[static_cast<size_t>(hint)])], x, 0.0) < 0.0)
    return true;
  const int k = any_ball_holding(x);
  if (k < 0) return false;
  hint = k;
  return true;
}

int BallField::any_ball_holding(const Vec3& x) const {
  // nearest(x, 0) < 0 exactly when some ball's φ, computed as there, is below 0; the traversal skips a
  // child only when its bound proves every ball in it has φ >= 0 (the bound nearest() starts with).
  auto holds = [&](int s) { return ball_phi_below(&slot_xyzr_[4 * static_cast<size_t>(s)], x, 0.0) < 0.0; };
  if (wide_.empty()) {
    for (int s = 0; s < static_cast<int>(slot_ball_.size()); ++s)
      if (holds(s)) return slot_ball_[static_cast<size_t>(s)];
    return -1;
  }
  const double allowance = 4e-6 * (1.0 + magnitude_ + x.cwiseAbs().maxCoeff());
  const float px = static_cast<float>(x[0]), py = static_cast<float>(x[1]), pz = static_cast<float>(x[2]);
  const float keep_below = wide_tree::round_up(allowance);
  // Entries: a wide node (count 0) or a leaf's slots, with its bound, tested when popped (push_children).
  wide_tree::QueryStack<4 * kMaxDepth + 8, /*Radii=*/true> stack;
  stack.push(0, 0, 0.0f, std::numeric_limits<float>::infinity());
  while (stack.top > 0) {
    const int top = --stack.top;
    if (!may_hold_below(stack.d2[top], stack.r[top], keep_below)) continue;
    const int id = stack.id[top], count = stack.count[top];
    if (count > 0) {
      for (int s = id; s < id + count; ++s)
        if (holds(s)) return slot_ball_[static_cast<size_t>(s)];
      continue;
    }
    push_children(wide_[static_cast<size_t>(id)], px, py, pz, stack);
  }
  return -1;
}

BallField::Nearest BallField::nearest(const Vec3& x, double slack, int hint) const {
  Nearest best;
  best.phi = slack;
  int best_slot = -1;
  // Exact test of the ball in slot s (double).
  auto test_slot = [&](int s) {
    const double* c = &slot_xyzr_[4 * static_cast<size_t>(s)];
    const double f = ball_phi_below(c, x, best.phi);
    if (!(f <= best.phi)) return;
    // Ties go to the lower ball index: the answer does not depend on the tree's order.
    if (f < best.phi || (f == best.phi && best_slot >= 0 && slot_ball_[s] < slot_ball_[best_slot])) {
      best.phi = f;
      best_slot = s;
    }
  };
  if (hint >= 0 && hint < size()) test_slot(ball_slot_[static_cast<size_t>(hint)]);
  if (wide_.empty()) {
    for (int s = 0; s < static_cast<int>(slot_ball_.size()); ++s) test_slot(s);
  } else {
    // A child may hold a ball with φ < best only if d − r_max < best, d the larger of x's distances to
    // the child's box and to its cylinder (both hold every centre in it). The float bound is a
    // lower bound less `allowance` (the rounding of the float arithmetic and of x), so a child is
    // skipped only when it provably cannot beat best.
    const double allowance = 4e-6 * (1.0 + magnitude_ + x.cwiseAbs().maxCoeff());
    const float px = static_cast<float>(x[0]), py = static_cast<float>(x[1]), pz = static_cast<float>(x[2]);
    auto limit = [&] { return wide_tree::round_up(best.phi + allowance); };
    auto test_leaf = [&](int first, int count) {
      for (int s = first; s < first + count; ++s) test_slot(s);
    };
    // Entries: a wide node (count 0) or a leaf's slots, with its squared distance bound (see
    // may_hold_below) and its largest radius.
    wide_tree::QueryStack<4 * kMaxDepth + 8, /*Radii=*/true> stack;
    stack.push(0, 0, 0.0f, std::numeric_limits<float>::infinity());  // the root: always visited
    float keep_below = limit();
    while (stack.top > 0) {
      const int top = --stack.top;
      if (!may_hold_below(stack.d2[top], stack.r[top], keep_below)) continue;
      const int id = stack.id[top], count = stack.count[top];
      if (count > 0) {
        test_leaf(id, count);
        keep_below = limit();
        continue;
      }
      push_children(wide_[static_cast<size_t>(id)], px, py, pz, stack);
    }
  }
  if (best_slot >= 0) {
    best.found = true;
    best.ball = slot_ball_[static_cast<size_t>(best_slot)];
    best.centre = centres_[static_cast<size_t>(best.ball)];
  } else {
    best.phi = slack;  // a lower bound: no ball's φ at x is below slack
  }
  return best;
}

bool BallField::project(Vec3& x, double slack, double tol, int* hint) const {
  for (int step = 0; step < 32; ++step) {
    const Nearest n = nearest(x, slack, hint ? *hint : -1);
    if (!n.found) return false;
    if (hint) *hint = n.ball;
    const Vec3 away = x - n.centre;
    const double len = away.norm();
    if (len < 1e-12) return false;
    if (n.phi >= 0) {
      x -= n.phi * away / len;
      return true;
    }
    if (n.phi > -tol) return true;
    x += (-n.phi + 0.25 * tol) * away / len;
  }
  return false;
}

}  // namespace crownlink
