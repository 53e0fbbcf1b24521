#version 330 core
// See mesh.vert: the lighting is per vertex; here only the side is chosen.
in vec4 v_front;
in vec4 v_back;

uniform float u_opacity;
uniform int u_flat;         // 1: ignore vertex colours and lighting, use u_flat_color
uniform vec4 u_flat_color;

out vec4 frag_color;

void main() {
  if (u_flat == 1) {
    frag_color = u_flat_color;
    return;
  }
  vec4 c = gl_FrontFacing ? v_front : v_back;
  frag_color = vec4(c.rgb, c.a * u_opacity);
}
