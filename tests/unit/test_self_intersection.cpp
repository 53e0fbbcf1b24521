// Self-intersections: crossing segments and faces, meshes that do and do not pass through themselves.
#include <crownlink/core/exceptions.h>
#include <crownlink/mesh/mesh_io.h>
#include <crownlink/mesh/self_intersection.h>

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "test_helpers.h"

namespace crownlink {
namespace {
using namespace test;

TEST(SegmentCrossesTriangle, ProperCrossingTouchingAndMisses) {
  const Vec3 a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  EXPECT_TRUE(segment_crosses_triangle({0.2, 0.2, -1}, {0.2, 0.2, 1}, a, b, c));
  EXPECT_TRUE(segment_crosses_triangle({0.2, 0.2, 1}, {0.2, 0.2, -1}, a, b, c));    // either direction
  EXPECT_FALSE(segment_crosses_triangle({0.8, 0.8, -1}, {0.8, 0.8, 1}, a, b, c));   // beside it
  EXPECT_FALSE(segment_crosses_triangle({0.2, 0.2, 0.5}, {0.2, 0.2, 1}, a, b, c));  // stops short
  EXPECT_FALSE(segment_crosses_triangle({0.2, 0.2, 0}, {0.2, 0.2, 1}, a, b, c));    // touches it only
  EXPECT_FALSE(segment_crosses_triangle({-1, 0.2, 0}, {2, 0.2, 0}, a, b, c));       // in its plane
}

TEST(SelfIntersections, ClosedSpheresAndOpenSurfacesHaveNone) {
  for (const TriMesh& m : {icosphere(3.0, 3), hemisphere(4.0, 12, 24), box({0, 0, 0}, {1, 2, 3}, 4), grid(5.0, 20)}) {
    const SelfIntersections s = find_self_intersections(m);
    EXPECT_TRUE(s.none()) << s.pairs.size() << " pairs, " << s.folded_edges << " folds";
    EXPECT_TRUE(s.faces.empty());
  }
}

TEST(SelfIntersections, TwoInterpenetratingSpheres) {
  // Two spheres of radius 1 about 1 apart cross along a circle: every face pair found joins one sphere
  // to the other, and both spheres contribute faces. (Not exactly 1 along x: the icosphere is
  // symmetric, so the mirrored faces would meet exactly on each other's edges, touching, not crossing.)
  const TriMesh a = icosphere(1.0, 3), b = icosphere(1.0, 3, Vec3(0.93, 0.11, 0.07));
  const TriMesh both = concatenate(a, b);
  const SelfIntersections s = find_self_intersections(both);
  ASSERT_FALSE(s.pairs.empty());
  for (const auto& [f, g] : s.pairs) {
    EXPECT_LT(f, a.num_faces());
    EXPECT_GE(g, a.num_faces());
  }
  bool on_a = false, on_b = false;
  for (int f : s.faces) (f < a.num_faces() ? on_a : on_b) = true;
  EXPECT_TRUE(on_a && on_b);
  // Far apart: none.
  const TriMesh apart = concatenate(a, icosphere(1.0, 3, Vec3(2.5, 0.0, 0.0)));
  EXPECT_TRUE(find_self_intersections(apart).none());
  // The same crossing pair beside a small sphere 10 km away: the grid of cells would be too large to
  // count through, and the search buckets by sorting instead; the same pairs are found.
  const TriMesh far = concatenate(both, icosphere(1.0, 1, Vec3(1e7, 1e7, 1e7)));
  const SelfIntersections sf = find_self_intersections(far);
  EXPECT_EQ(sf.pairs, s.pairs);
  EXPECT_EQ(sf.faces, s.faces);
}

TEST(SelfIntersections, AScratchKeptBetweenSearchesChangesNoAnswer) {
  // One scratch through searches of different meshes (larger, smaller, with and without crossings, whole
  // and touching some faces, the sorting path too): every answer as without it.
  const TriMesh a = icosphere(1.0, 3), b = icosphere(1.0, 3, Vec3(0.93, 0.11, 0.07));
  const TriMesh both = concatenate(a, b);
  const TriMesh far = concatenate(both, icosphere(1.0, 1, Vec3(1e7, 1e7, 1e7)));
  const TriMesh small = icosphere(2.0, 1);
  std::vector<char> some(static_cast<size_t>(both.num_faces()), 0);
  for (size_t f = 0; f < some.size(); f += 3) some[f] = 1;
  auto same = [](const SelfIntersections& x, const SelfIntersections& y) {
    return x.pairs == y.pairs && x.folded_pairs == y.folded_pairs && x.faces == y.faces &&
           x.folded_edges == y.folded_edges && x.truncated == y.truncated;
  };
  SelfIntersectionScratch scratch;
  for (int round = 0; round < 2; ++round) {
    EXPECT_TRUE(same(find_self_intersections(both, {}, &scratch), find_self_intersections(both)));
    EXPECT_TRUE(same(find_self_intersections(small, {}, &scratch), find_self_intersections(small)));
    EXPECT_TRUE(
        same(find_self_intersections_touching(both, some, {}, &scratch), find_self_intersections_touching(both, some)));
    EXPECT_TRUE(same(find_self_intersections(far, {}, &scratch), find_self_intersections(far)));
  }
  EXPECT_FALSE(find_self_intersections(both, {}, &scratch).pairs.empty());
}

TEST(SelfIntersections, AFoldedSheetIsFound) {
  // A flat grid whose right half is folded back over and down through its left half. (Heights chosen
  // so no vertex lands exactly on the sheet, where the fold would only touch it.)
  TriMesh m = grid(4.0, 16);
  TriMesh folded = m;
  for (Vec3& p : folded.vertices)
    if (p.x() > 2.0)
      p = Vec3(2.0 - 0.9 * (p.x() - 2.0), p.y(), 0.47 - 0.4 * (p.x() - 2.0));  // over, down through the left half
  EXPECT_TRUE(find_self_intersections(m).none());
  const SelfIntersections s = find_self_intersections(folded);
  EXPECT_FALSE(s.pairs.empty());
}

TEST(SelfIntersections, SharedVertexAndSharedEdgeCases) {
  // Two faces sharing vertex 0. Crossing: the second passes through the first beyond the corner.
  TriMesh m;
  m.vertices = {{0, 0, 0}, {2, 0, 0}, {0, 2, 0}, {1, 0.3, -1}, {0.3, 1, 1}};
  m.faces = {{0, 1, 2}, {0, 3, 4}};
  EXPECT_EQ(find_self_intersections(m).pairs.size(), 1U);
  // Not crossing: the second face stays on one side of the first.
  m.vertices[3] = {1, 0.3, 0.5};
  EXPECT_TRUE(find_self_intersections(m).none());
  // Two faces sharing an edge, folded flat onto each other: a folded edge, not a crossing pair.
  TriMesh f;
  f.vertices = {{0, 0, 0}, {1, 0, 0}, {0.3, 1, 0}, {0.6, 0.8, 0}};
  f.faces = {{0, 1, 2}, {1, 0, 3}};
  const SelfIntersections s = find_self_intersections(f);
  EXPECT_EQ(s.folded_edges, 1);
  EXPECT_EQ(s.faces, (std::vector<int>{0, 1}));
  // Unfolded (the usual hinge): nothing.
  f.vertices[3] = {0.5, -1, 0};
  EXPECT_TRUE(find_self_intersections(f).none());
}

TEST(SelfIntersections, PairsAroundAVertexAreSkippedOnlyWhenItsFanIsClean) {
  // A whole-mesh search passes over the face pairs around a vertex whose fan it proves clean (one ring,
  // normals near their sum, winding once); each fan below is not, and every answer must equal the
  // touching search of every face (which tests every pair).
  auto expect_every_pair_tested = [](const TriMesh& m, const std::string& where) {
    SelfIntersections all = find_self_intersections(m);
    const SelfIntersections every =
        find_self_intersections_touching(m, std::vector<char>(static_cast<size_t>(m.num_faces()), 1));
    EXPECT_EQ(all.pairs, every.pairs) << where;
    EXPECT_EQ(all.folded_pairs, every.folded_pairs) << where;
    EXPECT_EQ(all.faces, every.faces) << where;
    return all;
  };
  // A fan winding twice around its vertex (six faces of 120° each), its two laps tilted against each
  // other: every normal is near +z, but two faces sharing only the vertex cross. (Turned by 17° so that
  // no ring corner lies on a quadrant's boundary, which would leave the fan undecided.)
  TriMesh twice;
  twice.vertices.emplace_back(Vec3::Zero());
  for (int i = 0; i < 6; ++i) {
    const double a = (17.0 + 120.0 * i + (i >= 3 ? 10.0 : 0.0)) * std::acos(-1.0) / 180.0;
    twice.vertices.emplace_back(std::cos(a), std::sin(a), i % 2 == 0 ? 0.3 : -0.3);
  }
  for (int i = 0; i < 6; ++i) twice.faces.push_back({0, 1 + i, 1 + (i + 1) % 6});
  EXPECT_EQ(expect_every_pair_tested(twice, "twice").pairs, (std::vector<std::pair<int, int>>{{2, 5}}));
  // A vertex of a sphere pulled along the surface past its ring: its faces fold over their neighbours.
  for (const double slide : {0.6, 1.2, 2.5}) {
    TriMesh m = icosphere(1.0, 3);
    const Vec3 p = m.vertices[0];
    const double edge =
        (m.vertices[static_cast<size_t>(m.faces[0][1])] - m.vertices[static_cast<size_t>(m.faces[0][0])]).norm();
    m.vertices[0] = (p + slide * edge * p.unitOrthogonal()).normalized();
    const SelfIntersections all = expect_every_pair_tested(m, "slide " + std::to_string(slide));
    if (slide > 1.0) {
      EXPECT_FALSE(all.none()) << slide;
    }
  }
  // An interior vertex of a flat grid mirrored across the far edge of one of its faces: that face lies
  // folded on its neighbour.
  TriMesh g = grid(2.0, 6);
  EXPECT_TRUE(find_self_intersections(g).none());
  const int centre = static_cast<int>(g.vertices.size()) / 2;
  for (const Triangle& t : g.faces) {
    const int j = t[0] == centre ? 0 : (t[1] == centre ? 1 : (t[2] == centre ? 2 : -1));
    if (j < 0) continue;
    const Vec3 a = g.vertices[static_cast<size_t>(t[(j + 1) % 3])];
    const Vec3 along = (g.vertices[static_cast<size_t>(t[(j + 2) % 3])] - a).normalized();
    const Vec3 c = g.vertices[static_cast<size_t>(centre)];
    g.vertices[static_cast<size_t>(centre)] = 2.0 * (a + (c - a).dot(along) * along) - c;
    break;
  }
  EXPECT_FALSE(expect_every_pair_tested(g, "mirrored").none());
}

TEST(SelfIntersections, MaxPairsTruncatesAndBadOptionsThrow) {
  const TriMesh both = concatenate(icosphere(1.0, 3), icosphere(1.0, 3, Vec3(0.93, 0.11, 0.07)));
  SelfIntersectionOptions o;
  o.max_pairs = 3;
  const SelfIntersections s = find_self_intersections(both, o);
  EXPECT_EQ(s.pairs.size(), 3U);
  EXPECT_TRUE(s.truncated);
  o.max_pairs = 0;
  EXPECT_THROW(find_self_intersections(both, o), InputError);
  TriMesh bad;
  bad.vertices = {{0, 0, 0}};
  bad.faces = {{0, 1, 2}};
  EXPECT_THROW(find_self_intersections(bad), InputError);
}

TEST(SelfIntersections, TheBundledTeethDoNotCrossThemselves) {
  for (const char* name : {"molar-16.stl", "incisor-11.stl"}) {
    const TriMesh m = read_mesh(asset_dir() + "/teeth/" + name).mesh;
    EXPECT_TRUE(find_self_intersections(m).none()) << name;
  }
}

}  // namespace
}  // namespace crownlink
