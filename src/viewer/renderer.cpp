#include <crownlink/viewer/renderer.h>

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/type_ptr.hpp>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <utility>
#include <vector>

#include "gl.h"

namespace crownlink::viewer {

namespace {

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot open shader " + path + " (set CROWNLINK_SHADER_DIR to the shaders folder)");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

GLuint compile(GLenum type, const std::string& source, const std::string& path) {
  const GLuint sh = glCreateShader(type);
  const char* src = source.c_str();
  glShaderSource(sh, 1, &src, nullptr);
  glCompileShader(sh);
  GLint ok = 0;
  glGetShaderiv(sh, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    GLint len = 0;
    glGetShaderiv(sh, GL_INFO_LOG_LENGTH, &len);
    std::string log(static_cast<std::size_t>(std::max(len, 1)), '\0');
    glGetShaderInfoLog(sh, len, nullptr, log.data());
    glDeleteShader(sh);
    throw std::runtime_error("shader " + path + " does not compile: " + log);
  }
  return sh;
}

}  // namespace

// ---- ShaderProgram --------------------------------------------------------------------------------------

ShaderProgram::~ShaderProgram() {
  if (program_ != 0) glDeleteProgram(program_);
}

ShaderProgram::ShaderProgram(ShaderProgram&& other) noexcept : program_(std::exchange(other.program_, 0)) {}

ShaderProgram& ShaderProgram::operator=(ShaderProgram&& other) noexcept {
  if (this != &other) {
    if (program_ != 0) glDeleteProgram(program_);
    program_ = std::exchange(other.program_, 0);
  }
  return *this;
}

void ShaderProgram::load(const std::string& vertex_path, const std::string& fragment_path) {
  const GLuint vs = compile(GL_VERTEX_SHADER, read_text(vertex_path), vertex_path);
  GLuint fs = 0;
  try {
    fs = compile(GL_FRAGMENT_SHADER, read_text(fragment_path), fragment_path);
  } catch (...) {
    glDeleteShader(vs);
    throw;
  }
  const GLuint prog = glCreateProgram();
  glAttachShader(prog, vs);
  glAttachShader(prog, fs);
  glLinkProgram(prog);
  glDeleteShader(vs);
  glDeleteShader(fs);
  GLint ok = 0;
  glGetProgramiv(prog, GL_LINK_STATUS, &ok);
  if (!ok) {
    GLint len = 0;
    glGetProgramiv(prog, GL_INFO_LOG_LENGTH, &len);
    std::string log(static_cast<std::size_t>(std::max(len, 1)), '\0');
    glGetProgramInfoLog(prog, len, nullptr, log.data());
    glDeleteProgram(prog);
    throw std::runtime_error("shaders " + vertex_path + " + " + fragment_path + " do not link: " + log);
  }
  if (program_ != 0) glDeleteProgram(program_);
  program_ = prog;
}

void ShaderProgram::use() const {
  glUseProgram(program_);
}
int ShaderProgram::uniform(const char* name) const {
  return glGetUniformLocation(program_, name);
}

// ---- GpuMesh -------------------------------------------------------------------------------------------

GpuMesh::~GpuMesh() {
  release();
}

GpuMesh::GpuMesh(GpuMesh&& other) noexcept
    : vao_(std::exchange(other.vao_, 0)),
      vbo_pos_(std::exchange(other.vbo_pos_, 0)),
      vbo_nrm_(std::exchange(other.vbo_nrm_, 0)),
      vbo_col_(std::exchange(other.vbo_col_, 0)),
      ebo_(std::exchange(other.ebo_, 0)),
      vertex_count_(std::exchange(other.vertex_count_, 0)),
      index_count_(std::exchange(other.index_count_, 0)) {}

GpuMesh& GpuMesh::operator=(GpuMesh&& other) noexcept {
  if (this != &other) {
    release();
    vao_ = std::exchange(other.vao_, 0);
    vbo_pos_ = std::exchange(other.vbo_pos_, 0);
    vbo_nrm_ = std::exchange(other.vbo_nrm_, 0);
    vbo_col_ = std::exchange(other.vbo_col_, 0);
    ebo_ = std::exchange(other.ebo_, 0);
    vertex_count_ = std::exchange(other.vertex_count_, 0);
    index_count_ = std::exchange(other.index_count_, 0);
  }
  return *this;
}

void GpuMesh::release() {
  if (vao_ != 0) glDeleteVertexArrays(1, &vao_);
  GLuint bufs[4] = {vbo_pos_, vbo_nrm_, vbo_col_, ebo_};
  for (GLuint b : bufs) {
    if (b != 0) glDeleteBuffers(1, &b);
  }
  vao_ = vbo_pos_ = vbo_nrm_ = vbo_col_ = ebo_ = 0;
  vertex_count_ = index_count_ = 0;
}

void GpuMesh::upload(const MeshArrays& a) {
  if (vao_ == 0) {
    glGenVertexArrays(1, &vao_);
    glGenBuffers(1, &vbo_pos_);
    glGenBuffers(1, &vbo_nrm_);
    glGenBuffers(1, &vbo_col_);
    glGenBuffers(1, &ebo_);
  }
  const std::size_t n = a.positions.size();
  std::vector<glm::vec3> normals = a.normals;
  if (normals.size() != n) normals = compute_vertex_normals(a.positions, a.indices);
  std::vector<glm::vec4> colors = a.colors;
  if (colors.size() != n) colors.assign(n, glm::vec4(0.8f, 0.8f, 0.8f, 1.0f));

  glBindVertexArray(vao_);
  glBindBuffer(GL_ARRAY_BUFFER, vbo_pos_);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(n * sizeof(glm::vec3)), a.positions.data(), GL_DYNAMIC_DRAW);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, sizeof(glm::vec3), nullptr);
  glBindBuffer(GL_ARRAY_BUFFER, vbo_nrm_);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(n * sizeof(glm::vec3)), normals.data(), GL_DYNAMIC_DRAW);
  glEnableVertexAttribArray(1);
  glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, sizeof(glm::vec3), nullptr);
  glBindBuffer(GL_ARRAY_BUFFER, vbo_col_);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(n * sizeof(glm::vec4)), colors.data(), GL_DYNAMIC_DRAW);
  glEnableVertexAttribArray(2);
  glVertexAttribPointer(2, 4, GL_FLOAT, GL_FALSE, sizeof(glm::vec4), nullptr);
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, ebo_);
  glBufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(a.indices.size() * sizeof(std::uint32_t)),
               a.indices.data(), GL_STATIC_DRAW);
  glBindVertexArray(0);
  vertex_count_ = static_cast<int>(n);
  index_count_ = static_cast<int>(a.indices.size());
}

