#include <crownlink/core/exceptions.h>
#include <crownlink/frame/tooth_frame.h>
#include <crownlink/mesh/mesh_topology.h>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <random>

#include "test_helpers.h"
#include "test_helpers_frame.h"

using namespace crownlink;

namespace {
void expect_orthonormal_right_handed(const LocalFrame& f) {
  EXPECT_NEAR(f.x.norm(), 1.0, 1e-12);
  EXPECT_NEAR(f.y.norm(), 1.0, 1e-12);
  EXPECT_NEAR(f.z.norm(), 1.0, 1e-12);
  EXPECT_NEAR(f.x.dot(f.y), 0.0, 1e-12);
  EXPECT_NEAR(f.y.dot(f.z), 0.0, 1e-12);
  EXPECT_NEAR(f.z.dot(f.x), 0.0, 1e-12);
  Eigen::Matrix3d r;
  r << f.x, f.y, f.z;
  EXPECT_NEAR(r.determinant(), 1.0, 1e-12);
}

// A closed mesh, so Z follows the pick order; the landmarks are given directly.
const Landmarks kPicks{{-5, 1, 2}, {5, 1, 2}, {1, -4, 3}, {1, 4, 5}};
}  // namespace

TEST(ToothFrame, ConstructedCaseHasTheKnownAxesAndOrigin) {
  const TriMesh m = test::box({-6, -6, -1}, {6, 6, 7}, 2);
  const MeshTopology t(m);
  const ToothFrame tf = build_frame(m, t, kPicks);
  // AB = (10,0,0), CD = (0,8,2): AB × CD = (0,−20,80), X = +x, O = (1,1,2) (projected CD is x = 1).
  EXPECT_NEAR((tf.frame.x - Vec3(1, 0, 0)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((tf.frame.z - Vec3(0, -1, 4).normalized()).norm(), 0.0, 1e-12);
  EXPECT_NEAR((tf.frame.y - Vec3(0, 4, 1).normalized()).norm(), 0.0, 1e-12);
  EXPECT_NEAR((tf.frame.origin - Vec3(1, 1, 2)).norm(), 0.0, 1e-12);
  EXPECT_FALSE(tf.z_flipped);
  EXPECT_NEAR(tf.ab_cd_angle_deg, 90.0, 1e-9);
  // C sits 1 mm above line AB in world z; along the tilted Z that is (C − A)·Z.
  EXPECT_NEAR(tf.line_gap, std::abs((kPicks.C - kPicks.A).dot(Vec3(0, -1, 4).normalized())), 1e-12);
  expect_orthonormal_right_handed(tf.frame);
  EXPECT_TRUE(tf.origin_in_box);
}

TEST(ToothFrame, FrameMovesRigidlyWithTheMeshAndPicks) {
  std::mt19937_64 rng(11);
  const TriMesh m0 = test::box({-6, -6, -1}, {6, 6, 7}, 2);
  const ToothFrame ref = build_frame(m0, MeshTopology(m0), kPicks);
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::Matrix3d R = test::random_rotation(rng);
    const Vec3 tr(3.0 * trial, -2.0, 1.5);
    const TriMesh m = test::transformed(m0, R, tr);
    Landmarks p;
    for (int i = 0; i < 4; ++i) p[i] = R * kPicks[i] + tr;
    const ToothFrame tf = build_frame(m, MeshTopology(m), p);
    EXPECT_NEAR((tf.frame.x - R * ref.frame.x).norm(), 0.0, 1e-12);
    EXPECT_NEAR((tf.frame.y - R * ref.frame.y).norm(), 0.0, 1e-12);
    EXPECT_NEAR((tf.frame.z - R * ref.frame.z).norm(), 0.0, 1e-12);
    EXPECT_NEAR((tf.frame.origin - (R * ref.frame.origin + tr)).norm(), 0.0, 1e-11);
    EXPECT_NEAR((tf.box.min - ref.box.min).norm(), 0.0, 1e-11);
    EXPECT_NEAR((tf.box.max - ref.box.max).norm(), 0.0, 1e-11);
    expect_orthonormal_right_handed(tf.frame);
  }
}

TEST(ToothFrame, SkewLinesGiveThePointOfABClosestToCD) {
  const TriMesh m = test::box({-6, -6, -6}, {6, 6, 6}, 1);
  const Landmarks p{{-4, 0, 0}, {4, 0, 0}, {2, -3, 2.5}, {-1, 3, 2.5}};  // CD 2.5 mm above AB
  const ToothFrame tf = build_frame(m, MeshTopology(m), p);
  // Closest point of line AB to line CD: CD crosses y = 0 at x = 0.5.
  EXPECT_NEAR((tf.frame.origin - Vec3(0.5, 0, 0)).norm(), 0.0, 1e-12);
  EXPECT_NEAR(tf.line_gap, 2.5, 1e-12);
}

TEST(ToothFrame, BoxHoldsEveryVertexAndTouchesEachFace) {
  const TriMesh m = test::icosphere(4.0, 2, {1, 2, 3});
  const Landmarks p{{-3, 2, 3}, {5, 2, 3.5}, {1, -2, 2}, {1.5, 6, 4}};
  const ToothFrame tf = build_frame(m, MeshTopology(m), p);
  Vec3 lo = Vec3::Constant(1e9), hi = Vec3::Constant(-1e9);
  for (const Vec3& v : m.vertices) {
    const Vec3 l = tf.frame.to_local(v);
    EXPECT_TRUE((l.array() >= tf.box.min.array() - 1e-12).all() && (l.array() <= tf.box.max.array() + 1e-12).all());
    lo = lo.cwiseMin(l);
    hi = hi.cwiseMax(l);
  }
  EXPECT_NEAR((lo - tf.box.min).norm(), 0.0, 1e-12);
  EXPECT_NEAR((hi - tf.box.max).norm(), 0.0, 1e-12);
}

TEST(ToothFrame, UpsideDownCrownStillPointsZAwayFromTheMargin) {
  // Hemisphere dome rotated by 180° about X: the bulk is now below its margin (z = 0).
  const Eigen::Matrix3d flip = Eigen::AngleAxisd(M_PI, Vec3::UnitX()).toRotationMatrix();
  const TriMesh m = test::transformed(test::hemisphere(5.0, 12, 48), flip);
  const MeshTopology t(m);
  // Picks on the side wall at z = −2 in the usual order: AB = +x, CD = +y, so AB × CD = +z (toward
  // the margin); the frame must reverse it.
  const double rr = std::sqrt(25.0 - 4.0);
  const Landmarks p{{-rr, 0, -2}, {rr, 0, -2}, {0, -rr, -2}, {0, rr, -2}};
  const ToothFrame tf = build_frame(m, t, p);
  EXPECT_TRUE(tf.z_flipped);
  EXPECT_NEAR((tf.frame.z - Vec3(0, 0, -1)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((tf.frame.x - Vec3(1, 0, 0)).norm(), 0.0, 1e-12);
  expect_orthonormal_right_handed(tf.frame);
  EXPECT_NE(tf.z_reason.find("margin"), std::string::npos);
  // The box then spans the dome above O along Z: 3 mm up to the apex, 2 mm down to the margin.
  EXPECT_NEAR(tf.box.max.z(), 3.0, 1e-9);
  EXPECT_NEAR(tf.box.min.z(), -2.0, 1e-9);

  FrameOptions o;
  o.flip_z = true;
  EXPECT_NEAR((build_frame(m, t, p, o).frame.z - Vec3(0, 0, 1)).norm(), 0.0, 1e-12);
  o = {};
  o.orientation = ZOrientation::PickOrder;
  EXPECT_NEAR((build_frame(m, t, p, o).frame.z - Vec3(0, 0, 1)).norm(), 0.0, 1e-12);
}

TEST(ToothFrame, UprightCrownKeepsThePickOrderWhenItAlreadyPointsOcclusal) {
  const TriMesh m = test::hemisphere(5.0, 12, 48);
  const double rr = std::sqrt(21.0);
  const Landmarks p{{-rr, 0, 2}, {rr, 0, 2}, {0, -rr, 2}, {0, rr, 2}};
  const ToothFrame tf = build_frame(m, MeshTopology(m), p);
  EXPECT_FALSE(tf.z_flipped);
  EXPECT_NEAR((tf.frame.z - Vec3(0, 0, 1)).norm(), 0.0, 1e-12);
  // Swapping C and D reverses AB × CD; the margin rule turns Z back up and Y follows.
  const Landmarks q{p.A, p.B, p.D, p.C};
  const ToothFrame tq = build_frame(m, MeshTopology(m), q);
  EXPECT_TRUE(tq.z_flipped);
  EXPECT_NEAR((tq.frame.z - Vec3(0, 0, 1)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((tq.frame.y - Vec3(0, 1, 0)).norm(), 0.0, 1e-12);
}

TEST(ToothFrame, AMarginLevelWithTheBulkMakesTheSignDoubtful) {
  // A flat open sheet: its margin loop's centroid and its surface centroid coincide, so nothing tells
  // which way is occlusal; the frame says so. The hemisphere's bulk lies well above its margin: no doubt.
  const TriMesh sheet = test::grid(10.0, 10);
  const Vec3 c = sheet.vertices[static_cast<size_t>(sheet.num_vertices() / 2)];
  const Landmarks flat{c + Vec3(-4, 0, 0), c + Vec3(4, 0, 0), c + Vec3(0, -4, 0), c + Vec3(0, 4, 0)};
  const ToothFrame tf = build_frame(sheet, MeshTopology(sheet), flat);
  EXPECT_NE(tf.z_reason.find("the sign is doubtful"), std::string::npos) << tf.z_reason;
  const TriMesh dome = test::hemisphere(5.0, 12, 48);
  const double rr = std::sqrt(21.0);
  const ToothFrame td =
      build_frame(dome, MeshTopology(dome), Landmarks{{-rr, 0, 2}, {rr, 0, 2}, {0, -rr, 2}, {0, rr, 2}});
  EXPECT_EQ(td.z_reason.find("doubtful"), std::string::npos) << td.z_reason;
  // Picks that make Z nearly horizontal (2 deg above it): the bulk lies 2.5 mm above the margin, but only
  // 0.09 mm of that is along Z, under 5 % of it.
  const Landmarks sideways{{0, -4, 1}, {0, 4, 1}, {3, 0, 1}, Vec3(3, 0, 1) + 2.0 * Vec3(-0.035, 0, 1)};
  const ToothFrame ts = build_frame(dome, MeshTopology(dome), sideways);
  ASSERT_LT(std::abs(ts.frame.z.z()), 0.05);
  EXPECT_NE(ts.z_reason.find("the sign is doubtful"), std::string::npos) << ts.z_reason;
}

TEST(ToothFrame, DegeneratePicksAreClearInputErrors) {
  const TriMesh m = test::box({-6, -6, -6}, {6, 6, 6}, 1);
  const MeshTopology t(m);
  auto message = [&](const Landmarks& p) -> std::string {
    try {
      (void)build_frame(m, t, p);
    } catch (const InputError& e) {
      return e.what();
    }
    return "no error";
  };
  EXPECT_NE(message({{0, 0, 0}, {0.05, 0, 0}, {0, -3, 0}, {0, 3, 0}}).find("A and B coincide"), std::string::npos);
  EXPECT_NE(message({{-3, 0, 0}, {3, 0, 0}, {0, 3, 0}, {0, 3, 0.01}}).find("C and D coincide"), std::string::npos);
  EXPECT_NE(message({{-3, 0, 0}, {3, 0, 0}, {-3, 0, 0}, {0, 3, 0}}).find("A and C coincide"), std::string::npos);
  EXPECT_NE(message({{-3, 0, 0}, {3, 0, 0}, {-3, 1, 0}, {3, 1.2, 0}}).find("nearly parallel"), std::string::npos);
  EXPECT_NE(message({{-3, 0, 0}, {3, 0, 0}, {0, -3, NAN}, {0, 3, 0}}).find("not a finite"), std::string::npos);
  EXPECT_THROW((void)build_frame(TriMesh{}, MeshTopology{}, kPicks), InputError);
}

TEST(ToothFrame, OriginOutsideTheBoxIsReported) {
  const TriMesh m = test::box({-2, -2, -2}, {2, 2, 2}, 1);
  // CD far to the side: its projection crosses line AB at x = 10, outside the mesh.
  const Landmarks p{{-2, 0, 0}, {2, 0, 0}, {10, -2, 0.5}, {10, 2, 0.5}};
  const ToothFrame tf = build_frame(m, MeshTopology(m), p);
  EXPECT_NEAR((tf.frame.origin - Vec3(10, 0, 0)).norm(), 0.0, 1e-12);
  EXPECT_FALSE(tf.origin_in_box);
}

TEST(ToothFrame, CentroidsOfAHemisphere) {
  const TriMesh m = test::hemisphere(3.0, 30, 120);
  const MeshTopology t(m);
  EXPECT_NEAR((margin_centroid(m, t) - Vec3::Zero()).norm(), 0.0, 1e-12);
  // Surface centroid of a hemispherical shell: r/2 above the base.
  EXPECT_NEAR((surface_centroid(m) - Vec3(0, 0, 1.5)).norm(), 0.0, 0.01);
}
