// Undercuts along a path of insertion: areas and depths on shapes with known answers.
#include <crownlink/core/exceptions.h>
#include <crownlink/design/design_report.h>
#include <crownlink/geometry/undercut.h>

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "test_helpers.h"

namespace crownlink {
namespace {

constexpr double kPi = 3.14159265358979323846;

/// Open lateral surface of a truncated cone around z: radius r0 at z = 0 to r1 at z = height, `rings`
/// bands of `segments` quads. Outward oriented. r1 > r0 makes every face hang over the ones below.
TriMesh frustum(double r0, double r1, double height, int rings, int segments) {
  TriMesh m;
  for (int i = 0; i <= rings; ++i) {
    const double z = height * i / rings;
    const double r = r0 + (r1 - r0) * i / rings;
    for (int j = 0; j < segments; ++j) {
      const double phi = 2.0 * kPi * j / segments;
      m.vertices.emplace_back(r * std::cos(phi), r * std::sin(phi), z);
    }
  }
  auto at = [&](int i, int j) { return i * segments + (j % segments); };
  for (int i = 0; i < rings; ++i) {
    for (int j = 0; j < segments; ++j) {
      m.faces.push_back({at(i, j), at(i, j + 1), at(i + 1, j + 1)});
      m.faces.push_back({at(i, j), at(i + 1, j + 1), at(i + 1, j)});
    }
  }
  return m;
}

/// Flat annulus facing +z at height z, radii r_in to r_out, `segments` around.
TriMesh annulus(double r_in, double r_out, double z, int segments) {
  TriMesh m;
  for (const double r : {r_in, r_out})
    for (int j = 0; j < segments; ++j) {
      const double phi = 2.0 * kPi * j / segments;
      m.vertices.emplace_back(r * std::cos(phi), r * std::sin(phi), z);
    }
  for (int j = 0; j < segments; ++j) {
    const int a = j, b = (j + 1) % segments;
    m.faces.push_back({a, segments + a, segments + b});
    m.faces.push_back({a, segments + b, b});
  }
  return m;
}

/// The mesh rotated by `angle` (radians) about the x axis.
TriMesh rotated_about_x(TriMesh m, double angle) {
  const Eigen::Matrix3d rot = Eigen::AngleAxisd(angle, Vec3::UnitX()).toRotationMatrix();
  for (Vec3& v : m.vertices) v = rot * v;
  return m;
}

double angle_between(const Vec3& a, const Vec3& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

TEST(Undercut, ASphereIsUndercutBelowItsEquatorAsDeepAsItBulges) {
  const double r = 2.0;
  const TriMesh s = test::icosphere(r, 5);
  const Undercuts u = find_undercuts(s, Vec3(0, 0, 3));  // any length
  EXPECT_NEAR(u.axis.z(), 1.0, 1e-15);
  EXPECT_NEAR(u.undercut_area / u.area, 0.5, 0.01);
  int measured = 0;
  for (int v = 0; v < s.num_vertices(); ++v) {
    const Vec3& p = s.vertices[v];
    const double latitude = std::asin(std::clamp(p.z() / r, -1.0, 1.0));
    if (latitude > 0.02) {
      EXPECT_EQ(u.depth[v], 0.0) << "above the equator, vertex " << v;
    }
    if (latitude < -0.05 && latitude > -1.4) {
      // The equator overhangs a vertex at latitude −λ by r − r cos λ across the axis.
      EXPECT_NEAR(u.depth[v], r - r * std::cos(latitude), 0.01) << "vertex " << v;
      ++measured;
    }
  }
  EXPECT_GT(measured, 4000);
  EXPECT_GT(u.max_depth, 1.5);
  ASSERT_GE(u.deepest_vertex, 0);
  EXPECT_LT(s.vertices[u.deepest_vertex].z(), -1.9);
}

TEST(Undercut, TheToleranceLeavesOutFacesLessThanItBelowTheHorizontal) {
  const double r = 2.0;
  const TriMesh s = test::icosphere(r, 5);
  UndercutOptions o;
  o.tolerance_deg = 30.0;
  const Undercuts u = find_undercuts(s, Vec3::UnitZ(), o);
  // The cap below latitude −30°: 2π r² (1 − sin 30°), a quarter of the sphere.
  EXPECT_NEAR(u.undercut_area / u.area, 0.25, 0.01);
  for (int v = 0; v < s.num_vertices(); ++v)
    if (s.vertices[v].z() > -r * std::sin(29.0 * kPi / 180.0)) {
      EXPECT_EQ(u.depth[v], 0.0) << "vertex " << v;
    }
}

TEST(Undercut, AWallWideningUpwardIsUndercutByTheTopRimsOverhang) {
  const double r0 = 3.0, r1 = 3.6, height = 4.0;
  const TriMesh f = frustum(r0, r1, height, 20, 90);
  const Undercuts u = find_undercuts(f, Vec3::UnitZ());
  EXPECT_NEAR(u.undercut_area, u.area, 1e-9);  // every face hangs over the ones below
  for (int v = 0; v < f.num_vertices(); ++v) {
    const double z = f.vertices[v].z();
    EXPECT_NEAR(u.depth[v], (r1 - r0) * (1.0 - z / height), 1e-6) << "vertex " << v;
  }
  EXPECT_NEAR(u.max_depth, r1 - r0, 1e-6);
  EXPECT_EQ(f.vertices[u.deepest_vertex].z(), 0.0);
}

TEST(Undercut, DepthEndsWhereTheSurfaceAboveHasAGap) {
  // A separate ring above and beyond the wall's rim must not add to the wall's depths: seen along the
  // axis there is open space between the rim (3.6 mm) and the ring (4.6-5.6 mm).
  const double r0 = 3.0, r1 = 3.6, height = 4.0;
  const TriMesh f = frustum(r0, r1, height, 20, 90);
  const TriMesh both = test::concatenate(f, annulus(r1 + 1.0, r1 + 2.0, height + 1.0, 90));
  const Undercuts u = find_undercuts(both, Vec3::UnitZ());
  for (int v = 0; v < f.num_vertices(); ++v)
    EXPECT_NEAR(u.depth[v], (r1 - r0) * (1.0 - f.vertices[v].z() / height), 1e-6) << "vertex " << v;
  // Where the ring does overlap the rim seen along the axis, the run continues under it.
  const TriMesh joined = test::concatenate(f, annulus(r1 - 0.1, r1 + 2.0, height + 1.0, 90));
  const Undercuts w = find_undercuts(joined, Vec3::UnitZ());
  EXPECT_NEAR(w.depth[0], r1 + 2.0 - r0, 1e-6);
}

TEST(Undercut, AShelfFacingStraightDownIsMeasuredAwayFromTheAxis) {
  // A flat shelf facing -z (radii 3 to 3.6 at z = 2) under a wider ring (3 to 4.2 at z = 4): the shelf's
  // normals have no direction across the axis, so its vertices are measured away from the centre, out
  // to where the ring above ends: 1.2 mm from its inner edge, 0.6 mm from its outer one.
  const double r_in = 3.0, r_shelf = 3.6, r_ring = 4.2;
  TriMesh shelf = annulus(r_in, r_shelf, 2.0, 90);
  for (Triangle& t : shelf.faces) std::swap(t[1], t[2]);  // facing down
  const TriMesh both = test::concatenate(shelf, annulus(r_in, r_ring, 4.0, 90));
  const Undercuts u = find_undercuts(both, Vec3::UnitZ());
  for (int j = 0; j < 90; ++j) {
    EXPECT_NEAR(u.depth[j], r_ring - r_in, 1e-6) << "inner shelf vertex " << j;
    EXPECT_NEAR(u.depth[90 + j], r_ring - r_shelf, 1e-6) << "outer shelf vertex " << j;
  }
}

TEST(Undercut, VerticalAndConvergingWallsAreNotUndercut) {
  for (const double r1 : {3.0, 2.7}) {  // a cylinder; a wall converging upward (a 4° taper)
    const TriMesh f = frustum(3.0, r1, 4.0, 20, 90);
    const Undercuts u = find_undercuts(f, Vec3::UnitZ());
    EXPECT_EQ(u.undercut_area, 0.0) << "top radius " << r1;
    EXPECT_EQ(u.max_depth, 0.0) << "top radius " << r1;
    EXPECT_EQ(u.deepest_vertex, -1);
    // Seated from below instead, the converging wall is undercut all round.
    if (r1 < 3.0) {
      EXPECT_NEAR(find_undercuts(f, -Vec3::UnitZ()).undercut_area, u.area, 1e-9);
    }
  }
}

TEST(Undercut, AWallFacingTheAxisCountsAsAreaButGetsNoDepth) {
  // The inside of a tube narrowing upward (its faces turned to face the axis, and down): undercut faces,
  // but a depth there would run across the hollow to the far wall. Only walls facing away are measured.
  TriMesh inside = frustum(2.0, 1.5, 4.0, 20, 90);
  for (Triangle& t : inside.faces) std::swap(t[1], t[2]);
  const Undercuts u = find_undercuts(inside, Vec3::UnitZ());
  EXPECT_NEAR(u.undercut_area, u.area, 1e-9);
  EXPECT_EQ(u.max_depth, 0.0);
  // Around it, the outer wall of the same tube widening upward keeps its depths.
  const TriMesh tube = test::concatenate(frustum(3.0, 3.6, 4.0, 20, 90), inside);
  const Undercuts w = find_undercuts(tube, Vec3::UnitZ());
  EXPECT_NEAR(w.max_depth, 0.6, 1e-6);
  for (int v = 0; v < inside.num_vertices(); ++v)
    EXPECT_EQ(w.depth[tube.num_vertices() - inside.num_vertices() + v], 0.0);
}

TEST(Undercut, ADomeSeenAlongATiltedAxisIsUndercutOverALune) {
  // Tilted by θ, the part of the upper hemisphere facing away from the axis is a lune of area 2θr².
  const double r = 5.0, theta = 10.0 * kPi / 180.0;
  const TriMesh dome = test::hemisphere(r, 96, 384);  // the rim's band faces a little up: 1 % low
  EXPECT_EQ(find_undercuts(dome, Vec3::UnitZ()).undercut_area, 0.0);
  const Vec3 tilted(0.0, std::sin(theta), std::cos(theta));
  EXPECT_NEAR(find_undercuts(dome, tilted).undercut_area, 2.0 * theta * r * r, 0.02 * 2.0 * theta * r * r);
}

TEST(Undercut, TheLeastUndercutAxisFindsATiltedDomesOwnAxis) {
  const double r = 5.0, tilt = 7.0 * kPi / 180.0;
  const TriMesh dome = rotated_about_x(test::hemisphere(r, 48, 192), tilt);
  const Vec3 own_axis = Eigen::AngleAxisd(tilt, Vec3::UnitX()) * Vec3::UnitZ();
  const Undercuts along_z = find_undercuts(dome, Vec3::UnitZ());
  EXPECT_NEAR(along_z.undercut_area, 2.0 * tilt * r * r, 0.02 * 2.0 * tilt * r * r);
  const InsertionAxis best = least_undercut_axis(dome, Vec3::UnitZ());
  EXPECT_LT(angle_between(best.axis, own_axis), 1.0 * kPi / 180.0);
  EXPECT_NEAR(best.tilt_deg, 7.0, 1.0);
  EXPECT_LT(best.undercut_area, 0.1 * along_z.undercut_area);
  EXPECT_NEAR(best.undercut_area, find_undercuts(dome, best.axis).undercut_area, 1e-9);
  // Out of a cone too narrow to reach it, the best is on the cone's rim toward the dome's axis.
  InsertionSearchOptions narrow;
  narrow.max_tilt_deg = 3.0;
  const InsertionAxis rim = least_undercut_axis(dome, Vec3::UnitZ(), narrow);
  EXPECT_DOUBLE_EQ(rim.tilt_deg, 3.0);
  EXPECT_LT(angle_between(rim.axis, own_axis), 4.5 * kPi / 180.0);
}

TEST(Undercut, ASurfaceWithNoUndercutKeepsTheReferenceAxis) {
  const TriMesh dome = test::hemisphere(5.0, 24, 96);
  const Vec3 reference = Vec3(0, 0, 2);
  const InsertionAxis best = least_undercut_axis(dome, reference);
  EXPECT_EQ(best.tilt_deg, 0.0);
  EXPECT_EQ(best.axis, Vec3::UnitZ());
  EXPECT_EQ(best.undercut_area, 0.0);
}

TEST(Undercut, BadInputIsRefusedWithAReason) {
  const TriMesh dome = test::hemisphere(5.0, 8, 32);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW((void)find_undercuts(dome, Vec3::Zero()), InputError);
  EXPECT_THROW((void)find_undercuts(dome, Vec3(0, nan, 1)), InputError);
  for (const double t : {-1.0, 90.0, nan}) {
    UndercutOptions o;
    o.tolerance_deg = t;
    EXPECT_THROW((void)find_undercuts(dome, Vec3::UnitZ(), o), InputError) << t;
  }
  TriMesh broken = dome;
  broken.faces[3][1] = broken.num_vertices();
  try {
    (void)find_undercuts(broken, Vec3::UnitZ());
    ADD_FAILURE() << "a face index outside the vertices was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("face index"), std::string::npos) << e.what();
  }
  TriMesh not_finite = dome;
  not_finite.vertices[5].x() = nan;
  EXPECT_THROW((void)find_undercuts(not_finite, Vec3::UnitZ()), InputError);
  EXPECT_THROW((void)least_undercut_axis(not_finite, Vec3::UnitZ()), InputError);
  for (const double tilt : {-1.0, 90.0, nan}) {
    InsertionSearchOptions o;
    o.max_tilt_deg = tilt;
    EXPECT_THROW((void)least_undercut_axis(dome, Vec3::UnitZ(), o), InputError) << tilt;
  }
  for (const double step : {0.0, 10.5, nan}) {
    InsertionSearchOptions o;
    o.step_deg = step;
    EXPECT_THROW((void)least_undercut_axis(dome, Vec3::UnitZ(), o), InputError) << step;
  }
  EXPECT_THROW((void)least_undercut_axis(dome, Vec3::Zero()), InputError);
}

TEST(Undercut, TheReportSectionSaysWhatTheSearchesFound) {
  const double r0 = 3.0, r1 = 3.6, height = 4.0;
  const TriMesh f = frustum(r0, r1, height, 20, 90);
  const json::Value o = undercuts_to_json(f, Vec3(0, 0, 2));
  const Undercuts u = find_undercuts(f, Vec3::UnitZ());
  EXPECT_EQ(o.at("axis").as_vec3(), Vec3::UnitZ());
  EXPECT_EQ(o.at("area").as_number(), u.area);
  EXPECT_EQ(o.at("undercut_area").as_number(), u.area);
  EXPECT_NEAR(o.at("max_depth").as_number(), r1 - r0, 1e-6);
  EXPECT_EQ(o.at("deepest_point").as_vec3().z(), 0.0);
  // Depth falls linearly from 0.6 mm at the bottom ring to 0 at the top: 21 rings of 90 vertices.
  const json::Value& deeper = o.at("vertices_deeper_than");
  EXPECT_EQ(deeper.at("0").as_int(), 20 * 90);
  EXPECT_EQ(deeper.at("0.1").as_int(), 17 * 90);  // rings 0-16: depth 0.6 (1 - i/20) > 0.1
  EXPECT_EQ(deeper.at("0.25").as_int(), 12 * 90);
  EXPECT_EQ(deeper.at("0.5").as_int(), 4 * 90);
  const json::Value& best = o.at("least_undercut_axis");
  EXPECT_EQ(best.at("searched_within_deg").as_number(), 20.0);
  EXPECT_LE(best.at("undercut_area").as_number(), u.undercut_area);
  EXPECT_LE(best.at("tilt_deg").as_number(), 20.0);
}

TEST(Undercut, AnEmptyMeshHasNone) {
  const Undercuts u = find_undercuts(TriMesh{}, Vec3::UnitZ());
  EXPECT_EQ(u.area, 0.0);
  EXPECT_EQ(u.deepest_vertex, -1);
  EXPECT_TRUE(u.depth.empty());
}

}  // namespace
}  // namespace crownlink
