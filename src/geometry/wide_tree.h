#pragma once
// Internal to src/geometry: what the two float-bounded 4-wide query trees (SurfaceDistance's triangle
// hierarchy, BallField's kd-tree) share. Both are a binary tree in preorder (the left child follows its
// parent, `right` indexes the right child, leaves have count > 0) collapsed into 4-wide nodes whose
// children's bounds are floats rounded outward.
#include <crownlink/core/parallel.h>
#include <crownlink/mesh/tri_mesh.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace crownlink::wide_tree {

// The nearest float at most (at least) x: moved by more than half a float ulp first, no branch and no
// nextafter call (a refit converts every bound). Beyond float's range: +-FLT_MAX or +-inf, still on the
// right side of x.
inline float round_down(double x) {
  return static_cast<float>(std::min(x - (std::abs(x) * 0x1p-22 + 1e-30), double{std::numeric_limits<float>::max()}));
}
inline float round_up(double x) {
  return static_cast<float>(std::max(x + (std::abs(x) * 0x1p-22 + 1e-30), -double{std::numeric_limits<float>::max()}));
}

/// A cylinder (centre c, unit axis n, half-height tau, radius rho; doubles) as floats that still hold
/// everything it holds: moving the centre by dc and the axis by dn grows the half-height and the radius
/// by at most dc + 3 R dn, R = sqrt(tau^2 + rho^2) + dc.
inline void float_cylinder(const double c[3], const double n[3], double tau, double rho, float fc[3], float fn[3],
                           float& ftau, float& frho) {
  double dc2 = 0.0, dn2 = 0.0, nn = 0.0;
  for (int k = 0; k < 3; ++k) {
    fc[k] = static_cast<float>(c[k]);
    fn[k] = static_cast<float>(n[k]);
    dc2 += (c[k] - fc[k]) * (c[k] - fc[k]);
    dn2 += (n[k] - fn[k]) * (n[k] - fn[k]);
    nn += static_cast<double>(fn[k]) * fn[k];
  }
  const double dc = std::sqrt(dc2), dn = std::sqrt(dn2) + std::abs(std::sqrt(nn) - 1.0);
  const double grow = dc + 3.0 * (std::sqrt(tau * tau + rho * rho) + dc) * dn;
  ftau = round_up((tau + grow) * (1.0 + 1e-7));
  frho = round_up((rho + grow) * (1.0 + 1e-7));
}

/// The squared distance (float) from p to child i of wide node w, bounded below by the larger of its
/// distances to the child's box (w.lo, w.hi) and to its cylinder (w.c, w.n, w.tau, w.rho), all [3][4] or
/// [4] float arrays. The float rounding is the caller's to allow for.
template <class WideNode>
inline float box_cylinder_bound2(const WideNode& w, int i, float px, float py, float pz) {
  const float bx = std::max(std::max(w.lo[0][i] - px, px - w.hi[0][i]), 0.0f);
  const float by = std::max(std::max(w.lo[1][i] - py, py - w.hi[1][i]), 0.0f);
  const float bz = std::max(std::max(w.lo[2][i] - pz, pz - w.hi[2][i]), 0.0f);
  const float box = bx * bx + by * by + bz * bz;
  const float ex = px - w.c[0][i], ey = py - w.c[1][i], ez = pz - w.c[2][i];
  const float z = ex * w.n[0][i] + ey * w.n[1][i] + ez * w.n[2][i];
  const float dz = std::max(std::abs(z) - w.tau[i], 0.0f);
  const float lx = ex - z * w.n[0][i], ly = ey - z * w.n[1][i], lz = ez - z * w.n[2][i];
  const float dr = std::max(std::sqrt(lx * lx + ly * ly + lz * lz) - w.rho[i], 0.0f);
  return std::max(box, dz * dz + dr * dr);
}

/// The half-height and radius of a cylinder (centre, unit axis) around points given one at a time, and
/// the node fields it sets: c, n, tau, rho with a hair of slack against rounding (relative 1e-9, plus
/// 1e-12 of the coordinates' magnitude).
struct CylinderFit {
  Vec3 centre, axis;
  double tau = 0.0, rho2 = 0.0;

