// The distance field of a union of balls: values, the attaining ball, projection, bad input.
#include <crownlink/core/exceptions.h>
#include <crownlink/geometry/ball_field.h>

#include <gtest/gtest.h>

#include <random>

using namespace crownlink;

namespace {
BallField two_balls() {
  return BallField({Vec3(0, 0, 0), Vec3(3, 0, 0)}, {1.0, 2.0});
}

/// `count` balls on and around a sphere of radius 5 (as the crown's balls are), radii in [0, 2) and, with
/// `some_large`, every tenth in [0, 6).
void random_balls(std::mt19937& rng, bool some_large, std::vector<Vec3>& centres, std::vector<double>& radii,
                  int count = 2000) {
  std::uniform_real_distribution<double> u(-1.0, 1.0), ur(0.0, 2.0);
  for (int k = 0; k < count; ++k) {
    Vec3 d(u(rng), u(rng), u(rng));
    if (d.norm() < 1e-3) d = Vec3(1, 0, 0);
    centres.emplace_back(5.0 * d.normalized() + 0.2 * Vec3(u(rng), u(rng), u(rng)));
    radii.push_back(some_large && k % 10 == 0 ? 3.0 * ur(rng) : ur(rng));
  }
}
}  // namespace

TEST(BallField, PhiIsTheSignedDistanceToTheUnionInsideIt) {
  const BallField f = two_balls();
  EXPECT_DOUBLE_EQ(f(Vec3(0, 0, 0)), -1.0);
  EXPECT_DOUBLE_EQ(f(Vec3(3, 0, 0)), -2.0);
  EXPECT_DOUBLE_EQ(f(Vec3(0.5, 0, 0)), -0.5);  // ball 1: 0.5 - 1; ball 2: 2.5 - 2 = 0.5
  EXPECT_DOUBLE_EQ(f(Vec3(2.0, 0, 0)), -1.0);  // ball 2: 1 - 2; ball 1: 2 - 1 = 1
  EXPECT_DOUBLE_EQ(f(Vec3(0, 5, 0)), 0.0);     // outside every ball: the lower bound 0
}

TEST(BallField, NearestNamesTheBallAndIsExactWithinTheSlack) {
  const BallField f = two_balls();
  const BallField::Nearest n = f.nearest(Vec3(0, 1.5, 0), 1.0);
  ASSERT_TRUE(n.found);
  EXPECT_NEAR(n.phi, 0.5, 1e-12);
  EXPECT_EQ(n.centre, Vec3(0, 0, 0));
  EXPECT_FALSE(f.nearest(Vec3(0, 9, 0), 1.0).found);
}

TEST(BallField, ProjectLandsOnTheBoundaryOfTheUnion) {
  const BallField f = two_balls();
  Vec3 inside(0, 0.5, 0);
  ASSERT_TRUE(f.project(inside, 0.5, 1e-4));
  EXPECT_NEAR(f.nearest(inside, 0.5).phi, 0.0, 1e-3);
  EXPECT_GE(f.nearest(inside, 0.5).phi, -1e-4);
  Vec3 outside(0, 1.3, 0);
  ASSERT_TRUE(f.project(outside, 0.5, 1e-4));
  EXPECT_NEAR(outside.y(), 1.0, 1e-12);  // onto the nearer sphere, straight in
  Vec3 far(0, 3.0, 0);
  EXPECT_FALSE(f.project(far, 0.5, 1e-4));
}

TEST(BallField, BadInputIsAnInputError) {
  EXPECT_THROW(BallField({Vec3(0, 0, 0)}, {1.0, 2.0}), InputError);
  EXPECT_THROW(BallField({Vec3(0, 0, 0)}, {-1.0}), InputError);
  EXPECT_THROW(BallField({Vec3(0, 0, 0)}, {std::nan("")}), InputError);
}

TEST(BallField, TreeSearchEqualsTheBruteForceOverEveryBall) {
  // 2,000 balls of mixed radii on and around a sphere (as the crown's balls are), queried inside,
  // outside and far away with several slacks: the kd-tree's pruning by the node's largest radius must
  // never skip the attaining ball. With 6,000 the tree's two halves are built on two threads.
  for (const int count : {2000, 6000}) {
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    std::vector<Vec3> centres;
    std::vector<double> radii;
    random_balls(rng, true, centres, radii, count);
    BallField f(centres, radii);
    f.radius(17) = 4.0;  // a radius changed after construction
    radii[17] = 4.0;
    f.update_max();
    for (int q = 0; q < 3000; ++q) {
      const Vec3 x = (q % 3 == 0 ? 9.0 : 6.0) * Vec3(u(rng), u(rng), u(rng));
      const double slack = q % 4 == 0 ? 0.0 : 0.5 * (q % 4);
      double best = slack;
      int arg = -1;
      for (int k = 0; k < count; ++k) {
        const double phi = (x - centres[k]).norm() - radii[k];
        if (phi < best) {
          best = phi;
          arg = k;
        }
      }
      const BallField::Nearest n = f.nearest(x, slack);
      ASSERT_EQ(n.found, arg >= 0) << "query " << q;
      if (arg >= 0) {
        EXPECT_EQ(n.phi, best) << "query " << q;
        EXPECT_EQ(n.centre, centres[arg]) << "query " << q;
      } else {
        EXPECT_EQ(n.phi, slack);
      }
    }
  }
}