void GpuMesh::update_geometry(std::span<const glm::vec3> positions, std::span<const glm::vec3> normals) {
  if (vao_ == 0 || positions.size() != static_cast<std::size_t>(vertex_count_)) return;
  glBindBuffer(GL_ARRAY_BUFFER, vbo_pos_);
  glBufferSubData(GL_ARRAY_BUFFER, 0, static_cast<GLsizeiptr>(positions.size_bytes()), positions.data());
  if (normals.size() == positions.size()) {
    glBindBuffer(GL_ARRAY_BUFFER, vbo_nrm_);
    glBufferSubData(GL_ARRAY_BUFFER, 0, static_cast<GLsizeiptr>(normals.size_bytes()), normals.data());
  }
  glBindBuffer(GL_ARRAY_BUFFER, 0);
}

void GpuMesh::update_colors(std::span<const glm::vec4> colors) {
  if (vao_ == 0 || colors.size() != static_cast<std::size_t>(vertex_count_)) return;
  glBindBuffer(GL_ARRAY_BUFFER, vbo_col_);
  glBufferSubData(GL_ARRAY_BUFFER, 0, static_cast<GLsizeiptr>(colors.size_bytes()), colors.data());
  glBindBuffer(GL_ARRAY_BUFFER, 0);
}

void GpuMesh::draw_triangles() const {
  if (index_count_ == 0) return;
  glBindVertexArray(vao_);
  glDrawElements(GL_TRIANGLES, index_count_, GL_UNSIGNED_INT, nullptr);
  glBindVertexArray(0);
}