  CylinderFit(const Vec3& c, const Vec3& n) : centre(c), axis(n) {}
  void add(const Vec3& x) {
    const Vec3 e = x - centre;
    const double z = e.dot(axis);
    tau = std::max(tau, std::abs(z));
    rho2 = std::max(rho2, e.squaredNorm() - z * z);
  }
  template <class Node>
  void store(Node& n) const {
    const double pad = 1e-12 * (1.0 + centre.cwiseAbs().maxCoeff());
    for (int k = 0; k < 3; ++k) {
      n.c[k] = centre[k];
      n.n[k] = axis[k];
    }
    n.tau = tau * (1.0 + 1e-9) + pad;
    n.rho = std::sqrt(std::max(rho2, 0.0)) * (1.0 + 1e-9) + pad;
  }
};

/// The children of binary node b in its wide node: its grandchildren (a child that is a leaf stays one
/// child). Writes up to 4 node indices into kids and returns how many.
template <class Node>
int wide_children(const std::vector<Node>& nodes, int b, int kids[4]) {
  int k = 0;
  for (int c : {b + 1, nodes[static_cast<size_t>(b)].right}) {
    const Node& n = nodes[static_cast<size_t>(c)];
    if (n.count > 0) {
      kids[k++] = c;
    } else {
      kids[k++] = c + 1;
      kids[k++] = n.right;
    }
  }
  return k;
}

/// The two subtrees below a preorder tree's root (nodes[0], already made), built on two threads (parallel_for):
/// build_left(nodes) appends the left one to `nodes`, build_right(list) builds the right one into a list
/// of its own, which is then appended with its `right` indices moved: the same tree one thread builds.
/// The two must write disjoint data otherwise. Rethrows the first exception of either.
template <class Node, class BuildLeft, class BuildRight>
void build_halves_on_two_threads(std::vector<Node>& nodes, const BuildLeft& build_left, const BuildRight& build_right) {
  std::vector<Node> right_nodes;
  right_nodes.reserve(nodes.capacity() / 2 + 1);
  parallel_for(
      2,
      [&](int half) {
        if (half == 0)
          build_left(nodes);
        else
          build_right(right_nodes);
      },
      1);
  const int base = static_cast<int>(nodes.size());
  nodes[0].right = base;
  for (Node& r : right_nodes) {
    if (r.right >= 0) r.right += base;
    nodes.push_back(r);
  }
}

/// A query's traversal stack: entries (id, count, d2 and, with Radii, r) in one array per field, each
/// pushed and popped as itself. (An entry struct stored field by field and loaded whole cannot be
/// forwarded from the stores: every pop waited for them to reach the cache.) Capacity is the caller's to
/// bound.
template <int Capacity, bool Radii = false>
struct QueryStack {
  int id[Capacity], count[Capacity];
  float d2[Capacity], r[Radii ? Capacity : 1];
  int top = 0;

  void push(int i, int c, float d, float radius = 0.0f) { push_if(true, i, c, d, radius); }
  /// Writes the entry on top and keeps it only when `keep`, without a branch (an entry not kept is
  /// overwritten by the next).
  void push_if(bool keep, int i, int c, float d, float radius = 0.0f) {
    id[top] = i;
    count[top] = c;
    d2[top] = d;
    if constexpr (Radii) r[top] = radius;
    top += static_cast<int>(keep);
  }
};

/// Inserts e into kept[0, k) ordered by descending key(e) and increments k: pushed onto a stack in that
/// order, the nearest child is visited next.
template <class Entry, class Key>
void insert_farthest_first(Entry* kept, int& k, const Entry& e, Key key) {
  int j = k++;
  while (j > 0 && key(kept[j - 1]) < key(e)) {
    kept[j] = kept[j - 1];
    --j;
  }
  kept[j] = e;
}

}  // namespace crownlink::wide_tree
