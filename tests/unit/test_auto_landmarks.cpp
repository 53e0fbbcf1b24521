#include <crownlink/core/exceptions.h>
#include <crownlink/core/json.h>
#include <crownlink/frame/auto_landmarks.h>
#include <crownlink/frame/frame_report.h>
#include <crownlink/frame/tooth_frame.h>
#include <crownlink/mesh/mesh_io.h>
#include <crownlink/mesh/mesh_topology.h>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <random>

#include "test_helpers.h"
#include "test_helpers_frame.h"

using namespace crownlink;

namespace {

// A dome scaled per axis (an elliptic crown shell) rotated into an arbitrary pose.
TriMesh dome(const Vec3& scale, const Eigen::Matrix3d& R) {
  TriMesh m = test::hemisphere(1.0, 24, 96);
  for (Vec3& v : m.vertices) v = R * scale.cwiseProduct(v);
  return m;
}

double axis_angle(const Vec3& a, const Vec3& b) {  // angle between lines, degrees in [0, 90]
  const double d = test::angle_deg(a, b);
  return std::min(d, 180.0 - d);
}

struct Checked {
  AutoLandmarks al;
  ToothFrame tf;
};

// The properties every automatic frame must have.
Checked check_auto_frame(const TriMesh& m, double max_z_deg, const std::string& what) {
  const MeshTopology t(m);
  Checked c{auto_landmarks(m, t), {}};
  c.tf = build_frame(m, t, c.al.points);
  const LocalFrame& f = c.tf.frame;
  if (!t.boundary_loops().empty()) {
    const Vec3 away = (surface_centroid(m) - margin_centroid(m, t)).normalized();
    EXPECT_LT(test::angle_deg(f.z, away), max_z_deg) << what;
  }
  // A, B on opposite buccolingual sides of O, C, D on opposite mesiodistal sides.
  EXPECT_LT(f.to_local(c.al.points.A).x(), 0.0) << what;
  EXPECT_GT(f.to_local(c.al.points.B).x(), 0.0) << what;
  EXPECT_LT(f.to_local(c.al.points.C).y(), 0.0) << what;
  EXPECT_GT(f.to_local(c.al.points.D).y(), 0.0) << what;
  EXPECT_LT(axis_angle(f.x, c.al.buccolingual), 30.0) << what;
  EXPECT_TRUE(c.tf.origin_in_box) << what;
  EXPECT_FALSE(c.al.notes.empty()) << what;
  return c;
}

}  // namespace

TEST(AutoLandmarks, FlatPosteriorDomeInAnyPoseTakesTheLongerAxisAsBuccolingual) {
  std::mt19937_64 rng(21);
  for (int trial = 0; trial < 4; ++trial) {
    const Eigen::Matrix3d R = test::random_rotation(rng);
    const TriMesh m = dome({6.0, 5.0, 4.0}, R);  // 12 × 10 mm outline, 4 mm tall
    const Checked c = check_auto_frame(m, 2.0, "trial " + std::to_string(trial));
    EXPECT_LT(test::angle_deg(c.al.occlusal, R * Vec3::UnitZ()), 1e-6);
    EXPECT_EQ(c.al.kind, ToothKind::Posterior);
    // Symmetric heights: the cue is silent and the kind decides (with a note saying so).
    EXPECT_LT(axis_angle(c.al.buccolingual, R * Vec3::UnitX()), 1.0);
    bool told = false;
    for (const auto& n : c.al.notes) told = told || n.find("tooth kind decided") != std::string::npos;
    EXPECT_TRUE(told);
  }
}

TEST(AutoLandmarks, TallAnteriorDomeTakesTheShorterAxisAsBuccolingual) {
  const Eigen::Matrix3d R = Eigen::AngleAxisd(2.0, Vec3(1, -1, 0.5).normalized()).toRotationMatrix();
  const Checked c = check_auto_frame(dome({4.2, 3.5, 10.0}, R), 2.0, "tall dome");
  EXPECT_EQ(c.al.kind, ToothKind::Anterior);
  EXPECT_LT(axis_angle(c.al.buccolingual, R * Vec3::UnitY()), 1.0);
}

TEST(AutoLandmarks, LowerSidesAreBuccolingualWhateverTheirLength) {
  // A dome whose margin dips 1.5 mm on the ±y sides and rises on the ±x sides (the cervical line of a
  // real tooth rises proximally): y is buccolingual although x is the longer axis.
  TriMesh m = test::hemisphere(1.0, 24, 96);
  for (Vec3& v : m.vertices) {
    const double phi = std::atan2(v.y(), v.x());
    const double lift = 1.5 * std::cos(2 * phi) * (1.0 - v.z());  // ±1.5 mm at the margin, 0 at the pole
    v = Vec3(6.0 * v.x(), 5.0 * v.y(), 5.0 * v.z() + lift);
  }
  const Checked c = check_auto_frame(m, 5.0, "saddle margin");
  EXPECT_LT(axis_angle(c.al.buccolingual, Vec3::UnitY()), 1.0);
  EXPECT_GT(c.al.bl_score, 1.0);
}

TEST(AutoLandmarks, WithoutRefinementThePointsAreTheExtremeVertices) {
  const TriMesh m = dome({6.0, 5.0, 4.0}, Eigen::Matrix3d::Identity());
  AutoOptions o;
  o.refine = false;
  const AutoLandmarks al = auto_landmarks(m, MeshTopology(m), o);
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(al.points[i], al.seeds[i]);
    EXPECT_EQ(m.vertices[al.picks[i].vertex], al.points[i]);
  }
  EXPECT_GT(al.points.A.dot(al.buccolingual), al.points.B.dot(al.buccolingual));
  EXPECT_GT(al.points.D.dot(al.mesiodistal), al.points.C.dot(al.mesiodistal));
}