// ---- Renderer ------------------------------------------------------------------------------------------

Renderer::~Renderer() {
  if (line_vao_ != 0) glDeleteVertexArrays(1, &line_vao_);
  if (line_vbo_ != 0) glDeleteBuffers(1, &line_vbo_);
}

std::string default_shader_dir() {
  if (const char* env = std::getenv("CROWNLINK_SHADER_DIR"); env != nullptr && *env != '\0') return env;
#ifdef CROWNLINK_SHADER_DIR
  return CROWNLINK_SHADER_DIR;
#else
  return "shaders";
#endif
}

void Renderer::init(const std::string& shader_dir) {
  mesh_program_.load(shader_dir + "/mesh.vert", shader_dir + "/mesh.frag");
  line_program_.load(shader_dir + "/line.vert", shader_dir + "/line.frag");
  if (line_vao_ == 0) {
    glGenVertexArrays(1, &line_vao_);
    glGenBuffers(1, &line_vbo_);
    glBindVertexArray(line_vao_);
    glBindBuffer(GL_ARRAY_BUFFER, line_vbo_);
    glEnableVertexAttribArray(0);
    // OpenGL takes a buffer offset as a pointer: the integer-to-pointer casts are its API.
    // NOLINTBEGIN(performance-no-int-to-ptr)
    glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, sizeof(LineVertex),
                          reinterpret_cast<const void*>(offsetof(LineVertex, position)));
    glEnableVertexAttribArray(1);
    glVertexAttribPointer(1, 4, GL_FLOAT, GL_FALSE, sizeof(LineVertex),
                          reinterpret_cast<const void*>(offsetof(LineVertex, color)));
    // NOLINTEND(performance-no-int-to-ptr)
    glBindVertexArray(0);
  }
  ready_ = true;
}

void Renderer::begin_frame(const Camera& camera, const glm::vec4& clear_color, int x, int y) {
  width_ = camera.width();
  height_ = camera.height();
  view_ = camera.view_matrix();
  proj_ = camera.projection_matrix();
  ortho_ = camera.projection() == Projection::Orthographic;
  glDisable(GL_SCISSOR_TEST);
  glDepthMask(GL_TRUE);
  glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
  glClearColor(clear_color.r, clear_color.g, clear_color.b, clear_color.a);
  glClearDepth(1.0);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  glViewport(x, y, width_, height_);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LEQUAL);
  glDisable(GL_CULL_FACE);
  glEnable(GL_PROGRAM_POINT_SIZE);
}

void Renderer::draw_mesh(const GpuMesh& mesh, const MeshStyle& style) {
  if (!ready_ || mesh.empty()) return;
  mesh_program_.use();
  glUniformMatrix4fv(mesh_program_.uniform("u_view"), 1, GL_FALSE, glm::value_ptr(view_));
  glUniformMatrix4fv(mesh_program_.uniform("u_proj"), 1, GL_FALSE, glm::value_ptr(proj_));
  glUniform1i(mesh_program_.uniform("u_ortho"), ortho_ ? 1 : 0);
  glUniform1f(mesh_program_.uniform("u_opacity"), style.opacity);
  glUniform1i(mesh_program_.uniform("u_flat"), 0);
  const glm::vec4 keep_all{0.0f, 0.0f, 0.0f, 1.0f};
  glUniform4fv(mesh_program_.uniform("u_clip_plane"), 1, glm::value_ptr(style.clip_plane.value_or(keep_all)));
  if (style.clip_plane) glEnable(GL_CLIP_DISTANCE0);
  glEnable(GL_DEPTH_TEST);
  glPolygonMode(GL_FRONT_AND_BACK, GL_FILL);
  const bool translucent = style.opacity < 0.999f;
  if (!style.hide_fill) {
    glEnable(GL_POLYGON_OFFSET_FILL);
    glPolygonOffset(1.0f, 1.0f);
    if (translucent) {
      // Depth pre-pass, then blend only the nearest layer over the opaque scene.
      glColorMask(GL_FALSE, GL_FALSE, GL_FALSE, GL_FALSE);
      mesh.draw_triangles();
      glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
      glEnable(GL_BLEND);
      glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
      glDepthMask(GL_FALSE);
      mesh.draw_triangles();
      glDepthMask(GL_TRUE);
      glDisable(GL_BLEND);
    } else {
      glDisable(GL_BLEND);
      mesh.draw_triangles();
    }
    glDisable(GL_POLYGON_OFFSET_FILL);
  }
  if (style.wireframe || style.hide_fill) {
    glUniform1i(mesh_program_.uniform("u_flat"), 1);
    glm::vec4 wc = style.wire_color;
    if (translucent) wc.a *= style.opacity;
    glUniform4fv(mesh_program_.uniform("u_flat_color"), 1, glm::value_ptr(wc));
    glEnable(GL_BLEND);
    glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
    glDepthMask(GL_FALSE);
    glPolygonMode(GL_FRONT_AND_BACK, GL_LINE);
    mesh.draw_triangles();
    glPolygonMode(GL_FRONT_AND_BACK, GL_FILL);
    glDepthMask(GL_TRUE);
    glDisable(GL_BLEND);
  }
  glDisable(GL_CLIP_DISTANCE0);
}

