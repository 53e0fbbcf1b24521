#include <crownlink/core/exceptions.h>
#include <crownlink/frame/auto_landmarks.h>
#include <crownlink/frame/sef.h>
#include <crownlink/geometry/edge_geodesic.h>
#include <crownlink/mesh/mesh_io.h>
#include <crownlink/mesh/mesh_topology.h>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "test_helpers.h"
#include "test_helpers_frame.h"

using namespace crownlink;

namespace {
// 10 mm grid, 0.2 mm spacing, a 1 mm tall bump of σ = 1 mm whose apex is vertex (25, 25).
constexpr int kN = 50;
constexpr int kApex = 25 * (kN + 1) + 25;
TriMesh bump() {
  return test::bump_grid(10.0, kN, 1.0, 1.0, {5.0, 5.0});
}

class SefAllCriteria : public ::testing::TestWithParam<SefCriterion> {};
}  // namespace

TEST_P(SefAllCriteria, FindsTheApexOfABumpFromASeedOneAndAHalfMillimetresAway) {
  const TriMesh m = bump();
  const MeshTopology t(m);
  SefOptions o;
  o.criterion = GetParam();
  // A seed on the surface 1.5 mm from the apex in the plane, and one floating 0.5 mm above the surface.
  for (const Vec3& seed : {Vec3(6.5, 5.0, std::exp(-1.125)), Vec3(5.0, 3.5, std::exp(-1.125) + 0.5)}) {
    const SefResult r = pick_feature(m, t, seed, o);
    EXPECT_EQ(r.vertex, kApex) << to_string(o.criterion) << " picked " << r.point.transpose();
    EXPECT_NEAR(r.gaussian_curvature, 1.0, 0.1);  // K at the apex of A·exp(−r²/2σ²) is (A/σ²)²
    EXPECT_GT(r.region_vertices, 100);
    EXPECT_FALSE(r.reason.empty());
    EXPECT_EQ(r.criterion, o.criterion);
  }
}

INSTANTIATE_TEST_SUITE_P(Sef, SefAllCriteria,
                         ::testing::Values(SefCriterion::RawGaussian, SefCriterion::SmoothedGaussian,
                                           SefCriterion::NormalPeak),
                         [](const auto& info) {
                           std::string s = to_string(info.param);
                           for (char& c : s) c = c == '-' ? '_' : c;
                           return s;
                         });

TEST(Sef, SeedFiveMillimetresAboveTheSurfaceIsAClearInputError) {
  const TriMesh m = bump();
  const MeshTopology t(m);
  SefOptions o;
  o.label = "the seed for A";
  try {
    (void)pick_feature(m, t, Vec3(5.0, 5.0, 6.0), o);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "the seed for A is 5.0 mm from the surface; click within 2 mm");
  }
}

TEST(Sef, RegionIsGeodesicNotEuclidean) {
  // Two parallel sheets 1 mm apart (a thin wall seen from both sides): a seed on the lower sheet must
  // not pick a vertex of the upper one although it is within 2 mm in space.
  TriMesh lower = test::bump_grid(10.0, 50, 0.2, 1.0, {5.0, 5.0});
  TriMesh upper =
      test::transformed(test::bump_grid(10.0, 50, 0.9, 0.5, {5.0, 5.0}), Eigen::Matrix3d::Identity(), Vec3(0, 0, 1.0));
  const TriMesh m = test::concatenate(lower, upper);
  const MeshTopology t(m);
  for (SefCriterion c : {SefCriterion::RawGaussian, SefCriterion::NormalPeak}) {
    SefOptions o;
    o.criterion = c;
    const SefResult r = pick_feature(m, t, Vec3(5.0, 5.0, 0.1), o);
    EXPECT_LT(r.vertex, lower.num_vertices()) << to_string(c);
  }
}

TEST(Sef, BoundaryVerticesAreKeptOut) {
  // On a flat grid with a sharp corner the raw |K| would peak at the boundary corner (π/2 defect).
  const TriMesh m = test::grid(4.0, 20);
  const MeshTopology t(m);
  SefOptions o;
  o.criterion = SefCriterion::RawGaussian;
  const SefResult r = pick_feature(m, t, Vec3(0.1, 0.1, 0.0), o);
  EXPECT_FALSE(t.is_boundary_vertex(r.vertex));
  o.radius = 0.1;  // only the corner and its boundary neighbours are that close
  EXPECT_THROW((void)pick_feature(m, t, Vec3(0.0, 0.0, 0.0), o), InputError);
}

TEST(Sef, RejectsEmptyMeshNonFiniteSeedAndBadRadius) {
  const TriMesh m = bump();
  const MeshTopology t(m);
  EXPECT_THROW((void)pick_feature(TriMesh{}, MeshTopology{}, Vec3::Zero()), InputError);
  EXPECT_THROW((void)pick_feature(m, t, Vec3(NAN, 0, 0)), InputError);
  SefOptions o;
  o.radius = 0;
  EXPECT_THROW((void)pick_feature(m, t, Vec3(5, 5, 1), o), InputError);
}

