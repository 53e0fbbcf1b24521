#include <crownlink/core/exceptions.h>
#include <crownlink/core/json.h>
#include <crownlink/frame/frame_report.h>
#include <crownlink/frame/landmarks.h>
#include <crownlink/mesh/mesh_topology.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <string>
#include <vector>

#include "test_helpers.h"
#include "test_helpers_frame.h"

using namespace crownlink;

namespace {
std::string write(const std::string& dir, const std::string& name, const std::string& text) {
  std::string path = dir + "/" + name;
  std::ofstream(path) << text;
  return path;
}
std::string error_of(const std::string& path) {
  try {
    (void)read_landmarks(path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}
}  // namespace

TEST(Landmarks, ReadsBothFormats) {
  const std::string dir = test::temp_dir();
  const Landmarks a = read_landmarks(write(dir, "l.json", R"({"A":[1,2,3],"B":[4,5,6],"C":[7,8,9],"D":[0,0,1.5]})"));
  EXPECT_EQ(a.A, Vec3(1, 2, 3));
  EXPECT_EQ(a.D, Vec3(0, 0, 1.5));
  const Landmarks b = read_landmarks(
      write(dir, "side.json",
            R"({"landmarks":{"A":[1,2,3],"B":[4,5,6],"C":[7,8,9],"D":[0,0,1.5]},"axes":{"occlusal":[0,0,1]}})"));
  for (int i = 0; i < 4; ++i) EXPECT_EQ(a[i], b[i]);
}

TEST(Landmarks, WrittenLandmarksReadBackExactly) {
  Landmarks l;
  l.A = Vec3(5.350090503692627, 1.578503966331482, 2.1747894287109375);
  l.B = Vec3(-1.0 / 3.0, 1e-17, -0.0);
  l.C = Vec3(0.1, 0.2, 0.3);
  l.D = Vec3(-12345.678, 2.5e-9, 7);
  const std::string path = write(test::temp_dir(), "written.json", json::dump(landmarks_to_json(l)));
  const Landmarks back = read_landmarks(path);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(back[i], l[i]) << Landmarks::name(i);
}

TEST(Landmarks, BadFilesNameTheProblem) {
  const std::string dir = test::temp_dir();
  EXPECT_NE(error_of(write(dir, "m.json", R"({"A":[1,2,3],"B":[4,5,6],"C":[7,8,9]})")).find("\"D\" is missing"),
            std::string::npos);
  EXPECT_NE(error_of(write(dir, "s.json", R"({"A":[1,2],"B":[4,5,6],"C":[7,8,9],"D":[1,1,1]})")).find("landmark A"),
            std::string::npos);
  EXPECT_NE(error_of(write(dir, "t.json", R"([1,2,3])")).find("must be a JSON object"), std::string::npos);
  EXPECT_NE(error_of(write(dir, "u.json", R"({"A":)")).find("u.json"), std::string::npos);
  EXPECT_NE(error_of(dir + "/absent.json").find("absent.json"), std::string::npos);
}

TEST(Landmarks, SidecarIsFoundBesideTheMesh) {
  const std::string dir = test::temp_dir();
  EXPECT_EQ(sidecar_path(dir + "/molar-16.stl"), dir + "/molar-16.json");
  EXPECT_FALSE(read_sidecar_landmarks(dir + "/molar-16.stl").has_value());
  write(dir, "molar-16.json", R"({"axes":{"occlusal":[0,0,1]}})");
  EXPECT_FALSE(read_sidecar_landmarks(dir + "/molar-16.stl").has_value());  // no "landmarks" member
  write(dir, "molar-16.json", R"({"landmarks":{"A":[1,0,0],"B":[-1,0,0],"C":[0,1,0],"D":[0,-1,0]}})");
  const auto l = read_sidecar_landmarks(dir + "/molar-16.stl");
  ASSERT_TRUE(l.has_value());
  EXPECT_EQ(l->B, Vec3(-1, 0, 0));
  write(dir, "molar-16.json", R"({"landmarks":{"A":[1,0,0]}})");
  EXPECT_THROW((void)read_sidecar_landmarks(dir + "/molar-16.stl"), InputError);
}

TEST(Landmarks, FrameJsonHasTheDesignFields) {
  const TriMesh m = test::hemisphere(5.0, 16, 64);
  const MeshTopology t(m);
  const double rr = std::sqrt(25.0 - 4.0);
  const Landmarks seeds{{rr, 0, 2}, {-rr, 0, 2}, {0, rr, 2}, {0, -rr, 2}};
  const FrameReport r = run_frame_step(m, t, seeds);
  const json::Value v = json::parse(json::dump(frame_to_json(r)));
  for (const char* name : {"A", "B", "C", "D"}) {
    const json::Value& l = v.at("landmarks").at(name);
    const int vertex = l.at("vertex").as_int();
    ASSERT_GE(vertex, 0);
    EXPECT_EQ(l.at("point").as_vec3(), m.vertices[vertex]);
    EXPECT_TRUE(l.at("seed").is_array());
    EXPECT_TRUE(l.at("gaussian_curvature").is_number());
  }
  const json::Value& f = v.at("frame");
  EXPECT_NEAR((f.at("z").as_vec3() - Vec3(0, 0, 1)).norm(), 0.0, 0.05);
  for (const char* k : {"origin", "x", "y", "bbox_min", "bbox_max"}) EXPECT_TRUE(f.at(k).is_array()) << k;
  const json::Value& g = v.at("regions");
  EXPECT_EQ(g.at("occlusal").as_int() + g.at("axial").as_int(), m.num_vertices());
  EXPECT_EQ(g.at("occlusal").as_int(), r.counts.occlusal);
  EXPECT_GT(g.at("margin").as_int(), 0);
  EXPECT_TRUE(v.at("notes").is_array());
}

TEST(Landmarks, FrameStepNotesPicksWhoseLinesMeetAtASharpAngle) {
  // AB and CD are picked across the tooth in two directions about 90 degrees apart; at 40 degrees the
  // step says so (the frame is still built), at 90 it does not.
  const TriMesh m = test::hemisphere(5.0, 16, 64);
  const MeshTopology t(m);
  const double rr = std::sqrt(25.0 - 4.0);
  auto notes_for = [&](double degrees) {
    const double a = degrees * M_PI / 180.0;
    const Vec3 c(rr * std::cos(a), rr * std::sin(a), 2);
    const Landmarks seeds{{rr, 0, 2}, {-rr, 0, 2}, c, Vec3(-c.x(), -c.y(), 2)};
    return run_frame_step(m, t, seeds).notes;
  };
  auto mentions_the_angle = [](const std::vector<std::string>& notes) {
    return std::any_of(notes.begin(), notes.end(),
                       [](const std::string& n) { return n.find("AB and CD meet at only") != std::string::npos; });
  };
  EXPECT_TRUE(mentions_the_angle(notes_for(40.0)));
  EXPECT_FALSE(mentions_the_angle(notes_for(90.0)));
}

TEST(Landmarks, FrameStepNamesTheBadSeed) {
  const TriMesh m = test::hemisphere(5.0, 16, 64);
  const MeshTopology t(m);
  const Landmarks seeds{{4.5, 0, 2}, {-4.5, 0, 2}, {0, 20, 2}, {0, -4.5, 2}};
  try {
    (void)run_frame_step(m, t, seeds);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("the seed for C is"), std::string::npos) << e.what();
  }
}
