// The thickness loop on concentric hemispheres: a known answer for every variant.
#include <crownlink/core/exceptions.h>
#include <crownlink/deform/dmffd.h>
#include <crownlink/design/thickness_loop.h>
#include <crownlink/geometry/closest_point.h>
#include <crownlink/geometry/vertex_normals.h>
#include <crownlink/mesh/mesh_topology.h>

#include <gtest/gtest.h>

#include <cmath>

#include "test_helpers.h"

using namespace crownlink;

namespace {

struct Shells : test::ConcentricShells {
  std::vector<Vec3> reference, normals;
  DesignParams params;
};

Shells shells(double crown_r, double abutment_r) {
  Shells s{test::concentric_shells(crown_r, abutment_r), {}, {}, {}};
  s.reference = s.abutment.vertices;
  s.normals = vertex_normals(s.abutment);
  return s;
}

LoopContext context(const Shells& s) {
  LoopContext c;
  c.topology = &s.topology;
  c.faces = &s.crown.faces;
  c.labels = &s.labels;
  c.params = &s.params;
  c.fixed = s.fixed;
  c.reference = s.reference;
  c.reference_normals = s.normals;
  return c;
}

/// Min and max crown-side thickness over the vertices above height `z_min` (outside the margin band).
double min_max_thickness(const Shells& s, const std::vector<Vec3>& abutment, double& max, double z_min = 0.0) {
  const ThicknessField f = measure_crown_thickness(s.crown.vertices, abutment, context(s));
  double min = 1e9;
  max = 0;
  for (size_t i = 0; i < f.value.size(); ++i) {
    if (s.labels.in_margin_band[i] || s.crown.vertices[i].z() < z_min) continue;
    min = std::min(min, f.inside[i] ? -f.value[i] : f.value[i]);
    max = std::max(max, f.value[i]);
  }
  return min;
}

}  // namespace

TEST(ThicknessLoop, TheDemandIsTheMiddleOfTheRange) {
  // DESIGN.md's D_demand: what Eq. 4.7's move aims at in each region (default ranges).
  EXPECT_DOUBLE_EQ(demand_thickness(ThicknessRange{1.0, 1.5}), 1.25);
  EXPECT_DOUBLE_EQ(demand_thickness(ThicknessRange{1.5, 2.0}), 1.75);
}

TEST(ThicknessLoop, InRangeShellsNeedNoIteration) {
  Shells s = shells(5.0, 3.75);
  Dmffd local(BernsteinLattice(LocalFrame{}, LocalBox{Vec3(-4, -4, 0), Vec3(4, 4, 4)}, {{5, 5, 5}, 0.5}),
              s.abutment.vertices);
  const LoopResult r = run_thickness_loop(s.crown.vertices, s.abutment.vertices, local, context(s), 10);
  EXPECT_TRUE(r.converged);
  EXPECT_EQ(r.iterations, 0);
}

TEST(ThicknessLoop, CrownLinkVariantRestoresAThinShell) {
  for (double inner : {4.6, 3.0}) {  // too thin (0.4 mm) and too thick (2.0 mm)
    Shells s = shells(5.0, inner);
    Dmffd local(BernsteinLattice(LocalFrame{}, LocalBox{Vec3(-5, -5, 0), Vec3(5, 5, 5)}, {{5, 5, 5}, 0.5}),
                s.abutment.vertices);
    const LoopResult r = run_thickness_loop(s.crown.vertices, s.abutment.vertices, local, context(s), 40);
    double max = 0;
    const double min = min_max_thickness(s, s.abutment.vertices, max);
    EXPECT_TRUE(r.converged) << "inner " << inner << ": " << r.iterations << " iterations, min " << min << " max "
                             << max;
    EXPECT_GE(min, 1.0) << inner;
    EXPECT_LE(max, 1.5) << inner;
  }
}

