#version 330 core
// Smooth-shaded mesh with per-vertex colours (CrownLink viewer).
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec4 a_color;

uniform mat4 u_view;
uniform mat4 u_proj;

out vec3 v_normal;   // camera space
out vec3 v_position; // camera space
out vec4 v_color;

void main() {
  vec4 p = u_view * vec4(a_position, 1.0);
  v_position = p.xyz;
  v_normal = mat3(u_view) * a_normal;
  v_color = a_color;
  gl_Position = u_proj * p;
}
