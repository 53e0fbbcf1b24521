// The CrownLink thickness solve (the abutment as the crown's weighted erosion): the target field and
// cases with a known answer.
#include <crownlink/core/exceptions.h>
#include <crownlink/design/thickness_solve.h>
#include <crownlink/geometry/closest_point.h>
#include <crownlink/geometry/direction_field.h>
#include <crownlink/geometry/undercut.h>
#include <crownlink/mesh/mesh_topology.h>
#include <crownlink/mesh/self_intersection.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "test_helpers.h"

using namespace crownlink;

namespace {

struct Shells : test::ConcentricShells {
  std::vector<Vec3> rays;  ///< radial: the normals of the concentric spheres
  ThicknessRanges ranges;
};

Shells shells(double crown_r, double abutment_r, double occlusal_above_z = 1e9) {
  Shells s{test::concentric_shells(crown_r, abutment_r, occlusal_above_z), {}, {}};
  for (const Vec3& v : s.abutment.vertices) s.rays.push_back(v.normalized());
  return s;
}

ThicknessSolveInput input(const Shells& s, const std::vector<double>& targets) {
  ThicknessSolveInput in;
  in.topology = &s.topology;
  in.faces = &s.crown.faces;
  in.labels = &s.labels;
  in.ranges = &s.ranges;
  in.fixed = s.fixed;
  in.rays = s.rays;
  in.targets = targets;
  return in;
}

/// Crown-side exact thickness at every judged vertex (a target, outside the margin band): (min, max,
/// largest |t - target|).
struct Measured {
  double min = 1e9, max = -1e9, worst_error = 0;
};
Measured measure(const Shells& s, const std::vector<Vec3>& abutment, const std::vector<double>& targets) {
  const SurfaceDistance surface(TriMesh{abutment, s.crown.faces});
  Measured m;
  for (size_t i = 0; i < abutment.size(); ++i) {
    if (!std::isfinite(targets[i]) || s.labels.in_margin_band[i]) continue;  // the band is judged apart
    const double t = surface.closest(s.crown.vertices[i]).signed_distance();
    m.min = std::min(m.min, t);
    m.max = std::max(m.max, t);
    m.worst_error = std::max(m.worst_error, std::abs(t - targets[i]));
  }
  return m;
}

/// The shells' top drawn out into a cusp narrower than its 1.55 mm balls (the rays from its flanks cross
/// before they reach ∂E), with rays along the crown's smoothed normals.
void cusp(Shells& s) {
  for (std::vector<Vec3>* mesh : {&s.crown.vertices, &s.abutment.vertices})
    for (Vec3& v : *mesh)
      if (v.z() > 1.0) {
        const double k = std::max(0.25, 1.0 - 0.8 * (v.z() - 1.0) / 4.0);
        v = Vec3(k * v.x() + 0.3 * (v.z() - 1.0), k * v.y(), v.z() + 0.6 * (v.z() - 1.0));
      }
  s.rays = smoothed_normal_field(s.crown, s.topology);
}

int turned_faces(const Shells& s) {
  return count_turned_faces(s.crown.vertices, s.abutment.vertices, s.crown.faces);
}

/// The shells' rays tilted 30 degrees about the vertical: they reach ∂E out of order, turning faces over.
void tilt_rays(Shells& s) {
  for (size_t i = 0; i < s.rays.size(); ++i) {
    const Vec3 n = s.crown.vertices[i].normalized();
    Vec3 t = Vec3::UnitZ().cross(n);
    if (t.norm() < 0.1) t = Vec3::UnitX();
    s.rays[i] = (n + std::tan(M_PI / 6) * t.normalized()).normalized();
  }
}

}  // namespace

