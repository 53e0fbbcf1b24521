// The design session on analytic shapes and the bundled teeth: generation, edits, undo/redo, sessions,
// exports. Real crowns are in test_lffd_real.cpp.
#include <crownlink/core/exceptions.h>
#include <crownlink/core/json.h>
#include <crownlink/design/design_session.h>
#include <crownlink/design/solids.h>
#include <crownlink/design/thickness.h>
#include <crownlink/geometry/vertex_normals.h>
#include <crownlink/mesh/mesh_io.h>
#include <crownlink/mesh/self_intersection.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <optional>

#include "test_helpers.h"

using namespace crownlink;

namespace {

std::string molar() {
  return test::asset_dir() + "/teeth/molar-16.stl";
}
bool have_molar() {
  return std::filesystem::exists(molar());
}

DesignSession designed_molar() {
  DesignSession s;
  s.load_tooth(molar());
  s.auto_landmarks();
  s.generate_abutment();
  return s;
}

/// An edit along the crown's normal at a landmark (mm; negative presses in).
Edit normal_edit_at(char landmark, double mm) {
  Edit e;
  e.anchor = Edit::Anchor::Landmark;
  e.landmark = landmark;
  e.normal = mm;
  return e;
}

double max_difference(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  double m = 0;
  for (size_t i = 0; i < a.size(); ++i) m = std::max(m, (a[i] - b[i]).norm());
  return m;
}

}  // namespace

TEST(DesignSession, NothingHappensBeforeATooth) {
  DesignSession s;
  EXPECT_FALSE(s.has_tooth());
  EXPECT_THROW(s.auto_landmarks(), InputError);
  EXPECT_THROW(s.generate_abutment(), InputError);
  EXPECT_THROW(s.load_tooth("/nonexistent/tooth.stl"), InputError);
  EXPECT_FALSE(s.has_tooth());
}

TEST(DesignSession, GeneratedAbutmentIsInRangeAndWatertight) {
  if (!have_molar()) GTEST_SKIP() << "assets/teeth/molar-16.stl not generated yet";
  DesignSession s = designed_molar();
  ASSERT_TRUE(s.has_abutment());
  const ThicknessReport r = s.thickness_report();
  // The erosion loop keeps every judged vertex at or above its region's minimum on the bundled molar
  // (docs/algorithms/lffd.md: 97.9 % / 99.6 % in range after generation); the in-range bounds catch a
  // regression, they are not issue 4's 99 %.
  EXPECT_EQ(r.axial.below, 0) << "min axial " << r.axial.min;
  EXPECT_EQ(r.occlusal.below, 0) << "min occlusal " << r.occlusal.min;
  EXPECT_GE(r.axial.in_range_fraction, 0.95);
  EXPECT_GE(r.occlusal.in_range_fraction, 0.95);
  // None of the exported surfaces passes through itself (one that does cannot be milled or printed).
  EXPECT_TRUE(find_self_intersections(s.closed_abutment()).none());
  EXPECT_TRUE(find_self_intersections(s.inner_crown()).none());
  EXPECT_TRUE(find_self_intersections(s.crown_solid()).none());
  EXPECT_TRUE(check_watertight(s.closed_abutment()).ok()) << check_watertight(s.closed_abutment()).describe();
  EXPECT_TRUE(check_watertight(s.crown_solid()).ok()) << check_watertight(s.crown_solid()).describe();
  // The unavoidable too-thick vertices: computed on request (the GUI's U), then remembered.
  EXPECT_FALSE(s.forced_too_thick_if_known().has_value());
  const ForcedTooThick f = s.forced_too_thick();
  ASSERT_TRUE(s.forced_too_thick_if_known().has_value());
  EXPECT_EQ(s.forced_too_thick_if_known()->axial, f.axial);
  EXPECT_EQ(s.forced_too_thick_if_known()->occlusal, f.occlusal);
  EXPECT_EQ(f.axial_checked, r.axial.above);
  EXPECT_EQ(f.occlusal_checked, r.occlusal.above);
  EXPECT_LE(f.axial, f.axial_checked);
  EXPECT_GT(f.axial, 0);  // the molar's convex boundary forces some (lffd.md)
}

TEST(DesignSession, ATransitionBandIsReportedApartAndNeverThin) {
  if (!have_molar()) GTEST_SKIP() << "assets/teeth/molar-16.stl not generated yet";
  DesignSession s;
  s.load_tooth(molar());
  s.auto_landmarks();
  DesignParams p = s.params();
  p.transition_band = 1.0;
  s.set_params(p);
  s.generate_abutment();
  const RegionLabels& labels = s.labels();
  const RegionCounts counts = count_regions(labels);
  ASSERT_GT(counts.transition, 0);
  const ThicknessReport r = s.thickness_report();
  EXPECT_EQ(r.transition.count, counts.transition);
  EXPECT_EQ(r.axial.count + r.occlusal.count + r.transition.count + r.margin.count, s.crown().num_vertices());
  // The band keeps its minimum (balls) like every judged vertex; only its maximum is waived.
  EXPECT_EQ(r.axial.below + r.occlusal.below + r.transition.below, 0) << r.transition.min;
  // The unavoidable count looks at the judged regions only.
  const ForcedTooThick f = s.forced_too_thick();
  EXPECT_EQ(f.axial_checked, r.axial.above);
  EXPECT_EQ(f.occlusal_checked, r.occlusal.above);
  EXPECT_TRUE(find_self_intersections(s.closed_abutment()).none());
}

