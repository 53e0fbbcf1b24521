#include <crownlink/core/exceptions.h>
#include <crownlink/geometry/closest_point.h>
#include <crownlink/mesh/mesh_topology.h>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <random>
#include <string>

#include "test_helpers.h"

using namespace crownlink;

namespace {

/// Independent reference: the plane projection when it falls inside, else the best of the three edges.
double reference_distance(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  auto segment = [&](const Vec3& s, const Vec3& t) {
    const Vec3 d = t - s;
    const double u = std::clamp((p - s).dot(d) / d.squaredNorm(), 0.0, 1.0);
    return (p - (s + u * d)).norm();
  };
  const Vec3 n = (b - a).cross(c - a).normalized();
  const Vec3 q = p - (p - a).dot(n) * n;
  const bool inside =
      (b - a).cross(q - a).dot(n) >= 0 && (c - b).cross(q - b).dot(n) >= 0 && (a - c).cross(q - c).dot(n) >= 0;
  if (inside) return (p - q).norm();
  return std::min({segment(a, b), segment(b, c), segment(c, a)});
}

double brute_force(const TriMesh& m, const Vec3& p) {
  double best = std::numeric_limits<double>::infinity();
  for (const Triangle& f : m.faces)
    best = std::min(
        best,
        std::sqrt(closest_point_on_triangle(p, m.vertices[f[0]], m.vertices[f[1]], m.vertices[f[2]]).squared_distance));
  return best;
}

double brute_nearest_vertex(const TriMesh& m, const Vec3& p) {
  double best = std::numeric_limits<double>::infinity();
  for (const Vec3& v : m.vertices) best = std::min(best, (v - p).norm());
  return best;
}

/// Unit normal of every face of m (#F), from its corners' order.
std::vector<Vec3> unit_face_normals(const TriMesh& m) {
  std::vector<Vec3> normals;
  normals.reserve(m.faces.size());
  for (const Triangle& t : m.faces)
    normals.push_back((m.vertices[t[1]] - m.vertices[t[0]]).cross(m.vertices[t[2]] - m.vertices[t[0]]).normalized());
  return normals;
}

TriMesh bumpy_sphere(unsigned seed) {
  TriMesh m = test::icosphere(4.0, 3);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.85, 1.15);
  for (Vec3& v : m.vertices) v *= u(rng);
  return m;
}

std::vector<Vec3> random_points(int n, unsigned seed, double extent) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-extent, extent);
  std::vector<Vec3> pts(n);
  for (Vec3& p : pts) p = Vec3(u(rng), u(rng), u(rng));
  return pts;
}

void expect_exact(const TriMesh& m, const std::vector<Vec3>& queries) {
  const SurfaceDistance sd(m);
  for (const Vec3& q : queries) {
    const SurfaceHit hit = sd.closest(q);
    ASSERT_GE(hit.face, 0);
    EXPECT_NEAR(hit.distance, brute_force(m, q), 1e-12) << "query " << q.transpose();
    EXPECT_NEAR((hit.point - q).norm(), hit.distance, 1e-12);
    EXPECT_NEAR(hit.nearest_vertex_distance, brute_nearest_vertex(m, q), 1e-12);
    EXPECT_NEAR((m.vertices[hit.nearest_vertex] - q).norm(), hit.nearest_vertex_distance, 1e-12);
    const Triangle& f = m.faces[hit.face];
    const Vec3 rebuilt = hit.barycentric[0] * m.vertices[f[0]] + hit.barycentric[1] * m.vertices[f[1]] +
                         hit.barycentric[2] * m.vertices[f[2]];
    EXPECT_NEAR((rebuilt - hit.point).norm(), 0.0, 1e-9);
  }
}

}  // namespace

TEST(ClosestPointOnTriangle, MatchesAnIndependentReference) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  for (int trial = 0; trial < 2000; ++trial) {
    const Vec3 a(u(rng), u(rng), u(rng)), b(u(rng), u(rng), u(rng)), c(u(rng), u(rng), u(rng));
    const Vec3 p(2 * u(rng), 2 * u(rng), 2 * u(rng));
    const TrianglePoint r = closest_point_on_triangle(p, a, b, c);
    EXPECT_NEAR(std::sqrt(r.squared_distance), reference_distance(p, a, b, c), 1e-10);
    EXPECT_NEAR(r.barycentric.sum(), 1.0, 1e-12);
    EXPECT_GE(r.barycentric.minCoeff(), -1e-12);
    EXPECT_NEAR((r.barycentric[0] * a + r.barycentric[1] * b + r.barycentric[2] * c - r.point).norm(), 0.0, 1e-10);
    EXPECT_NEAR((p - r.point).squaredNorm(), r.squared_distance, 1e-12);
  }
}

TEST(ClosestPointOnTriangle, RegionsGiveExactBarycentrics) {
  const Vec3 a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  TrianglePoint r = closest_point_on_triangle(Vec3(-1, -1, 3), a, b, c);  // corner A
  EXPECT_EQ(r.barycentric, Vec3(1, 0, 0));
  EXPECT_DOUBLE_EQ(r.squared_distance, 11.0);
  r = closest_point_on_triangle(Vec3(0.5, -2, 0), a, b, c);  // edge AB
  EXPECT_EQ(r.barycentric[2], 0.0);
  EXPECT_DOUBLE_EQ(r.point.x(), 0.5);
  EXPECT_DOUBLE_EQ(r.squared_distance, 4.0);
  r = closest_point_on_triangle(Vec3(0.25, 0.25, -2), a, b, c);  // face
  EXPECT_DOUBLE_EQ(r.squared_distance, 4.0);
  EXPECT_NEAR((r.point - Vec3(0.25, 0.25, 0)).norm(), 0.0, 1e-15);
}