TEST(AutoLandmarks, AClosedMeshGetsTheShortestAxisAsItsGuessAndSaysSo) {
  // No margin loop to go by: the occlusal direction is the shortest principal axis, its sign arbitrary.
  std::mt19937_64 rng(7);
  const Eigen::Matrix3d R = test::random_rotation(rng);
  TriMesh m = test::icosphere(1.0, 4);
  for (Vec3& v : m.vertices) v = R * Vec3(6.0 * v.x(), 5.0 * v.y(), 4.0 * v.z());
  const AutoLandmarks al = auto_landmarks(m, MeshTopology(m));
  EXPECT_LT(axis_angle(al.occlusal, R.col(2)), 1.0);
  EXPECT_LT(axis_angle(al.buccolingual, R.col(0)), 1.0);  // the longer of the other two (a posterior crown)
  EXPECT_TRUE(std::any_of(al.notes.begin(), al.notes.end(), [](const std::string& n) {
    return n.find("no margin loop: the occlusal direction is a guess") != std::string::npos;
  }));
}

TEST(AutoLandmarks, EmptyMeshIsAnInputError) {
  EXPECT_THROW((void)auto_landmarks(TriMesh{}, MeshTopology{}), InputError);
}

TEST(AutoLandmarksRealCrowns, EveryCrownInItsOwnPoseAndRotated) {
  const auto crowns = test::shared_crowns();
  if (crowns.empty()) GTEST_SKIP() << "no real crowns: " << CROWNLINK_SHARED_DIR << "/teeth is absent";
  std::mt19937_64 rng(5);
  for (const std::string& path : crowns) {
    const TriMesh m0 = read_mesh(path).mesh;
    const Checked ref = check_auto_frame(m0, 20.0, path);
    for (int trial = 0; trial < 3; ++trial) {
      const Eigen::Matrix3d R = test::random_rotation(rng);
      const Checked c = check_auto_frame(test::transformed(m0, R, Vec3(10, -20, 5)), 20.0, path);
      // The decision does not depend on the pose.
      EXPECT_LT(test::angle_deg(c.al.occlusal, R * ref.al.occlusal), 0.1) << path;
      EXPECT_LT(axis_angle(c.al.buccolingual, R * ref.al.buccolingual), 0.1) << path;
      EXPECT_LT(test::angle_deg(c.tf.frame.z, R * ref.tf.frame.z), 1.0) << path;
    }
  }
}

TEST(AutoLandmarksRealCrowns, BuccolingualAxisMatchesTheVisualCheck) {
  // Decided by looking at occlusal and side views of each crown (docs/algorithms/frame.md): on the
  // library molar the buccolingual axis is the longer outline axis, on the incisor and the technician's
  // crown the shorter (the incisal edge and the central groove run along the longer one).
  const std::string dir = test::shared_teeth_dir();
  if (dir.empty()) GTEST_SKIP() << "no real crowns: " << CROWNLINK_SHARED_DIR << "/teeth is absent";
  for (const auto& [name, bl_is_longer] :
       std::vector<std::pair<std::string, bool>>{{"library-molar-16.stl", true},
                                                 {"library-incisor-11.stl", false},
                                                 {"technician-crown-1723719.ply", false}}) {
    const std::string path = dir + "/" + name;
    if (!std::filesystem::exists(path)) continue;
    const TriMesh m = read_mesh(path).mesh;
    const AutoLandmarks al = auto_landmarks(m, MeshTopology(m));
    EXPECT_EQ(al.bl_width > al.md_width, bl_is_longer) << name;
    EXPECT_GT(al.bl_score, 0.2) << name;
  }
}

TEST(AutoLandmarksBundled, SidecarAxesAgree) {
  const std::string dir = test::asset_dir() + "/teeth";
  std::vector<std::string> meshes;
  std::error_code ec;
  if (std::filesystem::is_directory(dir, ec))
    for (const auto& e : std::filesystem::directory_iterator(dir))
      if (e.path().extension() == ".stl" && std::filesystem::exists(sidecar_path(e.path().string())))
        meshes.push_back(e.path().string());
  if (meshes.empty()) GTEST_SKIP() << "no bundled teeth with sidecars in " << dir << " yet";
  for (const std::string& path : meshes) {
    const json::Value side = json::parse_file(sidecar_path(path));
    const json::Value* axes = side.find("axes");
    if (!axes) continue;
    const Vec3 occlusal = axes->at("occlusal").as_vec3("axes.occlusal").normalized();
    const TriMesh m = read_mesh(path).mesh;
    const MeshTopology t(m);
    const Checked c = check_auto_frame(m, 20.0, path);
    // The automatic occlusal direction within 10°. The frame's Z = AB × CD also tilts with the picks'
    // height differences (measured 16° on the bundled molar, 13° from its own sidecar seeds after SEF:
    // see docs/algorithms/frame.md), so it gets the 20° of the real crowns.
    EXPECT_LT(test::angle_deg(c.al.occlusal, occlusal), 10.0) << path;
    EXPECT_LT(test::angle_deg(c.tf.frame.z, occlusal), 20.0) << path;
    if (auto seeds = read_sidecar_landmarks(path)) {
      const FrameReport r = run_frame_step(m, t, *seeds);
      EXPECT_LT(test::angle_deg(r.frame.frame.z, occlusal), 20.0) << path << " (sidecar seeds)";
    }
  }
}
