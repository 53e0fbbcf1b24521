// The distance field of a union of balls. See ball_field.h.
#include <crownlink/core/exceptions.h>
#include <crownlink/geometry/ball_field.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <string>

namespace crownlink {
namespace {

constexpr int kLeafSize = 8;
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

  // Median split along the box's widest axis, preorder nodes (the left child follows its parent).
  slot_ball_.resize(centres_.size());
  std::iota(slot_ball_.begin(), slot_ball_.end(), 0);
  struct Builder {
    BallField& f;
    void build(int begin, int end, int depth) {
      const int id = static_cast<int>(f.nodes_.size());
      f.nodes_.push_back(Node{{0, 0, 0}, {0, 0, 0}, 0.0, begin, 0, -1});
      Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
      for (int s = begin; s < end; ++s) {
        lo = lo.cwiseMin(f.centres_[f.slot_ball_[s]]);
        hi = hi.cwiseMax(f.centres_[f.slot_ball_[s]]);
      }
      for (int k = 0; k < 3; ++k) {
        f.nodes_[id].lo[k] = lo[k];
        f.nodes_[id].hi[k] = hi[k];
      }
      if (end - begin <= kLeafSize || depth + 1 >= kMaxDepth) {
        f.nodes_[id].count = end - begin;
        return;
      }
      int axis = 0;
      (hi - lo).maxCoeff(&axis);
      const int mid = begin + (end - begin) / 2;
      std::nth_element(f.slot_ball_.begin() + begin, f.slot_ball_.begin() + mid, f.slot_ball_.begin() + end,
                       [&](int a, int b) { return f.centres_[a][axis] < f.centres_[b][axis]; });
      build(begin, mid, depth + 1);
      f.nodes_[id].right = static_cast<int>(f.nodes_.size());
      build(mid, end, depth + 1);
    }
  };
  if (!centres_.empty()) Builder{*this}.build(0, static_cast<int>(centres_.size()), 0);
  slot_xyzr_.resize(4 * centres_.size());
  for (size_t s = 0; s < slot_ball_.size(); ++s)
    for (int k = 0; k < 3; ++k) slot_xyzr_[4 * s + k] = centres_[slot_ball_[s]][k];
  update_max();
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
}

BallField::Nearest BallField::nearest(const Vec3& x, double slack) const {
  Nearest best;
  best.phi = slack;
  int best_slot = -1;
  // Squared distance from x to a node's box (0 inside).
  auto box_d2 = [&](const Node& n) {
    double d2 = 0.0;
    for (int k = 0; k < 3; ++k) {
      const double below = n.lo[k] - x[k], above = x[k] - n.hi[k];
      if (below > 0.0)
        d2 += below * below;
      else if (above > 0.0)
        d2 += above * above;
    }
    return d2;
  };
  // A node can hold a ball with φ < best only if |x − box| − r_max < best (squared, without a root).
  auto may_beat = [&](const Node& n, double d2) {
    const double reach = best.phi + n.r_max;
    return reach > 0.0 && d2 < reach * reach;
  };
  struct Entry {
    int node;
    double d2;
  };
  Entry stack[kMaxDepth + 2];
  int top = 0;
  if (!nodes_.empty()) stack[top++] = {0, box_d2(nodes_[0])};
  while (top > 0) {
    const Entry e = stack[--top];
    const Node& n = nodes_[static_cast<size_t>(e.node)];
    if (!may_beat(n, e.d2)) continue;
    if (n.count > 0) {
      for (int s = n.first; s < n.first + n.count; ++s) {
        const double* c = &slot_xyzr_[4 * static_cast<size_t>(s)];
        const double reach = best.phi + c[3];
        if (reach < 0.0) continue;
        const double dx = x[0] - c[0], dy = x[1] - c[1], dz = x[2] - c[2];
        const double d2 = dx * dx + dy * dy + dz * dz;
        if (d2 > reach * reach) continue;
        const double f = std::sqrt(d2) - c[3];
        // Ties go to the lower ball index: the answer does not depend on the tree's order.
        if (f < best.phi || (f == best.phi && best_slot >= 0 && slot_ball_[s] < slot_ball_[best_slot])) {
          best.phi = f;
          best_slot = s;
        }
      }
      continue;
    }
    const int l = e.node + 1, r = n.right;
    const double dl = box_d2(nodes_[static_cast<size_t>(l)]), dr = box_d2(nodes_[static_cast<size_t>(r)]);
    if (dl <= dr) {  // the nearer child is pushed last, so visited first
      stack[top++] = {r, dr};
      stack[top++] = {l, dl};
    } else {
      stack[top++] = {l, dl};
      stack[top++] = {r, dr};
    }
  }
  if (best_slot >= 0) {
    best.found = true;
    best.centre = centres_[static_cast<size_t>(slot_ball_[static_cast<size_t>(best_slot)])];
  } else {
    best.phi = std::max(slack, 0.0);  // a lower bound: x is in no ball, nor within slack of one
  }
  return best;
}

bool BallField::project(Vec3& x, double slack, double tol) const {
  for (int step = 0; step < 32; ++step) {
    const Nearest n = nearest(x, slack);
    if (!n.found) return false;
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
