#include <crownlink/core/exceptions.h>
#include <crownlink/design/thickness.h>
#include <crownlink/mesh/mesh_io.h>
#include <crownlink/mesh/mesh_topology.h>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <limits>
#include <random>
#include <string>

#include "test_helpers.h"

using namespace crownlink;

namespace {

constexpr double kR1 = 5.0;  // crown (outer sphere)
constexpr double kR2 = 3.5;  // abutment (inner sphere)

/// Largest circumradius over the faces of a mesh.
double max_circumradius(const TriMesh& m) {
  double r = 0.0;
  for (const Triangle& f : m.faces) {
    const Vec3 a = m.vertices[f[0]], b = m.vertices[f[1]], c = m.vertices[f[2]];
    const double ab = (b - a).norm(), bc = (c - b).norm(), ca = (a - c).norm();
    r = std::max(r, ab * bc * ca / (2.0 * (b - a).cross(c - a).norm()));
  }
  return r;
}

double longest_edge(const TriMesh& m) {
  double l = 0.0;
  for (const Triangle& f : m.faces)
    for (int k = 0; k < 3; ++k) l = std::max(l, (m.vertices[f[k]] - m.vertices[f[(k + 1) % 3]]).norm());
  return l;
}

/// The abutment sphere turned by an arbitrary rotation so that its vertices do not line up radially with
/// the crown's (then nearest-vertex and point-to-surface differ).
TriMesh rotated_inner_sphere() {
  TriMesh m = test::icosphere(kR2, 4);
  const Eigen::Matrix3d rot = Eigen::AngleAxisd(0.37, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  for (Vec3& v : m.vertices) v = rot * v;
  return m;
}

}  // namespace

TEST(Thickness, ConcentricSpheresPointToSurfaceIsTheGapUpToTheChordalError) {
  const TriMesh crown = test::icosphere(kR1, 4);
  const TriMesh abutment = rotated_inner_sphere();
  // Chordal error of the inner sphere: its vertices lie on radius R2, so every face lies inside the
  // sphere and its plane is at sqrt(R2^2 - rho^2) from the centre (rho its circumradius). From a crown
  // vertex p (|p| = R1), every abutment point x has |x| <= R2, so d >= R1 - R2; the ray from the centre
  // through p crosses a face at radius >= sqrt(R2^2 - rho^2), so d <= R1 - R2 + e with
  // e = R2 - sqrt(R2^2 - rho_max^2) ~ rho_max^2 / (2 R2). Subdivision 4 has 20 * 4^4 = 5120 faces with
  // edges subtending about 63.4 deg / 16 ~ 4 deg (up to ~1.2x that), so rho ~ 0.14 mm and e ~ 3e-3 mm.
  const double rho = max_circumradius(abutment);
  const double e = kR2 - std::sqrt(kR2 * kR2 - rho * rho);
  EXPECT_LT(e, 5e-3);
  EXPECT_GT(e, 1e-3);

  const ThicknessField f = crown_thickness(crown, abutment, ThicknessMethod::PointToSurface);
  ASSERT_EQ(f.value.size(), crown.vertices.size());
  EXPECT_EQ(f.method, ThicknessMethod::PointToSurface);
  double lo = 1e9, hi = -1e9;
  for (int i = 0; i < crown.num_vertices(); ++i) {
    EXPECT_GE(f.value[i], kR1 - kR2 - 1e-12);
    EXPECT_LE(f.value[i], kR1 - kR2 + e + 1e-12);
    EXPECT_EQ(f.inside[i], 0);
    EXPECT_NEAR((f.closest[i] - crown.vertices[i]).norm(), f.value[i], 1e-12);
    lo = std::min(lo, f.value[i]);
    hi = std::max(hi, f.value[i]);
  }
  EXPECT_GT(hi - lo, 1e-4);  // the chordal error is real, and within e
}

TEST(Thickness, NearestVertexOverestimatesByLessThanSixTenthsOfAnEdge) {
  const TriMesh crown = test::icosphere(kR1, 4);
  const TriMesh abutment = rotated_inner_sphere();
  const ThicknessField exact = crown_thickness(crown, abutment, ThicknessMethod::PointToSurface);
  const ThicknessField paper = crown_thickness(crown, abutment, ThicknessMethod::NearestVertex);
  EXPECT_EQ(paper.method, ThicknessMethod::NearestVertex);
  const double edge = longest_edge(abutment);
  double worst = 0.0;
  for (int i = 0; i < crown.num_vertices(); ++i) {
    const double over = paper.value[i] - exact.value[i];
    EXPECT_GE(over, -1e-12);
    EXPECT_LE(over, 0.6 * edge);
    worst = std::max(worst, over);
    // The paper's closest point is the nearest abutment vertex (brute force; no ties on this sphere).
    int nearest = 0;
    for (int v = 1; v < abutment.num_vertices(); ++v)
      if ((abutment.vertices[v] - crown.vertices[i]).norm() < (abutment.vertices[nearest] - crown.vertices[i]).norm())
        nearest = v;
    EXPECT_EQ(paper.closest[i], abutment.vertices[nearest]);
  }
  EXPECT_GT(worst, 0.01 * edge);  // the paper's measure does over-estimate
}

TEST(Thickness, AbutmentToCrownAndTheWrongSide) {
  const TriMesh crown = test::icosphere(kR1, 4);
  const TriMesh abutment = rotated_inner_sphere();
  // Abutment vertices (on radius R2) to the crown, which is inscribed in radius R1.
  const double rho = max_circumradius(crown);
  const ThicknessField a = abutment_thickness(abutment, crown);
  for (int i = 0; i < abutment.num_vertices(); ++i) {
    EXPECT_LE(a.value[i], kR1 - kR2 + 1e-12);
    EXPECT_GE(a.value[i], std::sqrt(kR1 * kR1 - rho * rho) - kR2 - 1e-12);
    EXPECT_EQ(a.inside[i], 0);
  }
  // Swapped roles: a "crown" inside its "abutment" interpenetrates everywhere; values are negative.
  const ThicknessField c = crown_thickness(abutment, crown);
  const ThicknessField d = abutment_thickness(crown, abutment);
  for (size_t i = 0; i < c.value.size(); ++i) {
    EXPECT_EQ(c.inside[i], 1);
    EXPECT_LT(c.value[i], -1.4);
  }
  for (size_t i = 0; i < d.value.size(); ++i) {
    EXPECT_EQ(d.inside[i], 1);
    EXPECT_LT(d.value[i], -1.4);
  }
  // The paper's measure flags the wrong side too.
  const ThicknessField e = crown_thickness(abutment, crown, ThicknessMethod::NearestVertex);
  for (char inside : e.inside) EXPECT_EQ(inside, 1);
}

TEST(Thickness, SharedConnectivityPrebuiltAndSubset) {
  // Crown and abutment with the same connectivity (the abutment is a scaled crown): crown vertex i
  // starts at abutment vertex i; answers equal the plain queries.
  const TriMesh crown = test::hemisphere(6.0, 12, 48);
  TriMesh abutment = crown;
  for (Vec3& v : abutment.vertices) v = Vec3(0.8 * v.x(), 0.8 * v.y(), 0.75 * v.z());
  const SurfaceDistance crown_surface(crown);
  const ThicknessField all = abutment_thickness(abutment.vertices, crown_surface);
  const ThicknessField plain = abutment_thickness(abutment, crown);
  for (size_t i = 0; i < all.value.size(); ++i) {
    EXPECT_NEAR(all.value[i], plain.value[i], 1e-12);
    EXPECT_NEAR(all.value[i], std::abs(crown_surface.closest(abutment.vertices[i]).distance), 1e-12);
  }

  const std::vector<int> subset = {0, 5, 17};
  const ThicknessField some =
      abutment_thickness(abutment.vertices, crown_surface, ThicknessMethod::PointToSurface, subset);
  for (int i = 0; i < static_cast<int>(some.value.size()); ++i) {
    const bool measured = i == 0 || i == 5 || i == 17;
    EXPECT_EQ(std::isnan(some.value[i]), !measured);
    EXPECT_EQ(some.closest[i].allFinite(), measured);
    if (measured) {
      EXPECT_NEAR(some.value[i], all.value[i], 1e-12);
    }
  }

  // In-place re-measure after moving a few abutment vertices.
  ThicknessField field = all;
  std::vector<Vec3> moved = abutment.vertices;
  moved[5] *= 0.9;
  moved[17] *= 0.9;
  const std::vector<int> changed = {5, 17};
  update_abutment_thickness(field, moved, crown_surface, changed);
  const ThicknessField fresh = abutment_thickness(moved, crown_surface);
  for (size_t i = 0; i < field.value.size(); ++i) EXPECT_NEAR(field.value[i], fresh.value[i], 1e-12);
  EXPECT_GT(field.value[5], all.value[5]);

  EXPECT_THROW(
      (void)abutment_thickness(abutment.vertices, crown_surface, ThicknessMethod::PointToSurface, std::vector<int>{-1}),
      InputError);
  ThicknessField short_field;
  EXPECT_THROW(update_abutment_thickness(short_field, moved, crown_surface, changed), InputError);
  EXPECT_THROW((void)crown_thickness(crown, TriMesh{}), InputError);

  // A non-finite point is named, whichever way it is measured; the field being updated keeps its values.
  auto message = [](const std::function<void()>& f) {
    try {
      f();
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("(accepted)");
  };
  std::vector<Vec3> broken = moved;
  broken[17].z() = std::numeric_limits<double>::infinity();
  EXPECT_EQ(message([&] { (void)abutment_thickness(broken, crown_surface); }),
            "abutment_thickness: vertex 17 has a non-finite coordinate");
  EXPECT_EQ(message([&] { (void)crown_thickness(broken, SurfaceDistance(abutment)); }),
            "crown_thickness: vertex 17 has a non-finite coordinate");
  const ThicknessField kept = field;
  EXPECT_EQ(message([&] { update_abutment_thickness(field, broken, crown_surface, changed); }),
            "update_abutment_thickness: vertex 17 has a non-finite coordinate");
  EXPECT_EQ(field.value, kept.value);
  EXPECT_EQ(message([&] { update_abutment_thickness(field, broken, crown_surface, std::vector<int>{5}); }),
            "(accepted)");  // only the vertices to re-measure are read
}

TEST(Thickness, LargeFieldsMatchSingleQueries) {
  // 10,242 vertices: measured on several threads when the machine has them; same numbers as one by one.
  const TriMesh crown = test::icosphere(kR1, 5);
  TriMesh abutment = crown;
  for (Vec3& v : abutment.vertices) v = Vec3(0.9 * v.x(), 0.92 * v.y(), 0.88 * v.z());
  const SurfaceDistance surface(abutment);
  const ThicknessField f = crown_thickness(crown.vertices, surface);
  for (int i = 0; i < crown.num_vertices(); i += 7) {
    const SurfaceHit h = surface.closest(crown.vertices[i]);
    EXPECT_NEAR(f.value[i], h.distance, 1e-12);
    EXPECT_EQ(f.closest[i], h.point);
  }
}

TEST(Thickness, SummaryByRegionWithTheMarginBandApart) {
  ThicknessField f;
  f.method = ThicknessMethod::NearestVertex;
  //            axial:  in    in    below  above  |  occlusal: in   in   below | band: axial-in, occlusal-below |
  //            unmeasured
  f.value = {1.2, 1.0, 0.7, 1.6, 1.8, 2.0, 1.2, 1.1, 1.0, std::numeric_limits<double>::quiet_NaN()};
  RegionLabels labels;
  using R = Region;
  labels.region = {R::Axial,    R::Axial,    R::Axial, R::Axial,    R::Occlusal,
                   R::Occlusal, R::Occlusal, R::Axial, R::Occlusal, R::Axial};
  labels.in_margin_band = {0, 0, 0, 0, 0, 0, 0, 1, 1, 0};

  const ThicknessReport r = summarize(f, labels);
  EXPECT_EQ(r.method, ThicknessMethod::NearestVertex);
  EXPECT_EQ(r.axial.count, 4);
  EXPECT_DOUBLE_EQ(r.axial.min, 0.7);
  EXPECT_DOUBLE_EQ(r.axial.max, 1.6);
  EXPECT_DOUBLE_EQ(r.axial.mean, (1.2 + 1.0 + 0.7 + 1.6) / 4);
  EXPECT_DOUBLE_EQ(r.axial.in_range_fraction, 0.5);
  EXPECT_EQ(r.axial.below, 1);
  EXPECT_EQ(r.axial.above, 1);
  EXPECT_EQ(r.axial.worst, (std::vector<int>{2, 3}));  // 0.3 below before 0.1 above

  EXPECT_EQ(r.occlusal.count, 3);
  EXPECT_DOUBLE_EQ(r.occlusal.min, 1.2);
  EXPECT_DOUBLE_EQ(r.occlusal.max, 2.0);
  EXPECT_NEAR(r.occlusal.in_range_fraction, 2.0 / 3.0, 1e-15);
  EXPECT_EQ(r.occlusal.below, 1);
  EXPECT_EQ(r.occlusal.above, 0);
  EXPECT_EQ(r.occlusal.worst, (std::vector<int>{6}));

  EXPECT_EQ(r.margin.count, 2);
  EXPECT_EQ(r.margin_excluded, 2);
  EXPECT_DOUBLE_EQ(r.margin.in_range_fraction, 0.5);  // 1.1 in the axial range, 1.0 below the occlusal one
  EXPECT_EQ(r.margin.below, 1);
  EXPECT_EQ(r.margin.worst, (std::vector<int>{8}));
  EXPECT_FALSE(r.all_in_range);

  // worst_count caps the list; in-range values only make all_in_range true.
  EXPECT_EQ(summarize(f, labels, {}, 1).axial.worst, (std::vector<int>{2}));
  ThicknessField good = f;
  good.value[2] = 1.0;
  good.value[3] = 1.5;
  good.value[6] = 1.5;
  const ThicknessReport ok = summarize(good, labels);
  EXPECT_TRUE(ok.all_in_range);  // the margin band's 1.0 (occlusal, below) does not count
  EXPECT_TRUE(ok.axial.worst.empty());
  EXPECT_DOUBLE_EQ(ok.axial.in_range_fraction, 1.0);

  // Custom ranges; an empty region reports zeros and a fraction of 1.
  ThicknessRanges wide;
  wide.axial = {0.0, 3.0};
  wide.occlusal = {0.0, 3.0};
  EXPECT_TRUE(summarize(f, labels, wide).all_in_range);
  RegionLabels no_band = labels;
  no_band.in_margin_band.clear();
  const ThicknessReport nb = summarize(f, no_band);
  EXPECT_EQ(nb.margin.count, 0);
  EXPECT_DOUBLE_EQ(nb.margin.in_range_fraction, 1.0);
  EXPECT_EQ(nb.axial.count + nb.occlusal.count, 9);
}

TEST(Thickness, TheTransitionBandIsJudgedApart) {
  // Vertex 2 (axial, too thin) and 4 (occlusal, too thick) in the transition band: reported there, not in
  // their regions; a margin-band vertex stays in the margin row. The band may be too thick, never too thin.
  ThicknessField f;
  f.value = {1.2, 1.4, 0.7, 1.8, 2.4, 0.5};
  RegionLabels labels;
  using R = Region;
  labels.region = {R::Axial, R::Axial, R::Axial, R::Occlusal, R::Occlusal, R::Axial};
  labels.in_margin_band = {0, 0, 0, 0, 0, 1};
  labels.in_transition_band = {0, 0, 1, 0, 1, 0};
  const ThicknessReport r = summarize(f, labels);
  EXPECT_EQ(r.axial.count, 2);
  EXPECT_EQ(r.occlusal.count, 1);
  EXPECT_EQ(r.margin.count, 1);
  EXPECT_EQ(r.transition.count, 2);
  EXPECT_EQ(r.transition.below, 1);
  EXPECT_EQ(r.transition.above, 1);
  EXPECT_DOUBLE_EQ(r.transition.min, 0.7);
  EXPECT_DOUBLE_EQ(r.transition.max, 2.4);
  EXPECT_EQ(r.transition.worst, (std::vector<int>{4, 2}));  // 0.4 above before 0.3 below
  EXPECT_FALSE(r.all_in_range);                             // vertex 2 is thin
  ThicknessField thick_only = f;
  thick_only.value[2] = 1.1;
  EXPECT_TRUE(summarize(thick_only, labels).all_in_range);  // vertex 4 (too thick) is allowed in the band
  RegionLabels without = labels;
  without.in_transition_band.clear();
  const ThicknessReport w = summarize(thick_only, without);
  EXPECT_EQ(w.transition.count, 0);
  EXPECT_FALSE(w.all_in_range);  // judged by its region, vertex 4 is too thick
}

TEST(Thickness, RangesAndBadInput) {
  const ThicknessRanges d;
  EXPECT_DOUBLE_EQ(d.of(Region::Axial).lo, 1.0);
  EXPECT_DOUBLE_EQ(d.of(Region::Axial).hi, 1.5);
  EXPECT_DOUBLE_EQ(d.of(Region::Occlusal).lo, 1.5);
  EXPECT_DOUBLE_EQ(d.of(Region::Occlusal).hi, 2.0);
  EXPECT_NO_THROW(d.validate());
  EXPECT_TRUE(d.axial.contains(1.0));
  EXPECT_TRUE(d.axial.contains(1.5));
  EXPECT_FALSE(d.axial.contains(1.5000001));

  ThicknessField f;
  f.value = {1.2};
  RegionLabels labels{{Region::Axial}, {0}, {}};
  auto bad = [&](ThicknessRange axial, ThicknessRange occlusal) {
    ThicknessRanges r;
    r.axial = axial;
    r.occlusal = occlusal;
    EXPECT_THROW(r.validate(), InputError);
    EXPECT_THROW((void)summarize(f, labels, r), InputError);
  };
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  bad({1.6, 1.5}, {1.5, 2.0});
  bad({1.0, 1.5}, {2.1, 2.0});
  bad({nan, 1.5}, {1.5, 2.0});
  bad({1.0, inf}, {1.5, 2.0});
  bad({-0.5, 1.5}, {1.5, 2.0});
  bad({1.0, 1.5}, {-2.0, -1.0});

  EXPECT_THROW((void)summarize(f, RegionLabels{{Region::Axial, Region::Axial}, {}, {}}, {}), InputError);
  EXPECT_THROW((void)summarize(f, RegionLabels{{Region::Axial}, {0, 1}, {}}, {}), InputError);
  EXPECT_THROW((void)summarize(f, RegionLabels{{Region::Axial}, {0}, {0, 1}}, {}), InputError);
  EXPECT_THROW((void)summarize(f, labels, {}, -1), InputError);
  EXPECT_STREQ(to_string(ThicknessMethod::PointToSurface), "point-to-surface");
  EXPECT_STREQ(to_string(ThicknessMethod::NearestVertex), "nearest-vertex");
}

namespace {

/// Brute-force closest distance over all triangles.
double brute_distance(const std::vector<Vec3>& x, const std::vector<Triangle>& faces, const Vec3& p) {
  double best = std::numeric_limits<double>::infinity();
  for (const Triangle& f : faces)
    best = std::min(best, closest_point_on_triangle(p, x[f[0]], x[f[1]], x[f[2]]).squared_distance);
  return std::sqrt(best);
}

/// A crown and an abutment of the same connectivity: the abutment is the crown pulled inward by 1-2 mm
/// along its normals (as the initial abutment), with noise.
std::vector<Vec3> inner_shell(const TriMesh& crown, unsigned seed) {
  const std::vector<Vec3> n = SurfaceDistance(crown).vertex_normals();
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> gap(1.0, 2.0), noise(-0.05, 0.05);
  std::vector<Vec3> a = crown.vertices;
  for (size_t i = 0; i < a.size(); ++i) a[i] -= gap(rng) * n[i] + Vec3(noise(rng), noise(rng), noise(rng));
  return a;
}

/// Meter results (repeated while the abutment moves) equal crown_thickness() and the brute force.
void expect_meter_exact(const TriMesh& crown, int stride) {
  std::vector<Vec3> abutment = inner_shell(crown, 61);
  const MeshTopology topology(crown);
  for (bool nearest : {false, true}) {
    CrownThicknessMeterOptions o;
    o.nearest_vertex = nearest;
    CrownThicknessMeter meter(abutment, crown.faces, topology, o);
    std::vector<Vec3> moving = abutment;
    for (int round = 0; round < 3; ++round) {
      const ThicknessField& f = meter.measure(crown.vertices, moving);
      const SurfaceDistance fresh(moving, crown.faces, topology);
      const ThicknessField ref = crown_thickness(crown.vertices, fresh);
      ASSERT_EQ(f.value.size(), crown.vertices.size());
      for (size_t i = 0; i < crown.vertices.size(); ++i) {
        EXPECT_NEAR(f.value[i], ref.value[i], 1e-12) << i;
        EXPECT_EQ(f.inside[i], ref.inside[i]) << i;
        const SurfaceHit& h = meter.hits()[i];
        EXPECT_NEAR((f.closest[i] - h.point).norm(), 0.0, 0.0);
        const Triangle& t = crown.faces[h.face];
        EXPECT_NEAR((h.barycentric[0] * moving[t[0]] + h.barycentric[1] * moving[t[1]] +
                     h.barycentric[2] * moving[t[2]] - h.point)
                        .norm(),
                    0.0, 1e-9);
        if (nearest) {
          EXPECT_EQ(h.nearest_vertex, fresh.nearest_vertex(crown.vertices[i]).index) << i;
        } else {
          EXPECT_EQ(h.nearest_vertex, -1) << i;
        }
      }
      // The brute force once per motion (the nearest-vertex pass equals crown_thickness() above).
      for (size_t i = 0; !nearest && i < crown.vertices.size(); i += static_cast<size_t>(stride))
        EXPECT_NEAR(std::abs(f.value[i]), brute_distance(moving, crown.faces, crown.vertices[i]), 1e-12) << i;
      // The loop's next step: a smooth bump of up to 0.2 mm.
      for (size_t i = 0; i < moving.size(); ++i)
        moving[i] += 0.1 * (1.0 + std::sin(0.9 * moving[i].x() + 0.5 * moving[i].y())) * Vec3(0.3, -0.2, 0.9);
    }
  }
}

}  // namespace

TEST(CrownThicknessMeter, EqualsTheBruteForceWhileTheAbutmentMoves) {
  expect_meter_exact(test::hemisphere(6.0, 24, 72), 7);
}

TEST(CrownThicknessMeter, EqualsTheBruteForceOnTheBundledTeeth) {
  for (const char* name : {"molar-16.stl", "incisor-11.stl"}) {
    const TriMesh crown = read_mesh(test::asset_dir() + "/teeth/" + name).mesh;
    SCOPED_TRACE(name);
    expect_meter_exact(crown, 41);
  }
}

TEST(CrownThicknessMeter, EqualsTheBruteForceOnRealCrowns) {
  const std::string dir = test::shared_teeth_dir();
  if (dir.empty()) GTEST_SKIP() << "no real crowns: " << CROWNLINK_SHARED_DIR << "/teeth is absent";
  for (const char* name : {"library-molar-16.stl", "scan-molar-26.ply", "technician-crown-1723719.ply"}) {
    const std::string path = dir + "/" + name;
    if (!std::filesystem::exists(path)) continue;
    SCOPED_TRACE(name);
    expect_meter_exact(read_mesh(path).mesh, 151);
  }
}

TEST(CrownThicknessMeter, BadInput) {
  const TriMesh crown = test::hemisphere(6.0, 8, 24);
  CrownThicknessMeter meter(crown.vertices, crown.faces, MeshTopology(crown));
  EXPECT_TRUE(meter.field().value.empty());
  EXPECT_THROW((void)meter.measure(std::vector<Vec3>(3, Vec3::Zero())), InputError);
  std::vector<Vec3> bad = crown.vertices;
  bad[0].x() = std::nan("");
  EXPECT_THROW((void)meter.measure(crown.vertices, bad), InputError);
  EXPECT_THROW((void)meter.measure(bad), InputError);
  EXPECT_EQ(meter.measure(crown.vertices).value.size(), crown.vertices.size());  // on the surface: 0
  EXPECT_NEAR(meter.field().value[5], 0.0, 1e-12);
}

TEST(CrownThicknessMeter, SeededFromAnEarlierEvaluationMeasuresTheSame) {
  // As in the design session: the thickness solve measures part of the crown on the meter's surface
  // (the seeds), then moves part of the abutment; the meter's next measure() starts from those answers.
  // It must equal a meter that was never seeded, bit for bit, also where crown vertices moved after
  // seeding and with seeds of another surface (ignored).
  const TriMesh crown = test::hemisphere(6.0, 24, 72);
  const MeshTopology topology(crown);
  const std::vector<Vec3> start = inner_shell(crown, 71);
  const size_t n = crown.vertices.size();
  for (int variant = 0; variant < 3; ++variant) {
    CrownThicknessMeter seeded(start, crown.faces, topology), plain(start, crown.faces, topology);
    (void)seeded.measure(crown.vertices);
    (void)plain.measure(crown.vertices);
    // The "solve": an evaluation of every other crown vertex at a bumped state, on the meter's surface.
    std::vector<Vec3> evaluated = start;
    for (Vec3& v : evaluated) v += 0.05 * std::sin(1.1 * v.x() + 0.4 * v.y()) * Vec3(0.2, 0.1, 1.0);
    SurfaceDistance& surface = seeded.abutment_surface();
    surface.refit(evaluated);
    std::vector<int> judged;
    std::vector<Vec3> points;
    for (size_t i = 0; i < n; i += 2) {
      judged.push_back(static_cast<int>(i));
      points.push_back(crown.vertices[i]);
    }
    std::vector<SurfaceHit> hits;
    ClosestQuery q;
    q.nearest_vertex = false;
    surface.closest_all(points, hits, q);
    const std::uint64_t generation = surface.generation();
    // Then a patch of the abutment moves again, and (variant 1) some crown vertices move.
    std::vector<Vec3> final_abutment = evaluated;
    for (Vec3& v : final_abutment)
      if (v.x() > 2.0) v += Vec3(0.0, 0.0, -0.15);
    std::vector<Vec3> final_crown = crown.vertices;
    if (variant == 1)
      for (size_t i = 0; i < n; i += 6) final_crown[i] += Vec3(0.1, 0.0, 0.05);
    if (variant == 2) {  // answers of another surface (the crown's own): they must not be used
      const SurfaceDistance other(crown);
      std::vector<SurfaceHit> foreign;
      other.closest_all(points, foreign, q);
      seeded.seed(judged, foreign, crown.vertices, &other, generation);  // a generation number of ours
    } else {
      seeded.seed(judged, hits, crown.vertices, &surface, generation);
    }
    const ThicknessField& a = seeded.measure(final_crown, final_abutment);
    const ThicknessField& b = plain.measure(final_crown, final_abutment);
    SCOPED_TRACE(variant);
    EXPECT_EQ(a.value, b.value);
    EXPECT_EQ(a.closest, b.closest);
    EXPECT_EQ(a.inside, b.inside);
    for (size_t i = 0; i < n; ++i) EXPECT_EQ(seeded.hits()[i].face, plain.hits()[i].face) << i;
    for (size_t i = 0; i < n; i += 37)
      EXPECT_NEAR(std::abs(a.value[i]), brute_distance(final_abutment, crown.faces, final_crown[i]), 1e-12);
  }
}

TEST(CrownThicknessMeter, BadSeedsAreInputErrors) {
  const TriMesh crown = test::hemisphere(6.0, 8, 24);
  CrownThicknessMeter meter(inner_shell(crown, 72), crown.faces, MeshTopology(crown));
  SurfaceDistance& surface = meter.abutment_surface();
  const std::vector<int> vertices = {0, 1};
  std::vector<SurfaceHit> hits(2);
  hits[0].face = hits[1].face = 0;
  EXPECT_THROW(meter.seed(vertices, std::vector<SurfaceHit>(1), crown.vertices, &surface, 0), InputError);
  EXPECT_THROW(meter.seed(vertices, hits, std::vector<Vec3>(3), &surface, 0), InputError);
  EXPECT_THROW(meter.seed(std::vector<int>{0, crown.num_vertices()}, hits, crown.vertices, &surface, 0), InputError);
  std::vector<SurfaceHit> bad_face = hits;
  bad_face[1].face = crown.num_faces();
  EXPECT_THROW(meter.seed(vertices, bad_face, crown.vertices, &surface, 0), InputError);
  EXPECT_THROW(meter.seed(vertices, hits, crown.vertices, &surface, surface.generation() + 1), InputError);
}
