// CrossingTracker: after any sequence of moves its answer equals a whole-mesh search of the same positions.
#include <crownlink/core/exceptions.h>
#include <crownlink/mesh/crossing_tracker.h>
#include <crownlink/mesh/self_intersection.h>

#include <gtest/gtest.h>

#include <random>

#include "test_helpers.h"

using namespace crownlink;
using namespace crownlink::test;

namespace {

void expect_same(const SelfIntersections& got, const SelfIntersections& want, const std::string& where) {
  EXPECT_EQ(got.pairs, want.pairs) << where;
  EXPECT_EQ(got.folded_pairs, want.folded_pairs) << where;
  EXPECT_EQ(got.folded_edges, want.folded_edges) << where;
  EXPECT_EQ(got.faces, want.faces) << where;
  EXPECT_EQ(got.truncated, want.truncated) << where;
}

}  // namespace

TEST(SelfIntersectionsTouching, ArePairsOfTheFullSearchWithAMarkedFace) {
  const TriMesh both = concatenate(icosphere(1.0, 3), icosphere(1.0, 3, Vec3(0.93, 0.11, 0.07)));
  const SelfIntersections all = find_self_intersections(both);
  ASSERT_GT(all.pairs.size(), 20U);
  std::vector<char> only(static_cast<size_t>(both.num_faces()), 0);
  for (int f = 0; f < both.num_faces(); f += 7) only[static_cast<size_t>(f)] = 1;
  std::vector<std::pair<int, int>> want;
  for (const auto& p : all.pairs)
    if (only[static_cast<size_t>(p.first)] || only[static_cast<size_t>(p.second)]) want.push_back(p);
  ASSERT_FALSE(want.empty());
  ASSERT_LT(want.size(), all.pairs.size());
  EXPECT_EQ(find_self_intersections_touching(both, only).pairs, want);
  EXPECT_THROW(find_self_intersections_touching(both, std::vector<char>(3, 1)), InputError);
}

TEST(SelfIntersectionsTouching, APatchOfMarkedFacesFindsEveryPairAndFoldOfIt) {
  // Marked faces in one patch of a large mesh: the search buckets only the faces near the patch, and
  // must still find each crossing and fold with a marked face, the faces just outside the patch too.
  const TriMesh spheres = concatenate(icosphere(1.0, 4), icosphere(1.0, 4, Vec3(0.93, 0.11, 0.07)));
  TriMesh m = concatenate(spheres, grid(2.0, 16));
  const size_t ns = spheres.vertices.size();
  for (size_t i = ns; i < m.vertices.size(); ++i) {
    Vec3& p = m.vertices[i];
    p += Vec3(-1.0, -1.0, 0.6);       // x, y in [-1, 1] at z = 0.6: through the spheres
    if (p.x() > 0.0) p.x() = -p.x();  // the grid's right half folded flat onto its left half
  }
  const SelfIntersections all = find_self_intersections(m);
  ASSERT_GT(all.folded_pairs.size(), 10U);
  for (const double radius : {0.15, 0.3, 0.6}) {
    // On the spheres' crossing circle; where the fold line meets the first sphere; the grid across it.
    for (const Vec3& at : {Vec3(0.40, 0.05, 0.91), Vec3(0.0, 0.8, 0.6), Vec3(-0.8, 0.0, 0.6)}) {
      std::vector<char> only(static_cast<size_t>(m.num_faces()), 0);
      for (int f = 0; f < m.num_faces(); ++f)
        for (int k = 0; k < 3; ++k)
          if ((m.vertices[static_cast<size_t>(m.faces[f][k])] - at).norm() < radius) only[static_cast<size_t>(f)] = 1;
      SelfIntersections want;
      for (const auto& p : all.pairs)
        if (only[static_cast<size_t>(p.first)] || only[static_cast<size_t>(p.second)]) want.pairs.push_back(p);
      for (const auto& p : all.folded_pairs)
        if (only[static_cast<size_t>(p.first)] || only[static_cast<size_t>(p.second)]) want.folded_pairs.push_back(p);
      const std::string where = "radius " + std::to_string(radius) + " at x " + std::to_string(at.x());
      ASSERT_FALSE(want.pairs.empty() && want.folded_pairs.empty()) << where;
      const SelfIntersections got = find_self_intersections_touching(m, only);
      EXPECT_EQ(got.pairs, want.pairs) << where;
      EXPECT_EQ(got.folded_pairs, want.folded_pairs) << where;
      EXPECT_EQ(got.folded_edges, static_cast<int>(want.folded_pairs.size())) << where;
    }
  }
}