TEST(ClosestPointOnTriangle, DegenerateTrianglesAreTheirSegments) {
  const Vec3 a(0, 0, 0), b(2, 0, 0), c(1, 0, 0);  // collinear
  const TrianglePoint r = closest_point_on_triangle(Vec3(1.5, 1, 0), a, b, c);
  EXPECT_TRUE(r.point.allFinite());
  EXPECT_DOUBLE_EQ(r.squared_distance, 1.0);
  const TrianglePoint s = closest_point_on_triangle(Vec3(0, 0, 3), a, a, a);  // a point
  EXPECT_DOUBLE_EQ(s.squared_distance, 9.0);
  EXPECT_NEAR(s.barycentric.sum(), 1.0, 1e-15);
  // Two corners at one point: the segment between the two distinct corners (Ericson's regions divide
  // zero by zero there), beyond either end and across its middle.
  const Vec3 p(0, 0, 0), q(4, 0, 0);
  for (const auto& [x, y, z] :
       {std::array<Vec3, 3>{p, p, q}, std::array<Vec3, 3>{p, q, p}, std::array<Vec3, 3>{q, p, p}})
    for (const Vec3& at : {Vec3(-1, 2, 0), Vec3(2, 0, 3), Vec3(6, 0, 0), Vec3(3, 1, 1)}) {
      const TrianglePoint t = closest_point_on_triangle(at, x, y, z);
      const double along = std::clamp(at.x(), 0.0, 4.0);
      ASSERT_TRUE(t.point.allFinite() && t.barycentric.allFinite()) << at.transpose();
      EXPECT_NEAR(t.squared_distance, (at - Vec3(along, 0, 0)).squaredNorm(), 1e-12) << at.transpose();
      EXPECT_NEAR((t.barycentric[0] * x + t.barycentric[1] * y + t.barycentric[2] * z - t.point).norm(), 0.0, 1e-12);
    }
}

// The four-lane test (what the hierarchy's leaves use) against the scalar function, bit for bit: points
// in every Voronoi region, triangles of every shape down to degenerate ones, one to four lanes.
TEST(ClosestPointOnTriangle, FourAtOnceAreBitForBitTheScalarFunction) {
  const auto bits = [](double x) { return std::bit_cast<std::uint64_t>(x); };
  std::mt19937 rng(31);
  std::uniform_real_distribution<double> u(-2.0, 2.0), t(0.0, 1.0);
  int regions[8] = {};  // by which barycentrics are 0 (a corner, an edge, the face), and degenerate lanes
  long lanes = 0;
  for (int round = 0; round < 20000; ++round) {
    double corners[4][9];
    const double* lane[4];
    for (int l = 0; l < 4; ++l) {
      double* c = corners[l];
      for (int k = 0; k < 9; ++k) c[k] = u(rng);
      const int shape = (round + l) % 6;
      const double s = t(rng);
      for (int k = 0; k < 3; ++k) {
        if (shape == 3) c[6 + k] = c[k] + s * (c[3 + k] - c[k]);                   // collinear
        if (shape == 4) c[3 + k] = c[k];                                           // two corners equal
        if (shape == 5) c[6 + k] = c[k] + s * (c[3 + k] - c[k]) + 1e-13 * u(rng);  // a sliver
      }
      lane[l] = c;
    }
    Vec3 p(2.0 * u(rng), 2.0 * u(rng), 2.0 * u(rng));
    if (round % 5 == 0) p = Vec3(lane[0][3], lane[0][4], lane[0][5]);  // on a corner
    const int count = 1 + round % 4;
    TrianglePoint four[4];
    closest_points_on_triangles(p, lane, count, four);
    for (int l = 0; l < count; ++l) {
      const double* c = lane[l];
      const Vec3 a(c[0], c[1], c[2]), b(c[3], c[4], c[5]), cc(c[6], c[7], c[8]);
      const TrianglePoint one = closest_point_on_triangle(p, a, b, cc);
      ++lanes;
      ASSERT_EQ(bits(one.squared_distance), bits(four[l].squared_distance)) << round << " " << l;
      for (int k = 0; k < 3; ++k) {
        ASSERT_EQ(bits(one.point[k]), bits(four[l].point[k])) << round << " " << l;
        ASSERT_EQ(bits(one.barycentric[k]), bits(four[l].barycentric[k])) << round << " " << l;
      }
      const bool flat = !((b - a).cross(cc - a).squaredNorm() > 0.0);
      const int zeros = (one.barycentric.array() == 0.0).count();
      ++regions[flat ? 7 : zeros == 2 ? 0 : zeros == 1 ? 1 : 2];
    }
  }
  EXPECT_EQ(lanes, 50000);
  EXPECT_GT(regions[0], 1000);  // corners
  EXPECT_GT(regions[1], 1000);  // edges
  EXPECT_GT(regions[2], 1000);  // the face
  EXPECT_GT(regions[7], 1000);  // degenerate triangles
}

TEST(TriangleCoveringRadius, MatchesDenseSamplingAndKnownShapes) {
  const double s3 = std::sqrt(3.0);
  EXPECT_NEAR(triangle_covering_radius(Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0.5, s3 / 2, 0)), 1 / s3, 1e-8);
  EXPECT_NEAR(triangle_covering_radius(Vec3(0, 0, 0), Vec3(2, 0, 0), Vec3(0, 2, 0)), std::sqrt(2.0), 1e-8);  // right
  // Obtuse: the bisector points on the long edge, not its midpoint (which is close to C).
  EXPECT_NEAR(triangle_covering_radius(Vec3(0, 0, 0), Vec3(2, 0, 0), Vec3(1, 0.1, 0)), 0.505, 1e-8);
  EXPECT_NEAR(triangle_covering_radius(Vec3(0, 0, 0), Vec3(2, 0, 0), Vec3(1, 0, 0)), 1.0, 1e-8);  // degenerate

  std::mt19937 rng(13);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int t = 0; t < 300; ++t) {
    const Vec3 a(u(rng), u(rng), u(rng)), b(u(rng), u(rng), u(rng));
    const Vec3 c =
        t % 2 ? Vec3(u(rng), u(rng), u(rng)) : a + std::abs(u(rng)) * (b - a) + 0.05 * Vec3(u(rng), u(rng), 0);
    const double h = triangle_covering_radius(a, b, c);
    double sampled = 0.0;
    const int n = 60;
    for (int i = 0; i <= n; ++i)
      for (int j = 0; j <= n - i; ++j) {
        const Vec3 x = a + (double(i) / n) * (b - a) + (double(j) / n) * (c - a);
        sampled = std::max(sampled, std::min({(x - a).norm(), (x - b).norm(), (x - c).norm()}));
      }
    const double longest = std::max({(a - b).norm(), (b - c).norm(), (c - a).norm()});
    EXPECT_LE(sampled, h * (1 + 1e-12));
    EXPECT_GE(sampled, h - 0.02 * longest);  // tight up to the sampling step
    EXPECT_LE(h, longest / s3 * (1 + 1e-8));
  }
}

