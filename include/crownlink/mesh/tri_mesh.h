#pragma once
/// @file tri_mesh.h
/// The triangle mesh every algorithm of the core library works on: plain arrays, millimetres.
#include <Eigen/Core>
#include <Eigen/Geometry>  // cross products on Vec3 everywhere

#include <array>
#include <vector>

namespace crownlink {

using Vec3 = Eigen::Vector3d;
/// Three vertex indices, counter-clockwise seen from outside (outward normal by the right-hand rule).
using Triangle = std::array<int, 3>;

/// An indexed triangle mesh: #V vertex positions (mm) and #F triangles indexing them.
struct TriMesh {
  std::vector<Vec3> vertices;   ///< #V positions in mm
  std::vector<Triangle> faces;  ///< #F triangles, indices into vertices

  [[nodiscard]] int num_vertices() const { return static_cast<int>(vertices.size()); }
  [[nodiscard]] int num_faces() const { return static_cast<int>(faces.size()); }
  [[nodiscard]] bool empty() const { return faces.empty(); }
};

}  // namespace crownlink
