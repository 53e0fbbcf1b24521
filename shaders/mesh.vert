#version 330 core
// Smooth-shaded mesh with per-vertex colours (CrownLink viewer). The lighting (two-sided Blinn-Phong with a
// headlight and a fill light) is evaluated per vertex, for the front and the back side; the fragment
// shader only picks one by gl_FrontFacing. On the tooth meshes (edges of 0.1-0.3 mm, a few pixels on
// screen) this looks the same as per-pixel lighting and costs a fraction of it on software rasterizers.
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec4 a_color;

uniform mat4 u_view;
uniform mat4 u_proj;
uniform int u_ortho;  // 1: orthographic projection (view direction is constant)
uniform vec4 u_clip_plane;  // a section keeps dot(u_clip_plane, (p, 1)) >= 0; (0, 0, 0, 1) keeps all

out vec4 v_front;  // lit colour of the front side
out vec4 v_back;   // lit colour of the back side (the inside of an open shell, drawn darker)

vec3 shade(vec3 n, vec3 v, vec3 base, float side) {
  vec3 l1 = normalize(vec3(0.25, 0.35, 1.0));   // headlight, slightly above-left
  vec3 l2 = normalize(vec3(-0.6, -0.4, 0.3));   // fill
  float diff = max(dot(n, l1), 0.0) * 0.75 + max(dot(n, l2), 0.0) * 0.2;
  vec3 h = normalize(l1 + v);
  float spec = pow(max(dot(n, h), 0.0), 48.0) * 0.25;
  return base * (0.22 + diff) * side + vec3(spec) * side;
}

void main() {
  vec4 p = u_view * vec4(a_position, 1.0);
  vec3 n = normalize(mat3(u_view) * a_normal);
  vec3 v = (u_ortho == 1) ? vec3(0.0, 0.0, 1.0) : normalize(-p.xyz);
  v_front = vec4(shade(n, v, a_color.rgb, 1.0), a_color.a);
  v_back = vec4(shade(-n, v, a_color.rgb, 0.6), a_color.a);
  gl_Position = u_proj * p;
  gl_ClipDistance[0] = dot(u_clip_plane, vec4(a_position, 1.0));  // used while GL_CLIP_DISTANCE0 is on
}
