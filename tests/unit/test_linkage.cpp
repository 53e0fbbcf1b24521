#include <crownlink/design/linkage.h>

#include <gtest/gtest.h>

using namespace crownlink;

namespace {
const LocalFrame kFrame{};               // world = local
const Vec3 kScale(0.875, 0.875, 0.767);  // s of Eq. 3.1 for a 10 × 10 × 7.5 box
const ThicknessRange kAxial{1.0, 1.5};
}  // namespace

TEST(Linkage, ProportionalIsEq46InTheFrame) {
  const Vec3 D(1.0, -2.0, 0.5);
  const LinkageResult r =
      linkage_displacement(D, kFrame, kScale, LinkageMode::Proportional, 1.25, Vec3::UnitX(), kAxial);
  EXPECT_NEAR(r.d.x(), 0.875, 1e-12);
  EXPECT_NEAR(r.d.y(), -1.75, 1e-12);
  EXPECT_NEAR(r.d.z(), 0.5 * 0.767, 1e-12);
}

TEST(Linkage, NoneMovesTheAbutmentLikeTheCrown) {
  const Vec3 D(2.0, 0, 0);
  const LinkageResult r = linkage_displacement(D, kFrame, kScale, LinkageMode::None, 1.25, Vec3::UnitX(), kAxial);
  EXPECT_EQ(r.d, D);
  EXPECT_DOUBLE_EQ(r.predicted_thickness, 1.25);
}

TEST(Linkage, LimitedKeepsTheThicknessInRangeWhereProportionalLeavesIt) {
  // Fig. 8: a large outward drag (3 mm) at an axial point of 1.25 mm.
  const Vec3 D(3.0, 0, 0);
  const LinkageResult prop =
      linkage_displacement(D, kFrame, kScale, LinkageMode::Proportional, 1.25, Vec3::UnitX(), kAxial);
  const LinkageResult lim = linkage_displacement(D, kFrame, kScale, LinkageMode::Limited, 1.25, Vec3::UnitX(), kAxial);
  EXPECT_GT(prop.predicted_thickness, kAxial.hi);  // 1.25 + 3·0.125 = 1.625
  EXPECT_TRUE(lim.limited);
  EXPECT_GE(lim.predicted_thickness, kAxial.lo);
  EXPECT_LE(lim.predicted_thickness, kAxial.hi);
  EXPECT_NEAR(lim.predicted_thickness, 1.25 + (D - lim.d).dot(Vec3::UnitX()), 1e-12);  // consistent
}

TEST(Linkage, LimitedLeavesSmallDragsProportional) {
  const Vec3 D(0.5, 0.2, 0);
  const LinkageResult prop =
      linkage_displacement(D, kFrame, kScale, LinkageMode::Proportional, 1.25, Vec3::UnitX(), kAxial);
  const LinkageResult lim = linkage_displacement(D, kFrame, kScale, LinkageMode::Limited, 1.25, Vec3::UnitX(), kAxial);
  EXPECT_FALSE(lim.limited);
  EXPECT_EQ(lim.d, prop.d);
}

TEST(Linkage, LimitedRestoresAThinPointIntoRange) {
  // Already too thin (0.8 mm) and pressed further in: the abutment retreats more than proportionally.
  const Vec3 D(-1.0, 0, 0);
  const LinkageResult lim = linkage_displacement(D, kFrame, kScale, LinkageMode::Limited, 0.8, Vec3::UnitX(), kAxial);
  EXPECT_TRUE(lim.limited);
  EXPECT_NEAR(lim.predicted_thickness, 1.05, 1e-12);  // lo + safety margin
  EXPECT_LT(lim.d.x(), -0.875);
}

TEST(Linkage, TheSafetyMarginIsAtMostAQuarterOfTheRange) {
  // A 0.2 mm wide range and a 0.1 mm margin: the limit aims at [1.05, 1.15], a quarter in from each
  // bound, not at [1.1, 1.1]; an outward drag of 3 mm ends at its upper end, a press at its lower.
  const ThicknessRange narrow{1.0, 1.2};
  const LinkageResult out =
      linkage_displacement(Vec3(3.0, 0, 0), kFrame, kScale, LinkageMode::Limited, 1.1, Vec3::UnitX(), narrow, 0.1);
  EXPECT_TRUE(out.limited);
  EXPECT_NEAR(out.predicted_thickness, 1.15, 1e-12);
  const LinkageResult in =
      linkage_displacement(Vec3(-3.0, 0, 0), kFrame, kScale, LinkageMode::Limited, 1.1, Vec3::UnitX(), narrow, 0.1);
  EXPECT_TRUE(in.limited);
  EXPECT_NEAR(in.predicted_thickness, 1.05, 1e-12);
}

TEST(Linkage, TangentialPartOfEq46IsKeptByTheLimit) {
  const Vec3 D(3.0, 1.0, 0);
  const LinkageResult lim = linkage_displacement(D, kFrame, kScale, LinkageMode::Limited, 1.25, Vec3::UnitX(), kAxial);
  EXPECT_NEAR(lim.d.y(), 0.875, 1e-12);
}