TEST(ThicknessLoop, PaperVariantMovesTowardTheRange) {
  Shells s = shells(5.0, 4.6);
  s.params.loop = LoopVariant::Paper;
  Dmffd local(BernsteinLattice(LocalFrame{}, LocalBox{Vec3(-5, -5, 0), Vec3(5, 5, 5)}, {{5, 5, 5}, 0.5}),
              s.abutment.vertices);
  // The paper's loop fits all handles through one 5x5x5 lattice: away from the fixed margin ring (which
  // the coarse lattice cannot follow) it reaches the range.
  double max0 = 0;
  const double min0 = min_max_thickness(s, s.abutment.vertices, max0, 2.5);
  run_thickness_loop(s.crown.vertices, s.abutment.vertices, local, context(s), 10);
  double max = 0;
  const double min = min_max_thickness(s, s.abutment.vertices, max, 2.5);
  EXPECT_LT(min0, 0.5);
  EXPECT_GE(min, 1.0);
  EXPECT_LE(max, 1.5);
}

TEST(ThicknessLoop, BothVariantsPausedBetweenIterationsEndWhereTheyEndUninterrupted) {
  for (LoopVariant variant : {LoopVariant::Paper, LoopVariant::CrownLink}) {
    const std::string name = variant == LoopVariant::Paper ? "paper" : "crownlink";
    Shells whole = shells(5.0, 4.6), paused = shells(5.0, 4.6);  // too thin: several iterations
    whole.params.loop = paused.params.loop = variant;
    const BernsteinLattice lattice(LocalFrame{}, LocalBox{Vec3(-5, -5, 0), Vec3(5, 5, 5)}, {{5, 5, 5}, 0.5});
    Dmffd local_whole(lattice, whole.abutment.vertices), local_paused(lattice, paused.abutment.vertices);
    // Balls of exactly the minimum: the chords of the abutment's triangles leave vertices too thin for a
    // few correction rounds.
    LoopContext cw = context(whole), cp = context(paused);
    cw.solve_options.clearance = cw.solve_options.boundary_clearance = 0.0;
    cp.solve_options = cw.solve_options;
    const LoopResult r = run_thickness_loop(whole.crown.vertices, whole.abutment.vertices, local_whole, cw, 6);
    ThicknessLoop loop(paused.crown.vertices, paused.abutment.vertices, local_paused, cp, 6);
    int runs = 0;
    while (!loop.run(1)) ASSERT_LT(++runs, 10) << name;
    EXPECT_GE(runs, 1) << name << ": the loop never paused";
    EXPECT_EQ(loop.result().iterations, r.iterations) << name;
    EXPECT_EQ(loop.result().converged, r.converged) << name;
    EXPECT_EQ(paused.abutment.vertices, whole.abutment.vertices) << name;
  }
}

