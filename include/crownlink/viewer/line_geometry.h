#pragma once
/// @file line_geometry.h
/// Builders of line batches (GL_LINES vertex pairs) for the renderer: frame axes, an oriented box, a
/// lattice of control points. Pure functions on plain vectors.
#include <crownlink/viewer/renderer.h>

#include <glm/glm.hpp>

#include <cstdint>
#include <span>
#include <vector>

namespace crownlink::viewer {

/// An oriented frame in world space: origin and three unit axes.
struct FrameAxes {
  glm::vec3 origin{0.0f};
  glm::vec3 x{1.0f, 0.0f, 0.0f};
  glm::vec3 y{0.0f, 1.0f, 0.0f};
  glm::vec3 z{0.0f, 0.0f, 1.0f};
  /// World point of local coordinates l.
  [[nodiscard]] glm::vec3 to_world(const glm::vec3& l) const { return origin + l.x * x + l.y * y + l.z * z; }
};

/// One segment.
void append_segment(std::vector<LineVertex>& out, const glm::vec3& a, const glm::vec3& b, const glm::vec4& color);
/// The three axes from the origin, `length` long, red X, green Y, blue Z.
void append_axes(std::vector<LineVertex>& out, const FrameAxes& frame, float length);
/// The 12 edges of the box [lo, hi] given in the frame's local coordinates.
void append_box(std::vector<LineVertex>& out, const FrameAxes& frame, const glm::vec3& lo, const glm::vec3& hi,
                const glm::vec4& color);
/// The lines of a lattice of (nx+1)·(ny+1)·(nz+1) world points stored with x fastest:
/// index = i + (nx+1)·(j + (ny+1)·k). Points beyond the span are ignored.
void append_lattice(std::vector<LineVertex>& out, std::span<const glm::vec3> points, int nx, int ny, int nz,
                    const glm::vec4& color);
/// The section of a triangle mesh (`indices`: 3 per triangle) by the plane through `point` with normal
/// `normal`: one segment per triangle the plane crosses, each end coloured by interpolating `colors`
/// along its edge (one colour per position; when `colors` is shorter, `color` everywhere). An edge's
/// crossing is computed from its two ends in index order, so the triangles on either side of an edge
/// share their segment's end exactly; a corner on the plane counts as on its positive side. Triangles
/// with an out-of-range index are skipped. Returns the number of segments appended.
int append_plane_section(std::vector<LineVertex>& out, std::span<const glm::vec3> positions,
                         std::span<const std::uint32_t> indices, const glm::vec3& point, const glm::vec3& normal,
                         std::span<const glm::vec4> colors, const glm::vec4& color);
/// The undeformed lattice points of the box [lo, hi] in the frame (for display before any edit).
std::vector<glm::vec3> regular_lattice(const FrameAxes& frame, const glm::vec3& lo, const glm::vec3& hi, int nx, int ny,
                                       int nz);

}  // namespace crownlink::viewer
