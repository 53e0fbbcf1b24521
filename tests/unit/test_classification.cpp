#include <crownlink/core/exceptions.h>
#include <crownlink/frame/classification.h>
#include <crownlink/geometry/vertex_normals.h>
#include <crownlink/mesh/mesh_io.h>
#include <crownlink/mesh/mesh_topology.h>
#include <crownlink/mesh/refinement.h>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "test_helpers.h"
#include "test_helpers_frame.h"

using namespace crownlink;

namespace {
LocalBox box_of(const TriMesh& m, const LocalFrame& f) {
  LocalBox b{Vec3::Constant(1e300), Vec3::Constant(-1e300)};
  for (const Vec3& v : m.vertices) {
    b.min = b.min.cwiseMin(f.to_local(v));
    b.max = b.max.cwiseMax(f.to_local(v));
  }
  return b;
}
}  // namespace

TEST(Classification, OpenCubeShellHasExactCounts) {
  // Cube [−1,1]³ without its bottom, 4×4 quads per face, O at the centre. Every vertex leaves the box
  // through its own face, and the top face owns its rim: occlusal = the 5×5 top vertices. Vertices:
  // 98 on the closed cube minus the bottom's 9 interior ones = 89.
  const TriMesh m = test::open_box({-1, -1, -1}, {1, 1, 1}, 4);
  const MeshTopology t(m);
  ASSERT_EQ(m.num_vertices(), 89);
  ASSERT_EQ(t.boundary_loops().size(), 1u);
  LocalFrame f;
  ClassifyOptions o;
  o.margin_band = 0.75;  // the rings at z = −1 and −0.5: 2 × 16 vertices
  const RegionLabels l = classify_regions(m, t, f, box_of(m, f), o);
  const RegionCounts c = count_regions(l);
  EXPECT_EQ(c.occlusal, 25);
  EXPECT_EQ(c.axial, 64);
  EXPECT_EQ(c.margin, 32);
  for (int v = 0; v < m.num_vertices(); ++v) {
    EXPECT_EQ(l.region[v] == Region::Occlusal, m.vertices[v].z() == 1.0) << v;
    EXPECT_EQ(l.in_margin_band[v] != 0, m.vertices[v].z() <= -0.5) << v;
  }
}

TEST(Classification, FrameIsUsedNotWorldAxes) {
  // The same shell rotated and moved, with the frame rotated along: identical labels.
  const TriMesh m0 = test::open_box({-1, -1, -1}, {1, 1, 1}, 4);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  const Vec3 tr(5, -3, 2);
  const TriMesh m = test::transformed(m0, R, tr);
  LocalFrame f{tr, R.col(0), R.col(1), R.col(2)};
  const RegionLabels l = classify_regions(m, MeshTopology(m), f, box_of(m, f));
  for (int v = 0; v < m.num_vertices(); ++v) EXPECT_EQ(l.region[v] == Region::Occlusal, m0.vertices[v].z() == 1.0);
}

TEST(Classification, HemisphereFollowsTheRayRule) {
  // Dome of radius 1 over O: box [−1,1]²×[0,1]. The ray through polar angle θ, azimuth φ leaves through
  // the top when cos θ ≥ sin θ·max(|cos φ|, |sin φ|).
  const TriMesh m = test::hemisphere(1.0, 24, 64);
  LocalFrame f;
  const LocalBox b = box_of(m, f);
  const RegionLabels l = classify_regions(m, MeshTopology(m), f, b);
  int occlusal = 0;
  for (int v = 0; v < m.num_vertices(); ++v) {
    const Vec3& p = m.vertices[v];
    const double lateral = std::max(std::abs(p.x()) / b.max.x(), std::abs(p.y()) / b.max.y());
    const bool expect = p.z() > 0 && p.z() / b.max.z() >= lateral * (1 - 1e-12);
    EXPECT_EQ(l.region[v] == Region::Occlusal, expect) << p.transpose();
    occlusal += expect;
  }
  EXPECT_GT(occlusal, 0);
  EXPECT_LT(occlusal, m.num_vertices());
}