TEST(DesignSession, DraggedVertexReachesItsTargetAndUndoRedoRoundTrip) {
  if (!have_molar()) GTEST_SKIP() << "assets/teeth/molar-16.stl not generated yet";
  DesignSession s = designed_molar();
  const auto before_crown = s.crown().vertices;
  const auto before_abutment = s.abutment().vertices;
  const int v = s.landmark('A')->vertex;
  const Vec3 target = s.crown().vertices[v] + s.frame().x * 0.4;
  (void)s.forced_too_thick();
  s.begin_drag(v);
  s.update_drag(s.frame().x * 0.2);
  EXPECT_FALSE(s.forced_too_thick_if_known().has_value());  // the thickness changed: forgotten
  s.update_drag(s.frame().x * 0.4);
  s.end_drag();
  EXPECT_LT((s.crown().vertices[v] - target).norm(), 1e-9);
  const auto after_crown = s.crown().vertices;
  const auto after_abutment = s.abutment().vertices;
  EXPECT_GT(max_difference(after_abutment, before_abutment), 0.05);  // the abutment followed
  s.undo();
  EXPECT_LT(max_difference(s.crown().vertices, before_crown), 1e-12);
  EXPECT_LT(max_difference(s.abutment().vertices, before_abutment), 1e-12);
  s.redo();
  EXPECT_LT(max_difference(s.crown().vertices, after_crown), 1e-12);
  EXPECT_LT(max_difference(s.abutment().vertices, after_abutment), 1e-12);
}

TEST(DesignSession, TheTimingsOfAGenerationAndOfADragGiveOurSolvesStages) {
  // last_timings() (the GUI's table, report.json's timings_ms) carries the solve's stages for both,
  // and they are its whole abutment time but for the drag's linkage DMFFD.
  if (!have_molar()) GTEST_SKIP() << "assets/teeth/molar-16.stl not generated yet";
  DesignSession s = designed_molar();
  const StageTimings generated = s.last_timings();
  EXPECT_GT(generated.erosion.placement_ms, 0);
  EXPECT_GT(generated.erosion.crossing_repair_ms, 0);
  EXPECT_NEAR(generated.erosion.sum(), generated.dmffd_abutment_ms, 1e-9 * generated.dmffd_abutment_ms);
  s.apply_edit(normal_edit_at('A', 0.3));
  const StageTimings edited = s.last_timings();
  EXPECT_GT(edited.erosion.placement_ms, 0);
  EXPECT_LE(edited.erosion.sum(), edited.dmffd_abutment_ms);
  EXPECT_GT(edited.erosion.sum(), 0.9 * edited.dmffd_abutment_ms);
}

TEST(DesignSession, AScriptedEditEndsWhereTheSameLiveDragEnds) {
  // apply_edit skips the live loop (end_drag places the abutment afresh): the result must be the drag's.
  if (!have_molar()) GTEST_SKIP() << "assets/teeth/molar-16.stl not generated yet";
  DesignSession scripted = designed_molar(), live = designed_molar();
  Edit e;
  e.anchor = Edit::Anchor::Landmark;
  e.landmark = 'A';
  e.kind = Edit::Kind::Normal;
  e.normal = 0.5;
  const int v = scripted.resolve_anchor(e);
  scripted.apply_edit(e);
  live.begin_drag(v);
  live.update_drag(scripted.crown().vertices[static_cast<size_t>(v)] - live.crown().vertices[static_cast<size_t>(v)]);
  live.end_drag();
  EXPECT_LT(max_difference(live.crown().vertices, scripted.crown().vertices), 1e-9);
  // The solve places the abutment from the crown, not from where the live loop left it: rounding only
  // (measured 2e-15 mm on 2026-12-25; 4.3e-6 mm when this test was written).
  EXPECT_LT(max_difference(live.abutment().vertices, scripted.abutment().vertices), 1e-9);
  const ThicknessReport a = scripted.thickness_report(), b = live.thickness_report();
  EXPECT_EQ(a.all_in_range, b.all_in_range);
  EXPECT_NEAR(a.axial.min, b.axial.min, 1e-6);
  EXPECT_NEAR(a.occlusal.in_range_fraction, b.occlusal.in_range_fraction, 1e-9);
  EXPECT_EQ(scripted.history().size(), live.history().size());
}

TEST(DesignSession, EndDragKeepsALiveLoopThatFinishedAndItIsTheScriptedEditsAbutment) {
  // When the last update_drag's loop ended before its cap, end_drag does not solve again: the abutment
  // it keeps must be the one a full solve of the same crown gives (the scripted edit's).
  if (!have_molar()) GTEST_SKIP() << "assets/teeth/molar-16.stl not generated yet";
  DesignSession scripted = designed_molar(), live = designed_molar();
  const int v = live.landmark('A')->vertex;
  const Vec3 D = 0.3 * live.frame().x;
  Edit e;
  e.anchor = Edit::Anchor::Landmark;
  e.landmark = 'A';
  e.kind = Edit::Kind::Move;
  e.move = D;
  scripted.apply_edit(e);
  live.begin_drag(v);
  live.update_drag(D);
  ASSERT_LT(live.last_timings().iterations, 2) << "the live loop hit its cap: this case does not test the reuse";
  const std::vector<Vec3> solved = live.abutment().vertices;
  live.end_drag();
  EXPECT_EQ(max_difference(live.abutment().vertices, solved), 0.0);  // kept, not solved again
  EXPECT_EQ(max_difference(live.crown().vertices, scripted.crown().vertices), 0.0);
  // The same crown and the same starting abutment (the linkage's): the same solve. (Re-solving from the
  // live result instead, as end_drag did before, moved it by 1.5e-8 mm.)
  EXPECT_LT(max_difference(live.abutment().vertices, scripted.abutment().vertices), 1e-12);
  const ThicknessReport a = scripted.thickness_report(), b = live.thickness_report();
  EXPECT_EQ(a.all_in_range, b.all_in_range);
  EXPECT_NEAR(a.axial.min, b.axial.min, 1e-12);
  EXPECT_EQ(a.occlusal.above, b.occlusal.above);
  EXPECT_EQ(a.axial.above, b.axial.above);
}