TEST(ThicknessTargets, TheMinimumPlusTheClearanceRampingToTheBoundaryClearance) {
  const Shells s = shells(5.0, 3.0, 3.5);
  const std::vector<double> t = thickness_targets(s.crown, s.topology, s.labels, s.ranges);
  ThicknessSolveOptions o;
  int far_occlusal = 0, far_axial = 0;
  for (size_t i = 0; i < t.size(); ++i) {
    // The margin line has none (it is held fixed); the band's vertices have their region's (they
    // place the abutment there; the band is judged apart).
    if (s.topology.is_boundary_vertex(static_cast<int>(i))) {
      EXPECT_TRUE(std::isnan(t[i]));
      continue;
    }
    const double z = s.crown.vertices[i].z();
    const ThicknessRange& r = s.ranges.of(s.labels.region[i]);
    EXPECT_GE(t[i], r.lo + o.boundary_clearance - 1e-12);  // never at or under the minimum
    EXPECT_LE(t[i], r.lo + o.clearance + 1e-12);
    // Far from the boundary (its arc distance on the sphere exceeds the ramp): minimum + clearance.
    const double arc = 5.0 * std::abs(std::asin(std::clamp(z / 5.0, -1.0, 1.0)) - std::asin(3.5 / 5.0));
    if (arc > o.boundary_ramp * 1.2) {
      EXPECT_NEAR(t[i], r.lo + o.clearance, 1e-12);
      (s.labels.region[i] == Region::Occlusal ? far_occlusal : far_axial)++;
    }
  }
  EXPECT_GT(far_occlusal, 100);
  EXPECT_GT(far_axial, 100);
  // Next to the boundary: minimum + boundary_clearance, growing by at most the ramp's slope times the
  // distance to the other region.
  for (size_t i = 0; i < t.size(); ++i) {
    if (s.labels.in_margin_band[i]) continue;
    const ThicknessRange& r = s.ranges.of(s.labels.region[i]);
    for (int j : s.topology.neighbors(static_cast<int>(i))) {
      if (s.labels.region[j] == s.labels.region[i]) continue;
      const double d = (s.crown.vertices[i] - s.crown.vertices[j]).norm();
      EXPECT_LE(t[i] - (r.lo + o.boundary_clearance),
                (o.clearance - o.boundary_clearance) * d / o.boundary_ramp + 1e-12);
    }
  }
}

TEST(ThicknessTargets, WithoutMarginBandTargetsTheBandHasNone) {
  const Shells s = shells(5.0, 3.0, 3.5);
  ThicknessSolveOptions o;
  o.margin_band_targets = false;
  const std::vector<double> t = thickness_targets(s.crown, s.topology, s.labels, s.ranges, o);
  int band = 0;
  for (size_t i = 0; i < t.size(); ++i) {
    EXPECT_EQ(std::isnan(t[i]), s.labels.in_margin_band[i] != 0);
    band += s.labels.in_margin_band[i];
  }
  EXPECT_GT(band, 50);
}

TEST(ThicknessTargets, TheMarginLineLiesAtTheAxialTarget) {
  ThicknessRanges r;
  EXPECT_DOUBLE_EQ(margin_line_depth(r), r.axial.lo + ThicknessSolveOptions{}.clearance);
  r.axial = {1.0, 1.08};
  EXPECT_DOUBLE_EQ(margin_line_depth(r), 1.0 + 0.25 * 0.08);  // capped as the targets
}

TEST(ThicknessTargets, TheClearanceStaysInTheLowerQuarterOfANarrowRange) {
  Shells s = shells(5.0, 3.0);
  s.ranges.axial = {1.0, 1.08};
  const std::vector<double> t = thickness_targets(s.crown, s.topology, s.labels, s.ranges);
  for (size_t i = 0; i < t.size(); ++i) {
    if (!std::isfinite(t[i])) continue;
    EXPECT_LE(t[i], 1.0 + 0.25 * 0.08 + 1e-12);
  }
}

TEST(ThicknessSolve, ConcentricShellsReachTheTargetEverywhere) {
  Shells s = shells(5.0, 3.0);  // 2 mm thick: too thick for the axial range [1.0, 1.5]
  const std::vector<double> targets = thickness_targets(s.crown, s.topology, s.labels, s.ranges);
  const ThicknessSolveResult r = solve_thickness(s.crown.vertices, s.abutment.vertices, input(s, targets), 20);
  EXPECT_TRUE(r.all_in_range);
  EXPECT_EQ(r.unplaced, 0);
  // The erosion of a sphere is the concentric sphere: every vertex at its ball radius, up to the chords
  // of the abutment's triangles (about 0.01 mm on this mesh).
  const Measured m = measure(s, s.abutment.vertices, targets);
  EXPECT_GE(m.min, 1.0);
  EXPECT_LE(m.max, 1.5);
  EXPECT_LT(m.worst_error, 0.02);
  EXPECT_LT(r.rms_error, 0.01);
}

