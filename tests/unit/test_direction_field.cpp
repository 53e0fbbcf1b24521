// The smoothed normal field (geometry/direction_field.h): unit, the normals on a sphere, the same field at
// any resolution (the cluster path on fine meshes agrees with the plain diffusion), thin walls kept apart.
#include <crownlink/core/exceptions.h>
#include <crownlink/geometry/direction_field.h>
#include <crownlink/mesh/mesh_io.h>
#include <crownlink/mesh/mesh_topology.h>
#include <crownlink/mesh/refinement.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "test_helpers.h"

namespace crownlink {
namespace {

double angle_deg(const Vec3& a, const Vec3& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) * 180.0 / M_PI;
}

// The q-quantile of the angles between two fields over the first `count` vertices.
double angle_quantile(const std::vector<Vec3>& a, const std::vector<Vec3>& b, size_t count, double q) {
  std::vector<double> angles;
  for (size_t i = 0; i < count; ++i) angles.push_back(angle_deg(a[i], b[i]));
  std::sort(angles.begin(), angles.end());
  return angles[static_cast<size_t>(q * static_cast<double>(angles.size() - 1))];
}

TEST(DirectionField, OnASphereItIsTheNormalOnBothPaths) {
  const TriMesh sphere = test::icosphere(5.0, 4);
  const MeshTopology topology(sphere);
  DirectionFieldOptions plain, clustered;
  clustered.max_passes = 40;  // far fewer than the ~600 passes 4 mm needs here: the cluster path
  for (const DirectionFieldOptions& o : {plain, clustered}) {
    const std::vector<Vec3> field = smoothed_normal_field(sphere, topology, o);
    double worst = 0;
    for (size_t i = 0; i < field.size(); ++i) {
      EXPECT_NEAR(field[i].norm(), 1.0, 1e-12);
      worst = std::max(worst, angle_deg(field[i], sphere.vertices[i].normalized()));
    }
    EXPECT_LT(worst, 4.0) << "max_passes " << o.max_passes;  // measured 1.9 (plain) and 3.4 (clusters)
  }
}

TEST(DirectionField, TheClusterPathAgreesWithThePlainDiffusionOnTheMolar) {
  const TriMesh molar = read_mesh(test::asset_dir() + "/teeth/molar-16.stl").mesh;
  const MeshTopology topology(molar);
  const std::vector<Vec3> plain = smoothed_normal_field(molar, topology);  // 637 passes
  DirectionFieldOptions few;
  few.max_passes = 100;
  const std::vector<Vec3> clustered = smoothed_normal_field(molar, topology, few);
  // measured: median 1.7, 99th percentile 4.9 degrees
  EXPECT_LT(angle_quantile(plain, clustered, plain.size(), 0.5), 2.5);
  EXPECT_LT(angle_quantile(plain, clustered, plain.size(), 0.99), 6.0);
}

TEST(DirectionField, AFinerMeshOfTheSameSurfaceGetsTheSameField) {
  // Refined to 100k vertices the plain diffusion would need 4,400 passes; capped at 2,000 it smoothed over
  // 2.7 mm instead of 4 mm. The cluster path keeps 4 mm.
  const TriMesh molar = read_mesh(test::asset_dir() + "/teeth/molar-16.stl").mesh;
  const std::vector<Vec3> coarse = smoothed_normal_field(molar, MeshTopology(molar));
  const TriMesh fine = refine_longest_edges(molar, 100000).mesh;
  const std::vector<Vec3> refined = smoothed_normal_field(fine, MeshTopology(fine));
  // At the molar's own vertices, measured: median 2.4, 99th percentile 6.2 degrees (the capped plain
  // diffusion: 7.4 and 18.4; the uncapped one, 20x slower: 3.4 and 9.3).
  EXPECT_LT(angle_quantile(coarse, refined, coarse.size(), 0.5), 3.0);
  EXPECT_LT(angle_quantile(coarse, refined, coarse.size(), 0.99), 8.0);
}

TEST(DirectionField, TheTwoSidesOfAThinPlateStayApart) {
  // A 12 x 12 x 0.05 mm plate: thinner than a cluster cell, so top and bottom share cells but must not
  // share clusters; the field in the middle of each side points away from the other side.
  const TriMesh plate = test::box(Vec3(-6, -6, -0.025), Vec3(6, 6, 0.025), 60);
  const MeshTopology topology(plate);
  DirectionFieldOptions o;
  o.max_passes = 200;
  ASSERT_GT(o.length / std::sqrt(0.5 * o.max_passes), 0.05);  // the cell is thicker than the plate
  const std::vector<Vec3> field = smoothed_normal_field(plate, topology, o);
  int top = 0, bottom = 0;
  for (size_t i = 0; i < plate.vertices.size(); ++i) {
    const Vec3& p = plate.vertices[i];
    if (std::abs(p.x()) > 1.0 || std::abs(p.y()) > 1.0) continue;
    if (p.z() > 0) {
      EXPECT_GT(field[i].z(), 0.95);
      ++top;
    } else {
      EXPECT_LT(field[i].z(), -0.95);
      ++bottom;
    }
  }
  EXPECT_GT(top, 10);
  EXPECT_GT(bottom, 10);
}

TEST(DirectionField, AnEmptyMeshOrANonPositiveLengthIsAnInputError) {
  const TriMesh sphere = test::icosphere(1.0, 1);
  DirectionFieldOptions o;
  o.length = 0;
  EXPECT_THROW((void)smoothed_normal_field(sphere, MeshTopology(sphere), o), InputError);
  const TriMesh empty;
  EXPECT_THROW((void)smoothed_normal_field(empty, MeshTopology(empty)), InputError);
}

}  // namespace
}  // namespace crownlink