TEST(DesignSession, TheDesignIsTheCrownsNotTheOrderOfTheEditsNorOfTheMouseSteps) {
  // The abutment is placed from the crown and the ranges alone (docs/algorithms/lffd.md, "What the design
  // depends on"): two moves in either order, and one drag in two mouse steps or in one, give the same
  // design. Measured 4e-14 mm and 2e-13 mm on the molar: rounding, where a solve that started from the
  // abutment it was given would differ by tenths of a millimetre.
  if (!have_molar()) GTEST_SKIP() << "assets/teeth/molar-16.stl not generated yet";
  DesignSession ac = designed_molar(), ca = designed_molar();
  auto move_at = [](char landmark, const Vec3& d) {
    Edit e = normal_edit_at(landmark, 0.0);
    e.kind = Edit::Kind::Move;
    e.move = d;
    return e;
  };
  const LocalFrame& f = ac.frame();
  const Edit a = move_at('A', 0.4 * f.x), c = move_at('C', -0.3 * f.y + 0.1 * f.z);
  const std::vector<Vec3> generated = ac.abutment().vertices;
  ac.apply_edit(a);
  ac.apply_edit(c);
  ca.apply_edit(c);
  ca.apply_edit(a);
  EXPECT_LT(max_difference(ac.crown().vertices, ca.crown().vertices), 1e-12);  // DMFFD is linear in the moves
  EXPECT_GT(max_difference(ac.abutment().vertices, generated), 0.05);          // the abutment followed
  EXPECT_LT(max_difference(ac.abutment().vertices, ca.abutment().vertices), 1e-9);
  EXPECT_EQ(ac.thickness_report().axial.above, ca.thickness_report().axial.above);

  DesignSession one = designed_molar(), two = designed_molar();
  const int v = one.landmark('A')->vertex;
  const Vec3 D = 0.4 * f.x;
  one.begin_drag(v);
  one.update_drag(D);
  one.end_drag();
  two.begin_drag(v);
  two.update_drag(0.5 * D);  // the loop runs here on a crown halfway, and its abutment is the next start
  two.update_drag(D);
  two.end_drag();
  EXPECT_LT(max_difference(one.crown().vertices, two.crown().vertices), 1e-12);
  EXPECT_LT(max_difference(one.abutment().vertices, two.abutment().vertices), 1e-9);
}

TEST(DesignSession, OurLoopReadsNeitherTheInitialDepthsNorTheSmoothingNorTheLinkageAndSaysSo) {
  // params_without_effect(): with the CrownLink loop and the offset initial abutment, D_axial, D_occlusion,
  // the smoothing passes, the local lattice and the linkage mode change nothing (the GUI greys them out,
  // a params file that sets them gets a warning). The paper's loop starts from the abutment they make.
  if (!have_molar()) GTEST_SKIP() << "assets/teeth/molar-16.stl not generated yet";
  auto designed_with = [](const DesignParams& p) {
    DesignSession s;
    s.load_tooth(molar());
    s.set_params(p);
    s.auto_landmarks();
    s.generate_abutment();
    return s;
  };
  DesignParams p;
  p.d_axial = 1.21;
  p.d_occlusion = 1.79;
  p.abutment_smoothing_iterations = 0;
  p.local_lattice = {3, 3, 3};
  p.linkage = LinkageMode::None;
  DesignSession ours = designed_molar(), changed = designed_with(p);
  ASSERT_FALSE(changed.warnings().empty());
  EXPECT_EQ(changed.warnings().front().rfind("params: d_axial 1.21, d_occlusion 1.79, smoothing_iterations 0, "
                                             "local_lattice [3,3,3], linkage \"none\" do not change the design",
                                             0),
            0u)
      << changed.warnings().front();
  EXPECT_EQ(changed.history().back(), "generate abutment (axial 1.00-1.50 mm, occlusal 1.50-2.00 mm)");
  EXPECT_LT(max_difference(ours.abutment().vertices, changed.abutment().vertices), 1e-9);
  ours.apply_edit(normal_edit_at('A', 0.5));
  changed.apply_edit(normal_edit_at('A', 0.5));
  EXPECT_LT(max_difference(ours.abutment().vertices, changed.abutment().vertices), 1e-9);
}

