// The least thickness any abutment meeting the minima can give a crown vertex: a sphere and a convex
// corner with a known answer, and the forced count.
#include <crownlink/core/exceptions.h>
#include <crownlink/design/thickness_bound.h>
#include <crownlink/geometry/ball_field.h>
#include <crownlink/geometry/closest_point.h>
#include <crownlink/mesh/mesh_topology.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "test_helpers.h"

using namespace crownlink;

namespace {
int nearest_vertex(const TriMesh& m, const Vec3& p) {
  int best = 0;
  for (int v = 1; v < m.num_vertices(); ++v)
    if ((m.vertices[v] - p).squaredNorm() < (m.vertices[best] - p).squaredNorm()) best = v;
  return best;
}
}  // namespace

TEST(ThicknessBound, OnAHemisphereItIsTheMinimum) {
  const TriMesh crown = test::hemisphere(5.0, 24, 96);
  const MeshTopology topology(crown);
  const std::vector<double> lower(crown.vertices.size(), 1.0);
  std::vector<Vec3> inward;
  for (const Vec3& v : crown.vertices) inward.emplace_back(-v.normalized());
  const std::vector<int> vertices = {0, nearest_vertex(crown, Vec3(3, 0, 4)), nearest_vertex(crown, Vec3(0, -4, 3))};
  const std::vector<double> least = least_possible_thickness(crown, topology, lower, inward, vertices);
  for (double t : least) EXPECT_NEAR(t, 1.0, 0.005);
}

TEST(ThicknessBound, ColumnsFindTheNearestClearPointWhereFewRaysMissIt) {
  // Eight rays and no local search land far from the inward normal; the columns along z (the nearest
  // point whose downward ray meets no ball) still find the minimum, and never less.
  const TriMesh crown = test::hemisphere(5.0, 24, 96);
  const MeshTopology topology(crown);
  const std::vector<double> lower(crown.vertices.size(), 1.0);
  std::vector<Vec3> inward;
  for (const Vec3& v : crown.vertices) inward.emplace_back(-v.normalized());
  const std::vector<int> vertices = {nearest_vertex(crown, Vec3(3, 0, 4)), nearest_vertex(crown, Vec3(0, -4, 3)),
                                     nearest_vertex(crown, Vec3(-2, 2, 4.1))};
  ThicknessBoundOptions few;
  few.directions = 8;
  few.refine_levels = 0;
  const std::vector<double> rays = least_possible_thickness(crown, topology, lower, inward, vertices, few);
  few.columns_axis = Vec3::UnitZ();
  const std::vector<double> both = least_possible_thickness(crown, topology, lower, inward, vertices, few);
  double gain = 0.0;
  for (size_t k = 0; k < vertices.size(); ++k) {
    EXPECT_LE(both[k], rays[k]) << k;
    gain = std::max(gain, rays[k] - both[k]);
    EXPECT_GE(both[k], 1.0 - 0.005) << k;
    EXPECT_LE(both[k], 1.0 + 0.05) << k;  // the columns are 0.05 mm apart
  }
  EXPECT_GT(gain, 0.1);  // the few rays miss the nearest point somewhere
}

TEST(ThicknessBound, AlongARayTheFirstClearPointIsExact) {
  // Balls on the x axis at 0, 1, 2 with radii 0.8, 0.7, 0.9 (each overlapping the next), inside a large
  // sphere: along +x from the origin the first point in no ball is the last ball's exit, 2.9 mm; along
  // +y it is the first ball's, 0.8 mm. Exact up to rounding, not to a bisection tolerance.
  const BallField balls({Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(2, 0, 0)}, {0.8, 0.7, 0.9});
  const TriMesh sphere = test::icosphere(20.0, 3);
  const SurfaceDistance inside(sphere);
  ThicknessBoundOptions o;
  o.refine_levels = 0;  // the ray itself, no local search
  const ClearPoint x = nearest_clear_point(balls, inside, Vec3::Zero(), 0, Vec3::UnitX(), {Vec3::UnitX()}, o);
  EXPECT_NEAR(x.distance, 2.9, 1e-8);
  EXPECT_NEAR((x.point - Vec3(2.9, 0, 0)).norm(), 0.0, 1e-8);
  const ClearPoint y = nearest_clear_point(balls, inside, Vec3::Zero(), 0, Vec3::UnitY(), {Vec3::UnitY()}, o);
  EXPECT_NEAR(y.distance, 0.8, 1e-8);
  // A ray that leaves the crown before it clears the balls finds nothing.
  const TriMesh small = test::icosphere(2.0, 3);
  const SurfaceDistance tight(small);
  EXPECT_FALSE(
      std::isfinite(nearest_clear_point(balls, tight, Vec3::Zero(), 0, Vec3::UnitX(), {Vec3::UnitX()}, o).distance));
}