TEST(ThicknessSolve, ARayTiltedFromTheNormalLandsOnTheBoundaryOfTheBallsNotWithinTheTolerance) {
  // Rays 30 degrees off the shells' normals: each leaves its own ball inside its neighbours' and goes
  // on, leaving one ball after another, to where it leaves the union: on ∂E to about 2e-6 mm (`past`).
  // Sphere tracing with bisection (before) stopped anywhere in its last bracket of 0.002 mm (tol): none
  // of these vertices was within 1e-5 mm.
  Shells s = shells(5.0, 3.0);
  tilt_rays(s);
  const std::vector<double> targets = thickness_targets(s.crown, s.topology, s.labels, s.ranges);
  ThicknessSolveOptions placement_only;  // the rays' points as they are: nothing relaxed or repaired
  placement_only.relax_passes = 0;
  placement_only.untangle_passes = 0;
  placement_only.crossing_repair_rounds = 0;
  const ThicknessSolveResult r =
      solve_thickness(s.crown.vertices, s.abutment.vertices, input(s, targets), 0, placement_only);
  EXPECT_EQ(r.unplaced, 0);
  // φ by brute force over every ball.
  auto phi = [&](const Vec3& x) {
    double f = std::numeric_limits<double>::infinity();
    for (size_t j = 0; j < targets.size(); ++j)
      if (std::isfinite(targets[j])) f = std::min(f, (x - s.crown.vertices[j]).norm() - targets[j]);
    return f;
  };
  int on_boundary = 0, placed = 0;
  double worst = 0.0;
  for (size_t i = 0; i < s.abutment.vertices.size(); ++i) {
    if (s.fixed[i] || s.abutment.vertices[i] == s.crown.vertices[i]) continue;  // at the crown: outside the balls
    ++placed;
    const double f = phi(s.abutment.vertices[i]);
    worst = std::max(worst, std::abs(f));
    on_boundary += std::abs(f) < 1e-5 ? 1 : 0;
  }
  ASSERT_GT(placed, 1000);
  EXPECT_LT(worst, 1e-5) << on_boundary << " of " << placed << " within 1e-5 mm of ∂E (tolerance "
                         << placement_only.tolerance << " mm)";
}

TEST(ThicknessSolve, TooThinShellsRetreat) {
  Shells s = shells(5.0, 4.6, 3.5);  // 0.4 mm: far too thin everywhere, occlusal cap above z = 3.5
  const std::vector<double> targets = thickness_targets(s.crown, s.topology, s.labels, s.ranges);
  const ThicknessSolveResult r = solve_thickness(s.crown.vertices, s.abutment.vertices, input(s, targets), 30);
  EXPECT_TRUE(r.all_in_range) << r.below << " below, " << r.above << " above";
  EXPECT_EQ(r.below, 0);
  const Measured m = measure(s, s.abutment.vertices, targets);
  EXPECT_GE(m.min, 1.0);
  EXPECT_LE(m.max, 2.0);
}

TEST(ThicknessSolve, TheMarginLoopStays) {
  Shells s = shells(5.0, 3.0);
  const std::vector<Vec3> before = s.abutment.vertices;
  const std::vector<double> targets = thickness_targets(s.crown, s.topology, s.labels, s.ranges);
  solve_thickness(s.crown.vertices, s.abutment.vertices, input(s, targets), 10);
  for (int v : s.topology.boundary_loops().front()) EXPECT_EQ(s.abutment.vertices[v], before[v]);
}

TEST(ThicknessSolve, WrongSizesAreAnInputError) {
  Shells s = shells(5.0, 3.0);
  std::vector<double> targets(3, 1.0);
  EXPECT_THROW(solve_thickness(s.crown.vertices, s.abutment.vertices, input(s, targets), 5), InputError);
}