TEST(SurfaceDistance, ExactAgainstBruteForceOnABumpySphere) {
  expect_exact(bumpy_sphere(3), random_points(400, 21, 7.0));
}

TEST(SurfaceDistance, ExactOnAMeshWhoseTreeIsBuiltOnTwoThreads) {
  // From 4,096 faces the hierarchy's two halves are built on two threads and joined: 5,120 faces.
  TriMesh m = test::icosphere(4.0, 4);
  ASSERT_GE(m.num_faces(), 4096);
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(0.9, 1.1);
  for (Vec3& v : m.vertices) v *= u(rng);
  expect_exact(m, random_points(300, 23, 7.0));
}

TEST(SurfaceDistance, ExactFarFromTheOriginWhereFloatBoundsAreCoarse) {
  // The hierarchy's bounds are floats (a unit roundoff of 2e-4 mm at 3,000 mm); they must stay lower
  // bounds there too, so the answer is the brute force's, for queries on, near and far from the surface.
  TriMesh m = bumpy_sphere(3);
  const Vec3 far(2000.0, -3000.0, 1500.0);
  for (Vec3& v : m.vertices) v += far;
  std::vector<Vec3> queries;
  std::mt19937 rng(31);
  std::uniform_real_distribution<double> t(0.0, 1.0), off(-0.01, 0.01);
  for (int i = 0; i < 300; ++i) {
    const Triangle& f = m.faces[static_cast<size_t>(i * 7) % m.faces.size()];
    const double a = t(rng), b = t(rng) * (1.0 - a);
    const Vec3 on = a * m.vertices[f[0]] + b * m.vertices[f[1]] + (1.0 - a - b) * m.vertices[f[2]];
    const Vec3 n = (m.vertices[f[1]] - m.vertices[f[0]]).cross(m.vertices[f[2]] - m.vertices[f[0]]).normalized();
    queries.emplace_back(on + (i % 3 == 0 ? 0.0 : off(rng)) * n);
  }
  for (const Vec3& q : random_points(100, 32, 7.0)) queries.emplace_back(q + far);
  const SurfaceDistance sd(m);
  for (const Vec3& q : queries) {
    EXPECT_NEAR(sd.closest(q).distance, brute_force(m, q), 1e-9) << "query " << q.transpose();
    EXPECT_NEAR(sd.closest(q).nearest_vertex_distance, brute_nearest_vertex(m, q), 1e-9);
  }
  // Beyond float's range (1e40 mm) the search tests every triangle: still the brute force.
  TriMesh huge = bumpy_sphere(1);
  for (Vec3& v : huge.vertices) v = 1e40 * Vec3(1, 1, 1) + 1e36 * v;
  const SurfaceDistance sh(huge);
  for (const Vec3& q : random_points(20, 33, 7.0)) {
    const Vec3 p = 1e40 * Vec3(1, 1, 1) + 1e36 * q;
    EXPECT_NEAR(sh.closest(p).distance / brute_force(huge, p), 1.0, 1e-12);
  }
}

TEST(SurfaceDistance, ExactOnAnOpenHemisphere) {
  expect_exact(test::hemisphere(5.0, 10, 36), random_points(300, 22, 8.0));
}

TEST(SurfaceDistance, ExactWithLongFaces) {
  // A dense sphere beside a coarse box: the box's faces are long faces, tested on every query.
  const TriMesh m = test::concatenate(test::icosphere(1.0, 3), test::box({3, -2, -2}, {7, 2, 2}, 1));
  const SurfaceDistance sd(m);
  EXPECT_EQ(sd.long_faces().size(), 12u);
  EXPECT_LT(sd.search_allowance(), 0.58 * sd.longest_edge());
  expect_exact(m, random_points(400, 23, 9.0));
}

TEST(SurfaceDistance, ExactOnAJaggedGridOfObtuseSlivers) {
  // In-plane jitter makes many obtuse triangles (covering radius set by the bisector points, not the
  // circumradius) and height noise makes the stars' cylinders thick; queries close to the surface stress
  // the certification bound most.
  TriMesh m = test::grid(4.0, 24);
  std::mt19937 rng(27);
  std::uniform_real_distribution<double> jitter(-0.07, 0.07), height(-0.05, 0.05);
  for (Vec3& v : m.vertices) v += Vec3(jitter(rng), jitter(rng), height(rng));
  std::vector<Vec3> queries;
  std::uniform_real_distribution<double> u(-0.5, 4.5), z(-0.4, 0.4);
  queries.reserve(400);
  for (int i = 0; i < 400; ++i) queries.emplace_back(u(rng), u(rng), z(rng));
  expect_exact(m, queries);
  const SurfaceDistance sd(m);
  for (const Vec3& q : queries) {
    EXPECT_NEAR(sd.closest_from_hint(q, 0).distance, sd.closest(q).distance, 1e-12);
  }
}

TEST(SurfaceDistance, HintGivesTheSameAnswerFromAnywhere) {
  const TriMesh m = bumpy_sphere(5);
  const SurfaceDistance sd(m);
  std::mt19937 rng(31);
  std::uniform_int_distribution<int> vertex(0, m.num_vertices() - 1);
  for (const Vec3& q : random_points(300, 24, 7.0)) {
    const SurfaceHit a = sd.closest(q);
    const SurfaceHit b = sd.closest_from_hint(q, vertex(rng));  // usually far from the answer
    EXPECT_NEAR(a.distance, b.distance, 1e-12);
    EXPECT_NEAR(a.nearest_vertex_distance, b.nearest_vertex_distance, 1e-12);
    EXPECT_EQ(a.outside, b.outside);
  }
  // Walking over a surface of two components (the hint on the wrong one) is still exact.
  const TriMesh two = test::concatenate(test::icosphere(1.0, 2), test::icosphere(1.0, 2, Vec3(5, 0, 0)));
  const SurfaceDistance sd2(two);
  const SurfaceHit h = sd2.closest_from_hint(Vec3(3.5, 0, 0), 0);  // hint on the left sphere
  EXPECT_NEAR(h.distance, brute_force(two, Vec3(3.5, 0, 0)), 1e-12);
  EXPECT_GT(h.point.x(), 3.0);
}