TEST(ThicknessBound, EveryRayFindsItsFirstClearPointAsABruteForceDoes) {
  // With no local search the answer is the least over the rays of each ray's first clear point: found
  // here by brute force (the union of every ball's chord interval on the ray, the end of the stretch
  // holding 0; infinite when that point is outside the crown), on an open hemisphere with uneven balls.
  // The search's shortcuts (hints from the previous ray, the limit) must not change it.
  const TriMesh crown = test::hemisphere(5.0, 24, 96);
  const SurfaceDistance surface(crown);
  std::vector<double> radii(crown.vertices.size(), 1.0);
  for (size_t k = 0; k < radii.size(); ++k) radii[k] += 0.6 * std::abs(std::sin(1.7 * static_cast<double>(k)));
  const BallField balls(crown.vertices, radii);
  const std::vector<Vec3> directions = sphere_directions(96);
  ThicknessBoundOptions o;
  o.refine_levels = 0;
  auto first_clear = [&](const Vec3& c, const Vec3& d) {
    std::vector<std::pair<double, double>> chords;
    for (size_t k = 0; k < radii.size(); ++k) {
      const Vec3 e = c - crown.vertices[k];
      const double b = e.dot(d), disc = b * b - (e.squaredNorm() - radii[k] * radii[k]);
      if (disc > 0) chords.emplace_back(-b - std::sqrt(disc), -b + std::sqrt(disc));
    }
    std::sort(chords.begin(), chords.end());
    double h = 0;
    for (const auto& [enter, leave] : chords)
      if (enter <= h) h = std::max(h, leave);
    return surface.signed_distance_from_hint(c + h * d, 0) < 0 ? h : std::numeric_limits<double>::infinity();
  };
  int compared = 0;
  for (int v = 0; v < crown.num_vertices(); v += 9) {
    const Vec3& c = crown.vertices[v];
    const Vec3 inward = -c.normalized();
    double expected = std::numeric_limits<double>::infinity();
    for (const Vec3& d : directions)
      if (d.dot(inward) >= -0.3) expected = std::min(expected, first_clear(c, d));
    const ClearPoint found = nearest_clear_point(balls, surface, c, v, inward, directions, o);
    if (!std::isfinite(expected)) {
      EXPECT_FALSE(std::isfinite(found.distance)) << "vertex " << v;
      continue;
    }
    EXPECT_NEAR(found.distance, expected, 1e-7) << "vertex " << v;
    ++compared;
  }
  EXPECT_GT(compared, 50);
}