TEST(ThicknessSolve, WarmFacesOfTheWrongSizeOrASurfaceOfAnotherMeshAreAnInputError) {
  Shells s = shells(5.0, 3.0);
  const std::vector<double> targets = thickness_targets(s.crown, s.topology, s.labels, s.ranges);
  ThicknessSolveInput in = input(s, targets);
  const std::vector<int> three(3, 0);
  in.warm_faces = three;
  EXPECT_THROW(ThicknessSolve(s.crown.vertices, s.abutment.vertices, in, 5), InputError);
  in.warm_faces = {};
  SurfaceDistance sphere(test::icosphere(3.0, 2));
  in.abutment_surface = &sphere;
  EXPECT_THROW(ThicknessSolve(s.crown.vertices, s.abutment.vertices, in, 5), InputError);
  in.abutment_surface = nullptr;
  in.crown_surface = &sphere;
  EXPECT_THROW(ThicknessSolve(s.crown.vertices, s.abutment.vertices, in, 5), InputError);
}

TEST(ThicknessSolve, AnEllipsoidalCrownAlongItsSmoothedNormalsHasNoThinVertex) {
  Shells s = shells(5.0, 3.0, 3.0);
  for (Vec3& v : s.crown.vertices) v = Vec3(1.3 * v.x(), v.y(), 0.9 * v.z());
  for (Vec3& v : s.abutment.vertices) v = Vec3(1.3 * v.x(), v.y(), 0.9 * v.z());
  s.rays = smoothed_normal_field(s.crown, s.topology);
  const std::vector<double> targets = thickness_targets(s.crown, s.topology, s.labels, s.ranges);
  const ThicknessSolveResult r = solve_thickness(s.crown.vertices, s.abutment.vertices, input(s, targets), 30);
  // No vertex too thin; a few next to the occlusal/axial boundary may stay a little too thick (the
  // occlusal balls reach over the axial vertices next to them).
  EXPECT_EQ(r.below, 0);
  int judged = 0;
  for (double t : targets) judged += std::isfinite(t) ? 1 : 0;
  EXPECT_LE(r.above, judged / 100) << r.above << " of " << judged << " too thick";
  const Measured m = measure(s, s.abutment.vertices, targets);
  EXPECT_GE(m.min, 1.0);
  EXPECT_LE(m.max, 2.0);
}

TEST(ThicknessSolve, AWallThinnerThanTwoBallsLeavesNoVertexTooThinAndTheAbutmentInside) {
  // Squashed to 5 mm across: above z = 4.5 the wall is thinner than two 1.05 mm balls, so no abutment
  // fits between its sides there (an incisal edge) and the abutment must end below it.
  Shells s = shells(5.0, 3.0, 3.5);
  for (Vec3& v : s.crown.vertices) v = Vec3(0.5 * v.x(), v.y(), v.z());
  for (Vec3& v : s.abutment.vertices) v = Vec3(0.5 * v.x(), v.y(), v.z());
  s.rays = smoothed_normal_field(s.crown, s.topology);
  const std::vector<double> targets = thickness_targets(s.crown, s.topology, s.labels, s.ranges);
  const ThicknessSolveResult r = solve_thickness(s.crown.vertices, s.abutment.vertices, input(s, targets), 30);
  EXPECT_EQ(r.below, 0);
  const Measured m = measure(s, s.abutment.vertices, targets);
  EXPECT_GE(m.min, 1.0);
  const SurfaceDistance crown(s.crown);
  for (size_t i = 0; i < s.abutment.vertices.size(); ++i) {
    if (s.fixed[i] || s.labels.in_margin_band[i]) continue;
    EXPECT_LT(crown.closest(s.abutment.vertices[i]).signed_distance(), 0.0) << "vertex " << i;
  }
}