TEST(SelfIntersectionsMoved, EqualTheTouchingSearchOnTheLastWholeMeshSearchsGrid) {
  // Patches pushed (the moved faces placed again on the kept grid), the second sphere moved far off the
  // grid and back (its border cells; half the faces: every face bucketed again), a touching search
  // with the same scratch in between (no grid kept: the ordinary search answers).
  TriMesh m = concatenate(icosphere(1.0, 3), icosphere(1.0, 3, Vec3(0.93, 0.11, 0.07)));
  const int na = static_cast<int>(icosphere(1.0, 3).vertices.size());
  SelfIntersectionScratch scratch;
  const size_t crossing = find_self_intersections(m, {}, &scratch).pairs.size();
  ASSERT_GT(crossing, 20U);
  std::vector<Vec3> before = m.vertices;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<size_t> pairs;
  for (int step = 0; step < 24; ++step) {
    if (step == 8 || step == 16) {  // off the grid, +x then -x, and back the step after
      const double dx = step == 8 ? 12.0 : -12.0;
      for (int i = na; i < m.num_vertices(); ++i) m.vertices[static_cast<size_t>(i)].x() += dx;
    } else if (step == 9 || step == 17) {
      const double dx = step == 9 ? -12.0 : 12.0;
      for (int i = na; i < m.num_vertices(); ++i) m.vertices[static_cast<size_t>(i)].x() += dx;
    } else if (step == 12) {
      (void)find_self_intersections_touching(m, std::vector<char>(static_cast<size_t>(m.num_faces()), 1), {}, &scratch);
      before = m.vertices;  // that search used the scratch: the next marks count from here
    } else {
      const Vec3 at = m.vertices[static_cast<size_t>(std::uniform_int_distribution<int>(0, m.num_vertices() - 1)(rng))];
      const Vec3 push(0.15 * u(rng), 0.15 * u(rng), 0.15 * u(rng));
      for (Vec3& p : m.vertices)
        if ((p - at).norm() < 0.3) p += push;
    }
    std::vector<char> moved(static_cast<size_t>(m.num_faces()), 0);
    for (int f = 0; f < m.num_faces(); ++f)
      for (int k = 0; k < 3; ++k) {
        const auto i = static_cast<size_t>(m.faces[f][k]);
        if (m.vertices[i] != before[i]) moved[static_cast<size_t>(f)] = 1;
      }
    before = m.vertices;
    const std::string where = "step " + std::to_string(step);
    const SelfIntersections got = find_self_intersections_moved(m, moved, {}, scratch);
    expect_same(got, find_self_intersections_touching(m, moved), where);
    pairs.push_back(find_self_intersections(m).pairs.size());
  }
  // The spheres apart (the pushes cross a sphere here and there too), then crossing again.
  EXPECT_LT(2 * pairs[8], pairs[7]);
  EXPECT_GT(pairs[9], pairs[8] + 20);
  EXPECT_LT(2 * pairs[16], pairs[15]);
  EXPECT_GT(pairs[17], pairs[16] + 20);
  EXPECT_THROW((void)find_self_intersections_moved(m, std::vector<char>(3, 1), {}, scratch), InputError);
}

