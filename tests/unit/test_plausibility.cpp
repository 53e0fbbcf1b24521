// Is it one tooth crown in mm? Units, full arches, holes, closed meshes: each refused with its exact
// message, directly and through DesignSession::load_tooth (the CLI's and the GUI's way in).
#include <crownlink/core/exceptions.h>
#include <crownlink/design/design_session.h>
#include <crownlink/mesh/mesh_facts.h>
#include <crownlink/mesh/mesh_io.h>
#include <crownlink/mesh/plausibility.h>

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "test_helpers.h"

namespace crownlink {
namespace {

/// The open hemisphere of radius 8 mm: bounding box 16 x 16 x 8, diagonal 24, one boundary loop.
TriMesh crown_like() {
  return test::hemisphere(8.0, 8, 32);
}

TriMesh scaled(TriMesh m, const Vec3& s) {
  for (Vec3& p : m.vertices) p = p.cwiseProduct(s);
  return m;
}

/// The 10 x 10 mm grid (1 mm cells) without the cells whose lower corners are listed: each missing cell
/// is a hole of 4 mm perimeter.
TriMesh grid_with_holes(const std::vector<std::pair<int, int>>& cells) {
  const TriMesh g = test::grid(10.0, 10);
  TriMesh out;
  out.vertices = g.vertices;
  for (const Triangle& f : g.faces) {
    const Vec3 c = (g.vertices[f[0]] + g.vertices[f[1]] + g.vertices[f[2]]) / 3.0;
    bool removed = false;
    for (const auto& [x, y] : cells) removed = removed || (c.x() > x && c.x() < x + 1 && c.y() > y && c.y() < y + 1);
    if (!removed) out.faces.push_back(f);
  }
  return out;
}

std::string load_error(const std::string& path) {
  DesignSession s;
  try {
    s.load_tooth(path);
  } catch (const InputError& e) {
    EXPECT_FALSE(s.has_tooth()) << "a refused tooth must leave the session as it was";
    return e.what();
  }
  return "(accepted)";
}

TEST(Plausibility, AToothSizedOpenCrownPasses) {
  EXPECT_EQ(tooth_plausibility_problem(crown_like(), "c.stl"), "");
  // The bundled teeth pass too.
  for (const char* tooth : {"/teeth/molar-16.stl", "/teeth/incisor-11.stl"}) {
    const std::string path = test::asset_dir() + tooth;
    if (!std::filesystem::exists(path)) continue;
    EXPECT_EQ(tooth_plausibility_problem(read_mesh(path).mesh, path), "") << path;
  }
}

TEST(Plausibility, MetresInchesCentimetresMicrometresSayTheFactor) {
  EXPECT_EQ(tooth_plausibility_problem(scaled(crown_like(), Vec3::Constant(0.001)), "m.stl"),
            "m.stl: the model is 0.024 units across (bounding box 0.016 x 0.016 x 0.008), but one tooth in "
            "millimetres is 4 to 40 mm across: it looks like metres; scale it by 1000 (to 24 mm) and load it again");
  EXPECT_EQ(tooth_plausibility_problem(scaled(crown_like(), Vec3::Constant(1.0 / 25.4)), "in.stl"),
            "in.stl: the model is 0.945 units across (bounding box 0.63 x 0.63 x 0.315), but one tooth in "
            "millimetres is 4 to 40 mm across: it looks like inches; scale it by 25.4 (to 24 mm) and load it again");
  // 2 units across: 51 mm in inches is too large, 20 mm in centimetres is a tooth.
  EXPECT_EQ(tooth_plausibility_problem(scaled(crown_like(), Vec3::Constant(1.0 / 12.0)), "cm.stl"),
            "cm.stl: the model is 2 units across (bounding box 1.33 x 1.33 x 0.667), but one tooth in "
            "millimetres is 4 to 40 mm across: it looks like centimetres; scale it by 10 (to 20 mm) and load it "
            "again");
  // 0.4 units: 10 mm in inches is closer to a tooth than 4 mm in centimetres.
  EXPECT_NE(tooth_plausibility_problem(scaled(crown_like(), Vec3::Constant(0.1 / 6.0)), "x.stl")
                .find("it looks like inches; scale it by 25.4 (to 10.2 mm)"),
            std::string::npos);
  // 1.4 units: 36 mm in inches and 14 mm in centimetres are both in range; 14 mm is nearer a tooth's 17.
  EXPECT_NE(tooth_plausibility_problem(scaled(crown_like(), Vec3::Constant(1.4 / 24.0)), "y.stl")
                .find("it looks like centimetres; scale it by 10 (to 14 mm)"),
            std::string::npos);
  EXPECT_EQ(tooth_plausibility_problem(scaled(crown_like(), Vec3::Constant(1000.0)), "um.stl"),
            "um.stl: the model is 2.4e+04 units across (bounding box 1.6e+04 x 1.6e+04 x 8e+03), but one tooth in "
            "millimetres is 4 to 40 mm across: it looks like micrometres; scale it by 0.001 (to 24 mm) and load it "
            "again");
  EXPECT_EQ(tooth_plausibility_problem(scaled(crown_like(), Vec3::Constant(1e-6)), "tiny.stl"),
            "tiny.stl: the model is 2.4e-05 units across (bounding box 1.6e-05 x 1.6e-05 x 8e-06), but one tooth in "
            "millimetres is 4 to 40 mm across: check the units of the export (CrownLink expects one tooth in "
            "millimetres)");
}

TEST(Plausibility, AFullArchIsRefusedWithItsLoopsAndComponents) {
  // Five crowns side by side: 58 x 10 x 5 mm.
  TriMesh arch;
  for (int i = 0; i < 5; ++i) {
    TriMesh c = test::hemisphere(5.0, 8, 32);
    for (Vec3& p : c.vertices) p.x() += 12.0 * i;
    arch = test::concatenate(arch, c);
  }
  EXPECT_EQ(tooth_plausibility_problem(arch, "arch.stl"),
            "arch.stl: the model is 59.1 units across (bounding box 58 x 10 x 5), but one tooth in millimetres is "
            "4 to 40 mm across: it looks like a full arch or several teeth (5 boundary loops, 5 components); cut out "
            "the one crown to design and load it alone");
}

TEST(Plausibility, HolesBesidesTheMarginAreListed) {
  EXPECT_EQ(tooth_plausibility_problem(grid_with_holes({{4, 4}}), "hole.stl"),
            "hole.stl: the surface has 2 boundary loops: the margin (the longest, 40 mm) and 1 hole (4 mm around); "
            "CrownLink needs one boundary loop, the margin: fill the holes in the scan software and load it again");
  EXPECT_EQ(tooth_plausibility_problem(grid_with_holes({{2, 2}, {6, 6}, {4, 7}}), "holes.stl"),
            "holes.stl: the surface has 4 boundary loops: the margin (the longest, 40 mm) and 3 holes (4 mm, 4 mm, "
            "4 mm around); CrownLink needs one boundary loop, the margin: fill the holes in the scan software and "
            "load it again");
  PlausibilityOptions lenient;
  lenient.require_one_loop = false;
  EXPECT_EQ(tooth_plausibility_problem(grid_with_holes({{4, 4}}), "hole.stl", lenient), "");
}

TEST(Plausibility, AClosedMeshHasNoMargin) {
  const std::string expected =
      "box.stl: the mesh is closed (no boundary loop), so it has no margin: CrownLink designs an open crown whose "
      "one boundary loop is the margin; cut the tooth at the margin line (remove its base) and load the open crown";
  EXPECT_EQ(tooth_plausibility_problem(test::box(Vec3(0, 0, 0), Vec3(10, 10, 10), 2), "box.stl"), expected);
  EXPECT_THROW(require_plausible_tooth(test::box(Vec3(0, 0, 0), Vec3(10, 10, 10), 2), "box.stl"), InputError);
  PlausibilityOptions closed_ok;
  closed_ok.require_margin = false;
  EXPECT_EQ(tooth_plausibility_problem(test::box(Vec3(0, 0, 0), Vec3(10, 10, 10), 2), "box.stl", closed_ok), "");
}

TEST(Plausibility, LoadToothRefusesEachClassWithTheSameMessage) {
  const std::string dir = test::temp_dir();
  const std::string metres = dir + "/metres.stl", closed = dir + "/closed.ply", holes = dir + "/holes.stl",
                    arch = dir + "/arch.stl";
  write_mesh(scaled(crown_like(), Vec3::Constant(0.001)), metres);
  write_mesh(test::box(Vec3(0, 0, 0), Vec3(10, 10, 10), 2), closed);
  write_mesh(grid_with_holes({{4, 4}}), holes);
  write_mesh(scaled(crown_like(), Vec3(6, 1, 1)), arch);  // one connected, elongated surface: 96 x 16 x 8
  EXPECT_EQ(load_error(metres),
            metres +
                ": the model is 0.024 units across (bounding box 0.016 x 0.016 x 0.008), but one tooth in "
                "millimetres is 4 to 40 mm across: it looks like metres; scale it by 1000 (to 24 mm) and load it "
                "again");
  EXPECT_EQ(load_error(closed),
            closed +
                ": the mesh is closed (no boundary loop), so it has no margin: CrownLink designs an open crown "
                "whose one boundary loop is the margin; cut the tooth at the margin line (remove its base) and "
                "load the open crown");
  EXPECT_EQ(load_error(holes),
            holes +
                ": the surface has 2 boundary loops: the margin (the longest, 40 mm) and 1 hole (4 mm around); "
                "CrownLink needs one boundary loop, the margin: fill the holes in the scan software and load it "
                "again");
  EXPECT_EQ(load_error(arch),
            arch +
                ": the model is 97.7 units across (bounding box 96 x 16 x 8), but one tooth in millimetres is 4 to "
                "40 mm across: it looks like a full arch or several teeth (1 boundary loop, 1 component); cut out "
                "the one crown to design and load it alone");
}

}  // namespace
}  // namespace crownlink
