// SideCache: remembered side tests must give the answer of a fresh query at every step of a walk.
#include <crownlink/core/exceptions.h>
#include <crownlink/geometry/side_cache.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "test_helpers.h"

using namespace crownlink;

TEST(SideCache, RandomWalksGetTheFreshAnswerAndMostNeedNoQuery) {
  // Small steps inside and outside a closed sphere (radius 2), across it too.
  const TriMesh m = test::icosphere(2.0, 3);
  const SurfaceDistance surface(m);
  SideCache cache(surface, 8);
  std::mt19937 rng(5);
  std::normal_distribution<double> step(0.0, 0.03);
  int steps = 0, crossings = 0;
  for (int slot = 0; slot < 8; ++slot) {
    Vec3 x = Vec3(0.3 * slot - 1.0, 0.2, 0.1).normalized() * (slot % 2 == 0 ? 1.7 : 2.3);
    bool last = cache.inside(x, slot, 0);
    for (int k = 0; k < 400; ++k, ++steps) {
      x += Vec3(step(rng), step(rng), step(rng)) + 0.004 * (slot % 2 == 0 ? x : -x);  // drifting across
      const bool fresh = surface.signed_distance_from_hint(x, 0) < 0.0;
      ASSERT_EQ(cache.inside(x, slot, 0), fresh) << "slot " << slot << " step " << k;
      crossings += fresh != last;
      last = fresh;
    }
  }
  EXPECT_GT(crossings, 0);                // the walks did cross the surface
  EXPECT_LT(cache.queries(), steps / 2);  // and most steps were answered from memory
}

TEST(SideCache, BesideAnOpenRimTheSideFlipsAwayFromTheSurfaceAndIsStillRight) {
  // An open hemisphere (radius 2, rim at z = 0): a point circling its rim at 0.3 mm turns from inside to
  // outside through the rim's tangent plane, 0.3 mm from the surface. A remembered answer that ignored
  // the boundary would keep the old side there.
  const TriMesh m = test::hemisphere(2.0, 24, 96);
  const SurfaceDistance surface(m);
  SideCache cache(surface, 1);
  const Vec3 rim(2.0, 0.0, 0.0);
  int flips = 0;
  bool last = false;
  for (int k = 0; k <= 600; ++k) {
    const double a = M_PI * k / 600.0;  // from straight inside (-x) over the rim's bottom to outside (+x)
    const Vec3 x = rim + 0.3 * Vec3(-std::cos(a), 0.0, -std::sin(a) + 0.0);
    const bool fresh = surface.signed_distance_from_hint(x, 0) < 0.0;
    ASSERT_EQ(cache.inside(x, 0, 0), fresh) << "step " << k;
    if (k > 0) flips += fresh != last;
    last = fresh;
  }
  EXPECT_EQ(flips, 1);
}