TEST(SurfaceDistance, SignedDistanceFromAHintIsTheHitsSignedDistance) {
  // The side test used by the thickness solve skips the nearest vertex; its value and sign must be
  // those of the full query (points inside and outside a bumpy sphere, hints anywhere).
  const TriMesh m = bumpy_sphere(5);
  const SurfaceDistance sd(m);
  std::mt19937 rng(37);
  std::uniform_int_distribution<int> vertex(0, m.num_vertices() - 1);
  int inside = 0;
  for (const Vec3& q : random_points(300, 41, 7.0)) {
    const int hint = vertex(rng);
    const double s = sd.signed_distance_from_hint(q, hint);
    EXPECT_EQ(s, sd.closest_from_hint(q, hint).signed_distance());
    inside += s < 0.0;
  }
  EXPECT_GT(inside, 0);
  EXPECT_LT(inside, 300);
  EXPECT_THROW((void)sd.signed_distance_from_hint(Vec3::Zero(), m.num_vertices()), InputError);
}

TEST(SurfaceDistance, SideOfASphereAndOfABox) {
  for (const TriMesh& m : {test::icosphere(2.0, 3), test::box({-1, -1, -1}, {1, 1, 1}, 2)}) {
    const SurfaceDistance sd(m);
    std::mt19937 rng(41);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (int i = 0; i < 500; ++i) {
      const Vec3 dir = Vec3(u(rng), u(rng), u(rng)).normalized();
      // Inside: well within both shapes; outside: beyond both, including near box edges and corners.
      EXPECT_FALSE(sd.closest(0.8 * std::abs(u(rng)) * dir).outside);
      const Vec3 out = dir * (2.1 + std::abs(u(rng)));
      EXPECT_TRUE(sd.closest(out).outside) << out.transpose();
      EXPECT_GT(sd.closest(out).signed_distance(), 0.0);
    }
    // Diagonal points outside a box corner and edge (closest point on a corner / an edge).
    EXPECT_TRUE(sd.closest(Vec3(3, 3, 3)).outside);
    EXPECT_TRUE(sd.closest(Vec3(3, 3, 0.1)).outside);
  }
}

TEST(SurfaceDistance, TheSideAtACornerIsTheAngleWeightedNormalsSide) {
  // At a corner the side is decided from the faces around it when they all agree, else by the
  // angle-weighted pseudonormal: either way it must be the pseudonormal's side. A bumpy sphere has
  // convex corners (every face agrees) and saddle ones (they do not) seen from both sides.
  const TriMesh m = bumpy_sphere(5);
  const SurfaceDistance sd(m);
  const MeshTopology topology(m);
  const std::vector<Vec3> normals = unit_face_normals(m);
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> u(-1.0, 1.0), depth(-0.6, 0.6);
  int corners = 0, agreeing = 0, mixed = 0, inside = 0;
  for (int i = 0; i < 20000; ++i) {
    const int v = std::uniform_int_distribution<int>(0, m.num_vertices() - 1)(rng);
    const Vec3 q = m.vertices[static_cast<size_t>(v)] * (1.0 + depth(rng) / 4.0) + 0.3 * Vec3(u(rng), u(rng), u(rng));
    const SurfaceHit hit = sd.closest(q);
    int zeros = 0, live = -1;
    for (int k = 0; k < 3; ++k) {
      if (hit.barycentric[k] == 0.0)
        ++zeros;
      else
        live = k;
    }
    if (zeros != 2) continue;
    const int corner = m.faces[static_cast<size_t>(hit.face)][live];
    ++corners;
    int above = 0, below = 0;
    for (int f : topology.vertex_faces(corner)) {
      if (normals[static_cast<size_t>(f)].dot(q - hit.point) > 0)
        ++above;
      else
        ++below;
    }
    if (above == 0 || below == 0)
      ++agreeing;
    else
      ++mixed;
    inside += !hit.outside;
    ASSERT_EQ(hit.outside, sd.outside_of_vertex(q, corner)) << "query " << q.transpose() << " corner " << corner;
  }
  EXPECT_GT(agreeing, 1000);  // 1,232 of 1,388 corner hits here
  EXPECT_GT(mixed, 100);      // the pseudonormal's own cases are covered too
  EXPECT_GT(inside, 300);     // from both sides
  EXPECT_GT(corners - inside, 300);
}

TEST(SurfaceDistance, VertexNormalsAreAngleWeighted) {
  // A box's corner sees each of its three faces through 90 degrees, whether one triangle or two hold
  // that angle: the angle-weighted normal is the corner's diagonal however the faces are split (a
  // normal summed per triangle leans toward the face split at that corner).
  const TriMesh cube = test::box(Vec3(-1, -1, -1), Vec3(1, 1, 1));
  const SurfaceDistance on_cube(cube);
  int corners = 0;
  for (int v = 0; v < cube.num_vertices(); ++v) {
    const Vec3& x = cube.vertices[static_cast<size_t>(v)];
    if (x.cwiseAbs().minCoeff() < 1.0 - 1e-12) continue;  // not a corner
    ++corners;
    EXPECT_NEAR((on_cube.vertex_normals()[static_cast<size_t>(v)] - x / std::sqrt(3.0)).norm(), 0.0, 1e-12)
        << "corner " << x.transpose();
  }
  EXPECT_EQ(corners, 8);
  // Everywhere on a bumpy sphere: the sum of the unit face normals weighted by the corner angles.
  const TriMesh m = bumpy_sphere(3);
  const SurfaceDistance sd(m);
  std::vector<Vec3> reference(m.vertices.size(), Vec3::Zero());
  const std::vector<Vec3> normals = unit_face_normals(m);
  for (size_t f = 0; f < m.faces.size(); ++f) {
    const Triangle& t = m.faces[f];
    for (int k = 0; k < 3; ++k) {
      const Vec3 e1 = m.vertices[t[(k + 1) % 3]] - m.vertices[t[k]], e2 = m.vertices[t[(k + 2) % 3]] - m.vertices[t[k]];
      reference[static_cast<size_t>(t[k])] += std::acos(e1.normalized().dot(e2.normalized())) * normals[f];
    }
  }
  for (size_t v = 0; v < m.vertices.size(); ++v)
    ASSERT_NEAR((sd.vertex_normals()[v] - reference[v].normalized()).norm(), 0.0, 1e-9) << "vertex " << v;
}