TEST(ThicknessBound, ASideCacheGivesTheSameClearPoints) {
  // Every fourth vertex of an open hemisphere (rays past 90 deg from inward leave it, some below its rim),
  // its clear point with the crown's side tests remembered in one SideCache over all calls and without
  // (fails when the cache ignores the rim: checked).
  const TriMesh crown = test::hemisphere(5.0, 24, 96);
  const SurfaceDistance surface(crown);
  std::vector<Vec3> centres = crown.vertices;
  std::vector<double> radii(centres.size(), 1.0);
  for (size_t k = 0; k < radii.size(); k += 7) radii[k] = 1.6;  // uneven: clear points off the plain offset
  const BallField balls(centres, radii);
  const std::vector<Vec3> directions = sphere_directions(96);
  SideCache sides(surface, crown.num_vertices());
  for (int v = 0; v < crown.num_vertices(); v += 4) {
    const Vec3 inward = -crown.vertices[v].normalized();
    const ClearPoint plain = nearest_clear_point(balls, surface, crown.vertices[v], v, inward, directions);
    const ClearPoint cached = nearest_clear_point(balls, surface, crown.vertices[v], v, inward, directions, {}, &sides);
    EXPECT_EQ(plain.distance, cached.distance) << "vertex " << v;
    EXPECT_EQ(plain.point, cached.point) << "vertex " << v;
  }
  EXPECT_GT(sides.queries(), 0);
}

TEST(ThicknessBound, AtAConvexCornerTheAxialVertexBelowTheEdgeIsForcedThick) {
  // A cube: top face "occlusal" (minimum 1.5 mm), the rest "axial" (1.0 mm). Under the top edge the
  // nearest point clear of every ball is the corner of the eroded cube: an axial vertex h below the
  // edge is sqrt(1.0^2 + (1.5 - h)^2) from it (up to the ripple of the balls, spacing 0.25 mm).
  const TriMesh crown = test::box(Vec3(-4, -4, -4), Vec3(4, 4, 4), 32);
  const MeshTopology topology(crown);
  RegionLabels labels;
  labels.region.assign(crown.vertices.size(), Region::Axial);
  labels.in_margin_band.assign(crown.vertices.size(), 0);
  std::vector<double> lower(crown.vertices.size(), 1.0);
  std::vector<Vec3> inward;
  for (size_t v = 0; v < crown.vertices.size(); ++v) {
    inward.emplace_back(-crown.vertices[v].normalized());
    if (crown.vertices[v].z() > 4.0 - 1e-9) {
      labels.region[v] = Region::Occlusal;
      lower[v] = 1.5;
    }
  }
  const int below_edge = nearest_vertex(crown, Vec3(4, 0, 3.75));
  const int mid_side = nearest_vertex(crown, Vec3(4, 0, -1));
  const int top = nearest_vertex(crown, Vec3(0, 0, 4));
  const std::vector<double> least =
      least_possible_thickness(crown, topology, lower, inward, std::vector<int>{below_edge, mid_side, top});
  EXPECT_NEAR(least[0], std::sqrt(1.0 + 1.25 * 1.25), 0.05);  // 1.60: more than the axial 1.5
  EXPECT_NEAR(least[1], 1.0, 0.005);
  EXPECT_NEAR(least[2], 1.5, 0.005);

  // A field that has both too thick at 1.7 mm: only the one under the edge is forced.
  ThicknessField field;
  field.value.assign(crown.vertices.size(), 1.2);
  for (size_t v = 0; v < crown.vertices.size(); ++v)
    if (labels.region[v] == Region::Occlusal) field.value[v] = 1.7;
  field.value[below_edge] = 1.7;
  field.value[mid_side] = 1.7;
  const ForcedTooThick forced = forced_too_thick(crown, topology, labels, ThicknessRanges{}, field, inward);
  EXPECT_EQ(forced.axial_checked, 2);
  EXPECT_EQ(forced.axial, 1);
  EXPECT_EQ(forced.occlusal_checked, 0);  // 1.7 is in the occlusal range
}

TEST(ThicknessBound, WrongSizesAreAnInputError) {
  const TriMesh crown = test::hemisphere(5.0, 6, 12);
  const MeshTopology topology(crown);
  const std::vector<double> lower(3, 1.0);
  const std::vector<Vec3> inward(crown.vertices.size(), Vec3::UnitZ());
  EXPECT_THROW((void)least_possible_thickness(crown, topology, lower, inward, std::vector<int>{0}), InputError);
  const std::vector<double> ok(crown.vertices.size(), 1.0);
  EXPECT_THROW((void)least_possible_thickness(crown, topology, ok, inward, std::vector<int>{-1}), InputError);
}
