#pragma once
/// @file ball_field.h
/// The distance field of a union of balls, φ(x) = min_k |x − c_k| − r_k (mm): negative inside some
/// ball, zero on the boundary of the union, positive outside it. φ is 1-Lipschitz, which is what makes
/// sphere tracing on it safe. The thickness loop (design/thickness_solve.h) keeps the abutment outside
/// the balls B(c_j, lo_j) around the crown vertices; design/thickness_bound.h asks how close to a crown
/// vertex any such abutment can come.
#include <crownlink/mesh/tri_mesh.h>

#include <vector>

namespace crownlink {

/// φ over #K balls (centres in mm, radii in mm >= 0). Const queries may run on several threads at once.
///
/// The balls sit in a kd-tree whose nodes carry their largest radius; a query visits the nodes (in any
/// order: with a good hint it mostly proves the ball it has) and skips a node when d(x, node) − r_max(node)
/// already reaches the best φ found (or the slack), tested on squares without a square root,
/// d the larger of the distances to the box and to a cylinder around the node's centres: the exact
/// minimum without collecting every ball within r_max + slack.
class BallField {
 public:
  /// Throws InputError when the sizes differ or a centre or radius is not finite.
  BallField(std::vector<Vec3> centres, std::vector<double> radii);

  [[nodiscard]] int size() const { return static_cast<int>(radii_.size()); }
  /// Radius of ball k, mm; after changing radii call update_max() before the next query.
  [[nodiscard]] double& radius(int k) { return radii_[k]; }
  [[nodiscard]] double radius(int k) const { return radii_[k]; }
  /// Centre of ball k, mm.
  [[nodiscard]] const Vec3& centre(int k) const { return centres_[k]; }
  /// Refreshes the tree's per-node largest radii after radius() changed some, O(#K).
  void update_max();

  /// φ(x), exact when negative; otherwise 0 (a lower bound: x is in no ball).
  [[nodiscard]] double operator()(const Vec3& x) const { return nearest(x, 0.0).phi; }

  /// φ(x) and the ball attaining it, exact when φ(x) < `slack` (`found`; of equal balls, the lowest
  /// index); otherwise `phi` = `slack`, a lower bound (φ(x) >= slack), and `centre` is meaningless.
  struct Nearest {
    double phi = 0.0;
    Vec3 centre = Vec3::Zero();
    bool found = false;
    int ball = -1;  ///< the ball attaining φ when `found`
  };
  [[nodiscard]] Nearest nearest(const Vec3& x, double slack) const { return nearest(x, slack, -1); }
  /// The same answer, with ball `hint` tested first (-1 or an index out of range: none): a hint that
  /// holds x deeply (the ball found at a nearby point) lets the search skip most of the tree.
  [[nodiscard]] Nearest nearest(const Vec3& x, double slack, int hint) const;

  /// φ(x) < 0, decided exactly as operator() decides it; `hint` (in/out) names a ball tried first, and
  /// on return a ball found holding x (unchanged when none does; the first found, not necessarily the
  /// deepest). A hint that holds x answers without a search: along a ray or a bisection the points near
  /// each other mostly lie in one ball; otherwise the search ends at the first ball holding x.
  [[nodiscard]] bool inside(const Vec3& x, int& hint) const;

  /// Moves x (within `slack` of the union's boundary) to the boundary: from outside the balls onto the
  /// sphere of the nearest one (exact: every other ball is at least as far); from inside, out of the
  /// deepest ball, one ball at a time (at most 32 steps), until φ > −tol. False when x is more than
  /// `slack` outside every ball or the walk does not settle.
  /// `hint` (may be null; in/out): a ball tried first by the first query, and on return the last ball
  /// found (the one x was moved onto): the next projection of a point near x starts from it.
  bool project(Vec3& x, double slack, double tol, int* hint = nullptr) const;

 private:
  /// A ball whose φ at x is below 0 (the test nearest() makes), or -1 when there is none: the search
  /// ends at the first one found.
  [[nodiscard]] int any_ball_holding(const Vec3& x) const;
  struct Node {
    double lo[3], hi[3];  // box of the node's centres, mm
    // A cylinder holding the centres too (centre c, unit axis n, half-height tau, radius rho, mm): the
    // centres lie on the crown's surface, and on a tilted patch the box is much wider than the patch.
    double c[3], n[3], tau, rho;
    double r_max;      // largest radius in the node, mm
    int first, count;  // leaf: slots [first, first + count); internal: count = 0, children below
    int right;         // internal: index of the right child (the left one follows the node)
  };
  /// The query layout: the binary tree collapsed into 4-wide nodes holding their children's boxes and
  /// largest radii in float (rounded outward), so one visit bounds four children in a few vector
  /// instructions. The balls themselves are tested in double.
  struct WideNode {
    float lo[3][4], hi[3][4], r_max[4];
    float c[3][4], n[3][4], tau[4], rho[4];  // the children's cylinders (float_cylinder: inflated)
    int child[4];  // >= 0: a wide node; -1: a leaf [first, first + count) or an empty slot (count 0)
    int first[4], count[4];
  };
  void build_wide();
  void update_wide();

  std::vector<double> radii_;      // per ball (the caller's order)
  std::vector<Vec3> centres_;      // per ball
  std::vector<int> slot_ball_;     // leaf order -> ball
  std::vector<int> ball_slot_;     // ball -> leaf order
  std::vector<double> slot_xyzr_;  // leaf order: x, y, z, r (kept in step with radii_ by update_max)
  std::vector<Node> nodes_;        // preorder
  std::vector<WideNode> wide_;     // empty when the tree is one leaf
  std::vector<int> wide_source_;   // 4 per wide node: the binary node behind each child (-1: empty)
  double magnitude_ = 0.0;         // largest |coordinate| of a centre, mm (the float allowance)
};

}  // namespace crownlink