TEST(SurfaceDistance, TheSideOnAnEdgeIsTheSideOfItsTwoFaces) {
  // Nearest to a point inside an edge, the side is that of the sum of the two faces' normals (the
  // edge's pseudonormal), not of the faces around one of its ends. Both sides of a sphere with bumps
  // of up to 30 % of its radius, where edges are sharply convex and concave.
  TriMesh m = test::icosphere(4.0, 3);
  std::mt19937 bumps(5);
  std::uniform_real_distribution<double> scale(0.7, 1.3);
  for (Vec3& v : m.vertices) v *= scale(bumps);
  const SurfaceDistance sd(m);
  const MeshTopology topology(m);
  const std::vector<Vec3> normals = unit_face_normals(m);
  std::mt19937 rng(23);
  std::uniform_real_distribution<double> u(-1.0, 1.0), depth(-0.6, 0.6);
  int edges = 0, inside = 0, not_the_ends_side = 0;
  for (int i = 0; i < 20000; ++i) {
    const int v = std::uniform_int_distribution<int>(0, m.num_vertices() - 1)(rng);
    const Vec3 q = m.vertices[static_cast<size_t>(v)] * (1.0 + depth(rng) / 4.0) + 0.3 * Vec3(u(rng), u(rng), u(rng));
    const SurfaceHit hit = sd.closest(q);
    int zero = -1, zeros = 0;
    for (int k = 0; k < 3; ++k)
      if (hit.barycentric[k] == 0.0) {
        zero = k;
        ++zeros;
      }
    if (zeros != 1) continue;
    const Triangle& t = m.faces[static_cast<size_t>(hit.face)];
    const int a = t[(zero + 1) % 3], b = t[(zero + 2) % 3];
    Vec3 pair = Vec3::Zero(), around_a = Vec3::Zero();
    for (int f : topology.vertex_faces(a)) {
      const Triangle& g = m.faces[static_cast<size_t>(f)];
      if (g[0] == b || g[1] == b || g[2] == b) pair += normals[static_cast<size_t>(f)];
      around_a += normals[static_cast<size_t>(f)];
    }
    const Vec3 d = q - hit.point;
    if (std::abs(d.dot(pair)) < 1e-9 * d.norm()) continue;  // on the edge's bisecting plane: either side
    ++edges;
    inside += !hit.outside;
    not_the_ends_side += (d.dot(pair) >= 0.0) != (d.dot(around_a) >= 0.0);
    ASSERT_EQ(hit.outside, d.dot(pair) >= 0.0) << "query " << q.transpose() << " edge " << a << "-" << b;
  }
  EXPECT_GT(edges, 3000);   // about 6,700 here
  EXPECT_GT(inside, 1000);  // from both sides
  EXPECT_GT(edges - inside, 1000);
  EXPECT_GT(not_the_ends_side, 50);  // 167: the faces around an end would often tell the other side
}

TEST(SurfaceDistance, UpdateFollowsTheDeformedMesh) {
  TriMesh m = bumpy_sphere(7);
  SurfaceDistance sd(m);
  for (Vec3& v : m.vertices) v = 1.5 * v + Vec3(0.3, 0, 0);
  sd.update(m.vertices);
  for (const Vec3& q : random_points(100, 25, 8.0)) {
    EXPECT_NEAR(sd.closest(q).distance, brute_force(m, q), 1e-12);
    EXPECT_NEAR(sd.closest_from_hint(q, 0).distance, brute_force(m, q), 1e-12);
  }
  EXPECT_THROW(sd.update(std::vector<Vec3>(3, Vec3::Zero())), InputError);
}

TEST(SurfaceDistance, UnreferencedVertexIsANearestVertexButNotSurface) {
  TriMesh m = test::icosphere(1.0, 2);
  m.vertices.emplace_back(0, 0, 3);  // no face uses it
  const SurfaceDistance sd(m);
  const SurfaceHit a = sd.closest(Vec3(0, 0, 3.1));
  EXPECT_EQ(a.nearest_vertex, m.num_vertices() - 1);
  EXPECT_NEAR(a.distance, 2.1, 1e-12);
  const SurfaceHit b = sd.closest_from_hint(Vec3(0, 0, 3.1), m.num_vertices() - 1);
  EXPECT_NEAR(b.distance, 2.1, 1e-12);
  EXPECT_EQ(b.nearest_vertex, m.num_vertices() - 1);
}

TEST(SurfaceDistance, BadInputIsInputError) {
  EXPECT_THROW(SurfaceDistance(TriMesh{}), InputError);
  TriMesh bad = test::icosphere(1.0, 0);
  bad.faces[3][1] = 99;
  EXPECT_THROW(SurfaceDistance{bad}, InputError);
  TriMesh nan = test::icosphere(1.0, 0);
  nan.vertices[2].x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(SurfaceDistance{nan}, InputError);
  const SurfaceDistance sd(test::icosphere(1.0, 1));
  EXPECT_THROW((void)sd.closest_from_hint(Vec3::Zero(), -1), InputError);
  EXPECT_THROW((void)sd.closest_from_hint(Vec3::Zero(), 1000), InputError);
  EXPECT_THROW((void)SurfaceDistance().closest(Vec3::Zero()), InputError);
}

// ---- the batch query and refit (the thickness loop's fast path) -----------------------------------------

namespace {

/// Batch answers equal the brute force over all triangles: distance, point on the face, nearest vertex.
void expect_batch_exact(const TriMesh& m, const SurfaceDistance& sd, const std::vector<Vec3>& queries,
                        const std::vector<SurfaceHit>& hits, bool with_nearest) {
  ASSERT_EQ(hits.size(), queries.size());
  for (size_t i = 0; i < queries.size(); ++i) {
    const SurfaceHit& h = hits[i];
    ASSERT_GE(h.face, 0);
    EXPECT_NEAR(h.distance, brute_force(m, queries[i]), 1e-12) << "query " << i << " " << queries[i].transpose();
    const Triangle& f = m.faces[h.face];
    EXPECT_NEAR(
        (closest_point_on_triangle(queries[i], m.vertices[f[0]], m.vertices[f[1]], m.vertices[f[2]]).point - h.point)
            .norm(),
        0.0, 1e-12);
    if (with_nearest) {
      EXPECT_NEAR(h.nearest_vertex_distance, brute_nearest_vertex(m, queries[i]), 1e-12);
    } else {
      EXPECT_EQ(h.nearest_vertex, -1);
    }
    const SurfaceHit single = sd.closest(queries[i]);
    EXPECT_EQ(h.outside, single.outside) << "query " << i;
  }
}

}  // namespace

