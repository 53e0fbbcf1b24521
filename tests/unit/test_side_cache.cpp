// SideCache: remembered side tests must give the answer of a fresh query at every step of a walk.
#include <crownlink/core/exceptions.h>
#include <crownlink/geometry/side_cache.h>

#include <gtest/gtest.h>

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

TEST(SideCache, ASlotOrHintOutOfRangeIsAnInputError) {
  const TriMesh m = test::icosphere(1.0, 1);
  const SurfaceDistance surface(m);
  SideCache cache(surface, 2);
  EXPECT_THROW((void)cache.inside(Vec3::Zero(), 2, 0), InputError);
  EXPECT_THROW((void)cache.inside(Vec3::Zero(), -1, 0), InputError);
  EXPECT_THROW((void)cache.inside(Vec3::Zero(), 0, m.num_vertices()), InputError);
}
