#include "test_helpers_frame.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numbers>

#include "test_helpers.h"

namespace crownlink::test {

TriMesh bump_grid(double size, int n, double amplitude, double sigma, const Eigen::Vector2d& center) {
  TriMesh m = grid(size, n);
  for (Vec3& v : m.vertices) {
    const double r2 = (Eigen::Vector2d(v.x(), v.y()) - center).squaredNorm();
    v.z() = amplitude * std::exp(-r2 / (2.0 * sigma * sigma));
  }
  return m;
}

TriMesh open_box(const Vec3& min, const Vec3& max, int n) {
  TriMesh closed = box(min, max, n);
  TriMesh m;
  m.vertices = closed.vertices;
  for (const Triangle& f : closed.faces) {
    bool bottom = true;
    for (int c : f) bottom = bottom && closed.vertices[c].z() == min.z();
    if (!bottom) m.faces.push_back(f);
  }
  // Drop the vertices only the bottom face used (its interior) and renumber.
  std::vector<int> remap(m.vertices.size(), -1);
  TriMesh out;
  for (Triangle f : m.faces) {
    for (int& c : f) {
      if (remap[c] < 0) {
        remap[c] = out.num_vertices();
        out.vertices.push_back(m.vertices[c]);
      }
      c = remap[c];
    }
    out.faces.push_back(f);
  }
  return out;
}

TriMesh transformed(const TriMesh& mesh, const Eigen::Matrix3d& rotation, const Vec3& translation) {
  TriMesh m = mesh;
  for (Vec3& v : m.vertices) v = rotation * v + translation;
  return m;
}

Eigen::Matrix3d random_rotation(std::mt19937_64& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::Quaterniond q(normal(rng), normal(rng), normal(rng), normal(rng));
  return q.normalized().toRotationMatrix();
}

double angle_deg(const Vec3& a, const Vec3& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) * 180.0 / std::numbers::pi;
}

std::vector<std::string> shared_crowns() {
  std::vector<std::string> out;
  const std::string dir = shared_teeth_dir();
  if (dir.empty()) return out;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    const std::string ext = e.path().extension().string();
    if (ext == ".stl" || ext == ".ply" || ext == ".obj") out.push_back(e.path().string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace crownlink::test