TEST(SurfaceDistanceBatch, EqualsBruteForceWithAnyHintsAndThreads) {
  const TriMesh m = bumpy_sphere(9);
  const SurfaceDistance sd(m);
  const std::vector<Vec3> queries = random_points(3000, 51, 8.0);  // > 1024: really threaded
  std::mt19937 rng(52);
  std::uniform_int_distribution<int> vertex(0, m.num_vertices() - 1), face(0, m.num_faces() - 1);
  std::vector<int> hint_vertices(queries.size()), hint_faces(queries.size());
  for (size_t i = 0; i < queries.size(); ++i) {
    hint_vertices[i] = i % 5 == 0 ? -1 : vertex(rng);  // mostly far from the answer
    hint_faces[i] = i % 3 == 0 ? -1 : face(rng);
  }
  for (int threads : {1, 2}) {
    for (bool nearest : {true, false}) {
      ClosestQuery q;
      q.hint_vertices = hint_vertices;
      q.hint_faces = hint_faces;
      q.nearest_vertex = nearest;
      q.max_threads = threads;
      std::vector<SurfaceHit> hits;
      sd.closest_all(queries, hits, q);
      expect_batch_exact(m, sd, std::vector<Vec3>(queries.begin(), queries.begin() + 400),
                         std::vector<SurfaceHit>(hits.begin(), hits.begin() + 400), nearest);
      for (size_t i = 400; i < queries.size(); i += 7) EXPECT_NEAR(hits[i].distance, brute_force(m, queries[i]), 1e-12);
    }
  }
  std::vector<SurfaceHit> plain;
  sd.closest_all(queries, {}, plain);  // no hints at all
  for (size_t i = 0; i < queries.size(); i += 11) EXPECT_NEAR(plain[i].distance, brute_force(m, queries[i]), 1e-12);

  std::vector<SurfaceHit> out;
  EXPECT_THROW(sd.closest_all(queries, std::vector<int>{0, 1}, out), InputError);  // wrong size
  ClosestQuery bad;
  std::vector<int> too_big(queries.size(), m.num_faces());
  bad.hint_faces = too_big;
  EXPECT_THROW(sd.closest_all(queries, out, bad), InputError);
  EXPECT_THROW(sd.closest_all(std::vector<Vec3>{Vec3(0, 0, std::nan(""))}, {}, out), InputError);
}

TEST(SurfaceDistanceBatch, LongSliversAndFarQueries) {
  // Needle triangles spanning the whole mesh (a fan from far-apart points) beside a fine sphere, and
  // queries from very close to 1000 mm away.
  TriMesh m = test::concatenate(test::icosphere(1.0, 3), test::box({3, -2, -2}, {7, 2, 2}, 1));
  const int base = m.num_vertices();
  for (int k = 0; k < 20; ++k) {
    const double t = 0.3 * k;
    m.vertices.emplace_back(-20.0, std::cos(t), std::sin(t));
    m.vertices.emplace_back(20.0, std::cos(t) + 1e-3, std::sin(t));
    m.vertices.emplace_back(0.0, 1.5 * std::cos(t), 1.5 * std::sin(t) + 0.01);
    m.faces.push_back({base + 3 * k, base + 3 * k + 1, base + 3 * k + 2});
  }
  m.vertices.emplace_back(0, 0, -5);  // unreferenced
  const SurfaceDistance sd(m);
  std::vector<Vec3> queries = random_points(600, 53, 9.0);
  for (const Vec3& q : random_points(200, 54, 1.0)) queries.emplace_back(1000.0 * q.normalized());
  for (const Vec3& q : random_points(200, 55, 1.0)) queries.emplace_back(q.normalized() * (1.0 + 1e-9));
  std::vector<int> hints(queries.size());
  for (size_t i = 0; i < hints.size(); ++i) hints[i] = static_cast<int>(i % m.num_vertices());
  std::vector<SurfaceHit> hits;
  sd.closest_all(queries, hints, hits);
  expect_batch_exact(m, sd, queries, hits, true);
  EXPECT_EQ(sd.nearest_vertex(Vec3(0, 0, -5.1)).index, m.num_vertices() - 1);
}

TEST(SurfaceDistanceBatch, RefitFollowsLargeMovesExactly) {
  // The hierarchy is built once; after refits (even to a very different shape) answers stay exact.
  TriMesh m = bumpy_sphere(11);
  SurfaceDistance sd(m);
  const std::vector<Vec3> queries = random_points(300, 56, 8.0);
  std::mt19937 rng(57);
  std::uniform_real_distribution<double> u(-0.3, 0.3);
  for (int round = 0; round < 3; ++round) {
    for (Vec3& v : m.vertices) v = Vec3(v.x() * (1.0 + 0.4 * round), v.y() + u(rng), v.z() * (1.0 - 0.2 * round));
    sd.refit(m.vertices);
    std::vector<SurfaceHit> hits;
    sd.closest_all(queries, {}, hits);
    expect_batch_exact(m, sd, queries, hits, true);
    for (size_t i = 0; i < m.faces.size(); ++i) {
      const Triangle& f = m.faces[i];
      const Vec3 n = (m.vertices[f[1]] - m.vertices[f[0]]).cross(m.vertices[f[2]] - m.vertices[f[0]]).normalized();
      EXPECT_NEAR((sd.face_normals()[i] - n).norm(), 0.0, 1e-12);
    }
  }
  // A non-finite coordinate is refused and the surface keeps its positions.
  std::vector<Vec3> bad = m.vertices;
  bad[3].y() = std::numeric_limits<double>::infinity();
  EXPECT_THROW(sd.refit(bad), InputError);
  EXPECT_EQ(sd.positions()[3], m.vertices[3]);
  EXPECT_THROW(sd.refit(std::vector<Vec3>(2, Vec3::Zero())), InputError);
  // Copies answer the same.
  const SurfaceDistance copy = sd;
  const Vec3 q(0.3, 7.0, -1.0);
  EXPECT_EQ(copy.closest(q).distance, sd.closest(q).distance);
  EXPECT_EQ(copy.vertex_normals().size(), m.vertices.size());
}