TEST(Classification, SinglePointsAndEdgeCases) {
  const LocalBox b{{-1, -1, -1}, {1, 1, 1}};
  EXPECT_EQ(classify_local_point({0.5, 0.0, 0.9}, b), Region::Occlusal);
  EXPECT_EQ(classify_local_point({0.9, 0.0, 0.5}, b), Region::Axial);
  EXPECT_EQ(classify_local_point({0.5, 0.5, 0.5}, b), Region::Occlusal);  // through the top corner: a tie
  EXPECT_EQ(classify_local_point({0.0, 0.0, -0.5}, b), Region::Axial);    // straight down
  EXPECT_EQ(classify_local_point({0.0, 0.0, 0.0}, b), Region::Axial);     // at O (documented choice)
  // O outside the box (box in x from 1 to 3): the first exit beyond the vertex decides.
  const LocalBox side{{1, -1, -1}, {3, 1, 1}};
  EXPECT_EQ(classify_local_point({2.0, 0.0, 0.9}, side), Region::Occlusal);  // t_x = 1.5 > t_z = 1.11
  EXPECT_EQ(classify_local_point({2.9, 0.0, 0.5}, side), Region::Axial);     // t_x = 1.03 < t_z = 2
}

TEST(Classification, FlatBoxAndBadOptionsAreInputErrors) {
  const TriMesh m = test::grid(2.0, 4);
  const MeshTopology t(m);
  LocalFrame f;
  EXPECT_THROW((void)classify_regions(m, t, f, box_of(m, f)), InputError);
  const TriMesh s = test::hemisphere(1.0, 4, 8);
  ClassifyOptions o;
  o.margin_band = -1;
  EXPECT_THROW((void)classify_regions(s, MeshTopology(s), f, box_of(s, f), o), InputError);
  EXPECT_THROW((void)classify_regions(s, t, f, box_of(s, f)), InputError);  // topology of another mesh
}

TEST(Classification, ClosedMeshHasNoMarginBand) {
  const TriMesh m = test::icosphere(1.0, 2);
  LocalFrame f;
  const RegionCounts c = count_regions(classify_regions(m, MeshTopology(m), f, box_of(m, f)));
  EXPECT_EQ(c.margin, 0);
  EXPECT_EQ(c.occlusal + c.axial, m.num_vertices());
}

TEST(Classification, DistanceToMarginPolylineIsExact) {
  // Hemisphere margin is the circle r = 2 at z = 0 (polygon of 64 sides); the pole is √(4 + 4) away from
  // every polygon vertex, slightly less from an edge midpoint (radius 2·cos(π/64)).
  const TriMesh m = test::hemisphere(2.0, 8, 64);
  const MeshTopology t(m);
  const auto d = distance_to_margin(m, t);
  const double rc = 2.0 * std::cos(M_PI / 64);
  EXPECT_NEAR(d[0], std::sqrt(rc * rc + 4.0), 1e-12);
  for (int v : t.boundary_loops().front()) EXPECT_EQ(d[v], 0.0);
}

namespace {

/// Every vertex against every margin segment: distance_to_margin's definition (and its first code).
std::vector<double> brute_force_distance_to_margin(const TriMesh& mesh, const MeshTopology& topology) {
  std::vector<double> dist(mesh.vertices.size(), std::numeric_limits<double>::infinity());
  if (topology.boundary_loops().empty()) return dist;
  const auto& loop = topology.boundary_loops().front();
  const size_t n = loop.size();
  for (size_t v = 0; v < mesh.vertices.size(); ++v) {
    const Vec3& p = mesh.vertices[v];
    double best = std::numeric_limits<double>::infinity();
    for (size_t i = 0; i < n; ++i) {
      const Vec3& a = mesh.vertices[loop[i]];
      const Vec3& b = mesh.vertices[loop[(i + 1) % n]];
      const Vec3 ab = b - a;
      const double len2 = ab.squaredNorm();
      const double s = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
      best = std::min(best, (p - (a + s * ab)).squaredNorm());
    }
    dist[v] = std::sqrt(best);
  }
  return dist;
}

int count_unequal(const std::vector<double>& a, const std::vector<double>& b) {
  int unequal = static_cast<int>(a.size() != b.size());
  for (size_t i = 0; i < std::min(a.size(), b.size()); ++i) unequal += a[i] != b[i];
  return unequal;
}

}  // namespace

