#pragma once
/// @file renderer.h
/// OpenGL 3.3 core renderer of the viewer: lit smooth-shaded meshes with per-vertex colours (optionally
/// translucent, with a wireframe overlay), coloured lines (frame axes, boxes, lattices), round point
/// markers (landmarks) and screen-space circles (the brush under the cursor). Shaders are loaded at run
/// time from a folder (CROWNLINK_SHADER_DIR, or the environment variable of the same name).
///
/// All functions need a current GL context; construction does not (init() does the GL work), so the
/// owning struct can be created before the window.
#include <crownlink/viewer/camera.h>
#include <crownlink/viewer/mesh_arrays.h>

#include <glm/glm.hpp>

#include <optional>
#include <span>
#include <string>

namespace crownlink::viewer {

/// A compiled and linked GLSL program (move-only).
class ShaderProgram {
 public:
  ShaderProgram() = default;
  ~ShaderProgram();
  ShaderProgram(const ShaderProgram&) = delete;
  ShaderProgram& operator=(const ShaderProgram&) = delete;
  ShaderProgram(ShaderProgram&& other) noexcept;
  ShaderProgram& operator=(ShaderProgram&& other) noexcept;

  /// Compiles the two files and links them. @throws std::runtime_error with the GLSL log on failure.
  void load(const std::string& vertex_path, const std::string& fragment_path);
  void use() const;
  [[nodiscard]] int uniform(const char* name) const;
  [[nodiscard]] unsigned id() const { return program_; }

 private:
  unsigned program_ = 0;
};

/// A mesh on the GPU: positions, normals, RGBA colours and indices (move-only).
class GpuMesh {
 public:
  GpuMesh() = default;
  ~GpuMesh();
  GpuMesh(const GpuMesh&) = delete;
  GpuMesh& operator=(const GpuMesh&) = delete;
  GpuMesh(GpuMesh&& other) noexcept;
  GpuMesh& operator=(GpuMesh&& other) noexcept;

  /// Uploads all arrays (replaces any previous content). Normals and colours must match positions in
  /// size; missing colours default to light grey.
  void upload(const MeshArrays& arrays);
  /// Replaces positions and normals (same vertex count as uploaded).
  void update_geometry(std::span<const glm::vec3> positions, std::span<const glm::vec3> normals);
  /// Replaces the colours (same vertex count as uploaded).
  void update_colors(std::span<const glm::vec4> colors);

  [[nodiscard]] bool empty() const { return index_count_ == 0; }
  [[nodiscard]] int vertex_count() const { return vertex_count_; }
  [[nodiscard]] int index_count() const { return index_count_; }
  /// Binds and issues the draw call (the program is set by the caller).
  void draw_triangles() const;

 private:
  void release();
  unsigned vao_ = 0, vbo_pos_ = 0, vbo_nrm_ = 0, vbo_col_ = 0, ebo_ = 0;
  int vertex_count_ = 0;
  int index_count_ = 0;
};

/// How a mesh is drawn.
struct MeshStyle {
  float opacity = 1.0f;    ///< < 1: blended over what was drawn before
  bool wireframe = false;  ///< overlay the edges
  glm::vec4 wire_color{0.05f, 0.05f, 0.08f, 0.35f};
  bool hide_fill = false;  ///< draw the wireframe only
  /// A section: (a, b, c, d) keeps the points with a·x + b·y + c·z + d >= 0 and cuts the rest away
  /// (gl_ClipDistance); pick_mesh() takes the same plane.
  std::optional<glm::vec4> clip_plane;
};

/// One vertex of a line or point batch.
struct LineVertex {
  glm::vec3 position{0.0f};
  glm::vec4 color{1.0f};
};

/// The renderer. Draw calls use the camera given to begin_frame.
class Renderer {
 public:
  Renderer() = default;
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  /// Loads the shaders from `shader_dir` (mesh.vert/frag, line.vert/frag) and creates buffers.
  /// @throws std::runtime_error naming the file and the GLSL error.
  void init(const std::string& shader_dir);
  [[nodiscard]] bool ready() const { return ready_; }

  /// Clears the whole framebuffer (colour and depth) and sets the GL viewport to the camera's size with
  /// its lower-left corner at (x, y) framebuffer pixels (the 3D view between the panels).
  void begin_frame(const Camera& camera, const glm::vec4& clear_color, int x = 0, int y = 0);
  /// Draws a mesh. Translucent meshes write depth in a first pass so that only their front layer is
  /// blended (draw opaque meshes first).
  void draw_mesh(const GpuMesh& mesh, const MeshStyle& style);
  /// Draws GL_LINES (pairs of vertices) in world space.
  void draw_lines(std::span<const LineVertex> vertices, float width = 1.5f, bool depth_test = true);
  /// Draws round point markers of `size_px` pixels in world space.
  void draw_points(std::span<const LineVertex> points, float size_px, bool depth_test = false);
  /// Draws a circle in pixel coordinates (origin top-left), e.g. the brush around the cursor.
  void draw_screen_circle(const glm::vec2& center_px, float radius_px, const glm::vec4& color, float width = 1.5f,
                          int segments = 72);

 private:
  void draw_line_batch(std::span<const LineVertex> vertices, const glm::mat4& mvp, unsigned mode, float size,
                       bool round);
  ShaderProgram mesh_program_;
  ShaderProgram line_program_;
  unsigned line_vao_ = 0, line_vbo_ = 0;
  glm::mat4 view_{1.0f};
  glm::mat4 proj_{1.0f};
  bool ortho_ = false;
  int width_ = 1, height_ = 1;
  bool ready_ = false;
};

/// The shader folder: $CROWNLINK_SHADER_DIR when set, else the compiled-in CROWNLINK_SHADER_DIR.
std::string default_shader_dir();

}  // namespace crownlink::viewer
