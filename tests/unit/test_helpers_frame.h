#pragma once
// Mesh builders and helpers for the frame tests (curvature, SEF, frame, classification, auto landmarks).
#include <crownlink/mesh/tri_mesh.h>

#include <Eigen/Geometry>

#include <random>
#include <string>
#include <vector>

namespace crownlink::test {

/// test::grid(size, n) lifted by a Gaussian bump z = amplitude·exp(−|p − center|² / (2σ²)).
TriMesh bump_grid(double size, int n, double amplitude, double sigma, const Eigen::Vector2d& center);
/// test::box(min, max, n) without its bottom face (z = min.z): an open box-like shell whose single
/// boundary loop is the bottom rim.
TriMesh open_box(const Vec3& min, const Vec3& max, int n);
/// Every vertex p -> R·p + t.
TriMesh transformed(const TriMesh& mesh, const Eigen::Matrix3d& rotation, const Vec3& translation = Vec3::Zero());
/// A uniformly random rotation.
Eigen::Matrix3d random_rotation(std::mt19937_64& rng);
/// Angle between two directions in degrees.
double angle_deg(const Vec3& a, const Vec3& b);
/// The real crowns in test::shared_teeth_dir() (full paths), or empty when the folder is absent.
std::vector<std::string> shared_crowns();

}  // namespace crownlink::test