TEST(Classification, DistanceToMarginEqualsTryingEverySegment) {
  // The segment tree must give every vertex exactly the brute force's distance (not merely close: the
  // margin band's <= and the landmark picks compare them): hemispheres with 8 to 2,000 margin segments
  // (leaves of 8, deep trees), vertices far above and on the margin, a mesh far from the origin.
  for (const int sides : {8, 64, 2000}) {
    TriMesh m = test::hemisphere(3.0, 12, sides);
    const MeshTopology t(m);
    EXPECT_EQ(count_unequal(distance_to_margin(m, t), brute_force_distance_to_margin(m, t)), 0) << sides;
    for (Vec3& x : m.vertices) x += Vec3(1000.0, -2000.0, 500.0);
    EXPECT_EQ(count_unequal(distance_to_margin(m, t), brute_force_distance_to_margin(m, t)), 0) << sides;
  }
  const std::string molar_path = test::asset_dir() + "/teeth/molar-16.stl";
  const TriMesh molar = read_mesh(molar_path).mesh;
  for (const int target : {0, 60000}) {  // the bundled molar's crown, and refined (a longer margin)
    const TriMesh m = target > 0 ? refine_longest_edges(molar, target).mesh : molar;
    const MeshTopology t(m);
    ASSERT_FALSE(t.boundary_loops().empty());
    EXPECT_EQ(count_unequal(distance_to_margin(m, t), brute_force_distance_to_margin(m, t)), 0)
        << m.num_vertices() << " vertices, " << t.boundary_loops().front().size() << " margin segments";
  }
}

TEST(Classification, WithinMarginFlagsExactlyTheVerticesAtMostThatFarFromIt) {
  // The margin band's flags without the distances must be the distances' `<=`, also at ties: radii that
  // are some vertex's exact distance (it and every vertex as far must be in), 0 (the margin itself), one
  // that holds everything, on hemispheres (also far from the origin) and the molar refined to 60k.
  auto check = [](const TriMesh& m, const std::string& what) {
    const MeshTopology t(m);
    const std::vector<double> d = distance_to_margin(m, t);
    std::vector<double> radii = {0.0, 0.25, 1.0, 2.0, 1e6};
    for (size_t v = 0; v < d.size(); v += d.size() / 7 + 1) radii.push_back(d[v]);
    for (const double r : radii) {
      const std::vector<char> in = within_margin(m, t, r);
      ASSERT_EQ(in.size(), d.size());
      int unequal = 0, flagged = 0;
      for (size_t v = 0; v < d.size(); ++v) {
        unequal += (in[v] != 0) != (d[v] <= r);
        flagged += in[v] != 0;
      }
      EXPECT_EQ(unequal, 0) << what << ", radius " << r;
      EXPECT_GT(flagged, 0) << what << ", radius " << r;  // at least the margin's own vertices
    }
  };
  for (const int sides : {8, 64, 2000}) {
    TriMesh m = test::hemisphere(3.0, 12, sides);
    check(m, std::to_string(sides) + " sides");
    for (Vec3& x : m.vertices) x += Vec3(1000.0, -2000.0, 500.0);
    check(m, std::to_string(sides) + " sides, far from the origin");
  }
  const TriMesh molar = read_mesh(test::asset_dir() + "/teeth/molar-16.stl").mesh;
  check(refine_longest_edges(molar, 60000).mesh, "the molar refined to 60k");
  // A closed mesh has no margin: nothing is within any radius of it.
  const TriMesh closed = test::icosphere(1.0, 1);
  const std::vector<char> none = within_margin(closed, MeshTopology(closed), 1e6);
  EXPECT_EQ(std::count(none.begin(), none.end(), 1), 0);
}