TEST(SurfaceDistanceBatch, RefitsGiveEigensFaceNormalsBitForBitAndExactAnswers) {
  // The refit computes four triangles at a time in vector lanes (and a last group of fewer per leaf):
  // each face normal must be Eigen's normalized cross product bit for bit, zero for a degenerate face,
  // and the cylinders around the triangles must still bound them (the answers stay exact).
  TriMesh m = bumpy_sphere(21);
  SurfaceDistance sd(m);
  auto expect_eigen_normals = [&](const std::string& what) {
    int differing = 0;
    for (size_t i = 0; i < m.faces.size(); ++i) {
      const Triangle& f = m.faces[i];
      const Vec3 n = (m.vertices[f[1]] - m.vertices[f[0]]).cross(m.vertices[f[2]] - m.vertices[f[0]]);
      const double len = n.norm();
      const Vec3 expected = len > 0.0 ? Vec3(n / len) : Vec3::Zero();
      const Vec3& got = sd.face_normals()[i];
      for (int k = 0; k < 3; ++k)
        differing += std::bit_cast<std::uint64_t>(got[k]) != std::bit_cast<std::uint64_t>(expected[k]);
    }
    EXPECT_EQ(differing, 0) << what;
  };
  expect_eigen_normals("built");
  // Queries near the surface, over corners and edges of the triangles (where a cylinder too small
  // would skip the closest triangle for a neighbour a little farther away).
  std::vector<Vec3> queries = random_points(100, 22, 6.0);
  std::mt19937 rng(23);
  std::uniform_real_distribution<double> near(-0.4, 0.4);
  for (size_t f = 0; f < m.faces.size(); f += 3)
    for (int k = 0; k < 3; ++k)
      queries.emplace_back(m.vertices[m.faces[f][k]] * 1.02 + Vec3(near(rng), near(rng), near(rng)) * 0.25);
  std::normal_distribution<double> g(0.0, 0.05);
  for (Vec3& v : m.vertices) v += Vec3(g(rng), g(rng), g(rng));
  for (size_t f = 0; f < m.faces.size(); f += 37) m.vertices[m.faces[f][1]] = m.vertices[m.faces[f][0]];  // degenerate
  sd.refit(m.vertices);  // every triangle moved: the full refit
  expect_eigen_normals("full refit");
  std::vector<SurfaceHit> hits;
  ClosestQuery q;
  q.nearest_vertex = false;
  sd.closest_all(queries, hits, q);
  expect_batch_exact(m, sd, queries, hits, false);
  for (int v : {3, 50, 51, 400}) m.vertices[static_cast<size_t>(v)] += Vec3(0.2, -0.1, 0.3);
  sd.refit(m.vertices);  // a few moved: only their triangles
  expect_eigen_normals("partial refit");
  sd.closest_all(queries, hits, q);
  expect_batch_exact(m, sd, queries, hits, false);
}

namespace {

/// Every field of two answers bit for bit (the tie rules included).
void expect_same_hits(const std::vector<SurfaceHit>& a, const std::vector<SurfaceHit>& b, const std::string& what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  int differing = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    const bool same = a[i].distance == b[i].distance && a[i].face == b[i].face && a[i].point == b[i].point &&
                      a[i].barycentric == b[i].barycentric && a[i].nearest_vertex == b[i].nearest_vertex &&
                      a[i].nearest_vertex_distance == b[i].nearest_vertex_distance && a[i].outside == b[i].outside;
    if (!same && ++differing <= 5)
      ADD_FAILURE() << what << ": point " << i << " face " << a[i].face << " vs " << b[i].face << ", distance "
                    << a[i].distance << " vs " << b[i].distance << ", nearest vertex " << a[i].nearest_vertex << " vs "
                    << b[i].nearest_vertex << ", outside " << a[i].outside << " vs " << b[i].outside;
  }
  EXPECT_EQ(differing, 0) << what;
}

}  // namespace

TEST(SurfaceDistanceSince, EqualsAFreshBatchAfterLocalGlobalAndUndoneMoves) {
  // A grid (queries above its vertices and edge midpoints: exact ties between the faces around them)
  // beside a bumpy sphere. Generation after generation a patch moves, everything moves, a move is taken
  // back (the positions of two generations ago), nothing moves, or some points move themselves (redo);
  // each time closest_all_since() from the answers before must equal closest_all() bit for bit.
  TriMesh m = test::concatenate(test::grid(6.0, 24), bumpy_sphere(21));
  for (Vec3& v : m.vertices)
    if (v.z() == 0.0) v.z() = -6.0;  // the grid below the sphere
  SurfaceDistance sd(m);
  std::vector<Vec3> points = random_points(700, 61, 7.0);
  for (int i = 0; i <= 24; i += 3)
    for (int j = 0; j <= 24; j += 4) {
      points.emplace_back(-3.0 + 0.25 * i, -3.0 + 0.25 * j, -5.2);          // above a grid vertex
      points.emplace_back(-3.0 + 0.25 * i + 0.125, -3.0 + 0.25 * j, -5.6);  // above an edge's midpoint
    }
  std::vector<int> hints(points.size());
  for (size_t i = 0; i < hints.size(); ++i) hints[i] = static_cast<int>((7 * i) % m.vertices.size());

  std::mt19937 rng(62);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (bool nearest : {false, true}) {
    ClosestQuery q;
    q.hint_vertices = hints;
    q.nearest_vertex = nearest;
    SurfaceDistance surface = sd;
    std::vector<Vec3> x = m.vertices, before = x;
    std::vector<SurfaceHit> since;
    surface.closest_all(points, since, q);
    std::uint64_t generation = surface.generation();
    int incremental_steps = 0;
    for (int step = 0; step < 12; ++step) {
      std::vector<char> redo;
      const std::vector<Vec3> previous = x;
      const int kind = step % 6;
      if (kind == 0 || kind == 3) {  // a patch of the sphere moves
        const Vec3 centre = x[m.vertices.size() - 1 - static_cast<size_t>(step)];
        for (Vec3& v : x)
          if ((v - centre).norm() < 1.5) v += 0.3 * Vec3(u(rng), u(rng), u(rng));
      } else if (kind == 1) {  // everything moves a little
        for (Vec3& v : x) v += 0.02 * Vec3(u(rng), u(rng), u(rng));
      } else if (kind == 2) {  // taken back to two generations ago
        x = before;
      } else if (kind == 4) {  // nothing moves, but some points do
        redo.assign(points.size(), 0);
        for (size_t i = 0; i < points.size(); i += 9) {
          points[i] += Vec3(0.4, -0.2, 0.1);
          redo[i] = 1;
        }
      } else {  // a few grid vertices (ties) move
        for (int k = 0; k < 40; k += 3) x[static_cast<size_t>(k) * 13] += Vec3(0.0, 0.0, 0.05 * u(rng));
      }
      before = previous;
      surface.refit(x);
      surface.closest_all_since(points, since, generation, q, redo);
      generation = surface.generation();
      std::vector<SurfaceHit> fresh, rebuilt;
      surface.closest_all(points, fresh, q);
      const std::string what =
          "step " + std::to_string(step) + (nearest ? " with" : " without") + " the nearest vertex";
      expect_same_hits(since, fresh, what);
      // A surface built afresh at these positions (a hierarchy of its own, not refitted): the refits,
      // which redo only what moved when little did, left no stale bound.
      SurfaceDistance(TriMesh{x, m.faces}).closest_all(points, rebuilt, q);
      expect_same_hits(fresh, rebuilt, what + ", against a new surface");
      ++incremental_steps;
    }
    EXPECT_EQ(incremental_steps, 12);
    // The answers are also the brute force's (the fresh batch is tested elsewhere; here once more).
    TriMesh now{x, m.faces};
    expect_batch_exact(now, surface, points, since, nearest);
  }
}

