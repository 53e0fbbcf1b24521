// The params and edits files: defaults, round trips and every documented error.
#include <crownlink/core/exceptions.h>
#include <crownlink/design/design_params.h>
#include <crownlink/design/edits.h>

#include <gtest/gtest.h>

using namespace crownlink;

namespace {
std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(DesignParams, DefaultsAreThePapers) {
  const DesignParams p;
  EXPECT_DOUBLE_EQ(p.ranges.axial.lo, 1.0);
  EXPECT_DOUBLE_EQ(p.ranges.axial.hi, 1.5);
  EXPECT_DOUBLE_EQ(p.ranges.occlusal.lo, 1.5);
  EXPECT_DOUBLE_EQ(p.ranges.occlusal.hi, 2.0);
  EXPECT_DOUBLE_EQ(p.cement_gap, 0.05);
  EXPECT_DOUBLE_EQ(p.d_axial, 1.25);
  EXPECT_DOUBLE_EQ(p.d_occlusion, 1.75);
  EXPECT_EQ(p.crown_lattice, (std::array<int, 3>{10, 10, 10}));
  EXPECT_EQ(p.local_lattice, (std::array<int, 3>{5, 5, 5}));
  EXPECT_DOUBLE_EQ(p.steep_occlusal_angle, 180.0);  // the paper's box classification alone
  EXPECT_DOUBLE_EQ(p.transition_band, 0.0);         // no boundary band judged apart
  EXPECT_FALSE(p.path_of_insertion);                // the paper's abutment, undercuts and all
  EXPECT_NO_THROW(p.validate());
}

TEST(DesignParams, JsonRoundTrip) {
  DesignParams p;
  p.d_axial = 1.2;
  p.linkage = LinkageMode::Proportional;
  p.loop = LoopVariant::Paper;
  p.local_lattice = {6, 7, 8};
  p.steep_occlusal_angle = 60.0;
  p.transition_band = 1.0;
  p.path_of_insertion = true;
  p.insertion_taper = 3.0;
  const DesignParams q = params_from_json(params_to_json(p));
  EXPECT_TRUE(q.path_of_insertion);
  EXPECT_DOUBLE_EQ(q.insertion_taper, 3.0);
  EXPECT_DOUBLE_EQ(q.steep_occlusal_angle, 60.0);
  EXPECT_DOUBLE_EQ(q.transition_band, 1.0);
  const ClassifyOptions co = classify_options(q);
  EXPECT_DOUBLE_EQ(co.steep_occlusal_angle, 60.0);
  EXPECT_DOUBLE_EQ(co.transition_band, 1.0);
  EXPECT_DOUBLE_EQ(co.margin_band, q.margin_band);
  EXPECT_EQ(json::dump(params_to_json(p)), json::dump(params_to_json(q)));
}

TEST(DesignParams, TheParamsOurLoopDoesNotReadAreNamedAndWarnedOfOnlyWhenSet) {
  using Keys = std::vector<std::string>;
  DesignParams p;  // the defaults: our loop, the offset initial abutment, no path of insertion
  EXPECT_EQ(params_without_effect(p),
            (Keys{"d_axial", "d_occlusion", "smoothing_iterations", "local_lattice", "linkage", "insertion_taper"}));
  EXPECT_EQ(params_without_effect_warning(p), "") << "the defaults are no one's choice: nothing to warn of";
  p.initial_scaling = InitialScaling::PerSide;  // its margin line comes from D
  EXPECT_EQ(params_without_effect(p), (Keys{"smoothing_iterations", "local_lattice", "linkage", "insertion_taper"}));
  p.path_of_insertion = true;
  EXPECT_EQ(params_without_effect(p), (Keys{"smoothing_iterations", "local_lattice", "linkage"}));
  p.loop = LoopVariant::Paper;  // the paper's loop reads every one of them
  EXPECT_EQ(params_without_effect(p), Keys{});
  p.d_axial = 1.21;
  p.linkage = LinkageMode::None;
  EXPECT_EQ(params_without_effect_warning(p), "");

  DesignParams q;
  q.d_axial = 1.21;
  EXPECT_EQ(params_without_effect_warning(q),
            "params: d_axial 1.21 does not change the design with \"loop\": \"crownlink\", which places the "
            "abutment from the crown and the thickness ranges (it sets the paper's loop, \"loop\": \"paper\")");
  q.linkage = LinkageMode::None;
  q.local_lattice = {3, 3, 3};
  q.insertion_taper = 3;
  EXPECT_EQ(params_without_effect_warning(q),
            "params: d_axial 1.21, local_lattice [3,3,3], linkage \"none\" do not change the design with \"loop\": "
            "\"crownlink\", which places the abutment from the crown and the thickness ranges (they set the paper's "
            "loop, \"loop\": \"paper\"); insertion_taper 3 does nothing without \"path_of_insertion\": true");
  q = DesignParams{};
  q.insertion_taper = 2.5;
  EXPECT_EQ(params_without_effect_warning(q),
            "params: insertion_taper 2.5 does nothing without \"path_of_insertion\": true");
  q.path_of_insertion = true;
  EXPECT_EQ(params_without_effect_warning(q), "");
}

TEST(DesignParams, EveryRangesEndsAreAccepted) {
  const DesignParams p = params_from_json(json::parse(
      R"({"axial_range": [0.5, 10], "d_axial": 4, "d_occlusion": 5, "margin_band": 5, "transition_band": 5,
          "cement_gap": 0.5, "smoothing_iterations": 1000, "max_iterations": 0, "max_abutment_reduction": 5,
          "brush_falloff_exponent": 10, "steep_occlusal_angle": 180, "insertion_taper": 15})"));
  EXPECT_DOUBLE_EQ(p.ranges.axial.hi, 10.0);
  EXPECT_DOUBLE_EQ(p.d_axial, 4.0);
  EXPECT_DOUBLE_EQ(p.cement_gap, 0.5);
  EXPECT_EQ(p.abutment_smoothing_iterations, 1000);
  EXPECT_EQ(p.max_iterations, 0);
  EXPECT_DOUBLE_EQ(p.insertion_taper, 15.0);
}

TEST(DesignParams, BadValuesNameTheParameter) {
  EXPECT_NE(error_of([] { params_from_json(json::parse(R"({"cement_gap": -0.05})")); }).find("cement_gap"),
            std::string::npos);
  EXPECT_NE(
      error_of([] { params_from_json(json::parse(R"({"axial_range": [1.5, 1.0]})")); }).find("lower end must be below"),
      std::string::npos);
  EXPECT_NE(error_of([] { params_from_json(json::parse(R"({"crown_lattice": 0})")); }).find("between 1 and 40"),
            std::string::npos);
  EXPECT_NE(error_of([] { params_from_json(json::parse(R"({"local_lattice": 200})")); }).find("between 1 and 40"),
            std::string::npos);
  EXPECT_NE(error_of([] { params_from_json(json::parse(R"({"dx": 1})")); }).find("unknown parameter \"dx\""),
            std::string::npos);
  EXPECT_NE(error_of([] {
              params_from_json(json::parse(R"({"linkage": "rigid"})"));
            }).find("\"none\", \"proportional\" or \"limited\""),
            std::string::npos);
  EXPECT_NE(error_of([] { params_from_json(json::parse(R"([1])")); }).find("JSON object"), std::string::npos);
  // Each remaining documented range and spelling, by its message.
  const std::pair<const char*, const char*> refused[] = {
      {R"({"axial_range": [1.0, 12]})", "axial_range ends at 12 mm: more than 10 mm is not a crown"},
      {R"({"occlusal_range": [1.5]})", "must be [lo, hi] in mm"},
      {R"({"smoothing_iterations": 1001})", "smoothing_iterations must be between 0 and 1000, not 1001"},
      {R"({"max_iterations": -1})", "max_iterations must be between 0 and 1000, not -1"},
      {R"({"max_abutment_reduction": 5.5})", "max_abutment_reduction must be between 0 and 5 mm"},
      {R"({"brush_falloff_exponent": 0})", "brush_falloff_exponent must be in (0, 10]"},
      {R"({"d_axial": 4.5})", "d_axial must be above 0 and at most 4 mm"},
      {R"({"d_occlusion": 0})", "d_occlusion must be above 0 and at most 5 mm"},
      {R"({"margin_band": 6})", "margin_band must be between 0 and 5 mm"},
      {R"({"cement_gap": 0.6})", "cement_gap must be between 0 and 0.5 mm"},
      {R"({"loop": "fast"})", "\"paper\" or \"crownlink\""},
      {R"({"initial_scaling": "shrink"})", "\"paper\", \"per-side\" or \"offset\""},
  };
  for (const auto& [text, message] : refused) {
    const std::string json_text = text;  // a copy: Clang 14 (clang-tidy) cannot capture a structured binding
    EXPECT_NE(error_of([&json_text] { params_from_json(json::parse(json_text)); }).find(message), std::string::npos)
        << text;
  }
  EXPECT_NE(error_of([] {
              params_from_json(json::parse(R"({"transition_band": -1})"));
            }).find("transition_band must be between 0 and 5"),
            std::string::npos);
  EXPECT_NE(error_of([] {
              params_from_json(json::parse(R"({"steep_occlusal_angle": 0})"));
            }).find("steep_occlusal_angle must be above 0"),
            std::string::npos);
  EXPECT_NE(error_of([] { params_from_json(json::parse(R"({"steep_occlusal_angle": 270})")); }).find("at most 180"),
            std::string::npos);
  EXPECT_NE(error_of([] {
              params_from_json(json::parse(R"({"insertion_taper": 20})"));
            }).find("insertion_taper must be between 0 and 15"),
            std::string::npos);
  EXPECT_NE(error_of([] { params_from_json(json::parse(R"({"path_of_insertion": 1})")); }).find("path_of_insertion"),
            std::string::npos);
}

TEST(Edits, StandardEditsParse) {
  const auto edits = edits_from_json(json::parse(
      R"([{"at":"A","normal":0.5},{"at":"occlusal","normal":0.4},{"at":"C","normal":-0.4},{"at":"D","normal":0.3,"radius":1.5}])"));
  ASSERT_EQ(edits.size(), 4u);
  EXPECT_EQ(edits[0].anchor, Edit::Anchor::Landmark);
  EXPECT_EQ(edits[0].landmark, 'A');
  EXPECT_DOUBLE_EQ(edits[0].normal, 0.5);
  EXPECT_EQ(edits[1].anchor, Edit::Anchor::Occlusal);
  EXPECT_DOUBLE_EQ(edits[3].radius, 1.5);
  EXPECT_EQ(json::dump(edits_to_json(edits)), json::dump(edits_to_json(edits_from_json(edits_to_json(edits)))));
}

TEST(Edits, TheLimitsThemselvesAreAllowed) {
  // 5 mm along the normal or as a move, and a 10 mm brush, are the largest edits the file may hold.
  const auto edits = edits_from_json(
      json::parse(R"([{"at":"A","normal":-5},{"at":"B","move":[0,3,4]},{"at":"C","normal":1,"radius":10}])"));
  ASSERT_EQ(edits.size(), 3u);
  EXPECT_DOUBLE_EQ(edits[0].normal, -5.0);
  EXPECT_DOUBLE_EQ(edits[1].move.norm(), 5.0);
  EXPECT_DOUBLE_EQ(edits[2].radius, 10.0);
}

TEST(Edits, MoveInLocalFrameAndPointAnchor) {
  const auto edits = edits_from_json(json::parse(R"([{"at":[1,2,3],"move":[0,0,0.3],"frame":"local"}])"));
  ASSERT_EQ(edits.size(), 1u);
  EXPECT_EQ(edits[0].anchor, Edit::Anchor::Point);
  EXPECT_EQ(edits[0].point, Vec3(1, 2, 3));
  EXPECT_TRUE(edits[0].move_in_local_frame);
}

TEST(Edits, EveryErrorSaysWhichEditAndWhat) {
  EXPECT_NE(error_of([] {
              edits_from_json(json::parse(R"([{"at":"E","normal":0.5}])"));
            }).find("edits[0].at: unknown landmark \"E\""),
            std::string::npos);
  EXPECT_NE(error_of([] { edits_from_json(json::parse(R"([{"at":"A"}])")); }).find("exactly one of"),
            std::string::npos);
  EXPECT_NE(error_of([] {
              edits_from_json(json::parse(R"([{"at":"A","normal":0.5,"move":[0,0,1]}])"));
            }).find("exactly one of"),
            std::string::npos);
  EXPECT_NE(error_of([] { edits_from_json(json::parse(R"([{"at":"A","normal":50}])")); }).find("beyond"),
            std::string::npos);
  EXPECT_NE(error_of([] { edits_from_json(json::parse(R"([{"at":"A","normal":0.5,"radius":-1}])")); }).find("radius"),
            std::string::npos);
  EXPECT_NE(error_of([] {
              edits_from_json(json::parse(R"([{"at":"A","normal":0.5,"colour":1}])"));
            }).find("unknown key \"colour\""),
            std::string::npos);
  EXPECT_NE(error_of([] {
              edits_from_json(json::parse(R"([{"at":"A","normal":0.5},{"at":"B","move":[0,3,4.01]}])"));
            }).find("edits[1].move: longer than 5 mm"),
            std::string::npos);
  EXPECT_NE(error_of([] {
              edits_from_json(json::parse(R"([{"at":"A","normal":0.5,"frame":"local"}])"));
            }).find("edits[0].frame only applies to \"move\""),
            std::string::npos);
  EXPECT_NE(error_of([] { edits_from_json(json::parse(R"([{"at":3,"normal":0.5}])")); }).find("edits[0].at must be"),
            std::string::npos);
  EXPECT_NE(error_of([] {
              edits_from_json(json::parse(R"([{"at":"A","normal":0.5},7])"));
            }).find("edits[1]: each edit is an object"),
            std::string::npos);
  EXPECT_NE(error_of([] {
              edits_from_json(json::parse(R"([{"at":"A","normal":0.5,"radius":10.5}])"));
            }).find("between 0 and 10 mm"),
            std::string::npos);
  EXPECT_NE(error_of([] { edits_from_json(json::parse(R"({"at":"A"})")); }).find("JSON list"), std::string::npos);
  EXPECT_NE(error_of([] {
              edits_from_json(json::parse(R"([{"at":"A","move":[0,0,1],"frame":"global"}])"));
            }).find("\"local\" or \"world\""),
            std::string::npos);
}