TEST(ThicknessSolve, RaysThatCrossUnderACuspDoNotFoldTheAbutment) {
  // The crown's top drawn out into a cusp narrower than its 1.55 mm balls: the rays from its flanks
  // cross before they reach ∂E. Without the repair the abutment passes through itself there; with it
  // (the default) it does not, and no vertex is too thin.
  auto crossings = [](const Shells& s) {
    return find_self_intersections(TriMesh{s.abutment.vertices, s.crown.faces}).pairs.size();
  };
  Shells off = shells(5.0, 3.0, 3.0);
  cusp(off);
  const std::vector<double> targets = thickness_targets(off.crown, off.topology, off.labels, off.ranges);
  ThicknessSolveOptions no_repair;
  no_repair.crossing_repair_rounds = 0;
  (void)solve_thickness(off.crown.vertices, off.abutment.vertices, input(off, targets), 30, no_repair);
  EXPECT_GT(crossings(off), 0U) << "the case no longer makes rays cross: it tests nothing";

  Shells on = shells(5.0, 3.0, 3.0);
  cusp(on);
  const ThicknessSolveResult r = solve_thickness(on.crown.vertices, on.abutment.vertices, input(on, targets), 30);
  EXPECT_EQ(crossings(on), 0U);
  EXPECT_EQ(r.crossing_faces, 0);
  EXPECT_EQ(r.below, 0);
  EXPECT_GE(measure(on, on.abutment.vertices, targets).min, 1.0);
}

namespace {

/// The cusp of cusp() with balls of exactly the minimum (no clearance): the abutment's chords leave
/// vertices too thin, and their balls grow over about ten correction rounds.
struct UnclearedCusp {
  Shells s = shells(5.0, 3.0, 3.0);
  ThicknessSolveOptions options;
  std::vector<double> targets;
  UnclearedCusp() {
    cusp(s);
    options.clearance = options.boundary_clearance = 0.0;
    targets = thickness_targets(s.crown, s.topology, s.labels, s.ranges, options);
  }
};

void expect_same_result(const ThicknessSolveResult& a, const ThicknessSolveResult& b, const std::string& where) {
  EXPECT_EQ(a.iterations, b.iterations) << where;
  EXPECT_EQ(a.all_in_range, b.all_in_range) << where;
  EXPECT_EQ(a.below, b.below) << where;
  EXPECT_EQ(a.above, b.above) << where;
  EXPECT_EQ(a.rms_error, b.rms_error) << where;
  EXPECT_EQ(a.projected, b.projected) << where;
  EXPECT_EQ(a.unplaced, b.unplaced) << where;
  EXPECT_EQ(a.refilled, b.refilled) << where;
  EXPECT_EQ(a.crossing_faces, b.crossing_faces) << where;
}

}  // namespace

TEST(ThicknessSolve, PausingBetweenRoundsChangesNothing) {
  // A solve run one round at a time ends bit for bit where the uninterrupted solve ends, and each pause
  // shows what a solve capped at that many rounds returns (UnclearedCusp: about ten rounds).
  UnclearedCusp c;
  Shells& s = c.s;
  const ThicknessSolveOptions& options = c.options;
  const ThicknessSolveInput in = input(s, c.targets);
  const std::vector<Vec3> start = s.abutment.vertices;
  std::vector<Vec3> whole = start;
  const ThicknessSolveResult whole_result = solve_thickness(s.crown.vertices, whole, in, 30, options);
  ASSERT_GE(whole_result.iterations, 3) << "too few rounds to pause between";

  std::vector<Vec3> paused = start;
  ThicknessSolve solve(s.crown.vertices, paused, in, 30, options);
  int runs = 0;
  while (!solve.run(1)) {
    ++runs;
    std::vector<Vec3> capped = start;
    const ThicknessSolveResult capped_result = solve_thickness(s.crown.vertices, capped, in, runs, options);
    EXPECT_EQ(paused, capped) << "after " << runs << " rounds";
    expect_same_result(solve.result(), capped_result, "after " + std::to_string(runs) + " rounds");
    EXPECT_FALSE(solve.run(0));  // starts no round
    ASSERT_LT(runs, 40);
  }
  EXPECT_GE(runs, 2);
  EXPECT_TRUE(solve.finished());
  EXPECT_TRUE(solve.run(5));  // nothing more to do
  EXPECT_EQ(paused, whole);
  expect_same_result(solve.result(), whole_result, "at the end");
}