TEST(CrossingTracker, EveryAnswerOfARandomWalkEqualsAFullSearch) {
  // Two spheres crossing, then patches of vertices pushed around, a sphere moved away and back, and
  // steps that move nothing; a grid folded over and back gives folded edges. The tracker must follow
  // pairs appearing and vanishing through partial searches.
  const TriMesh spheres = concatenate(icosphere(1.0, 3), icosphere(1.0, 3, Vec3(0.93, 0.11, 0.07)));
  TriMesh m = concatenate(spheres, grid(2.0, 8));
  for (size_t i = spheres.vertices.size(); i < m.vertices.size(); ++i) m.vertices[i] += Vec3(4.0, 0.0, 0.0);
  const std::vector<Vec3> grid_rest(m.vertices.begin() + static_cast<std::ptrdiff_t>(spheres.vertices.size()),
                                    m.vertices.end());  // x in [4, 6]: folds about x = 5
  CrossingTrackerOptions options;
  options.full_search_share = 0.9;  // the partial search even when half the mesh moved
  CrossingTracker tracker(m.faces, m.num_vertices(), options);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const int na = static_cast<int>(icosphere(1.0, 3).vertices.size()), ns = static_cast<int>(spheres.vertices.size());
  std::vector<size_t> pairs;
  for (int step = 0; step < 40; ++step) {
    if (step % 10 == 3) {
      // nothing moves
    } else if (step % 10 == 5) {  // the second sphere away from the first, or back
      const Vec3 d = (step % 20 == 5 ? 1.0 : -1.0) * Vec3(3.0, 0.0, 0.0);
      for (int i = na; i < ns; ++i) m.vertices[static_cast<size_t>(i)] += d;
    } else if (step % 10 == 7) {  // fold the grid's right half flat onto its left half, or unfold it
      const bool fold = step % 20 == 7;
      for (size_t k = 0; k < grid_rest.size(); ++k) {
        Vec3 p = grid_rest[k];
        if (fold && p.x() > 5.0) p.x() = 10.0 - p.x();
        m.vertices[static_cast<size_t>(ns) + k] = p;
      }
    } else {  // a patch of the spheres pushed
      const Vec3 at = m.vertices[static_cast<size_t>(std::uniform_int_distribution<int>(0, ns - 1)(rng))];
      const Vec3 push(0.2 * u(rng), 0.2 * u(rng), 0.2 * u(rng));
      for (int i = 0; i < ns; ++i)
        if ((m.vertices[static_cast<size_t>(i)] - at).norm() < 0.4) m.vertices[static_cast<size_t>(i)] += push;
    }
    const SelfIntersections& got = tracker.update(m.vertices);
    expect_same(got, find_self_intersections(m), "step " + std::to_string(step));
    int grid_folds = 0;  // the pushes fold and cross a sphere here and there too
    for (const auto& [f, g] : got.folded_pairs) grid_folds += f >= spheres.num_faces();
    const bool folded = (step >= 7 && step < 17) || (step >= 27 && step < 37);
    EXPECT_EQ(grid_folds, folded ? 8 : 0) << "step " << step;  // the 8 edges along x = 5
    pairs.push_back(got.pairs.size());
  }
  // Moving the second sphere away removes most pairs, moving it back brings them again.
  EXPECT_LT(2 * pairs[5], pairs[4]);
  EXPECT_GT(pairs[15], pairs[14] + 50);
  EXPECT_EQ(tracker.full_searches(), 1);  // the first answer only
  EXPECT_GT(tracker.partial_searches(), 30);
  EXPECT_EQ(tracker.reused(), 4);
}

TEST(CrossingTracker, ManyMovedFacesAndTruncatedAnswersSearchEverything) {
  TriMesh m = concatenate(icosphere(1.0, 3), icosphere(1.0, 3, Vec3(0.93, 0.11, 0.07)));
  CrossingTracker tracker(m.faces, m.num_vertices());
  tracker.update(m.vertices);
  for (Vec3& p : m.vertices) p *= 1.01;  // every vertex: more than half the faces
  expect_same(tracker.update(m.vertices), find_self_intersections(m), "all moved");
  EXPECT_EQ(tracker.full_searches(), 2);
  CrossingTrackerOptions options;
  options.search.max_pairs = 3;
  CrossingTracker truncating(m.faces, m.num_vertices(), options);
  truncating.update(m.vertices);
  m.vertices[0] += Vec3(0.01, 0, 0);
  expect_same(truncating.update(m.vertices), find_self_intersections(m, options.search), "truncated");
  EXPECT_EQ(truncating.full_searches(), 2);
}

TEST(CrossingTracker, BadInputThrows) {
  const TriMesh m = icosphere(1.0, 1);
  EXPECT_THROW(CrossingTracker(m.faces, 3), InputError);  // faces index vertices beyond 3
  CrossingTracker tracker(m.faces, m.num_vertices());
  EXPECT_THROW(tracker.update(std::vector<Vec3>(3, Vec3::Zero())), InputError);
  EXPECT_TRUE(tracker.update(m.vertices).none());  // still usable after the bad call
}