TEST(BallField, EqualBallsTieToTheLowerIndex) {
  const BallField f({Vec3(1, 0, 0), Vec3(-1, 0, 0), Vec3(0, 1, 0)}, {0.5, 0.5, 0.2});
  EXPECT_EQ(f.nearest(Vec3(0, 0, 0), 1.0).centre, Vec3(1, 0, 0));
}

TEST(BallField, EqualBallsInATreeTieToTheLowerIndexWhateverTheHint) {
  // 3,000 balls (a tree whose leaves hold the balls in no index order) and three copies each of three
  // balls, larger than any other ball there: the answer is the lowest index among the equal copies,
  // whichever copy (or the original) the hint names.
  std::mt19937 rng(5);
  std::vector<Vec3> centres;
  std::vector<double> radii;
  random_balls(rng, false, centres, radii, 3000);
  const int originals[3] = {17, 1200, 2999};
  for (int copy = 0; copy < 3; ++copy)
    for (int o : originals) {
      centres.push_back(centres[static_cast<size_t>(o)]);
      radii.push_back(3.0);  // the random radii are below 2
    }
  const BallField f(centres, radii);
  for (int k = 0; k < 3; ++k) {
    const int first = 3000 + k;
    const Vec3 x = centres[static_cast<size_t>(first)] + Vec3(0.01, -0.02, 0.005);
    for (int hint : {-1, first, first + 3, first + 6, originals[k]}) {
      const BallField::Nearest nb = f.nearest(x, 0.0, hint);
      ASSERT_TRUE(nb.found);
      EXPECT_EQ(nb.ball, first) << "hint " << hint;
    }
  }
}

TEST(BallField, APointOnASphereIsNotInsideWithOrWithoutAHint) {
  // phi < 0 is "inside": a point exactly on a ball's sphere (and in no other ball) is not, whether the
  // hint names that ball or none does.
  const BallField f({Vec3(0, 0, 0), Vec3(4, 0, 0), Vec3(0, 0, 8)}, {1.0, 0.5, 2.0});
  const Vec3 on_spheres[] = {{1, 0, 0}, {0, -1, 0}, {4.5, 0, 0}, {4, 0, 0.5}, {0, 0, 6}, {2, 0, 8}};
  const int ball_of[] = {0, 0, 1, 1, 2, 2};
  for (int k = 0; k < 6; ++k) {
    for (int hint : {-1, ball_of[k]}) {
      int h = hint;
      EXPECT_FALSE(f.inside(on_spheres[k], h)) << on_spheres[k].transpose() << " hint " << hint;
      EXPECT_EQ(h, hint);
    }
    EXPECT_EQ(f(on_spheres[k]), 0.0);
  }
}

TEST(BallField, WithANegativeSlackWhatIsNotFoundIsBoundedBelowByTheSlack) {
  // nearest(x, slack) finds the ball only when phi(x) < slack; otherwise its phi is a lower bound of
  // phi(x). With a negative slack x may still be inside a ball, less deeply than the slack: the bound
  // is then the slack, not 0.
  const BallField f({Vec3(0, 0, 0)}, {1.0});
  const BallField::Nearest shallow = f.nearest(Vec3(0.8, 0, 0), -0.5);  // phi = -0.2
  EXPECT_FALSE(shallow.found);
  EXPECT_LE(shallow.phi, -0.2);
  EXPECT_EQ(shallow.phi, -0.5);
  const BallField::Nearest deep = f.nearest(Vec3(0.3, 0, 0), -0.5);  // phi = -0.7
  ASSERT_TRUE(deep.found);
  EXPECT_NEAR(deep.phi, -0.7, 1e-15);
  const BallField::Nearest outside = f.nearest(Vec3(3, 0, 0), 0.5);  // phi = 2
  EXPECT_FALSE(outside.found);
  EXPECT_EQ(outside.phi, 0.5);
}