void Renderer::draw_line_batch(std::span<const LineVertex> vertices, const glm::mat4& mvp, unsigned mode, float size,
                               bool round) {
  if (!ready_ || vertices.empty()) return;
  line_program_.use();
  glUniformMatrix4fv(line_program_.uniform("u_mvp"), 1, GL_FALSE, glm::value_ptr(mvp));
  glUniform1f(line_program_.uniform("u_point_size"), size);
  glUniform1i(line_program_.uniform("u_round"), round ? 1 : 0);
  glBindVertexArray(line_vao_);
  glBindBuffer(GL_ARRAY_BUFFER, line_vbo_);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(vertices.size_bytes()), vertices.data(), GL_STREAM_DRAW);
  glEnable(GL_BLEND);
  glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
  glDrawArrays(mode, 0, static_cast<GLsizei>(vertices.size()));
  glDisable(GL_BLEND);
  glBindVertexArray(0);
}

void Renderer::draw_lines(std::span<const LineVertex> vertices, float width, bool depth_test) {
  if (depth_test) {
    glEnable(GL_DEPTH_TEST);
  } else {
    glDisable(GL_DEPTH_TEST);
  }
  glLineWidth(width);
  draw_line_batch(vertices, proj_ * view_, GL_LINES, 1.0f, false);
  glLineWidth(1.0f);
  glEnable(GL_DEPTH_TEST);
}

void Renderer::draw_points(std::span<const LineVertex> points, float size_px, bool depth_test) {
  if (depth_test) {
    glEnable(GL_DEPTH_TEST);
  } else {
    glDisable(GL_DEPTH_TEST);
  }
  draw_line_batch(points, proj_ * view_, GL_POINTS, size_px, true);
  glEnable(GL_DEPTH_TEST);
}

void Renderer::draw_screen_circle(const glm::vec2& center_px, float radius_px, const glm::vec4& color, float width,
                                  int segments) {
  if (segments < 8) segments = 8;
  std::vector<LineVertex> v;
  v.reserve(static_cast<std::size_t>(segments) * 2);
  const float two_pi = 6.2831853f;
  for (int i = 0; i < segments; ++i) {
    const float a0 = two_pi * static_cast<float>(i) / static_cast<float>(segments);
    const float a1 = two_pi * static_cast<float>(i + 1) / static_cast<float>(segments);
    v.push_back({glm::vec3(center_px + radius_px * glm::vec2(std::cos(a0), std::sin(a0)), 0.0f), color});
    v.push_back({glm::vec3(center_px + radius_px * glm::vec2(std::cos(a1), std::sin(a1)), 0.0f), color});
  }
  const glm::mat4 pixels = glm::ortho(0.0f, static_cast<float>(width_), static_cast<float>(height_), 0.0f, -1.0f, 1.0f);
  glDisable(GL_DEPTH_TEST);
  glLineWidth(width);
  draw_line_batch(v, pixels, GL_LINES, 1.0f, false);
  glLineWidth(1.0f);
  glEnable(GL_DEPTH_TEST);
}

}  // namespace crownlink::viewer
