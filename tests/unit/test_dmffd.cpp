// Dmffd (closed form) and DmffdReference (dense SVD baseline), Sec. 4.1 Eq. 4.5.
#include <crownlink/core/exceptions.h>
#include <crownlink/deform/dmffd.h>
#include <crownlink/deform/dmffd_reference.h>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

#include "test_helpers.h"

namespace crownlink {
namespace {

LocalFrame tilted_frame() {
  LocalFrame f;
  f.origin = Vec3(1.0, 2.0, -1.0);
  f.z = Vec3(0.2, 0.1, 1.0).normalized();
  f.x = Vec3(1.0, -0.3, 0.0).cross(f.z).normalized();
  f.y = f.z.cross(f.x);
  return f;
}

LocalBox box_of(const std::vector<Vec3>& pts, const LocalFrame& f) {
  LocalBox b{Vec3::Constant(1e300), Vec3::Constant(-1e300)};
  for (const Vec3& p : pts) {
    b.min = b.min.cwiseMin(f.to_local(p));
    b.max = b.max.cwiseMax(f.to_local(p));
  }
  return b;
}

BernsteinLattice lattice_for(const std::vector<Vec3>& pts, std::array<int, 3> cells, double padding = 0.5) {
  const LocalFrame f = tilted_frame();
  return BernsteinLattice(f, box_of(pts, f), {cells, padding});
}

std::vector<int> random_handles(int nv, int k, unsigned seed) {
  std::vector<int> all(static_cast<size_t>(nv));
  std::iota(all.begin(), all.end(), 0);
  std::mt19937 rng(seed);
  std::shuffle(all.begin(), all.end(), rng);
  all.resize(static_cast<size_t>(k));
  return all;
}

std::vector<Vec3> random_moves(int k, double scale, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-scale, scale);
  std::vector<Vec3> d(static_cast<size_t>(k));
  for (Vec3& x : d) x = Vec3(u(rng), u(rng), u(rng));
  return d;
}

double max_norm(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  double m = 0.0;
  for (size_t i = 0; i < a.size(); ++i) m = std::max(m, (a[i] - b[i]).norm());
  return m;
}

TEST(Dmffd, OneHandleLandsExactlyAndLatticeStaysConsistent) {
  const TriMesh mesh = test::hemisphere(5.0, 24, 48);
  Dmffd d(lattice_for(mesh.vertices, {10, 10, 10}), mesh.vertices);
  EXPECT_EQ(d.num_points(), mesh.num_vertices());
  std::vector<Vec3> pts = mesh.vertices;
  const int h = 300;
  const Vec3 move(0.3, -0.2, 0.5);
  const std::vector<int> handles{h};
  const std::vector<Vec3> moves{move};
  const DragResult r = d.drag(handles, moves, pts);
  EXPECT_EQ(r.handles, 1);
  EXPECT_EQ(r.rank, 1);
  EXPECT_LT(r.max_handle_error, 1e-12);
  EXPECT_LT((pts[h] - mesh.vertices[h] - move).norm(), 1e-12);
  // Every point is where the deformed lattice puts it (V = B P, Eq. 4.4), and displacement() agrees.
  double worst = 0.0;
  for (int v = 0; v < mesh.num_vertices(); ++v) {
    worst = std::max(worst, (d.lattice().evaluate(d.parameters(v)) - pts[v]).norm());
    worst = std::max(worst, (d.displacement(v) - (pts[v] - mesh.vertices[v])).norm());
  }
  EXPECT_LT(worst, 1e-12);
  // The drag is local-ish and smooth: far points move less than the handle.
  EXPECT_LT((pts[0] - mesh.vertices[0]).norm(), move.norm());
}

TEST(Dmffd, EmptyDragDoesNothing) {
  const TriMesh mesh = test::icosphere(3.0, 2);
  Dmffd d(lattice_for(mesh.vertices, {4, 4, 4}), mesh.vertices);
  std::vector<Vec3> pts = mesh.vertices;
  const DragResult r = d.drag({}, {}, pts);
  EXPECT_EQ(r.handles, 0);
  EXPECT_EQ(r.rank, 0);
  EXPECT_EQ(max_norm(pts, mesh.vertices), 0.0);
}

// The closed form equals the dense SVD pseudo-inverse of the paper on the same input.
TEST(Dmffd, ClosedFormMatchesDenseSvdBaseline) {
  const TriMesh mesh = test::icosphere(5.0, 4, Vec3(0.5, -0.3, 2.0));  // 2562 vertices
  ASSERT_GE(mesh.num_vertices(), 2000);
  struct Config {
    std::array<int, 3> cells;
    int k;
    double scale;
  };
  const Config configs[] = {{{10, 10, 10}, 1, 0.5}, {{10, 10, 10}, 4, 0.4}, {{6, 6, 6}, 12, 0.3},
                            {{4, 6, 3}, 10, 0.3},   {{5, 5, 5}, 30, 0.2},   {{3, 3, 3}, 100, 0.2}};
  unsigned seed = 1;
  for (const Config& c : configs) {
    SCOPED_TRACE(::testing::Message() << c.cells[0] << "x" << c.cells[1] << "x" << c.cells[2] << " k=" << c.k);
    const BernsteinLattice lat = lattice_for(mesh.vertices, c.cells);
    Dmffd fast(lat, mesh.vertices);
    DmffdReference ref(lat, mesh.vertices);
    std::vector<Vec3> pf = mesh.vertices, pr = mesh.vertices;
    for (int drag = 0; drag < 2; ++drag) {  // two successive drags: incremental vs re-evaluated
      const std::vector<int> h = random_handles(mesh.num_vertices(), c.k, seed++);
      const std::vector<Vec3> dv = random_moves(c.k, c.scale, seed++);
      const DragResult rf = fast.drag(h, dv, pf);
      const DragResult rr = ref.drag(h, dv, pr);
      EXPECT_EQ(rf.rank, rr.rank);
      EXPECT_EQ(rf.handles, c.k);
      const double size = std::max(max_norm(pr, mesh.vertices), 1e-3);
      EXPECT_LT(max_norm(pf, pr), 1e-9 * size);
      EXPECT_LT(max_norm(fast.lattice().control_points(), ref.lattice().control_points()),
                1e-9 * max_norm(ref.lattice().control_points(), lat.control_points()));
      EXPECT_NEAR(rf.max_handle_error, rr.max_handle_error, 1e-9 * size);
    }
  }
}

// The kernel K(a, b) = Π_axis Σ_i b_i(s_a) b_i(s_b) from the de Casteljau values (the oracle of the
// drags with up to 24 handles, which evaluate it in power form).
double kernel_by_values(const BernsteinLattice& lat, const Vec3& a, const Vec3& b) {
  const Vec3 sa = lat.parameters(a), sb = lat.parameters(b);
  double k = 1.0;
  for (int axis = 0; axis < 3; ++axis) {
    const int d = lat.cells()[axis];
    std::vector<double> ba(static_cast<size_t>(d + 1)), bb(static_cast<size_t>(d + 1));
    bernstein_values(d, sa[axis], ba.data());
    bernstein_values(d, sb[axis], bb.data());
    double sum = 0.0;
    for (int i = 0; i <= d; ++i) sum += ba[static_cast<size_t>(i)] * bb[static_cast<size_t>(i)];
    k *= sum;
  }
  return k;
}

TEST(Dmffd, DragsOfUpTo24HandlesMoveEveryPointByTheKernel) {
  // ΔV(v) = Σ_h K(v, h) y_h with y = G⁻¹ ΔV_h, G_ab = K(a, b): on a mesh large enough for the drag to
  // run on two threads, with a frozen point, on the crown's lattice, on the largest degree the power
  // form takes (16) and on one above it (17: the Bernstein values' route), mixed degrees too.
  TriMesh mesh = test::icosphere(6.0, 7, Vec3(0.3, -0.2, 1.0));  // 163,842 vertices
  ASSERT_GT(mesh.num_vertices(), 2 * 32768);
  std::vector<Vec3> pts = mesh.vertices;
  pts.emplace_back(100, 0, 0);  // outside: frozen
  const int out = static_cast<int>(pts.size()) - 1;
  DmffdOptions o;
  o.freeze_outside = true;
  for (const std::array<int, 3> cells : {std::array<int, 3>{10, 10, 10}, {16, 16, 16}, {17, 17, 17}, {16, 3, 9}}) {
    SCOPED_TRACE(::testing::Message() << cells[0] << "x" << cells[1] << "x" << cells[2]);
    const BernsteinLattice lat = lattice_for(mesh.vertices, cells);
    Dmffd d(lat, pts, o);  // the drags follow each other: each is incremental, by the binding's kernel
    std::vector<Vec3> moved = pts;
    for (const int k : {1, 2, 5, 24}) {
      SCOPED_TRACE(::testing::Message() << k << " handles");
      const std::vector<Vec3> before = moved;
      std::vector<int> h;
      h.reserve(static_cast<size_t>(k));
      for (int a = 0; a < k; ++a) h.push_back(1234 + a * (out - 1234) / k);  // spread over the sphere
      const std::vector<Vec3> dv = random_moves(k, 0.3, 7);
      const DragResult r = d.drag(h, dv, moved);
      ASSERT_EQ(r.rank, k);
      Eigen::MatrixXd g(k, k), rhs(k, 3);
      for (int a = 0; a < k; ++a) {
        rhs.row(a) = dv[static_cast<size_t>(a)].transpose();
        for (int b = 0; b < k; ++b) g(a, b) = kernel_by_values(lat, pts[h[a]], pts[h[b]]);
      }
      const Eigen::MatrixXd y = g.ldlt().solve(rhs);
      double worst = 0.0;
      for (int v = 0; v < out; v += 211) {  // every lane of a group of 16, every chunk
        Vec3 expected = Vec3::Zero();
        for (int a = 0; a < k; ++a) expected += kernel_by_values(lat, pts[v], pts[h[a]]) * y.row(a).transpose();
        worst = std::max(worst, (moved[v] - before[v] - expected).norm());
      }
      EXPECT_LT(worst, 1e-12);
      for (int a = 0; a < k; ++a) EXPECT_LT((moved[h[a]] - before[h[a]] - dv[static_cast<size_t>(a)]).norm(), 1e-12);
      EXPECT_EQ(moved[out], pts[out]);
    }
  }
}

// k = 200 handles on a 3x3x3 lattice (64 control points): more handles than unknowns.
TEST(Dmffd, ManyHandlesWithAffineTargetsAreReproducedExactly) {
  const TriMesh mesh = test::icosphere(4.0, 3);  // 642 vertices
  const BernsteinLattice lat = lattice_for(mesh.vertices, {3, 3, 3});
  ASSERT_EQ(lat.num_control_points(), 64);
  Dmffd d(lat, mesh.vertices);
  Eigen::Matrix3d a;
  a << 1.05, 0.02, -0.01, 0.03, 0.97, 0.04, -0.02, 0.01, 1.1;
  const Vec3 t(0.1, -0.2, 0.3);
  const std::vector<int> h = random_handles(mesh.num_vertices(), 200, 7);
  std::vector<Vec3> dv;
  dv.reserve(h.size());
  for (int v : h) dv.emplace_back(a * mesh.vertices[v] + t - mesh.vertices[v]);
  std::vector<Vec3> pts = mesh.vertices;
  const DragResult r = d.drag(h, dv, pts);
  EXPECT_EQ(r.handles, 200);
  // Points on a sphere leave an 8-dimensional null space: (|x − c|² − r²)·(any trilinear polynomial) is
  // tricubic and vanishes on the sphere, so rank(B_h) = 64 − 8.
  EXPECT_EQ(r.rank, 56);
  EXPECT_LT(r.max_handle_error, 1e-9);
  // The lattice reproduces affine maps, so every point (not only the handles) lands on A v + t.
  for (int v = 0; v < mesh.num_vertices(); ++v) EXPECT_LT((pts[v] - (a * mesh.vertices[v] + t)).norm(), 1e-9);
}

TEST(Dmffd, ManyHandlesWithInconsistentTargetsGiveTheBaselineLeastSquares) {
  const TriMesh mesh = test::icosphere(4.0, 3);
  const BernsteinLattice lat = lattice_for(mesh.vertices, {3, 3, 3});
  Dmffd fast(lat, mesh.vertices);
  DmffdReference ref(lat, mesh.vertices);
  const std::vector<int> h = random_handles(mesh.num_vertices(), 200, 11);
  const std::vector<Vec3> dv = random_moves(200, 0.3, 12);
  std::vector<Vec3> pf = mesh.vertices, pr = mesh.vertices;
  const DragResult rf = fast.drag(h, dv, pf);
  const DragResult rr = ref.drag(h, dv, pr);
  EXPECT_GT(rf.max_handle_error, 1e-3);  // really inconsistent
  EXPECT_NEAR(rf.max_handle_error, rr.max_handle_error, 1e-9);
  double res_f = 0.0, res_r = 0.0;
  for (size_t a = 0; a < h.size(); ++a) {
    res_f += (pf[h[a]] - mesh.vertices[h[a]] - dv[a]).squaredNorm();
    res_r += (pr[h[a]] - mesh.vertices[h[a]] - dv[a]).squaredNorm();
  }
  EXPECT_NEAR(res_f, res_r, 1e-9 * res_r);
  EXPECT_LT(max_norm(pf, pr), 1e-9);
  // Least squares: any perturbation of P increases the residual; checked through the normal equations,
  // B_hᵀ r = 0, using the dense rows of the baseline.
  Eigen::MatrixXd r(h.size(), 3);
  for (size_t a = 0; a < h.size(); ++a) r.row(a) = (pf[h[a]] - mesh.vertices[h[a]] - dv[a]).transpose();
  Eigen::MatrixXd bh(h.size(), 64);
  for (size_t a = 0; a < h.size(); ++a) bh.row(a) = ref.basis_matrix().row(h[a]);
  EXPECT_LT((bh.transpose() * r).norm(), 1e-9);
}

TEST(Dmffd, CoincidentHandlesAverageWithoutBlowUp) {
  const TriMesh mesh = test::icosphere(4.0, 3);
  std::vector<Vec3> pts0 = mesh.vertices;
  pts0.emplace_back(mesh.vertices[5] + Vec3(1e-10, -2e-10, 1e-10));  // nearly identical to vertex 5
  const int near = static_cast<int>(pts0.size()) - 1;
  const Vec3 d1(0.4, 0.0, 0.0), d2(0.0, 0.0, 0.6);
  for (auto cells : {std::array<int, 3>{10, 10, 10}, std::array<int, 3>{3, 3, 3}}) {
    Dmffd d(lattice_for(pts0, cells), pts0);
    std::vector<Vec3> pts = pts0;
    // The same point twice with different targets.
    const std::vector<int> same{5, 5};
    const std::vector<Vec3> moves{d1, d2};
    DragResult r = d.drag(same, moves, pts);
    EXPECT_EQ(r.rank, 1);
    EXPECT_LT((pts[5] - pts0[5] - 0.5 * (d1 + d2)).norm(), 1e-12);
    EXPECT_NEAR(r.max_handle_error, (0.5 * (d2 - d1)).norm(), 1e-12);
    // Nearly identical points, different targets, plus a distinct handle: the near pair averages.
    const std::vector<int> near_pair{5, near, 100};
    const std::vector<Vec3> moves3{d1, d2, Vec3(0, 0.2, 0)};
    pts = pts0;
    d.lattice().reset();
    Dmffd fresh(lattice_for(pts0, cells), pts0);
    r = fresh.drag(near_pair, moves3, pts);
    EXPECT_EQ(r.rank, 2);
    for (const Vec3& p : pts) ASSERT_TRUE(p.allFinite());
    EXPECT_LT((pts[5] - pts0[5] - 0.5 * (d1 + d2)).norm(), 1e-6);
    EXPECT_LT((pts[near] - pts0[near] - 0.5 * (d1 + d2)).norm(), 1e-6);
    EXPECT_LT((pts[100] - pts0[100] - Vec3(0, 0.2, 0)).norm(), 1e-6);
    // No blow-up: nothing moves much further than the largest request.
    EXPECT_LT(max_norm(pts, pts0), 2.0);
  }
}

TEST(Dmffd, RankDeficientHandlesOnAPlaneMatchBaseline) {
  // A flat grid at z = 0 inside a 3x3x3 lattice whose z range is [-1, 1]: every handle row has the same
  // z factor, so rank(B_h) <= 4·4 = 16 < k = 40 <= 64.
  const TriMesh g = test::grid(6.0, 10);
  const LocalFrame f;
  const BernsteinLattice lat(f, LocalBox{Vec3(0, 0, -0.5), Vec3(6, 6, 0.5)}, {{3, 3, 3}, 0.5});
  Dmffd fast(lat, g.vertices);
  DmffdReference ref(lat, g.vertices);
  const std::vector<int> h = random_handles(g.num_vertices(), 40, 3);
  const std::vector<Vec3> dv = random_moves(40, 0.3, 4);
  std::vector<Vec3> pf = g.vertices, pr = g.vertices;
  const DragResult rf = fast.drag(h, dv, pf);
  const DragResult rr = ref.drag(h, dv, pr);
  EXPECT_EQ(rf.rank, 16);
  EXPECT_EQ(rr.rank, 16);
  EXPECT_LT(max_norm(pf, pr), 1e-9);
  EXPECT_LT(max_norm(fast.lattice().control_points(), ref.lattice().control_points()), 1e-9);
  EXPECT_NEAR(rf.max_handle_error, rr.max_handle_error, 1e-9);
}

TEST(Dmffd, UpdateIsIncrementalOnChangedPoints) {
  const TriMesh mesh = test::icosphere(3.0, 2);
  Dmffd d(lattice_for(mesh.vertices, {5, 5, 5}), mesh.vertices);
  std::vector<Vec3> pts = mesh.vertices;
  pts[7] += Vec3(0.01, 0.02, 0.03);  // someone else moved it
  const std::vector<int> h{3};
  const std::vector<Vec3> dv{Vec3(0, 0, 0.2)};
  d.drag(h, dv, pts);
  EXPECT_LT((pts[7] - (mesh.vertices[7] + Vec3(0.01, 0.02, 0.03) + d.displacement(7))).norm(), 1e-13);
  EXPECT_LT((pts[3] - mesh.vertices[3] - Vec3(0, 0, 0.2)).norm(), 1e-12);
}

TEST(Dmffd, OutsidePointsThrowOrFreeze) {
  const TriMesh mesh = test::icosphere(3.0, 2);
  const BernsteinLattice lat = lattice_for(mesh.vertices, {4, 4, 4});
  std::vector<Vec3> pts = mesh.vertices;
  pts.emplace_back(100, 0, 0);
  EXPECT_THROW(Dmffd(lat, pts), InputError);
  EXPECT_THROW(DmffdReference(lat, pts), InputError);
  DmffdOptions o;
  o.freeze_outside = true;
  Dmffd d(lat, pts, o);
  DmffdReference ref(lat, pts, o);
  const int out = static_cast<int>(pts.size()) - 1;
  EXPECT_TRUE(d.frozen(out));
  EXPECT_FALSE(d.frozen(0));
  std::vector<Vec3> pf = pts, pr = pts;
  const std::vector<int> h{0, out};
  const std::vector<Vec3> dv{Vec3(0.1, 0, 0), Vec3(0, 1, 0)};
  const DragResult r = d.drag(h, dv, pf);
  ref.drag(h, dv, pr);
  EXPECT_EQ(r.rank, 1);
  EXPECT_EQ(pf[out], pts[out]);
  EXPECT_EQ(pr[out], pts[out]);
  EXPECT_NEAR(r.max_handle_error, 1.0, 1e-12);
  EXPECT_LT((pf[0] - pts[0] - Vec3(0.1, 0, 0)).norm(), 1e-12);
  EXPECT_LT(max_norm(pf, pr), 1e-9);
}

TEST(Dmffd, ManyPointsBindOnEveryCoreAsOneLoopDoes) {
  // Enough points for the binding to run on several threads: outside points far apart in the order, the
  // message naming the first of them, the frozen flags exactly theirs, a lattice at rest moving nothing,
  // and a drag equal to the reference implementation's everywhere.
  const TriMesh mesh = test::icosphere(3.0, 5);  // 10,242 vertices
  ASSERT_GT(mesh.num_vertices(), 10000);
  const BernsteinLattice lat = lattice_for(mesh.vertices, {6, 6, 6});
  std::vector<Vec3> pts = mesh.vertices;
  pts[500] = Vec3(100, 0, 0);
  pts[9000] = Vec3(0, -100, 0);
  try {
    Dmffd d(lat, pts);
    ADD_FAILURE() << "points outside the lattice were bound";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("point 500 lies outside"), std::string::npos) << e.what();
  }
  DmffdOptions o;
  o.freeze_outside = true;
  Dmffd d(lat, pts, o);
  DmffdReference ref(lat, pts, o);
  int frozen = 0;
  for (int i = 0; i < d.num_points(); ++i) {
    frozen += d.frozen(i);
    EXPECT_EQ(d.displacement(i), Vec3::Zero()) << i;
  }
  EXPECT_EQ(frozen, 2);
  EXPECT_TRUE(d.frozen(500) && d.frozen(9000));
  std::vector<Vec3> pf = pts, pr = pts;
  const std::vector<int> h{0, 4000, 10000};
  const std::vector<Vec3> dv{Vec3(0.1, 0, 0), Vec3(0, 0.2, 0), Vec3(0, 0, -0.1)};
  d.drag(h, dv, pf);
  ref.drag(h, dv, pr);
  EXPECT_LT(max_norm(pf, pr), 1e-9);
  EXPECT_EQ(pf[500], pts[500]);
}

