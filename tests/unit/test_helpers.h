#pragma once
// Shared mesh builders and paths for the unit tests. Analytic shapes with known answers.
#include <crownlink/frame/regions.h>
#include <crownlink/mesh/mesh_topology.h>
#include <crownlink/mesh/self_intersection.h>
#include <crownlink/mesh/tri_mesh.h>

#include <string>
#include <vector>

namespace crownlink::test {

/// Closed icosphere of radius r centred at c, `subdivisions` loop-style refinements (0 = icosahedron,
/// 20 faces; each level multiplies faces by 4). Outward oriented.
TriMesh icosphere(double r, int subdivisions, const Vec3& c = Vec3::Zero());
/// Open upper hemisphere (z >= 0) of radius r: `rings` latitude rings, `segments` around. One boundary
/// loop of `segments` edges on z = 0. Outward oriented.
TriMesh hemisphere(double r, int rings, int segments);
/// hemisphere() whose rim (its boundary loop, z = 0) zigzags: rim vertex j at z = +amplitude for even j,
/// -amplitude for odd j (a scan's ragged gum line). `segments` even.
TriMesh jagged_rim_hemisphere(double r, int rings, int segments, double amplitude);
/// Closed axis-aligned box [min, max] split into `n` x `n` quads per face (2 triangles each). Outward.
TriMesh box(const Vec3& min, const Vec3& max, int n = 1);
/// Flat grid in z = 0 over [0, size]^2 with n x n quads; one boundary loop. Normals +z.
TriMesh grid(double size, int n);
/// Concatenates two meshes (no welding).
TriMesh concatenate(const TriMesh& a, const TriMesh& b);

/// A SelfIntersections no search returns (a pair of faces -1, truncated): passed to a function that
/// should overwrite it, so that a test sees when it does not.
SelfIntersections poisoned_crossings();
/// Every field of a and b equal (pairs, folds, faces, truncated).
bool same_crossings(const SelfIntersections& a, const SelfIntersections& b);

/// Concentric shells for the thickness loops: a crown hemisphere of radius crown_r (24 rings, 96
/// segments, open at z = 0) and the same mesh scaled about the origin to abutment_r (vertex i under
/// vertex i), so the thickness is crown_r − abutment_r. Labels: margin band below z = 1 mm, occlusal above
/// z = occlusal_above_z (none by default), axial otherwise; `fixed` marks the margin loop.
struct ConcentricShells {
  TriMesh crown, abutment;
  MeshTopology topology;
  RegionLabels labels;
  std::vector<char> fixed;
};
ConcentricShells concentric_shells(double crown_r, double abutment_r, double occlusal_above_z = 1e9);

/// assets/ in the source tree (compile-time path).
std::string asset_dir();
/// ../shared/teeth beside the source tree, or "" when absent (tests then GTEST_SKIP with a message).
std::string shared_teeth_dir();
/// A fresh empty temporary folder for the calling test (removed at exit by the OS's tmp policy).
std::string temp_dir();

}  // namespace crownlink::test
