#pragma once
/// @file offscreen.h
/// An offscreen colour + depth target for drawing the 3D view at a lower resolution and scaling it up
/// into the window (the app does so on software rasterizers while the camera or a drag moves). Needs a
/// current OpenGL 3.3 context; all GL objects are owned by the object.
namespace crownlink::viewer {

/// A framebuffer object with an RGBA8 colour and a 24-bit depth renderbuffer.
class OffscreenTarget {
 public:
  OffscreenTarget() = default;
  ~OffscreenTarget();
  OffscreenTarget(const OffscreenTarget&) = delete;
  OffscreenTarget& operator=(const OffscreenTarget&) = delete;

  /// (Re)allocates the buffers when the size changed, binds the target for drawing and sets the
  /// viewport to all of it. Returns false (and binds nothing) if the framebuffer is incomplete.
  bool bind(int width, int height);
  /// Scales the target's contents (linear filtering) into the rectangle (x, y, width, height) of the
  /// default framebuffer (GL coordinates, origin bottom-left) and leaves the default framebuffer bound.
  void blit_to_window(int x, int y, int width, int height) const;
  [[nodiscard]] int width() const { return width_; }
  [[nodiscard]] int height() const { return height_; }

 private:
  void release();
  unsigned fbo_ = 0, color_ = 0, depth_ = 0;
  int width_ = 0, height_ = 0;
};

}  // namespace crownlink::viewer