TEST(DesignSession, EndDragFinishesALiveLoopThatPausedAtItsCap) {
  // When the last update_drag's loop paused at its live cap (two rounds), end_drag runs that same loop
  // on instead of solving again: the committed abutment is the scripted edit's (the same crown, the same
  // start). Two cases on the bundled molar, found among a few edits by their scripted round counts
  // (which move with any change to the solve): one that takes more than two rounds (the live drag shows
  // two, end_drag the rest), one that takes exactly two (the loop then ended, nothing is left for it).
  const std::string molar = test::asset_dir() + "/teeth/molar-16.stl";
  if (!std::filesystem::exists(molar)) GTEST_SKIP() << molar << " not generated yet";
  auto designed = [&] {
    DesignSession s;
    s.load_tooth(molar);
    s.auto_landmarks();
    s.generate_abutment();
    return s;
  };
  auto edit_at = [](char landmark, double amount) {
    Edit e;
    e.anchor = Edit::Anchor::Landmark;
    e.landmark = landmark;
    e.normal = amount;
    return e;
  };
  constexpr int kLiveRounds = 2;  // update_drag's cap (DesignSession::update_drag)
  std::optional<std::pair<Edit, int>> longer, exactly_live;
  {
    DesignSession probe = designed();
    for (const auto& [landmark, amount] : std::vector<std::pair<char, double>>{
             {'D', -0.6}, {'A', -1.2}, {'D', -0.8}, {'B', -1.2}, {'D', -0.4}, {'D', -1.0}, {'C', -1.4}, {'A', 1.2}}) {
      probe.apply_edit(edit_at(landmark, amount));
      const int rounds = probe.last_timings().iterations;
      probe.undo();
      if (rounds > kLiveRounds && !longer) longer.emplace(edit_at(landmark, amount), rounds);
      if (rounds == kLiveRounds && !exactly_live) exactly_live.emplace(edit_at(landmark, amount), rounds);
      if (longer && exactly_live) break;
    }
  }
  ASSERT_TRUE(longer) << "no candidate edit takes more than " << kLiveRounds << " rounds: add one";
  ASSERT_TRUE(exactly_live) << "no candidate edit takes exactly " << kLiveRounds << " rounds: add one";
  for (const auto& [e, rounds] : {*longer, *exactly_live}) {
    DesignSession scripted = designed(), live = designed();
    scripted.apply_edit(e);
    const int v = live.landmark(e.landmark)->vertex;
    live.begin_drag(v);
    live.update_drag(e.normal * vertex_normals(live.crown())[static_cast<size_t>(v)]);
    const std::string where = std::string("edit at ") + e.landmark + " by " + std::to_string(e.normal) + " mm";
    EXPECT_EQ(live.last_timings().iterations, kLiveRounds) << where;
    live.end_drag();
    EXPECT_EQ(live.last_timings().iterations, rounds) << where;  // the live rounds and the rest, once
    EXPECT_EQ(scripted.last_timings().iterations, rounds) << where;
    EXPECT_EQ(max_difference(live.crown().vertices, scripted.crown().vertices), 0.0) << where;
    // (The scripted edit holds the reduction limit once more before its loop: about 1e-16 mm.)
    EXPECT_LT(max_difference(live.abutment().vertices, scripted.abutment().vertices), 1e-9) << where;
    const ThicknessReport a = scripted.thickness_report(), b = live.thickness_report();
    EXPECT_EQ(a.axial.above, b.axial.above) << where;
    EXPECT_EQ(a.occlusal.above, b.occlusal.above) << where;
    EXPECT_EQ(a.axial.below + a.occlusal.below, b.axial.below + b.occlusal.below) << where;
  }
}

TEST(DesignSession, SaveAndLoadReopensTheSameDesign) {
  if (!have_molar()) GTEST_SKIP() << "assets/teeth/molar-16.stl not generated yet";
  DesignSession s = designed_molar();
  s.apply_edit(normal_edit_at('B', 0.3));
  const std::string path = test::temp_dir() + "/design.crownlink.json";
  s.save(path);
  EXPECT_FALSE(s.modified());
  DesignSession t;
  t.load(path);
  EXPECT_EQ(t.crown().vertices, s.crown().vertices);
  EXPECT_EQ(t.abutment().vertices, s.abutment().vertices);
  EXPECT_EQ(t.crown_lattice_points(), s.crown_lattice_points());
  EXPECT_EQ(t.thickness().value, s.thickness().value);
  EXPECT_EQ(t.frame().origin, s.frame().origin);
}

TEST(DesignSession, BadSessionFileChangesNothing) {
  if (!have_molar()) GTEST_SKIP() << "assets/teeth/molar-16.stl not generated yet";
  DesignSession s = designed_molar();
  const auto crown = s.crown().vertices;
  const std::string path = test::temp_dir() + "/bad.json";
  { std::ofstream(path) << R"({"format": "crownlink-session", "version": 1, "tooth": {"vertices": [1, 2]}})"; }
  EXPECT_THROW(s.load(path), InputError);
  EXPECT_EQ(s.crown().vertices, crown);
  { std::ofstream(path) << "{\"format\": \"something else\"}"; }
  EXPECT_THROW(s.load(path), InputError);
}

TEST(DesignSession, ASessionFileThatDisagreesWithItselfIsRefusedAndChangesNothing) {
  // Each part reads well on its own; together they make no design (a hand-edited or mixed-up file).
  if (!have_molar()) GTEST_SKIP() << "assets/teeth/molar-16.stl not generated yet";
  DesignSession s = designed_molar();
  s.apply_edit(normal_edit_at('A', 0.2));  // so that the lattices are saved (a lattice at rest is saved as [])
  const std::string good = test::temp_dir() + "/whole.crownlink.json";
  s.save(good);
  const json::Value saved = json::parse_file(good);
  const auto crown = s.crown().vertices;
  auto load_error = [&](const json::Value& doc) {
    const std::string path = test::temp_dir() + "/edited.crownlink.json";
    { std::ofstream(path) << json::dump(doc); }
    std::string message = "(loaded)";
    try {
      s.load(path);
    } catch (const InputError& e) {
      message = e.what();
    }
    EXPECT_EQ(s.crown().vertices, crown);
    return message.rfind(path, 0) == 0 ? message.substr(path.size()) : "(no path) " + message;
  };
  auto without_last_point = [](const json::Value& a) {
    json::Value b = json::Value::array();
    const auto& numbers = a.as_array();
    for (size_t i = 0; i + 3 < numbers.size(); ++i) b.push_back(numbers[i]);
    return b;
  };
  ASSERT_EQ(saved.at("crown_lattice").as_array().size(), 3u * 11 * 11 * 11);
  ASSERT_EQ(saved.at("abutment_lattice").as_array().size(), 3u * 11 * 11 * 11);
  json::Value doc = saved;
  doc["crown_lattice"] = without_last_point(saved.at("crown_lattice"));
  EXPECT_EQ(load_error(doc), ".crown_lattice does not match params.crown_lattice");
  doc = saved;
  doc["abutment_lattice"] = without_last_point(saved.at("abutment_lattice"));
  EXPECT_EQ(load_error(doc), ".abutment_lattice does not match params.crown_lattice");
  doc = saved;
  doc["landmarks"]["B"] = saved.at("landmarks").at("A");  // two picks at one place: no frame
  EXPECT_NE(load_error(doc).find(": landmarks A and B coincide"), std::string::npos);
  EXPECT_EQ(load_error(saved), "(no path) (loaded)");  // the file as saved opens
}

