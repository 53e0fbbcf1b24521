// The distance field of a union of balls: values, the attaining ball, projection, bad input.
#include <crownlink/core/exceptions.h>
#include <crownlink/geometry/ball_field.h>
#include <gtest/gtest.h>

using namespace crownlink;

namespace {
BallField two_balls() { return BallField({Vec3(0, 0, 0), Vec3(3, 0, 0)}, {1.0, 2.0}); }
}  // namespace

TEST(BallField, PhiIsTheSignedDistanceToTheUnionInsideIt) {
  const BallField f = two_balls();
  EXPECT_DOUBLE_EQ(f(Vec3(0, 0, 0)), -1.0);
  EXPECT_DOUBLE_EQ(f(Vec3(3, 0, 0)), -2.0);
  EXPECT_DOUBLE_EQ(f(Vec3(0.5, 0, 0)), -0.5);  // ball 1: 0.5 - 1; ball 2: 2.5 - 2 = 0.5
  EXPECT_DOUBLE_EQ(f(Vec3(2.0, 0, 0)), -1.0);  // ball 2: 1 - 2; ball 1: 2 - 1 = 1
  EXPECT_DOUBLE_EQ(f(Vec3(0, 5, 0)), 0.0);  // outside every ball: the lower bound 0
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
