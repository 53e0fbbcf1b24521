#pragma once
/// @file local_frame.h
/// The tooth's local coordinate system (paper Sec. 2): origin O and the right-handed orthonormal axes
/// X (buccolingual, along AB), Y = Z × X (mesiodistal) and Z (occlusal). Coordinates in mm.
#include <crownlink/mesh/tri_mesh.h>

namespace crownlink {

/// A rigid frame: world = origin + x*l.x + y*l.y + z*l.z for local coordinates l.
struct LocalFrame {
  Vec3 origin = Vec3::Zero();
  Vec3 x = Vec3::UnitX();
  Vec3 y = Vec3::UnitY();
  Vec3 z = Vec3::UnitZ();

  /// World point -> local coordinates (mm).
  [[nodiscard]] Vec3 to_local(const Vec3& p) const {
    const Vec3 d = p - origin;
    return {d.dot(x), d.dot(y), d.dot(z)};
  }
  /// Local coordinates -> world point.
  [[nodiscard]] Vec3 to_world(const Vec3& l) const { return origin + l.x() * x + l.y() * y + l.z() * z; }
  /// World direction -> local components.
  [[nodiscard]] Vec3 dir_to_local(const Vec3& d) const { return {d.dot(x), d.dot(y), d.dot(z)}; }
  /// Local direction -> world direction.
  [[nodiscard]] Vec3 dir_to_world(const Vec3& l) const { return l.x() * x + l.y() * y + l.z() * z; }
};

/// An axis-aligned box in local frame coordinates (mm).
struct LocalBox {
  Vec3 min = Vec3::Zero();
  Vec3 max = Vec3::Zero();
  [[nodiscard]] Vec3 extent() const { return max - min; }
};

}  // namespace crownlink