TEST(DesignSession, ExportsAreWatertightAndTheOffsetIsTheCementGap) {
  if (!have_molar()) GTEST_SKIP() << "assets/teeth/molar-16.stl not generated yet";
  DesignSession s = designed_molar();
  const std::string dir = test::temp_dir() + "/out";
  const ExportPaths p = s.export_all(dir);
  for (const std::string& f : {p.abutment, p.crown_solid}) {
    const ReadResult r = read_mesh(f);
    EXPECT_TRUE(check_watertight(r.mesh).ok()) << f << ": " << check_watertight(r.mesh).describe();
  }
  const TriMesh inner = s.inner_crown();
  ASSERT_EQ(inner.num_vertices(), s.abutment().num_vertices());
  for (int v = 0; v < inner.num_vertices(); v += 97)
    EXPECT_NEAR((inner.vertices[v] - s.abutment().vertices[v]).norm(), s.params().cement_gap, 1e-9);
}

TEST(DesignSession, ExportMeshesFollowEveryChangeOfTheDesign) {
  // The export meshes are built once per state (an export and its report ask for them several times):
  // after an edit, an undo and a redo each must describe the abutment as it is then.
  if (!have_molar()) GTEST_SKIP() << "assets/teeth/molar-16.stl not generated yet";
  DesignSession s = designed_molar();
  auto expect_current = [&](const char* when) {
    const TriMesh inner = s.inner_crown(), closed = s.closed_abutment(), solid = s.crown_solid();
    const std::vector<Vec3>& a = s.abutment().vertices;
    ASSERT_EQ(inner.num_vertices(), static_cast<int>(a.size())) << when;
    double off = 0, closed_off = 0;
    for (size_t v = 0; v < a.size(); ++v) {
      off = std::max(off, std::abs((inner.vertices[v] - a[v]).norm() - s.params().cement_gap));
      closed_off = std::max(closed_off, (closed.vertices[v] - a[v]).norm());  // the open surface's vertices come first
    }
    EXPECT_LT(off, 1e-9) << when;
    EXPECT_EQ(closed_off, 0.0) << when;
    EXPECT_EQ(solid.vertices.front(), s.crown().vertices.front()) << when;  // the outer surface first
    const DesignSession::ExportCrossings found = s.export_crossings();      // what report.json says
    EXPECT_TRUE(test::same_crossings(found.closed_abutment, find_self_intersections(closed))) << when;
    EXPECT_TRUE(test::same_crossings(found.inner_crown, find_self_intersections(inner))) << when;
    EXPECT_TRUE(test::same_crossings(found.crown_solid, find_self_intersections(solid))) << when;
  };
  expect_current("after generation");
  const std::vector<Vec3> before = s.abutment().vertices;
  Edit e;
  e.anchor = Edit::Anchor::Landmark;
  e.landmark = 'A';
  e.normal = 0.4;
  s.apply_edit(e);
  ASSERT_GT(max_difference(before, s.abutment().vertices), 1e-3);
  expect_current("after an edit");
  s.undo();
  expect_current("after undo");
  s.redo();
  expect_current("after redo");
}

TEST(DesignSession, EditFarFromTheToothIsRejectedAndChangesNothing) {
  if (!have_molar()) GTEST_SKIP() << "assets/teeth/molar-16.stl not generated yet";
  DesignSession s = designed_molar();
  const int steps = s.history_position();
  Edit e;
  e.anchor = Edit::Anchor::Point;
  e.point = Vec3(100, 100, 100);
  e.normal = 0.2;
  EXPECT_THROW(s.apply_edit(e), InputError);
  EXPECT_EQ(s.history_position(), steps);
}

TEST(DesignSession, CrownIsTheToothRightAfterLoading) {
  if (!have_molar()) GTEST_SKIP() << "assets/teeth/molar-16.stl not generated yet";
  DesignSession s;
  s.load_tooth(molar());
  EXPECT_EQ(s.crown().vertices, s.tooth().vertices);
  EXPECT_EQ(s.crown().faces, s.tooth().faces);
  EXPECT_FALSE(s.modified());
}

TEST(DesignSession, FlipFrameZReversesZAndYIsUndoableAndSaved) {
  if (!have_molar()) GTEST_SKIP() << "assets/teeth/molar-16.stl not generated yet";
  DesignSession s;
  s.load_tooth(molar());
  EXPECT_THROW(s.flip_frame_z(), InputError);  // no frame yet
  s.auto_landmarks();
  const LocalFrame before = s.frame();
  const long long occlusal_before = std::count(s.labels().region.begin(), s.labels().region.end(), Region::Occlusal);
  const int steps = s.history_position();
  s.flip_frame_z();
  EXPECT_TRUE(s.frame_z_flipped());
  EXPECT_EQ(s.history_position(), steps + 1);
  const LocalFrame& f = s.frame();
  EXPECT_LT((f.z + before.z).norm(), 1e-12);         // Z reversed
  EXPECT_LT((f.y + before.y).norm(), 1e-12);         // Y follows
  EXPECT_LT((f.x - before.x).norm(), 1e-12);         // X stays along AB
  EXPECT_NEAR(f.x.cross(f.y).dot(f.z), 1.0, 1e-12);  // still right-handed
  // The classes follow the new top face: the former gingival side is now "occlusal".
  const long long occlusal_after = std::count(s.labels().region.begin(), s.labels().region.end(), Region::Occlusal);
  EXPECT_NE(occlusal_after, occlusal_before);
  // Saved and reopened with the flip.
  const std::string path = test::temp_dir() + "/flipped.crownlink.json";
  s.save(path);
  DesignSession t;
  t.load(path);
  EXPECT_TRUE(t.frame_z_flipped());
  EXPECT_LT((t.frame().z - f.z).norm(), 1e-12);
  // Undo brings the original frame back; redo the flipped one.
  s.undo();
  EXPECT_FALSE(s.frame_z_flipped());
  EXPECT_LT((s.frame().z - before.z).norm(), 1e-12);
  s.redo();
  EXPECT_LT((s.frame().z + before.z).norm(), 1e-12);
  // Flipping twice is the original frame again.
  s.flip_frame_z();
  EXPECT_FALSE(s.frame_z_flipped());
  EXPECT_LT((s.frame().z - before.z).norm(), 1e-12);
}

