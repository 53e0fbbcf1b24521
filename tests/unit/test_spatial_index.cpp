#include <crownlink/core/exceptions.h>
#include <crownlink/geometry/spatial_index.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <set>

using namespace crownlink;

namespace {

std::vector<Vec3> random_points(int n, unsigned seed, double extent = 10.0) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-extent, extent);
  std::vector<Vec3> pts(n);
  for (Vec3& p : pts) p = Vec3(u(rng), u(rng), u(rng));
  return pts;
}

std::vector<double> brute_distances(const std::vector<Vec3>& pts, const Vec3& q) {
  std::vector<double> d;
  d.reserve(pts.size());
  for (const Vec3& p : pts) d.push_back((p - q).norm());
  return d;
}

}  // namespace

TEST(PointIndex, NearestMatchesBruteForce) {
  const std::vector<Vec3> pts = random_points(2000, 1);
  const PointIndex index(pts);
  EXPECT_EQ(index.size(), 2000);
  for (const Vec3& q : random_points(300, 2, 12.0)) {
    const std::vector<double> d = brute_distances(pts, q);
    const auto it = std::min_element(d.begin(), d.end());
    const Neighbor n = index.nearest(q);
    ASSERT_GE(n.index, 0);
    EXPECT_NEAR(n.distance, *it, 1e-12);
    EXPECT_NEAR(d[n.index], *it, 1e-12);  // the index points at a nearest point (ties allowed)
  }
}

TEST(PointIndex, KNearestMatchesBruteForceInOrder) {
  const std::vector<Vec3> pts = random_points(1500, 3);
  const PointIndex index(pts);
  for (const Vec3& q : random_points(100, 4)) {
    std::vector<double> d = brute_distances(pts, q);
    const std::vector<Neighbor> k = index.k_nearest(q, 9);
    ASSERT_EQ(k.size(), 9u);
    std::vector<double> sorted = d;
    std::sort(sorted.begin(), sorted.end());
    for (size_t i = 0; i < k.size(); ++i) {
      EXPECT_NEAR(k[i].distance, sorted[i], 1e-12);
      EXPECT_NEAR(d[k[i].index], k[i].distance, 1e-12);
      if (i > 0) {
        EXPECT_LE(k[i - 1].distance, k[i].distance);
      }
    }
  }
}

TEST(PointIndex, RadiusSearchMatchesBruteForce) {
  const std::vector<Vec3> pts = random_points(3000, 5);
  const PointIndex index(pts);
  for (const Vec3& q : random_points(100, 6)) {
    const double r = 2.5;
    const std::vector<double> d = brute_distances(pts, q);
    std::set<int> expected;
    for (int i = 0; i < static_cast<int>(pts.size()); ++i)
      if (d[i] <= r) expected.insert(i);
    const std::vector<int> found = index.radius_search(q, r);
    EXPECT_EQ(std::set<int>(found.begin(), found.end()), expected);
    EXPECT_EQ(found.size(), expected.size());  // no duplicates
    for (size_t i = 1; i < found.size(); ++i) EXPECT_LE(d[found[i - 1]], d[found[i]] + 1e-15);

    std::vector<Neighbor> buffer{{7, 1.0}};  // stale content is cleared
    index.radius_neighbors(q, r, buffer, false);
    EXPECT_EQ(buffer.size(), expected.size());
    for (const Neighbor& n : buffer) EXPECT_NEAR(n.distance, d[n.index], 1e-12);
  }
}

TEST(PointIndex, RadiusIsAClosedBall) {
  const PointIndex index(std::vector<Vec3>{{0, 0, 0}, {1, 0, 0}, {0, 2, 0}});
  const std::vector<int> found = index.radius_search(Vec3::Zero(), 1.0);
  EXPECT_EQ(found, (std::vector<int>{0, 1}));
  EXPECT_EQ(index.radius_search(Vec3::Zero(), 0.0), (std::vector<int>{0}));
  EXPECT_TRUE(index.radius_search(Vec3::Zero(), -1.0).empty());
}

TEST(PointIndex, PointsAtTheSameDistanceComeInIndexOrder) {
  // 60 points at exactly 1 from the origin (ten copies of each of the six unit vectors) and 80 at 2,
  // shuffled together: by ascending distance, then ascending index.
  std::vector<Vec3> pts;
  for (int copy = 0; copy < 10; ++copy)
    for (int s : {1, -1})
      for (int a = 0; a < 3; ++a) pts.emplace_back(static_cast<double>(s) * Vec3::Unit(a));
  for (int k = 0; k < 80; ++k) pts.emplace_back(2.0 * Vec3::Unit(k % 3));
  std::mt19937 rng(3);
  std::shuffle(pts.begin(), pts.end(), rng);
  const PointIndex index(pts);
  const std::vector<int> found = index.radius_search(Vec3::Zero(), 2.0);
  ASSERT_EQ(found.size(), pts.size());
  std::vector<int> expected(pts.size());
  std::iota(expected.begin(), expected.end(), 0);
  std::stable_sort(expected.begin(), expected.end(), [&](int a, int b) { return pts[a].norm() < pts[b].norm(); });
  EXPECT_EQ(found, expected);
}

TEST(PointIndex, EdgeCasesAndRebuild) {
  PointIndex empty;
  EXPECT_TRUE(empty.empty());
  EXPECT_EQ(empty.nearest(Vec3::Zero()).index, -1);
  EXPECT_TRUE(std::isinf(empty.nearest(Vec3::Zero()).distance));
  EXPECT_TRUE(empty.k_nearest(Vec3::Zero(), 3).empty());
  EXPECT_TRUE(empty.radius_search(Vec3::Zero(), 5.0).empty());

  PointIndex index(std::vector<Vec3>{{0, 0, 0}, {5, 0, 0}});
  EXPECT_EQ(index.k_nearest(Vec3(4, 0, 0), 10).size(), 2u);  // k > N gives N
  EXPECT_TRUE(index.k_nearest(Vec3::Zero(), 0).empty());
  EXPECT_EQ(index.nearest(Vec3(4, 0, 0)).index, 1);

  index.rebuild({{4, 0, 0}, {0, 0, 0}, {9, 9, 9}});
  EXPECT_EQ(index.size(), 3);
  EXPECT_EQ(index.nearest(Vec3(3.9, 0, 0)).index, 0);
  EXPECT_DOUBLE_EQ(index.points()[2].x(), 9.0);

  // Copies and moves answer like the original.
  const PointIndex copy = index;
  EXPECT_EQ(copy.nearest(Vec3(8, 8, 8)).index, 2);
  PointIndex moved = std::move(index);
  EXPECT_EQ(moved.nearest(Vec3(0.1, 0, 0)).index, 1);
  PointIndex assigned;
  assigned = copy;
  EXPECT_EQ(assigned.nearest(Vec3(8, 8, 8)).index, 2);
}

TEST(PointIndex, NonFiniteCoordinateIsInputError) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(PointIndex(std::vector<Vec3>{{0, 0, 0}, {nan, 0, 0}}), InputError);
  PointIndex index(std::vector<Vec3>{{0, 0, 0}});
  EXPECT_THROW(index.rebuild({{0, std::numeric_limits<double>::infinity(), 0}}), InputError);
  EXPECT_TRUE(index.empty());
  EXPECT_THROW(PointIndex(std::vector<Vec3>{{0, 0, 0}}, PointIndexOptions{0}), InputError);
}