TEST(ThicknessLoop, ASharedMeterChangesNoAnswer) {
  // The session's meter: the solve refits the meter's abutment surface instead of building one and
  // starts from its last closest faces, measure_crown_thickness() measures with it, and the meter is
  // refitted to other shapes between the paused loop's runs. Everything ends bit for bit as without it.
  Shells plain = shells(5.0, 4.6), shared = shells(5.0, 4.6);
  const BernsteinLattice lattice(LocalFrame{}, LocalBox{Vec3(-5, -5, 0), Vec3(5, 5, 5)}, {{5, 5, 5}, 0.5});
  Dmffd local_plain(lattice, plain.abutment.vertices), local_shared(lattice, shared.abutment.vertices);
  LoopContext cp = context(plain), cs = context(shared);
  cp.solve_options.clearance = cp.solve_options.boundary_clearance = 0.0;  // a few correction rounds
  cs.solve_options = cp.solve_options;

  // The meter built on another shape (its hierarchy splits differently) and measured there once (warm
  // starts from faces that are not this abutment's answers).
  std::vector<Vec3> elsewhere = shared.abutment.vertices;
  for (Vec3& v : elsewhere) v = Vec3(0.7 * v.x() + 0.4, 1.2 * v.y(), 0.9 * v.z() + 0.3);
  CrownThicknessMeterOptions mo;
  mo.nearest_vertex = true;
  CrownThicknessMeter meter(elsewhere, shared.crown.faces, shared.topology, mo);
  (void)meter.measure(shared.crown.vertices);
  cs.meter = &meter;

  const LoopResult r = run_thickness_loop(plain.crown.vertices, plain.abutment.vertices, local_plain, cp, 6);
  ThicknessLoop loop(shared.crown.vertices, shared.abutment.vertices, local_shared, cs, 6);
  int runs = 0;
  while (!loop.run(1)) {
    ASSERT_LT(++runs, 10);
    (void)measure_crown_thickness(shared.crown.vertices, elsewhere, cs);  // the surface moved under the solve
  }
  EXPECT_GE(runs, 1) << "the loop never paused: nothing moved the surface under it";
  EXPECT_EQ(loop.result().iterations, r.iterations);
  EXPECT_EQ(shared.abutment.vertices, plain.abutment.vertices);

  for (const std::vector<Vec3>* abutment : {&plain.abutment.vertices, &elsewhere, &plain.abutment.vertices}) {
    const ThicknessField a = measure_crown_thickness(plain.crown.vertices, *abutment, cp);
    const ThicknessField b = measure_crown_thickness(shared.crown.vertices, *abutment, cs);
    EXPECT_EQ(a.value, b.value);
    EXPECT_EQ(a.closest, b.closest);
    EXPECT_EQ(a.inside, b.inside);
  }
}

TEST(ThicknessLoop, MeasuredThicknessIsTheExactDistanceWithAndWithoutTheMeter) {
  // measure_crown_thickness gives every crown vertex its exact closest abutment point, with and without
  // the session's meter, on a bumped abutment whose closest points lie inside faces.
  Shells s = shells(5.0, 4.6);
  std::vector<Vec3> bumped = s.abutment.vertices;  // not concentric: the closest points lie off the corners
  for (Vec3& v : bumped) v += 0.08 * std::sin(3.0 * v.x() + 2.0 * v.y()) * v.normalized();
  LoopContext plain = context(s), metered = context(s);
  CrownThicknessMeter meter(s.abutment.vertices, s.crown.faces, s.topology);
  metered.meter = &meter;

  const SurfaceDistance surface(TriMesh{bumped, s.abutment.faces});
  int off_corner = 0;
  for (const LoopContext* c : {&plain, &metered}) {
    const ThicknessField f = measure_crown_thickness(s.crown.vertices, bumped, *c);
    ASSERT_EQ(f.value.size(), s.crown.vertices.size());
    for (size_t i = 0; i < s.crown.vertices.size(); ++i) {
      const SurfaceHit h = surface.closest(s.crown.vertices[i]);
      EXPECT_EQ(f.value[i], h.distance) << "crown vertex " << i;
      EXPECT_EQ(f.closest[i], h.point) << "crown vertex " << i;
      if (h.barycentric.maxCoeff() < 1.0) ++off_corner;
    }
  }
  EXPECT_GT(off_corner, 100) << "the closest points should lie inside faces, not on their corners";
}

TEST(ThicknessLoop, AMeterOnAnotherConnectivityIsAnInputError) {
  Shells s = shells(5.0, 4.6);
  const BernsteinLattice lattice(LocalFrame{}, LocalBox{Vec3(-5, -5, 0), Vec3(5, 5, 5)}, {{5, 5, 5}, 0.5});
  Dmffd local(lattice, s.abutment.vertices);
  const TriMesh sphere = test::icosphere(4.0, 3);
  CrownThicknessMeter other(sphere.vertices, sphere.faces, MeshTopology(sphere));
  LoopContext c = context(s);
  c.meter = &other;
  EXPECT_THROW(ThicknessLoop(s.crown.vertices, s.abutment.vertices, local, c, 3), InputError);
}