TEST(DesignSession, NewLandmarksGiveWhatRebuildingTheirStepGivesAndBadOnesChangeNothing) {
  if (!have_molar()) GTEST_SKIP() << "assets/teeth/molar-16.stl not generated yet";
  DesignSession s = designed_molar();
  // A landmark moved: the design built on the old frame is dropped, and the frame, box, classes, crown
  // lattice and crown are those that undo + redo rebuild from the history for the same step.
  const Vec3 a = s.landmark('A')->seed;
  const Vec3 b = s.landmark('B')->seed;
  s.set_landmark('A', a + 0.02 * (b - a));
  ASSERT_FALSE(s.has_abutment());
  ASSERT_TRUE(s.has_frame());
  const LocalFrame frame = s.frame();
  const LocalBox box = s.box();
  const RegionLabels labels = s.labels();
  const std::vector<Vec3> lattice = s.crown_lattice_points();
  const std::vector<Vec3> crown = s.crown().vertices;
  const long long revision = s.revision();
  s.undo();
  EXPECT_TRUE(s.has_abutment());
  const long long undone = s.revision();  // undo and redo each change the design: each counts
  EXPECT_GT(undone, revision);
  s.redo();
  EXPECT_GT(s.revision(), undone);
  EXPECT_EQ(s.frame().origin, frame.origin);
  EXPECT_EQ(s.frame().x, frame.x);
  EXPECT_EQ(s.frame().z, frame.z);
  EXPECT_EQ(s.box().min, box.min);
  EXPECT_EQ(s.box().max, box.max);
  EXPECT_EQ(s.labels().region, labels.region);
  EXPECT_EQ(s.labels().in_margin_band, labels.in_margin_band);
  EXPECT_EQ(s.crown_lattice_points(), lattice);
  EXPECT_EQ(s.crown().vertices, crown);
  // Landmarks that give no frame (B on A: no X axis) throw and leave the session as it was.
  s.undo();
  const int position = s.history_position();
  const std::vector<Vec3> abutment = s.abutment().vertices;
  EXPECT_THROW(s.set_landmark('B', a), InputError);
  EXPECT_EQ(s.history_position(), position);
  EXPECT_TRUE(s.has_abutment());
  EXPECT_EQ(s.abutment().vertices, abutment);
  EXPECT_EQ(s.landmark('B')->seed, b);
  EXPECT_FALSE(s.thickness().value.empty());
}

TEST(DesignSession, UndoAndRedoGiveTheThicknessMeasuringGives) {
  // Undo and redo restore each step's own thickness field instead of measuring it again: it must be
  // exactly the field that step had, and what measuring its crown against its abutment gives.
  if (!have_molar()) GTEST_SKIP() << "assets/teeth/molar-16.stl not generated yet";
  DesignSession s = designed_molar();
  auto expect_measured = [&](const std::string& when) {
    const ThicknessField fresh = crown_thickness(s.crown(), s.abutment(), ThicknessMethod::PointToSurface);
    const ThicknessField& f = s.thickness();
    ASSERT_EQ(f.value.size(), fresh.value.size()) << when;
    EXPECT_EQ(f.value, fresh.value) << when;
    EXPECT_EQ(f.closest, fresh.closest) << when;
    EXPECT_EQ(f.inside, fresh.inside) << when;
  };
  std::vector<ThicknessField> at(static_cast<size_t>(s.history_position()) + 1);  // the field of each step
  auto record = [&](const std::string& what) {
    expect_measured(what);
    at.resize(static_cast<size_t>(s.history_position()) + 1);
    at[static_cast<size_t>(s.history_position())] = s.thickness();
  };
  record("after generating");
  const int generated = s.history_position();
  Edit e;
  e.anchor = Edit::Anchor::Landmark;
  e.landmark = 'C';
  e.kind = Edit::Kind::Normal;
  e.normal = -0.4;
  s.apply_edit(e);
  record("after the edit");
  ASSERT_NE(s.thickness().value, at[static_cast<size_t>(generated)].value);
  DesignParams p = s.params();
  p.d_axial = 1.22;  // a parameter change commits, then generates the abutment again: two steps
  s.set_params(p);
  record("after the parameter change");
  const int last = s.history_position();
  ASSERT_GE(last, generated + 2);
  for (int round = 0; round < 2; ++round) {
    while (s.history_position() > generated) {
      s.undo();
      const auto k = static_cast<size_t>(s.history_position());
      expect_measured("after undo to step " + std::to_string(k));
      if (!at[k].value.empty()) {
        EXPECT_EQ(s.thickness().value, at[k].value) << k;
        EXPECT_EQ(s.thickness().closest, at[k].closest) << k;
      }
    }
    while (s.history_position() < last) {
      s.redo();
      const auto k = static_cast<size_t>(s.history_position());
      expect_measured("after redo to step " + std::to_string(k));
      if (!at[k].value.empty()) {
        EXPECT_EQ(s.thickness().value, at[k].value) << k;
      }
    }
  }
}

