// The least thickness an abutment the crown can be seated on can give: a straight and a bulging can with
// known answers, a closed crown that cannot be seated, a tilted path, and every bad input.
#include <crownlink/core/exceptions.h>
#include <crownlink/design/insertion_bound.h>
#include <crownlink/design/thickness_bound.h>
#include <crownlink/mesh/mesh_topology.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <vector>

#include "test_helpers.h"

namespace crownlink {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kHeight = 6.0;
constexpr int kWallRings = 24;  // wall rings above the margin ring
constexpr int kSegments = 128;

/// An open crown around z: the wall r = radius(z) for z in [0, kHeight] (ring 0, z = 0, is the margin),
/// then a flat top at z = kHeight closed at the axis. Faces counter-clockwise seen from outside.
TriMesh can_crown(const std::function<double(double)>& radius) {
  std::vector<std::pair<double, double>> profile;  // (r, z) from the margin up, then in across the top
  for (int i = 0; i <= kWallRings; ++i) {
    const double z = kHeight * i / kWallRings;
    profile.emplace_back(radius(z), z);
  }
  const double top = radius(kHeight);
  for (int k = 1; k < 16; ++k) profile.emplace_back(top * (1.0 - k / 16.0), kHeight);
  TriMesh m;
  for (const auto& [r, z] : profile)
    for (int j = 0; j < kSegments; ++j) {
      const double phi = 2.0 * kPi * j / kSegments;
      m.vertices.emplace_back(r * std::cos(phi), r * std::sin(phi), z);
    }
  const int centre = m.num_vertices();
  m.vertices.emplace_back(0.0, 0.0, kHeight);
  auto at = [&](size_t i, int j) { return static_cast<int>(i) * kSegments + (j % kSegments); };
  for (size_t i = 0; i + 1 < profile.size(); ++i)
    for (int j = 0; j < kSegments; ++j) {
      m.faces.push_back({at(i, j), at(i, j + 1), at(i + 1, j + 1)});
      m.faces.push_back({at(i, j), at(i + 1, j + 1), at(i + 1, j)});
    }
  for (int j = 0; j < kSegments; ++j)
    m.faces.push_back({at(profile.size() - 1, j), at(profile.size() - 1, j + 1), centre});
  return m;
}

/// Minimum balls of radius r at every vertex but the margin ring's (a crown's margin band has none).
std::vector<double> balls_above_margin(const TriMesh& crown, double r) {
  std::vector<double> lower(crown.vertices.size(), r);
  for (int j = 0; j < kSegments; ++j) lower[j] = std::numeric_limits<double>::infinity();
  return lower;
}

/// Vertex j of wall ring i.
int wall_vertex(int ring, int j = 0) {
  return ring * kSegments + j;
}

const double kStraight = 5.0;
double straight(double) {
  return kStraight;
}
double bulging(double z) {
  return 4.0 + std::sin(kPi * z / kHeight);
}  // widest (5 mm) at mid-height

TEST(InsertionBound, OnAStraightWallItIsTheMinimum) {
  const TriMesh crown = can_crown(straight);
  const MeshTopology topology(crown);
  const std::vector<double> lower = balls_above_margin(crown, 1.0);
  const std::vector<int> mid = {wall_vertex(kWallRings / 2), wall_vertex(kWallRings / 2, 37)};
  const std::vector<double> seated = least_insertable_thickness(crown, topology, lower, Vec3::UnitZ(), mid);
  for (const double t : seated) {
    EXPECT_GE(t, 1.0 - 0.005);  // the wall's chords lie 0.0015 mm inside the circle
    EXPECT_LE(t, 1.0 + 0.05);   // the grid's columns are 0.05 mm apart
  }
}

TEST(InsertionBound, ATaperAddsItsConvergenceDownToTheLowestBall) {
  // The cone from a point at radius s and height z clears the lowest balls (radius R, height z1) when
  // (R - s - (z - z1) tan t) cos t >= r: the least thickness is r / cos t + (z - z1) tan t.
  const TriMesh crown = can_crown(straight);
  const MeshTopology topology(crown);
  const std::vector<double> lower = balls_above_margin(crown, 1.0);
  const int ring = kWallRings / 2;
  const double z = kHeight * ring / kWallRings, z1 = kHeight / kWallRings;
  for (const double taper : {3.0, 6.0}) {
    InsertionBoundOptions o;
    o.taper_deg = taper;
    const double t = taper * kPi / 180.0;
    const double expected = 1.0 / std::cos(t) + (z - z1) * std::tan(t);
    const std::vector<int> mid = {wall_vertex(ring)};
    const double seated = least_insertable_thickness(crown, topology, lower, Vec3::UnitZ(), mid, o)[0];
    EXPECT_NEAR(seated, expected, 0.05) << taper << " deg";
  }
}

TEST(InsertionBound, UnderABulgeItIsTheDepthOfTheBulgeMore) {
  // Seated along z, nothing may lie farther out than the lowest ring of balls allows (radius
  // bulging(z1) - 1): at the widest the crown is 5 - that thick, where any abutment could reach 1 mm.
  const TriMesh crown = can_crown(bulging);
  const MeshTopology topology(crown);
  const std::vector<double> lower = balls_above_margin(crown, 1.0);
  const std::vector<int> widest = {wall_vertex(kWallRings / 2)};
  const double expected = 5.0 - (bulging(kHeight / kWallRings) - 1.0);
  const double seated = least_insertable_thickness(crown, topology, lower, Vec3::UnitZ(), widest)[0];
  EXPECT_NEAR(seated, expected, 0.05);
  std::vector<Vec3> inward(crown.vertices.size());
  for (size_t v = 0; v < inward.size(); ++v)
    inward[v] = -Vec3(crown.vertices[v].x(), crown.vertices[v].y(), 0).normalized();
  inward.back() = -Vec3::UnitZ();
  const double free = least_possible_thickness(crown, topology, lower, inward, widest)[0];
  EXPECT_NEAR(free, 1.0, 0.02);  // without a path of insertion the minimum itself
}

TEST(InsertionBound, ANearerPointFartherAcrossTheAxisWinsOverADeeperOne) {
  // The lowest ring's balls are wider (1.1 mm) than the rest (1 mm). For a vertex on ring 2 the columns
  // 1.0-1.1 mm in from the wall hold points under that ring's balls, below the margin, about 1.2 mm away
  // (inside: the open crown's sign there follows the wall's face); the nearest point is level with the
  // vertex on the first column past the wide balls, 1.1 mm in. A search that took the deeper points before
  // every column out to their distance had been seen would answer about 1.2.
  const TriMesh crown = can_crown(straight);
  const MeshTopology topology(crown);
  std::vector<double> lower = balls_above_margin(crown, 1.0);
  for (int j = 0; j < kSegments; ++j) lower[static_cast<size_t>(wall_vertex(1, j))] = 1.1;
  const std::vector<int> ring2 = {wall_vertex(2)};
  const double t = least_insertable_thickness(crown, topology, lower, Vec3::UnitZ(), ring2)[0];
  EXPECT_NEAR(t, 1.1, 0.01);
}

TEST(InsertionBound, AVertexGetsTheSameAnswerAskedAloneOrAmongOthers) {
  // A batch searches its vertices in space order, reuses its heap and prunes each search by its
  // neighbour's answer; none of that may show in an answer. Under the bulge the answers grow from 1 to
  // 1.9 mm within a few rings, so neighbours' answers differ. (A guess that falls short, which makes the
  // search go again unpruned, has not been seen on any crown: the answers change little faster than the
  // distance between vertices, which the guess allows for.)
  const TriMesh crown = can_crown(bulging);
  const MeshTopology topology(crown);
  const std::vector<double> lower = balls_above_margin(crown, 1.0);
  InsertionBoundOptions o;
  o.taper_deg = 3.0;
  std::vector<int> batch;
  for (int ring = 1; ring <= kWallRings; ++ring)
    for (int j = 0; j < kSegments; j += 16) batch.push_back(wall_vertex(ring, j + ring % 16));
  const std::vector<double> together = least_insertable_thickness(crown, topology, lower, Vec3::UnitZ(), batch, o);
  double least = std::numeric_limits<double>::infinity(), most = 0.0;
  for (size_t k = 0; k < batch.size(); k += 8) {
    const std::vector<int> one = {batch[k]};
    const double alone = least_insertable_thickness(crown, topology, lower, Vec3::UnitZ(), one, o)[0];
    EXPECT_EQ(together[k], alone) << "vertex " << batch[k];
    least = std::min(least, alone);
    most = std::max(most, alone);
  }
  EXPECT_LT(least, 1.2);  // the case does ask for widening searches
  EXPECT_GT(most, 1.8);
}

TEST(InsertionBound, ATiltedPathGivesTheUprightAnswer) {
  TriMesh crown = can_crown(bulging);
  const double angle = 20.0 * kPi / 180.0;
  const Eigen::Matrix3d rot = Eigen::AngleAxisd(angle, Vec3::UnitX()).toRotationMatrix();
  for (Vec3& v : crown.vertices) v = rot * v + Vec3(1.0, -2.0, 3.0);
  const MeshTopology topology(crown);
  const std::vector<double> lower = balls_above_margin(crown, 1.0);
  const std::vector<int> widest = {wall_vertex(kWallRings / 2)};
  const double expected = 5.0 - (bulging(kHeight / kWallRings) - 1.0);
  EXPECT_NEAR(least_insertable_thickness(crown, topology, lower, rot * Vec3::UnitZ(), widest)[0], expected, 0.05);
}

TEST(InsertionBound, AClosedCrownCannotBeSeated) {
  const TriMesh crown = test::icosphere(5.0, 3);
  const MeshTopology topology(crown);
  const std::vector<double> lower(crown.vertices.size(), 1.0);
  const std::vector<int> all = {0, 7, 100, crown.num_vertices() - 1};
  for (const double t : least_insertable_thickness(crown, topology, lower, Vec3::UnitZ(), all))
    EXPECT_EQ(t, std::numeric_limits<double>::infinity());
}

TEST(InsertionBound, BadInputIsAnInputError) {
  const TriMesh crown = can_crown(straight);
  const MeshTopology topology(crown);
  const std::vector<double> lower = balls_above_margin(crown, 1.0);
  const std::vector<int> one = {wall_vertex(3)};
  auto run = [&](std::span<const double> l, const Vec3& axis, std::span<const int> v, const InsertionBoundOptions& o) {
    return least_insertable_thickness(crown, topology, l, axis, v, o);
  };
  const std::vector<double> short_lower(lower.begin(), lower.end() - 1);
  EXPECT_THROW(run(short_lower, Vec3::UnitZ(), one, {}), InputError);
  const std::vector<int> missing = {crown.num_vertices()};
  EXPECT_THROW(run(lower, Vec3::UnitZ(), missing, {}), InputError);
  EXPECT_THROW(run(lower, Vec3::Zero(), one, {}), InputError);
  EXPECT_THROW(run(lower, Vec3(std::nan(""), 0, 1), one, {}), InputError);
  InsertionBoundOptions o;
  o.taper_deg = 30.0;
  EXPECT_THROW(run(lower, Vec3::UnitZ(), one, o), InputError);
  o.taper_deg = -1.0;
  EXPECT_THROW(run(lower, Vec3::UnitZ(), one, o), InputError);
  o = {};
  o.grid_step = 0.0;
  EXPECT_THROW(run(lower, Vec3::UnitZ(), one, o), InputError);
  o = {};
  o.search_radius = 0.0;
  EXPECT_THROW(run(lower, Vec3::UnitZ(), one, o), InputError);
  EXPECT_TRUE(run(lower, Vec3::UnitZ(), {}, {}).empty());
}

}  // namespace
}  // namespace crownlink