TEST(SurfaceDistanceSince, GenerationCountsRefitsAndBadCallsAreInputErrors) {
  const TriMesh m = bumpy_sphere(23);
  SurfaceDistance sd(m);
  EXPECT_EQ(sd.generation(), 0u);
  sd.refit(m.vertices);
  sd.update(m.vertices);
  EXPECT_EQ(sd.generation(), 2u);
  const SurfaceDistance copy = sd;
  EXPECT_EQ(copy.generation(), 2u);

  const std::vector<Vec3> points = random_points(50, 63, 6.0);
  std::vector<SurfaceHit> hits;
  sd.closest_all(points, {}, hits);
  // Nothing moved (a refit to the same positions): the answers stand.
  sd.refit(m.vertices);
  std::vector<SurfaceHit> same = hits;
  sd.closest_all_since(points, same, 2, ClosestQuery{});
  expect_same_hits(same, hits, "no move");

  ClosestQuery q;
  std::vector<SurfaceHit> short_list(hits.begin(), hits.begin() + 10);
  EXPECT_THROW(sd.closest_all_since(points, short_list, 2, q), InputError);  // not one per point
  std::vector<SurfaceHit> ok = hits;
  EXPECT_THROW(sd.closest_all_since(points, ok, sd.generation() + 1, q), InputError);  // a future generation
  const std::vector<char> redo(3, 1);
  EXPECT_THROW(sd.closest_all_since(points, ok, 2, q, redo), InputError);  // redo of the wrong size
  ok[4].face = m.num_faces();
  EXPECT_THROW(sd.closest_all_since(points, ok, 2, q), InputError);  // a face out of range
  // Bad hints are refused by the query that was called, by name.
  auto message = [&](const ClosestQuery& bad, bool since) {
    std::vector<SurfaceHit> answers = hits;
    try {
      if (since)
        sd.closest_all_since(points, answers, 2, bad);
      else
        sd.closest_all(points, answers, bad);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("(accepted)");
  };
  const std::vector<int> three_hints(3, 0);
  std::vector<int> far_hint(points.size(), 0);
  far_hint[7] = m.num_vertices();
  ClosestQuery short_hints, out_of_range;
  short_hints.hint_vertices = three_hints;
  out_of_range.hint_vertices = far_hint;
  EXPECT_EQ(message(short_hints, true), "SurfaceDistance::closest_all_since: 3 hint vertices for 50 points");
  EXPECT_EQ(message(out_of_range, true), "SurfaceDistance::closest_all_since: hint vertices " +
                                             std::to_string(m.num_vertices()) + " out of range [-1, " +
                                             std::to_string(m.num_vertices()) + ")");
  EXPECT_EQ(message(short_hints, false), "SurfaceDistance::closest_all: 3 hint vertices for 50 points");
  ok = hits;
  ok[4].face = -1;  // never answered: searched in full
  sd.closest_all_since(points, ok, 2, q);
  expect_same_hits(ok, hits, "a point without an earlier answer");
  std::vector<Vec3> bad_points = points;
  bad_points[7].x() = std::nan("");
  ok = hits;
  EXPECT_THROW(sd.closest_all_since(bad_points, ok, 2, q), InputError);
  EXPECT_THROW(SurfaceDistance().closest_all_since(points, ok, 0, q), InputError);  // empty surface
}

TEST(SurfaceDistanceSince, ANearestVertexThatMovedAwayIsSearchedAgain) {
  // The closest face of the query is a large triangle below it that does not move; its nearest vertex
  // is a corner of a small triangle A beside it, which moves away. The new nearest vertex is then a
  // corner of an unmoved small triangle B, which only a full search finds.
  TriMesh m;
  m.vertices = {Vec3(-10, -10, 0), Vec3(10, -10, 0),   Vec3(0, 10, 0),        // large, below
                Vec3(0.5, 0, 1),   Vec3(1.5, 0, 1.2),  Vec3(1.0, 1, 1.2),     // A: (0.5, 0, 1) nearest
                Vec3(-0.8, 0, 1),  Vec3(-1.8, 0, 1.2), Vec3(-1.3, -1, 1.2)};  // B: (-0.8, 0, 1) next
  m.faces = {{0, 1, 2}, {3, 4, 5}, {6, 7, 8}};
  SurfaceDistance sd(m);
  const std::vector<Vec3> points = {Vec3(0, 0, 0.5)};
  ClosestQuery q;
  q.nearest_vertex = true;
  std::vector<SurfaceHit> hits;
  sd.closest_all(points, hits, q);
  ASSERT_EQ(hits[0].face, 0);
  ASSERT_EQ(hits[0].nearest_vertex, 3);
  const std::uint64_t since = sd.generation();
  std::vector<Vec3> x = m.vertices;
  for (int v = 3; v < 6; ++v) x[static_cast<size_t>(v)] += Vec3(8, 0, 5);  // A goes far away
  sd.refit(x);
  sd.closest_all_since(points, hits, since, q);
  EXPECT_EQ(hits[0].face, 0);
  EXPECT_EQ(hits[0].nearest_vertex, 6);
  EXPECT_NEAR(hits[0].nearest_vertex_distance, (Vec3(-0.8, 0, 1) - points[0]).norm(), 1e-15);
}