TEST(DesignSession, BrushPushMovesNoVertexFartherThanThePush) {
  if (!have_molar()) GTEST_SKIP() << "assets/teeth/molar-16.stl not generated yet";
  DesignSession s = designed_molar();
  for (const double radius : {1.5, 6.0}) {
    const std::vector<Vec3> before = s.crown().vertices;
    const int v = s.landmark('D')->vertex;
    const Vec3& centre = before[v];
    const Vec3 push = 0.3 * (centre - s.frame().origin).normalized();
    s.begin_drag(v, radius);
    s.update_drag(push);
    s.end_drag();
    double largest = 0, far_largest = 0;
    for (size_t i = 0; i < before.size(); ++i) {
      const double moved = (s.crown().vertices[i] - before[i]).norm();
      largest = std::max(largest, moved);
      if ((before[i] - centre).norm() > radius + 2.5) far_largest = std::max(far_largest, moved);
    }
    const double centre_moved = (s.crown().vertices[v] - centre).norm();
    EXPECT_GT(centre_moved, 0.9 * push.norm()) << "radius " << radius;  // the brush centre follows the push
    EXPECT_LE(largest, 1.05 * push.norm()) << "radius " << radius;      // nothing overshoots it
    if (radius < 2) {
      EXPECT_LT(far_largest, 0.25 * push.norm());  // the far side hardly moves
    }
    s.undo();
  }
}

TEST(DesignSession, LargePressWarnsAndKeepsTheMinimumAwayFromIt) {
  if (!have_molar()) GTEST_SKIP() << "assets/teeth/molar-16.stl not generated yet";
  DesignSession s = designed_molar();
  const ThicknessReport before = s.thickness_report();
  Edit press;  // assets/edits/large-press.json: {"at":"B","normal":-1.5}
  press.anchor = Edit::Anchor::Landmark;
  press.landmark = 'B';
  press.normal = -1.5;
  s.apply_edit(press);
  bool warned = false;
  for (const std::string& w : s.warnings()) warned = warned || w.find("beyond the linkage limit") != std::string::npos;
  EXPECT_TRUE(warned) << "no linkage-limit warning for a 1.5 mm press";
  EXPECT_TRUE(check_watertight(s.closed_abutment()).ok()) << check_watertight(s.closed_abutment()).describe();
  // Beyond the limit the abutment stays valid: it does not pass through itself.
  const SelfIntersections crossings = find_self_intersections(s.closed_abutment());
  EXPECT_TRUE(crossings.none()) << crossings.pairs.size() << " crossing face pairs";
  // Away from the press the abutment followed: no more vertices too thin there than before the edit. The
  // press moves the crown over one handle's lattice kernel (measured: 4-6 mm from B the crown moved far
  // enough for the reduction limit to hold the abutment), so "away" is beyond 6 mm.
  const Vec3 b = s.crown().vertices[s.landmark('B')->vertex];
  const ThicknessField& t = s.thickness();
  const RegionLabels& labels = s.labels();
  int thin_far = 0;
  for (size_t i = 0; i < t.value.size(); ++i) {
    if (labels.in_margin_band[i] || (s.crown().vertices[i] - b).norm() < 6.0) continue;
    const double lo = labels.region[i] == Region::Occlusal ? 1.5 : 1.0;
    if ((t.inside[i] ? -t.value[i] : t.value[i]) < lo) ++thin_far;
  }
  EXPECT_LE(thin_far, before.axial.below + before.occlusal.below);
}

TEST(DesignSession, LargePressOnTheIncisorLeavesAClosedAbutmentThatDoesNotCrossItself) {
  // On the incisor B (the cingulum) lies near the scalloped margin: the 1.5 mm press pulls the lingual
  // wall in under the margin's proximal peaks, where the ear-clipped cap spans (97 crossing pairs before
  // the skirt). The exported abutment must stay valid all the same.
  const std::string incisor = test::asset_dir() + "/teeth/incisor-11.stl";
  if (!std::filesystem::exists(incisor)) GTEST_SKIP() << "assets/teeth/incisor-11.stl not generated yet";
  DesignSession s;
  s.load_tooth(incisor);
  s.auto_landmarks();
  s.generate_abutment();
  Edit press;
  press.anchor = Edit::Anchor::Landmark;
  press.landmark = 'B';
  press.normal = -1.5;
  s.apply_edit(press);
  ASSERT_TRUE(find_self_intersections(s.abutment()).none());
  const TriMesh closed = s.closed_abutment();
  EXPECT_TRUE(check_watertight(closed).ok()) << check_watertight(closed).describe();
  const SelfIntersections crossings = find_self_intersections(closed);
  EXPECT_TRUE(crossings.none()) << crossings.pairs.size() << " crossing face pairs";
}

TEST(DesignSession, CancelDragPutsBackWhatTheDragStartedFrom) {
  // The GUI's Esc during a drag: the crown, the abutment and their thickness as at begin_drag, no step.
  if (!have_molar()) GTEST_SKIP() << "assets/teeth/molar-16.stl not generated yet";
  DesignSession s = designed_molar();
  const auto crown = s.crown().vertices;
  const auto abutment = s.abutment().vertices;
  const auto thickness = s.thickness().value;
  const int steps = s.history_position();
  const bool modified = s.modified();
  const int v = s.landmark('A')->vertex;
  s.begin_drag(v, 1.5);
  s.update_drag(s.frame().x * 0.4);
  ASSERT_TRUE(s.dragging());
  ASSERT_GT(max_difference(s.crown().vertices, crown), 0.3);  // the live drag did move the crown
  ASSERT_GT(max_difference(s.abutment().vertices, abutment), 0.01);
  s.cancel_drag();
  EXPECT_FALSE(s.dragging());
  EXPECT_EQ(s.crown().vertices, crown);
  EXPECT_EQ(s.abutment().vertices, abutment);
  EXPECT_EQ(s.thickness().value, thickness);
  EXPECT_EQ(s.history_position(), steps);
  EXPECT_FALSE(s.can_redo());
  EXPECT_EQ(s.modified(), modified);
  // Nothing of the cancelled drag is left over: the next one starts from scratch and ends as usual.
  EXPECT_THROW(s.update_drag(s.frame().x * 0.1), InputError);
  s.begin_drag(v);
  s.update_drag(s.frame().x * 0.2);
  s.end_drag();
  EXPECT_LT((s.crown().vertices[v] - (crown[v] + s.frame().x * 0.2)).norm(), 1e-9);
  EXPECT_EQ(s.history_position(), steps + 1);
  s.cancel_drag();  // no drag: nothing to do
  EXPECT_EQ(s.history_position(), steps + 1);
}

