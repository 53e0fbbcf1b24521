// BernsteinLattice (Sec. 4.1, Eq. 4.1–4.4): linear precision at rest, parameters, indexing, validation.
#include <crownlink/core/exceptions.h>
#include <crownlink/deform/bernstein_lattice.h>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <cmath>
#include <numeric>

#include "test_helpers.h"

namespace crownlink {
namespace {

// A rotated, translated orthonormal frame.
LocalFrame tilted_frame() {
  LocalFrame f;
  f.origin = Vec3(3.0, -2.0, 7.5);
  f.z = Vec3(0.3, -0.2, 1.0).normalized();
  f.x = Vec3(1.0, 0.4, 0.0).cross(f.z).normalized();
  f.y = f.z.cross(f.x);
  return f;
}

LocalBox box_of(const std::vector<Vec3>& pts, const LocalFrame& f) {
  LocalBox b;
  b.min = Vec3::Constant(1e300);
  b.max = Vec3::Constant(-1e300);
  for (const Vec3& p : pts) {
    const Vec3 l = f.to_local(p);
    b.min = b.min.cwiseMin(l);
    b.max = b.max.cwiseMax(l);
  }
  return b;
}

TEST(BernsteinValues, PartitionOfUnityAndBinomialForm) {
  for (int n : {1, 2, 5, 10, 20}) {
    for (double s : {0.0, 0.13, 0.5, 0.77, 1.0}) {
      double b[65];
      bernstein_values(n, s, b);
      double sum = 0.0;
      for (int i = 0; i <= n; ++i) {
        double c = 1.0;
        for (int r = 1; r <= i; ++r) c = c * (n - i + r) / r;
        EXPECT_NEAR(b[i], c * std::pow(1 - s, n - i) * std::pow(s, i), 1e-14) << n << " " << s << " " << i;
        EXPECT_GE(b[i], 0.0);
        sum += b[i];
      }
      EXPECT_NEAR(sum, 1.0, 1e-14);
    }
  }
}

TEST(BernsteinLattice, RestReproducesEveryVertexExactly) {
  const TriMesh sphere = test::icosphere(5.0, 3, Vec3(3.5, -1.0, 8.0));
  const LocalFrame f = tilted_frame();
  for (auto cells : {std::array<int, 3>{10, 10, 10}, std::array<int, 3>{5, 5, 5}, std::array<int, 3>{1, 2, 3}}) {
    const BernsteinLattice lat(f, box_of(sphere.vertices, f), {cells, 0.5});
    for (const Vec3& v : sphere.vertices) {
      const Vec3 stu = lat.parameters(v);
      EXPECT_TRUE((stu.array() > 0.0).all() && (stu.array() < 1.0).all());
      EXPECT_LT((lat.evaluate(stu) - v).norm(), 1e-12);
    }
  }
}

TEST(BernsteinLattice, ParametersOfBoxCornersAndIndexing) {
  const LocalFrame f = tilted_frame();
  LocalBox box{Vec3(-1, -2, -3), Vec3(4, 2, 1)};
  const BernsteinLattice lat(f, box, {{3, 4, 5}, 0.5});
  EXPECT_EQ(lat.num_control_points(), 4 * 5 * 6);
  EXPECT_EQ(lat.cells(), (std::array<int, 3>{3, 4, 5}));
  const LocalBox pb = lat.padded_box();
  EXPECT_LT((pb.min - Vec3(-1.5, -2.5, -3.5)).norm(), 1e-15);
  EXPECT_LT((pb.max - Vec3(4.5, 2.5, 1.5)).norm(), 1e-15);
  EXPECT_LT((lat.parameters(f.to_world(pb.min))).norm(), 1e-13);
  EXPECT_LT((lat.parameters(f.to_world(pb.max)) - Vec3(1, 1, 1)).norm(), 1e-13);
  EXPECT_LT((lat.parameters(f.to_world(Vec3(1.5, 0.0, -1.0))) - Vec3(0.5, 0.5, 0.5)).norm(), 1e-13);
  // Eq. 4.3 and the flat index i + (l+1)(j + (m+1)k).
  const std::vector<Vec3> rest = lat.rest_control_points();
  EXPECT_LT(
      (rest[lat.index(2, 3, 4)] - f.to_world(Vec3(-1.5 + 2.0 * 6 / 3, -2.5 + 3.0 * 5 / 4, -3.5 + 4.0 * 5 / 5))).norm(),
      1e-12);
  EXPECT_EQ(lat.index(2, 3, 4), 2 + 4 * (3 + 5 * 4));
  // The corners of the volume interpolate the corner control points.
  EXPECT_LT((lat.evaluate(Vec3(1, 0, 1)) - rest[lat.index(3, 0, 5)]).norm(), 1e-12);
}

TEST(BernsteinLattice, MovingOneControlPointMovesPointsByItsWeight) {
  const LocalFrame f;
  const BernsteinLattice rest_lat(f, LocalBox{Vec3(0, 0, 0), Vec3(1, 1, 1)}, {{2, 2, 2}, 0.0});
  BernsteinLattice lat = rest_lat;
  std::vector<Vec3> p = lat.control_points();
  p[lat.index(1, 1, 1)] += Vec3(0, 0, 1);
  lat.set_control_points(p);
  // Centre: weight of the middle control point is (2·0.5·0.5)^3 = 1/8.
  EXPECT_NEAR(lat.evaluate(Vec3(0.5, 0.5, 0.5)).z(), 0.5 + 0.125, 1e-14);
  lat.reset();
  EXPECT_NEAR(lat.evaluate(Vec3(0.5, 0.5, 0.5)).z(), 0.5, 1e-14);
}

TEST(BernsteinLattice, InputErrors) {
  const LocalFrame f;
  const LocalBox box{Vec3(0, 0, 0), Vec3(1, 2, 3)};
  EXPECT_THROW(BernsteinLattice(f, box, {{0, 10, 10}, 0.5}), InputError);
  EXPECT_THROW(BernsteinLattice(f, box, {{10, 65, 10}, 0.5}), InputError);
  EXPECT_THROW(BernsteinLattice(f, box, {{10, 10, -1}, 0.5}), InputError);
  EXPECT_THROW(BernsteinLattice(f, box, {{10, 10, 10}, -0.1}), InputError);
  EXPECT_THROW(BernsteinLattice(f, box, {{10, 10, 10}, std::nan("")}), InputError);
  EXPECT_THROW(BernsteinLattice(f, LocalBox{Vec3(0, 0, 0), Vec3(1, 0, 1)}), InputError);
  EXPECT_THROW(BernsteinLattice(f, LocalBox{Vec3(0, 0, 0), Vec3(1, 1, -1)}), InputError);
  EXPECT_THROW(BernsteinLattice(f, LocalBox{Vec3(0, 0, 0), Vec3(1, 1, INFINITY)}), InputError);
  LocalFrame bad;
  bad.x = Vec3(1, 1, 0);
  EXPECT_THROW(BernsteinLattice(bad, box), InputError);
  BernsteinLattice lat(f, box, {{1, 64, 1}, 0.0});
  EXPECT_EQ(lat.num_control_points(), 2 * 65 * 2);
  EXPECT_THROW(lat.set_control_points(std::vector<Vec3>(3)), InputError);
  std::vector<Vec3> p = lat.control_points();
  p[5].x() = std::nan("");
  EXPECT_THROW(lat.set_control_points(p), InputError);
}

}  // namespace
}  // namespace crownlink