TEST(SideCache, ADonorsPointDecidesAsAFreshQueryWouldAlsoBesideTheRim) {
  // The placement's case: many slots, each tested once, each with the slot before as its donor. Points
  // on an open hemisphere's inside and outside, and on both sides of its rim (a donor's point inside next
  // to the rim must not decide for a neighbour whose closest point is the rim): every answer is the
  // fresh query's, and most came from the donor.
  const TriMesh m = test::hemisphere(2.0, 24, 96);
  const SurfaceDistance surface(m);
  const int n = 2000;
  SideCache cache(surface, n);
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Vec3 x(0.0, 0.0, 1.0);
  int flips = 0;
  bool last = true;
  for (int slot = 0; slot < n; ++slot) {
    // A wandering chain of points 0.05 mm apart, 1.7-2.3 mm from the centre, above z = -0.4 (the cap is
    // z >= 0, its rim at z = 0).
    x += 0.05 * Vec3(u(rng), u(rng), u(rng)).normalized();
    x *= std::clamp(x.norm(), 1.7, 2.3) / x.norm();
    if (x.z() < -0.4) x.z() += 0.1;
    const bool fresh = surface.signed_distance_from_hint(x, 0) < 0.0;
    ASSERT_EQ(cache.inside(x, slot, 0, slot > 0 ? slot - 1 : -1), fresh) << "slot " << slot;
    flips += fresh != last;
    last = fresh;
  }
  EXPECT_GT(flips, 4);                // the chain crossed the surface (or passed the rim) often
  EXPECT_LT(cache.queries(), n / 2);  // and most slots were decided by their donor's point
  // Around the rim, as in the test above, each point a new slot whose donor is the one before: the side
  // flips once, 0.3 mm from the surface, where a donor that ignored the rim would keep the old side.
  SideCache rim_cache(surface, 601);
  int rim_flips = 0;
  for (int k = 0; k <= 600; ++k) {
    const double a = M_PI * k / 600.0;
    const Vec3 p = Vec3(2.0, 0.0, 0.0) + 0.3 * Vec3(-std::cos(a), 0.0, -std::sin(a));
    const bool fresh = surface.signed_distance_from_hint(p, 0) < 0.0;
    ASSERT_EQ(rim_cache.inside(p, k, 0, k > 0 ? k - 1 : -1), fresh) << "rim step " << k;
    if (k > 0) rim_flips += fresh != last;
    last = fresh;
  }
  EXPECT_EQ(rim_flips, 1);
  EXPECT_THROW((void)cache.inside(x, 0, 0, n), InputError);  // a donor out of range
}

TEST(SideCache, LongJumpsBesideACoarseRimGetTheFreshAnswer) {
  // The rule's allowance for the rim between its vertices, stressed: a hemisphere with an 8-sided rim
  // (edges 1.5 mm, so a rim edge's middle lies up to 0.75 mm nearer than its vertices) and jumps of up to
  // 0.6 mm between tests, from points whose closest surface point is near the rim. A remembered side that
  // took the nearest rim vertex for the rim keeps the old side past the flip beside the rim. (Without the
  // 2 |x - p| term the rule is unsound too, but not on a cap that curves away from its rim: see
  // tests/mutations.json, sc-holds-margin.)
  const TriMesh m = test::hemisphere(2.0, 4, 8);
  const SurfaceDistance surface(m);
  SideCache cache(surface, 4);
  std::mt19937 rng(21);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int flips = 0;
  for (int slot = 0; slot < 4; ++slot) {
    Vec3 x(1.6, 0.0, 0.2);
    bool last = cache.inside(x, slot, 0);
    for (int k = 0; k < 3000; ++k) {
      x += 0.6 * std::abs(u(rng)) * Vec3(u(rng), u(rng), u(rng)).normalized();
      // Kept within 0.8 mm of the rim's circle (radius 2 in z = 0), on both sides of it and of its plane.
      const Vec3 on_rim = 2.0 * Vec3(x.x(), x.y(), 0.0).normalized();
      if ((x - on_rim).norm() > 0.8) x = on_rim + 0.8 * (x - on_rim).normalized();
      const bool fresh = surface.signed_distance_from_hint(x, 0) < 0.0;
      ASSERT_EQ(cache.inside(x, slot, 0), fresh) << "slot " << slot << " step " << k << " at " << x.transpose();
      flips += fresh != last;
      last = fresh;
    }
  }
  EXPECT_GT(flips, 100);
}

TEST(SideCache, ASlotOrHintOutOfRangeIsAnInputError) {
  const TriMesh m = test::icosphere(1.0, 1);
  const SurfaceDistance surface(m);
  SideCache cache(surface, 2);
  EXPECT_THROW((void)cache.inside(Vec3::Zero(), 2, 0), InputError);
  EXPECT_THROW((void)cache.inside(Vec3::Zero(), -1, 0), InputError);
  EXPECT_THROW((void)cache.inside(Vec3::Zero(), 0, m.num_vertices()), InputError);
}