TEST(DesignSession, BadDragsAreInputErrorsAndChangeNothing) {
  if (!have_molar()) GTEST_SKIP() << "assets/teeth/molar-16.stl not generated yet";
  DesignSession s = designed_molar();
  const auto crown = s.crown().vertices;
  const int steps = s.history_position();
  const int n = s.crown().num_vertices();
  auto message = [&](int vertex, double radius) {
    try {
      s.begin_drag(vertex, radius);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("(accepted)");
  };
  EXPECT_EQ(message(-1, 0), "crown vertex -1 does not exist");
  EXPECT_EQ(message(n, 0), "crown vertex " + std::to_string(n) + " does not exist");
  EXPECT_EQ(message(0, -0.5), "brush radius must be between 0 and 10 mm, not -0.50");
  EXPECT_EQ(message(0, 10.5), "brush radius must be between 0 and 10 mm, not 10.50");
  EXPECT_EQ(message(0, std::nan("")).rfind("brush radius must be between 0 and 10 mm", 0), 0u);
  EXPECT_FALSE(s.dragging());
  EXPECT_THROW(s.update_drag(Vec3(0.1, 0, 0)), InputError);  // no drag in progress
  EXPECT_THROW(s.end_drag(), InputError);
  EXPECT_EQ(message(0, 10.0), "(accepted)");  // the limit itself is a brush
  EXPECT_EQ(message(1, 0), "a drag is already in progress: end or cancel it first");
  // Nothing else may change the design under a drag.
  EXPECT_THROW(s.generate_abutment(), InputError);
  EXPECT_THROW(s.set_params(s.params()), InputError);
  EXPECT_THROW(s.flip_frame_z(), InputError);
  s.cancel_drag();
  EXPECT_EQ(s.crown().vertices, crown);
  EXPECT_EQ(s.history_position(), steps);
}

TEST(DesignSession, ParamsTheDesignCannotTakeAreRefusedAndTheDesignStays) {
  // Valid on their own, impossible for this tooth: the molar's frame origin is within 4 mm of a side of
  // its box along Y, so per-side scaling by D_axial = 4 mm has no abutment to give.
  if (!have_molar()) GTEST_SKIP() << "assets/teeth/molar-16.stl not generated yet";
  DesignSession s = designed_molar();
  const DesignParams before = s.params();
  const auto abutment = s.abutment().vertices;
  const int steps = s.history_position();
  DesignParams p = before;
  p.initial_scaling = InitialScaling::PerSide;
  p.d_axial = 4.0;
  try {
    s.set_params(p);
    ADD_FAILURE() << "per-side scaling by 4 mm was accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              "the frame origin is within 4 mm of a side of the tooth's box along Y: per-side scaling is impossible; "
              "check the landmarks or use \"initial_scaling\": \"paper\"");
  }
  EXPECT_EQ(s.params().initial_scaling, before.initial_scaling);
  EXPECT_EQ(s.params().d_axial, before.d_axial);
  EXPECT_EQ(s.history_position(), steps);
  ASSERT_TRUE(s.has_abutment());
  EXPECT_EQ(s.abutment().vertices, abutment);
  EXPECT_EQ(s.thickness_report().axial.below, 0);  // the derived state is the design's again, not half-built
}

TEST(DesignSession, HistoryKeepsTheLoadAndTheLatestStepsUpToItsLimit) {
  // 200 steps at most (design_session.h): beyond them the oldest after the load go. Flipping Z before an
  // abutment exists is a cheap step.
  if (!have_molar()) GTEST_SKIP() << "assets/teeth/molar-16.stl not generated yet";
  DesignSession s;
  s.load_tooth(molar());
  s.auto_landmarks();
  const LocalFrame start = s.frame();
  const int first = s.history_position();
  const int flips = 231;
  for (int i = 0; i < flips; ++i) s.flip_frame_z();
  ASSERT_LT(first + flips, 260);
  EXPECT_EQ(s.history_position(), 200);
  const std::vector<std::string> h = s.history();
  ASSERT_EQ(h.size(), 200u);
  EXPECT_EQ(h.front().rfind("load", 0), 0u) << h.front();
  EXPECT_TRUE(s.frame_z_flipped());  // an odd number of flips
  // Undo walks back through the kept steps, each the frame it was, and ends at the load.
  for (int i = 0; i < 199; ++i) {
    ASSERT_TRUE(s.can_undo());
    s.undo();
    if (s.has_frame()) {
      EXPECT_LT((s.frame().z - start.z * (s.frame_z_flipped() ? -1.0 : 1.0)).norm(), 1e-12);
    }
  }
  EXPECT_EQ(s.history_position(), 1);
  EXPECT_FALSE(s.can_undo());
  EXPECT_FALSE(s.has_landmarks());  // the load's own state: the tooth, nothing picked
  EXPECT_EQ(s.crown().vertices, s.tooth().vertices);
}