TEST(Sef, ClosestSurfacePointOnABox) {
  const TriMesh m = test::box({0, 0, 0}, {2, 2, 2}, 2);
  const auto [p, f] = closest_surface_point(m, Vec3(1.2, 0.7, 5.0));
  EXPECT_NEAR((p - Vec3(1.2, 0.7, 2.0)).norm(), 0.0, 1e-12);
  EXPECT_GE(f, 0);
  const auto [q, g] = closest_surface_point(m, Vec3(3, 3, 3));  // nearest is the corner
  EXPECT_NEAR((q - Vec3(2, 2, 2)).norm(), 0.0, 1e-12);
  (void)g;
}

TEST(Sef, ClosestSurfacePointInEveryRegionOfATriangle) {
  // One triangle A(0,0,0) B(4,0,0) C(0,4,0): a point above each of its seven Voronoi regions.
  TriMesh m;
  m.vertices = {Vec3(0, 0, 0), Vec3(4, 0, 0), Vec3(0, 4, 0)};
  m.faces = {{0, 1, 2}};
  const std::pair<Vec3, Vec3> cases[] = {
      {Vec3(1, 1, 5), Vec3(1, 1, 0)},    // inside
      {Vec3(2, -1, 3), Vec3(2, 0, 0)},   // edge AB
      {Vec3(-1, 2, 1), Vec3(0, 2, 0)},   // edge AC
      {Vec3(3, 3, 2), Vec3(2, 2, 0)},    // edge BC
      {Vec3(-1, -1, 1), Vec3(0, 0, 0)},  // corner A
      {Vec3(5, -1, 0), Vec3(4, 0, 0)},   // corner B
      {Vec3(-1, 5, 2), Vec3(0, 4, 0)},   // corner C
  };
  for (const auto& [query, expected] : cases) {
    const auto [p, f] = closest_surface_point(m, query);
    EXPECT_NEAR((p - expected).norm(), 0.0, 1e-12) << "query " << query.transpose();
    EXPECT_EQ(f, 0);
  }
}

TEST(SefRealCrowns, DefaultCriterionLandsCloserToTheFeatureThanRawCurvature) {
  // The measurement behind SefOptions::criterion (docs/algorithms/frame.md). Reference feature: the
  // extreme vertex along ±buccolingual / ±mesiodistal (the height of contour and the contact
  // convexity, from auto_landmarks without refinement). Clicks: 10 random vertices within 1.5 mm
  // (geodesic) of it. Error: distance from the pick to the reference.
  const auto crowns = test::shared_crowns();
  if (crowns.empty()) GTEST_SKIP() << "no real crowns: " << CROWNLINK_SHARED_DIR << "/teeth is absent";
  struct Criterion {
    const char* name;
    SefCriterion c;
    double smoothing;
  };
  const Criterion criteria[] = {{"raw-gaussian", SefCriterion::RawGaussian, 0.6},
                                {"smoothed-gaussian r=0.6", SefCriterion::SmoothedGaussian, 0.6},
                                {"smoothed-gaussian r=1.0", SefCriterion::SmoothedGaussian, 1.0},
                                {"normal-peak", SefCriterion::NormalPeak, 0.6}};
  std::vector<double> total(std::size(criteria), 0.0);
  int features = 0;
  double click_total = 0;
  std::mt19937_64 rng(5);
  for (const std::string& path : crowns) {
    const TriMesh m = read_mesh(path).mesh;
    const MeshTopology t(m);
    const GaussianCurvature g = gaussian_curvature(m, t);
    AutoOptions ao;
    ao.refine = false;
    const AutoLandmarks al = auto_landmarks(m, t, ao);
    EdgeGeodesic geodesic(m, t);
    std::printf("%s\n", path.c_str());
    for (int i = 0; i < 4; ++i) {
      const int ref = al.picks[i].vertex;
      const auto disc = geodesic.ball({{ref, 0.0}}, 1.5);
      std::vector<int> clicks;
      clicks.reserve(10);
      for (int k = 0; k < 10; ++k) clicks.push_back(disc[rng() % disc.size()].first);
      double click_error = 0;
      for (int v : clicks) click_error += (m.vertices[v] - m.vertices[ref]).norm();
      click_total += click_error / clicks.size();
      std::printf("  %s: click itself %.2f mm", Landmarks::name(i), click_error / clicks.size());
      for (size_t c = 0; c < std::size(criteria); ++c) {
        SefOptions o;
        o.criterion = criteria[c].c;
        o.smoothing_radius = criteria[c].smoothing;
        double sum = 0;
        for (int v : clicks) sum += (pick_feature(m, t, g, m.vertices[v], o).point - m.vertices[ref]).norm();
        total[c] += sum / clicks.size();
        std::printf("  %s %.2f mm", criteria[c].name, sum / clicks.size());
      }
      std::printf("\n");
      ++features;
    }
  }
  std::printf("mean over %d features: click itself %.2f mm", features, click_total / features);
  for (size_t c = 0; c < std::size(criteria); ++c) std::printf("  %s %.2f mm", criteria[c].name, total[c] / features);
  std::printf("\n");
  EXPECT_EQ(SefOptions{}.criterion, SefCriterion::NormalPeak);
  EXPECT_LT(total[3], total[0]);  // normal-peak beats the paper's raw |K|
  EXPECT_LT(total[3], total[1]);
  EXPECT_LT(total[3], total[2]);
}