TEST(ThicknessSolve, ItsTimeIsTimedByStageAndKeptAcrossPauses) {
  // UnclearedCusp: every stage does work, the repair (rays cross under the cusp) and the rounds (chords
  // leave vertices thin) too. solve_ms is the sum of the stages, and a solve run one round at a time
  // keeps the time of the rounds before each pause.
  UnclearedCusp c;
  Shells& s = c.s;
  const ThicknessSolveOptions& options = c.options;
  const ThicknessSolveInput in = input(s, c.targets);
  std::vector<Vec3> whole = s.abutment.vertices;
  const ThicknessSolveResult w = solve_thickness(s.crown.vertices, whole, in, 30, options);
  ASSERT_GE(w.iterations, 3);
  EXPECT_GT(w.stages.setup_ms, 0.0);
  EXPECT_GT(w.stages.placement_ms, 0.0);
  EXPECT_GT(w.stages.crossing_repair_ms, 0.0);
  EXPECT_GT(w.stages.relaxation_ms, 0.0);
  EXPECT_GT(w.stages.corrections_ms, 0.0);
  EXPECT_GT(w.thickness_ms, 0.0);
  EXPECT_DOUBLE_EQ(w.solve_ms, w.stages.sum());

  std::vector<Vec3> paused = s.abutment.vertices;
  ThicknessSolve solve(s.crown.vertices, paused, in, 30, options);
  ThicknessSolveResult before;
  int runs = 0;
  for (bool done = false; !done && runs < 40; ++runs) {
    done = solve.run(1);
    const ThicknessSolveResult& now = solve.result();
    const std::string where = "after run " + std::to_string(runs + 1);
    EXPECT_DOUBLE_EQ(now.solve_ms, now.stages.sum()) << where;
    EXPECT_GT(now.stages.placement_ms, 0.0) << where;
    if (runs > 0) {  // each later run starts a round, which ends with a measurement unless it stops the solve
      EXPECT_GT(now.stages.corrections_ms, before.stages.corrections_ms) << where;
      EXPECT_GE(now.stages.crossing_repair_ms, before.stages.crossing_repair_ms) << where;
      if (!done) {
        EXPECT_GT(now.thickness_ms, before.thickness_ms) << where;
      }
    }
    before = now;
  }
  EXPECT_GE(runs, 3);
}

TEST(ThicknessSolve, TheResultsCrossingsAreThoseOfTheAbutmentItLeaves) {
  // result().crossings stands in for a search of the whole abutment (the session's crossing warning):
  // after every paused round and at the end it is exactly find_self_intersections() of the positions
  // the solve left. Without the repair the cusp's abutment crosses itself, so the lists are not empty.
  for (const int repair_rounds : {0, 8}) {
    Shells s = shells(5.0, 3.0, 3.0);
    cusp(s);
    ThicknessSolveOptions options;
    options.clearance = options.boundary_clearance = 0.0;  // about ten rounds (above)
    options.crossing_repair_rounds = repair_rounds;
    const std::vector<double> targets = thickness_targets(s.crown, s.topology, s.labels, s.ranges, options);
    ThicknessSolve solve(s.crown.vertices, s.abutment.vertices, input(s, targets), 30, options);
    int runs = 0, crossing_states = 0;
    bool finished = false;
    while (!finished) {
      finished = solve.run(1);
      const SelfIntersections want = find_self_intersections(TriMesh{s.abutment.vertices, s.crown.faces});
      const SelfIntersections& got = solve.result().crossings;
      const std::string where = "repair rounds " + std::to_string(repair_rounds) + ", run " + std::to_string(runs);
      EXPECT_EQ(got.pairs, want.pairs) << where;
      EXPECT_EQ(got.folded_pairs, want.folded_pairs) << where;
      EXPECT_EQ(got.folded_edges, want.folded_edges) << where;
      EXPECT_EQ(got.faces, want.faces) << where;
      EXPECT_EQ(static_cast<int>(got.faces.size()), solve.result().crossing_faces) << where;
      crossing_states += want.pairs.empty() ? 0 : 1;
      ASSERT_LT(++runs, 40);
    }
    EXPECT_GE(runs, 2) << "repair rounds " << repair_rounds;
    if (repair_rounds == 0) {
      EXPECT_GT(crossing_states, 0) << "the abutment never crossed itself: nothing compared";
    }
  }
}