TEST(Dmffd, InputErrors) {
  const TriMesh mesh = test::icosphere(3.0, 1);
  const BernsteinLattice lat = lattice_for(mesh.vertices, {3, 3, 3});
  for (double reg : {-1e-3, 1.0, std::nan("")}) {
    DmffdOptions o;
    o.regularization = reg;
    EXPECT_THROW(Dmffd(lat, mesh.vertices, o), InputError);
    EXPECT_THROW(DmffdReference(lat, mesh.vertices, o), InputError);
  }
  std::vector<Vec3> bad = mesh.vertices;
  bad[2].y() = INFINITY;
  EXPECT_THROW(Dmffd(lat, bad), InputError);
  Dmffd d(lat, mesh.vertices);
  DmffdReference ref(lat, mesh.vertices);
  std::vector<Vec3> pts = mesh.vertices;
  const std::vector<int> one{0}, two{0, 1}, oor{mesh.num_vertices()}, neg{-1};
  const std::vector<Vec3> mv{Vec3(0, 0, 1)}, nan_mv{Vec3(0, std::nan(""), 0)};
  EXPECT_THROW(d.drag(two, mv, pts), InputError);
  EXPECT_THROW(d.drag(oor, mv, pts), InputError);
  EXPECT_THROW(d.drag(neg, mv, pts), InputError);
  EXPECT_THROW(d.drag(one, nan_mv, pts), InputError);
  EXPECT_THROW(ref.drag(two, mv, pts), InputError);
  EXPECT_THROW(ref.drag(oor, mv, pts), InputError);
  EXPECT_THROW(ref.drag(one, nan_mv, pts), InputError);
  std::vector<Vec3> short_pts(3);
  EXPECT_THROW(d.drag(one, mv, short_pts), InputError);
  EXPECT_THROW(ref.drag(one, mv, short_pts), InputError);
  EXPECT_EQ(max_norm(pts, mesh.vertices), 0.0);  // nothing happened
}

}  // namespace
}  // namespace crownlink