TEST(BallField, FloatBoundsNeverSkipTheAnswerFarFromTheOrigin) {
  // The tree prunes with float bounds (rounded outward, less an allowance); the balls are tested in
  // double. Far from the origin (a scan in machine coordinates) float rounding is about 1e-4 mm, so
  // queries on and within 1e-9 mm of the spheres are where a bound that is not a lower bound would
  // skip the attaining ball.
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0), ur(0.5, 1.8);
  const Vec3 offset(1500.0, -2500.0, 800.0);
  std::vector<Vec3> centres;
  std::vector<double> radii;
  for (int k = 0; k < 1500; ++k) {
    centres.emplace_back(offset + 4.0 * Vec3(u(rng), u(rng), 0.3 * u(rng)));
    radii.push_back(ur(rng));
  }
  const BallField f(centres, radii);
  // The case where a bound is tight: the ball extreme along a direction, with the largest radius of
  // its leaf, queried just inside its sphere beyond it, where |x - box| - r_max equals its φ.
  for (int trial = 0; trial < 400; ++trial) {
    std::vector<Vec3> c;
    std::vector<double> r;
    for (int k = 0; k < 12; ++k) {
      c.emplace_back(offset + Vec3(u(rng), u(rng), u(rng)));
      r.push_back(0.5 + 0.1 * ur(rng));
    }
    Vec3 dir(u(rng), u(rng), u(rng));
    if (dir.norm() < 1e-3) dir = Vec3(1, 0, 0);
    dir.normalize();
    int k = 0;
    for (int j = 1; j < 12; ++j)
      if (c[j].dot(dir) > c[k].dot(dir)) k = j;
    r[k] = 1.0;
    const BallField g(c, r);
    const Vec3 x = c[k] + (r[k] - 1e-9) * dir;
    const BallField::Nearest n = g.nearest(x, 0.0);
    ASSERT_TRUE(n.found) << "trial " << trial;
    double best = 0.0;
    for (int j = 0; j < 12; ++j) best = std::min(best, (x - c[j]).norm() - r[j]);
    EXPECT_EQ(n.phi, best) << "trial " << trial;
  }
  for (int q = 0; q < 2000; ++q) {
    const int k = q % 1500;
    Vec3 dir(u(rng), u(rng), u(rng));
    if (dir.norm() < 1e-3) dir = Vec3(0, 0, 1);
    const double nudge = (q % 3 - 1) * 1e-9;
    const Vec3 x = centres[k] + (radii[k] + nudge) * dir.normalized();
    double best = 0.0;
    int arg = -1;
    for (int j = 0; j < 1500; ++j) {
      const double phi = (x - centres[j]).norm() - radii[j];
      if (phi < best || (phi == best && arg >= 0 && j < arg)) {
        best = phi;
        arg = j;
      }
    }
    const BallField::Nearest n = f.nearest(x, 0.0);
    ASSERT_EQ(n.found, arg >= 0) << "query " << q;
    if (arg >= 0) {
      EXPECT_EQ(n.phi, best) << "query " << q;
      EXPECT_EQ(n.centre, centres[arg]) << "query " << q;
    }
  }
}

TEST(BallField, CylinderBoundsNeverSkipTheAnswerOnATiltedPatch) {
  // The tree also bounds a node by a cylinder around its centres (axis: their direction of least
  // spread). Balls on a plane tilted against every axis (as a crown's flank is), 0.05 mm thick, far from
  // the origin: the tight queries lie just inside the sphere of the ball farthest off the plane, straight
  // above or below it, where the distance to the cylinder of any node holding it, less r_max, equals its
  // φ. A cylinder that did not hold every centre (too short, off axis) skips the attaining ball there.
  std::mt19937 rng(23);
  std::uniform_real_distribution<double> u(-1.0, 1.0), ur(1.0, 1.6);
  const Vec3 offset(-900.0, 1200.0, 400.0);
  const Vec3 normal = Vec3(1.0, 2.0, 3.0).normalized();
  const Vec3 e1 = normal.cross(Vec3::UnitX()).normalized(), e2 = normal.cross(e1);
  std::vector<Vec3> centres;
  std::vector<double> radii;
  for (int k = 0; k < 3000; ++k) {
    centres.emplace_back(offset + 6.0 * u(rng) * e1 + 6.0 * u(rng) * e2 + 0.05 * u(rng) * normal);
    radii.push_back(ur(rng));
  }
  const BallField f(centres, radii);
  auto brute = [&](const Vec3& x) {
    double best = 0.0;
    int arg = -1;
    for (int j = 0; j < static_cast<int>(centres.size()); ++j) {
      const double phi = (x - centres[j]).norm() - radii[j];
      if (phi < best || (phi == best && arg >= 0 && j < arg)) {
        best = phi;
        arg = j;
      }
    }
    return std::pair(best, arg);
  };
  std::vector<Vec3> queries;
  for (int k = 0; k < 3000; k += 7) {  // straight above and below each ball, just inside its sphere
    for (double side : {1.0, -1.0}) queries.emplace_back(centres[k] + side * (radii[k] - 1e-9) * normal);
  }
  for (int q = 0; q < 1000; ++q)  // anywhere near the patch
    queries.emplace_back(offset + 7.0 * u(rng) * e1 + 7.0 * u(rng) * e2 + 2.0 * u(rng) * normal);
  for (size_t q = 0; q < queries.size(); ++q) {
    const auto [best, arg] = brute(queries[q]);
    const BallField::Nearest n = f.nearest(queries[q], 0.0);
    ASSERT_EQ(n.found, arg >= 0) << "query " << q;
    if (arg >= 0) {
      EXPECT_EQ(n.phi, best) << "query " << q;
      EXPECT_EQ(n.ball, arg) << "query " << q;
    }
  }
}