TEST(ThicknessSolve, ABadPausedSolveThrowsWhenMade) {
  Shells s = shells(5.0, 3.0);
  std::vector<double> targets(3, 1.0);
  EXPECT_THROW(ThicknessSolve(s.crown.vertices, s.abutment.vertices, input(s, targets), 5), InputError);
}

TEST(ThicknessSolve, AnErrorInsideARunIsThrownAndTheSolveCannotGoOn) {
  Shells s = shells(5.0, 3.0);
  const std::vector<double> targets = thickness_targets(s.crown, s.topology, s.labels, s.ranges);
  std::vector<Vec3> crown = s.crown.vertices;
  crown[5].x() = std::nan("");  // found by the run (the crown's surface), not by the constructor
  ThicknessSolve solve(crown, s.abutment.vertices, input(s, targets), 5);
  EXPECT_THROW(solve.run(1), InputError);
  EXPECT_THROW(solve.run(1), SolveError);
  EXPECT_FALSE(solve.finished());
}

TEST(ThicknessSolve, CountTurnedFacesCountsFacesWhoseNormalsDisagree) {
  // Two triangles over a square: the abutment a copy 1 mm lower, then one corner moved across the other
  // triangle's diagonal (that face turns over), then a face collapsed to a line (counted: no side).
  const std::vector<Vec3> crown = {{0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
  const std::vector<Triangle> faces = {{0, 1, 2}, {0, 2, 3}};
  std::vector<Vec3> abutment = crown;
  for (Vec3& v : abutment) v.z() -= 1.0;
  EXPECT_EQ(count_turned_faces(crown, abutment, faces), 0);
  abutment[3] = Vec3(1.5, -0.5, 0.0);  // face (0, 2, 3) now winds the other way
  EXPECT_EQ(count_turned_faces(crown, abutment, faces), 1);
  abutment[1] = Vec3(0.5, 0.5, 0.0);  // face (0, 1, 2): three collinear corners
  EXPECT_EQ(count_turned_faces(crown, abutment, faces), 2);
  EXPECT_THROW((void)count_turned_faces(crown, std::vector<Vec3>(3), faces), InputError);
  EXPECT_THROW((void)count_turned_faces(crown, abutment, std::vector<Triangle>{{0, 1, 4}}), InputError);
}

TEST(ThicknessSolve, UntanglingKeepsItsBestPass) {
  // Turned faces after placing (and relaxing) the abutment, with no correction round and no repair:
  // without untangling, untangled pass after pass as each comes (untangle_patience 0), and by default
  // (it stops after three passes without a new fewest and returns to its best pass).
  auto turned_after = [](void (*shape)(Shells&), int relax_passes, int untangle_passes, int patience) {
    Shells s = shells(5.0, 3.0, 3.0);
    shape(s);
    ThicknessSolveOptions o;
    o.crossing_repair_rounds = 0;
    o.relax_passes = relax_passes;
    o.untangle_passes = untangle_passes;
    o.untangle_patience = patience;
    const std::vector<double> targets = thickness_targets(s.crown, s.topology, s.labels, s.ranges, o);
    (void)solve_thickness(s.crown.vertices, s.abutment.vertices, input(s, targets), 0, o);
    return turned_faces(s);
  };
  const int patience = ThicknessSolveOptions{}.untangle_patience;
  ASSERT_GT(patience, 0);
  // Under the cusp the rays cross, and the passes turn more faces over than back (904 -> 1,337 when
  // measured): the default leaves no more than it found.
  const int found = turned_after(cusp, 4, 0, patience);
  const int plain = turned_after(cusp, 4, 30, 0);
  const int kept = turned_after(cusp, 4, 30, patience);
  ASSERT_GT(found, 0) << "the cusp turns no face over: the case tests nothing";
  EXPECT_GT(plain, found) << "the passes no longer turn faces over under the cusp: the case tests nothing";
  EXPECT_LE(kept, found);
  // Tilted rays (44 turned faces when measured): untangling turns them back.
  const int tilted_found = turned_after(tilt_rays, 0, 0, patience);
  ASSERT_GT(tilted_found, 0) << "the tilted rays turn no face over: the case tests nothing";
  EXPECT_LT(turned_after(tilt_rays, 0, 30, patience), tilted_found / 4);
}

namespace {
/// The shells' wall flared out from the margin (0.75 of the sphere's radius there, all of it from 2 mm
/// up): the crown bulges 0.8 mm over its margin, as a molar's height of contour does.
void flare(Shells& s) {
  for (std::vector<Vec3>* mesh : {&s.crown.vertices, &s.abutment.vertices})
    for (Vec3& v : *mesh) {
      const double k = 0.75 + 0.25 * std::min(1.0, v.z() / 2.0);
      v = Vec3(k * v.x(), k * v.y(), v.z());
    }
  s.rays = smoothed_normal_field(s.crown, s.topology);
}
}  // namespace

TEST(ThicknessSolve, APathOfInsertionLeavesNoUndercutAndNoVertexTooThin) {
  for (const double taper : {0.0, 3.0}) {
    Shells s = shells(5.0, 3.0);
    flare(s);
    const std::vector<double> targets = thickness_targets(s.crown, s.topology, s.labels, s.ranges);
    Shells free = s;
    solve_thickness(free.crown.vertices, free.abutment.vertices, input(free, targets), 20);
    const Undercuts before = find_undercuts(free.abutment, Vec3::UnitZ());
    ASSERT_GT(before.max_depth, 0.5) << "the abutment follows the flare: the case tests nothing";
    ThicknessSolveOptions seat;
    seat.seat_axis = Vec3::UnitZ();
    seat.seat_taper_deg = taper;
    const ThicknessSolveResult r = solve_thickness(s.crown.vertices, s.abutment.vertices, input(s, targets), 20, seat);
    const Undercuts after = find_undercuts(s.abutment, Vec3::UnitZ());
    EXPECT_LT(after.max_depth, 0.05) << taper << " deg: the abutment still overhangs";
    EXPECT_EQ(r.below, 0) << taper << " deg";
    EXPECT_GE(measure(s, s.abutment.vertices, targets).min, 1.0) << taper << " deg";
    EXPECT_TRUE(find_self_intersections(s.abutment).none()) << taper << " deg";
    // Seated, the crown is thicker over the flare: as thick as the flare is deep, and then some.
    EXPECT_GT(measure(s, s.abutment.vertices, targets).max, measure(free, free.abutment.vertices, targets).max + 0.5);
    if (taper > 0) {
      // Walls converging by the taper: no face of the wall above the band leans less than it, within the
      // balls' scallops (a quarter of a radius apart).
      int steep = 0, walls = 0;
      for (const Triangle& f : s.abutment.faces) {
        const Vec3 n = (s.abutment.vertices[f[1]] - s.abutment.vertices[f[0]])
                           .cross(s.abutment.vertices[f[2]] - s.abutment.vertices[f[0]])
                           .normalized();
        if (s.abutment.vertices[f[0]].z() < 1.5 || std::abs(n.z()) > 0.5) continue;
        ++walls;
        steep += n.z() < std::sin(1.0 * M_PI / 180.0) ? 1 : 0;
      }
      ASSERT_GT(walls, 0);
      EXPECT_LT(steep, walls / 20) << steep << " of " << walls << " wall faces lean less than 1 deg";
    }
  }
}

TEST(ThicknessSolve, WithAPathOfInsertionTheRowsAboveTheMarginLineDoNotLeanOutPastIt) {
  // The margin line is fixed and has no ball of its own: its shadow keeps the band's rows over it.
  Shells s = shells(5.0, 3.0);
  flare(s);
  const std::vector<double> targets = thickness_targets(s.crown, s.topology, s.labels, s.ranges);
  ThicknessSolveOptions seat;
  seat.seat_axis = Vec3::UnitZ();
  solve_thickness(s.crown.vertices, s.abutment.vertices, input(s, targets), 20, seat);
  double margin_radius = 1e9;
  for (int v : s.topology.boundary_loops().front())
    margin_radius = std::min(margin_radius, s.abutment.vertices[v].head<2>().norm());
  double widest = 0;
  for (size_t i = 0; i < s.abutment.vertices.size(); ++i)
    if (!s.fixed[i]) widest = std::max(widest, s.abutment.vertices[i].head<2>().norm());
  EXPECT_LE(widest, margin_radius + 0.05);
}
