#pragma once
/// @file camera.h
/// The viewer's camera: an orbit camera around a target point, with perspective or orthographic
/// projection, trackball orbit, pan, zoom toward the cursor, fit-to-view and standard dental views
/// aligned with the tooth's anatomical directions. Pure math (GLM), no GL calls, so it is unit-tested
/// without a window.
///
/// Pixel convention: (0, 0) is the top-left corner of the viewport, x grows to the right, y grows
/// downward, and the viewport is `width` × `height` pixels (framebuffer pixels, i.e. already multiplied by
/// the HiDPI content scale). Pixel coordinates are continuous: the centre of the viewport is (w/2, h/2).
#include <glm/glm.hpp>
#include <glm/gtc/quaternion.hpp>

namespace crownlink::viewer {

/// A ray in world coordinates; `direction` has unit length.
struct Ray {
  glm::vec3 origin{0.0f};
  glm::vec3 direction{0.0f, 0.0f, -1.0f};
  /// The point origin + t·direction.
  [[nodiscard]] glm::vec3 at(float t) const { return origin + t * direction; }
};

/// Projection of the camera.
enum class Projection { Perspective, Orthographic };

/// The standard dental views: where the eye is relative to the tooth.
enum class StandardView {
  Occlusal,  ///< looking down onto the occlusal surface (lingual at the top of the screen)
  Buccal,    ///< from the buccal side, occlusal up
  Lingual,   ///< from the lingual side, occlusal up
  Mesial,    ///< from the mesial side, occlusal up
  Distal,    ///< from the distal side, occlusal up
};

/// The anatomical directions of a tooth, in world coordinates, that the standard views align with.
/// The app fills it from the tooth's local frame (Z occlusal, X buccal→lingual, ±Y distal depending on
/// where the mesial contact is). The vectors need not be exactly orthonormal: `occlusal` is kept, the
/// others are orthogonalised against it.
struct ViewFrame {
  glm::vec3 center{0.0f};                ///< the point the views look at (e.g. the box centre)
  glm::vec3 occlusal{0.0f, 0.0f, 1.0f};  ///< gingival → occlusal
  glm::vec3 lingual{1.0f, 0.0f, 0.0f};   ///< buccal → lingual
  glm::vec3 distal{0.0f, 1.0f, 0.0f};    ///< mesial → distal
};

/// Orbit camera. The eye sits at `distance` from `target`, oriented by a unit quaternion (camera space →
/// world space; the camera looks along its −Z). The orthographic view shows the same extent at the target
/// as the perspective one, so switching projection keeps the tooth's size on screen.
class Camera {
 public:
  Camera();

  // ---- state -------------------------------------------------------------------------------------
  /// Sets the viewport size in pixels (clamped to at least 1×1).
  void set_viewport(int width, int height);
  [[nodiscard]] int width() const { return width_; }
  [[nodiscard]] int height() const { return height_; }

  void set_projection(Projection p) { projection_ = p; }
  [[nodiscard]] Projection projection() const { return projection_; }
  /// Vertical field of view of the perspective projection (radians; fixed at 30°).
  [[nodiscard]] float fov_y() const { return fov_y_; }

  [[nodiscard]] const glm::vec3& target() const { return target_; }
  [[nodiscard]] float distance() const { return distance_; }
  [[nodiscard]] const glm::quat& orientation() const { return orientation_; }
  /// Places the camera directly: target, eye distance and orientation (normalised).
  void set_pose(const glm::vec3& target, float distance, const glm::quat& orientation);

  /// Radius (world units) of the scene around the target; near and far planes are derived from it.
  void set_scene_radius(float r);
  [[nodiscard]] float scene_radius() const { return scene_radius_; }

  // ---- derived -----------------------------------------------------------------------------------
  [[nodiscard]] glm::vec3 eye() const;
  [[nodiscard]] glm::vec3 forward() const;  ///< unit view direction (eye → target)
  [[nodiscard]] glm::vec3 up() const;       ///< unit screen-up direction in world space
  [[nodiscard]] glm::vec3 right() const;    ///< unit screen-right direction in world space
  [[nodiscard]] glm::mat4 view_matrix() const;
  [[nodiscard]] glm::mat4 projection_matrix() const;
  [[nodiscard]] float near_plane() const;
  [[nodiscard]] float far_plane() const;
  /// World units per pixel at the depth of the target (used by pan and by screen-sized markers).
  [[nodiscard]] float world_per_pixel() const;
  /// World units per pixel at a given point (its depth along the view direction).
  [[nodiscard]] float world_per_pixel_at(const glm::vec3& p) const;

  // ---- conversions -------------------------------------------------------------------------------
  /// The ray through pixel (x, y) (continuous pixel coordinates, origin top-left). It starts on the near
  /// plane; for the orthographic projection all rays are parallel to forward().
  [[nodiscard]] Ray ray_from_pixel(float x, float y) const;
  /// Projects a world point to pixel coordinates (x, y) and depth in [0, 1] (z; outside means clipped).
  [[nodiscard]] glm::vec3 project(const glm::vec3& world) const;

  // ---- interaction -------------------------------------------------------------------------------
  /// Trackball orbit about the target by a mouse drag of (dx, dy) pixels: dragging right turns the scene
  /// right, dragging down tips it toward the viewer. The target and the distance are unchanged.
  void orbit(float dx_pixels, float dy_pixels);
  /// Moves the target (and the eye with it) so that the scene follows the cursor by (dx, dy) pixels.
  void pan(float dx_pixels, float dy_pixels);
  /// Zooms by `factor` (< 1 moves closer) keeping the point under pixel (x, y) at the target's depth
  /// fixed on screen. The distance is clamped to a range derived from the scene radius.
  void zoom_at(float x, float y, float factor);
  /// The zoom factor for a number of mouse-wheel steps (positive = zoom in).
  [[nodiscard]] static float wheel_factor(float steps);
  /// Centres on a sphere and sets the distance so that it fills the view with a small margin.
  /// Keeps the orientation.
  void fit(const glm::vec3& center, float radius);
  /// Turns to a standard view of the tooth, looking at frame.center (keeps the distance).
  void set_standard_view(StandardView view, const ViewFrame& frame);

  /// The orientation (camera → world) of a standard view for a frame.
  [[nodiscard]] static glm::quat standard_orientation(StandardView view, const ViewFrame& frame);

 private:
  int width_ = 1280;
  int height_ = 800;
  Projection projection_ = Projection::Perspective;
  float fov_y_ = glm::radians(30.0f);
  glm::vec3 target_{0.0f};
  float distance_ = 50.0f;
  glm::quat orientation_{1.0f, 0.0f, 0.0f, 0.0f};
  float scene_radius_ = 10.0f;
  float rotate_speed_ = 0.01f;  ///< radians per pixel
};

/// A readable name of a standard view ("Occlusal", ...).
const char* to_string(StandardView view);

}  // namespace crownlink::viewer