TEST(BallField, AHintNeverChangesTheAnswer) {
  // The same random field as above: nearest() with any hint (the attaining ball, a ball far away, a
  // ball holding the point but not deepest, none, out of range) gives the unhinted answer bit for bit;
  // inside() decides as operator() does and leaves the hint at a ball holding the point; project()
  // with a hint lands where it does without one.
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Vec3> centres;
  std::vector<double> radii;
  random_balls(rng, false, centres, radii);
  const BallField f(centres, radii);
  int holding_hints = 0;
  for (int q = 0; q < 3000; ++q) {
    const Vec3 x = 6.0 * Vec3(u(rng), u(rng), u(rng));
    const double slack = q % 3 == 0 ? 0.0 : 0.3;
    const BallField::Nearest plain = f.nearest(x, slack);
    int holding = -1;  // some ball holding x that is not the deepest
    for (int k = 0; k < 2000 && holding < 0; ++k)
      if (k != plain.ball && (x - centres[k]).norm() < radii[k]) holding = k;
    holding_hints += holding >= 0;
    for (int hint : {plain.ball, holding, q % 2000, -1, 5000}) {
      const BallField::Nearest n = f.nearest(x, slack, hint);
      ASSERT_EQ(n.found, plain.found) << "query " << q << " hint " << hint;
      EXPECT_EQ(n.phi, plain.phi) << "query " << q << " hint " << hint;
      EXPECT_EQ(n.ball, plain.ball) << "query " << q << " hint " << hint;
      int h = hint;
      const bool in = f.inside(x, h);
      EXPECT_EQ(in, f(x) < 0.0) << "query " << q << " hint " << hint;
      if (in) {
        EXPECT_LT((x - centres[static_cast<size_t>(h)]).norm(), radii[static_cast<size_t>(h)]);
      } else {
        EXPECT_EQ(h, hint);
      }
    }
    Vec3 a = x, b = x;
    int h = holding;
    const bool pa = f.project(a, 0.5, 1e-4), pb = f.project(b, 0.5, 1e-4, &h);
    ASSERT_EQ(pa, pb) << "query " << q;
    EXPECT_EQ(a, b) << "query " << q;
  }
  EXPECT_GT(holding_hints, 300);  // the case where a hint holds x but is not the answer was exercised
}

TEST(BallField, InsideDecidesOnEverySphereAsTheDeepestBallDoes) {
  // Points a hair inside and outside each ball's sphere (1e-12 relative) and 1,500 mm off the origin,
  // where the float bounds' allowance decides: inside() with no hint (its search ends at the first ball
  // holding x) answers as nearest() does, and names a ball that holds x.
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Vec3> centres;
  std::vector<double> radii;
  random_balls(rng, true, centres, radii);
  const Vec3 offset(1500.0, -800.0, 300.0);
  for (Vec3& c : centres) c += offset;
  const BallField f(centres, radii);
  int in_count = 0, out_count = 0;
  for (size_t k = 0; k < centres.size(); ++k) {
    // Mostly away from the shell's centre, so that some of the points lie outside every ball.
    const Vec3 d = ((centres[k] - offset).normalized() + 0.3 * Vec3(u(rng), u(rng), u(rng))).normalized();
    for (double s : {1.0 - 1e-12, 1.0 + 1e-12}) {
      const Vec3 x = centres[k] + s * radii[k] * d;
      int h = -1;
      const bool in = f.inside(x, h);
      ASSERT_EQ(in, f.nearest(x, 0.0).phi < 0.0) << "ball " << k << " scale " << s;
      if (in) {
        EXPECT_LT((x - centres[static_cast<size_t>(h)]).norm(), radii[static_cast<size_t>(h)]) << "ball " << k;
        ++in_count;
      } else {
        ++out_count;
      }
    }
  }
  EXPECT_GT(in_count, 1000);
  EXPECT_GT(out_count, 30);  // points outside every ball, next to a sphere
}
