// Numeric parameters out of their meaning, each refused with its exact message (the CLI prints it as
// its one line; the GUI shows it in its dialog): negative gaps, ranges with lo > hi, lattices of 0 or
// 200 cells, D larger than the tooth's box.
#include <crownlink/core/exceptions.h>
#include <crownlink/core/json.h>
#include <crownlink/design/design_params.h>
#include <crownlink/design/initial_abutment.h>

#include <gtest/gtest.h>

#include <functional>
#include <string>

namespace crownlink {
namespace {

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "(accepted)";
}

std::string params_error(const char* text) {
  return error_of([text] { (void)params_from_json(json::parse(text), {}, "p.json"); });
}

TEST(BadParams, EachOutOfMeaningValueHasItsExactMessage) {
  EXPECT_EQ(params_error(R"({"cement_gap": -0.05})"), "p.json: cement_gap must be between 0 and 0.5 mm, not -0.05");
  EXPECT_EQ(params_error(R"({"margin_band": -1})"), "p.json: margin_band must be between 0 and 5 mm, not -1");
  EXPECT_EQ(params_error(R"({"axial_range": [1.5, 1.0]})"),
            "p.json: axial_range is [1.5, 1]: its lower end must be below its upper end");
  EXPECT_EQ(params_error(R"({"occlusal_range": [-1, 2]})"), "p.json: occlusal_range must start above 0 mm, not at -1");
  EXPECT_EQ(params_error(R"({"crown_lattice": 0})"),
            "p.json: crown_lattice cells must each be between 1 and 40, not 0");
  EXPECT_EQ(params_error(R"({"local_lattice": [3, 200, 3]})"),
            "p.json: local_lattice cells must each be between 1 and 40, not 200");
  EXPECT_EQ(params_error(R"({"d_axial": 0})"), "p.json: d_axial must be above 0 and at most 4 mm, not 0");
  EXPECT_EQ(params_error(R"({"d_occlusion": 12})"), "p.json: d_occlusion must be above 0 and at most 5 mm, not 12");
  EXPECT_EQ(params_error(R"({"cement_gap": 0.05})"), "(accepted)");
}

TEST(BadParams, DLargerThanTheToothsBoxSaysWhatToChoose) {
  LocalBox box;
  box.min = Vec3(-1, -1.5, -0.5);
  box.max = Vec3(1, 1.5, 2.5);  // 2 x 3 x 3 mm
  EXPECT_EQ(error_of([&] { (void)abutment_scale(box, 2.5, 1.5, InitialScaling::Paper); }),
            "the tooth's box is 2 mm along X, not more than d_axial = 2.5 mm: the abutment would vanish; choose "
            "d_axial below 2 mm (or check the landmarks)");
  EXPECT_EQ(error_of([&] { (void)abutment_scale(box, 1.0, 4.0, InitialScaling::Paper); }),
            "the tooth's box is 3 mm along Z, not more than d_occlusion = 4 mm: the abutment would vanish; choose "
            "d_occlusion below 3 mm (or check the landmarks)");
  EXPECT_EQ(error_of([&] { (void)abutment_scale(box, 0.5, 1.0, InitialScaling::Paper); }), "(accepted)");
  // Per side, D is taken off each side's own distance from O: 1 mm to the sides along X, 1.5 along Y,
  // 2.5 to the top (the bottom, the margin's side, stays).
  EXPECT_EQ(error_of([&] { (void)abutment_scale(box, 1.2, 1.0, InitialScaling::PerSide); }),
            "the frame origin is within 1.2 mm of a side of the tooth's box along X: per-side scaling is "
            "impossible; check the landmarks or use \"initial_scaling\": \"paper\"");
  EXPECT_EQ(error_of([&] { (void)abutment_scale(box, 0.5, 2.5, InitialScaling::PerSide); }),
            "the frame origin is within 2.5 mm of a side of the tooth's box along Z: per-side scaling is "
            "impossible; check the landmarks or use \"initial_scaling\": \"paper\"");
  const AbutmentScale s = abutment_scale(box, 0.5, 2.0, InitialScaling::PerSide);
  EXPECT_DOUBLE_EQ(s.positive.x(), 0.5);  // 1 - 0.5 / 1
  EXPECT_DOUBLE_EQ(s.negative.y(), 1.0 - 0.5 / 1.5);
  EXPECT_DOUBLE_EQ(s.positive.z(), 1.0 - 2.0 / 2.5);
  EXPECT_DOUBLE_EQ(s.negative.z(), 1.0);
}

}  // namespace
}  // namespace crownlink