TEST(Classification, SteepOcclusalVerticesBecomeAxial) {
  // On a dome over O the box calls occlusal the vertices up to 45-55° from the pole. With a 30° limit a
  // box-occlusal vertex stays occlusal exactly when its normal is within 30° of Z; axial ones stay axial;
  // 180° is the box.
  const TriMesh m = test::hemisphere(1.0, 24, 64);
  const MeshTopology t(m);
  LocalFrame f;
  const LocalBox b = box_of(m, f);
  const RegionLabels box = classify_regions(m, t, f, b);
  ClassifyOptions o;
  o.steep_occlusal_angle = 30.0;
  const RegionLabels steep = classify_regions(m, t, f, b, o);
  const std::vector<Vec3> normals = vertex_normals(m);
  int moved = 0;
  for (int v = 0; v < m.num_vertices(); ++v) {
    const bool within = normals[v].z() >= std::cos(M_PI / 6.0);
    EXPECT_EQ(steep.region[v] == Region::Occlusal, box.region[v] == Region::Occlusal && within) << v;
    moved += box.region[v] != steep.region[v];
  }
  EXPECT_GT(moved, 0);  // the ring between 30° and the box's rim
  o.steep_occlusal_angle = 180.0;
  EXPECT_EQ(classify_regions(m, t, f, b, o).region, box.region);
  EXPECT_TRUE(box.in_transition_band.empty());
}

TEST(Classification, TransitionBandIsTheVerticesNearTheOtherRegion) {
  // Flagged exactly when outside the margin band and within b of a vertex of the other region that is
  // outside the margin band too (brute force); regions themselves unchanged.
  const TriMesh m = test::hemisphere(1.0, 24, 64);
  const MeshTopology t(m);
  LocalFrame f;
  const LocalBox b = box_of(m, f);
  ClassifyOptions o;
  o.margin_band = 0.2;
  o.transition_band = 0.15;
  const RegionLabels l = classify_regions(m, t, f, b, o);
  ClassifyOptions plain;
  plain.margin_band = 0.2;
  EXPECT_EQ(l.region, classify_regions(m, t, f, b, plain).region);
  ASSERT_EQ(l.in_transition_band.size(), static_cast<size_t>(m.num_vertices()));
  int flagged = 0;
  for (int v = 0; v < m.num_vertices(); ++v) {
    double nearest = 1e300;
    for (int w = 0; w < m.num_vertices(); ++w)
      if (!l.in_margin_band[w] && l.region[w] != l.region[v])
        nearest = std::min(nearest, (m.vertices[v] - m.vertices[w]).norm());
    const bool expect = !l.in_margin_band[v] && nearest <= o.transition_band;
    EXPECT_EQ(l.in_transition_band[v] != 0, expect) << v;
    EXPECT_EQ(l.judged_apart(v), l.in_margin_band[v] || expect) << v;
    flagged += expect;
  }
  EXPECT_GT(flagged, 0);
  EXPECT_EQ(count_regions(l).transition, flagged);
}

TEST(Classification, BadBandAndAngleOptionsAreInputErrors) {
  const TriMesh s = test::hemisphere(1.0, 4, 8);
  const MeshTopology t(s);
  LocalFrame f;
  for (double band : {-0.1, std::nan(""), HUGE_VAL}) {
    ClassifyOptions o;
    o.transition_band = band;
    EXPECT_THROW((void)classify_regions(s, t, f, box_of(s, f), o), InputError) << band;
  }
  for (double angle : {0.0, -5.0, 180.5, std::nan("")}) {
    ClassifyOptions o;
    o.steep_occlusal_angle = angle;
    EXPECT_THROW((void)classify_regions(s, t, f, box_of(s, f), o), InputError) << angle;
  }
}
