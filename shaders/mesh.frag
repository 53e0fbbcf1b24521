#version 330 core
// Two-sided Blinn-Phong with a headlight and a fill light; back faces (the inside of an open shell) are
// drawn darker so the technician can tell them apart.
in vec3 v_normal;
in vec3 v_position;
in vec4 v_color;

uniform float u_opacity;
uniform int u_flat;         // 1: ignore vertex colours and lighting, use u_flat_color
uniform vec4 u_flat_color;
uniform int u_ortho;        // 1: orthographic projection (view direction is constant)

out vec4 frag_color;

void main() {
  if (u_flat == 1) {
    frag_color = u_flat_color;
    return;
  }
  vec3 n = normalize(v_normal);
  vec3 v = (u_ortho == 1) ? vec3(0.0, 0.0, 1.0) : normalize(-v_position);
  float side = 1.0;
  if (!gl_FrontFacing) {
    n = -n;
    side = 0.6;
  }
  vec3 l1 = normalize(vec3(0.25, 0.35, 1.0));   // headlight, slightly above-left
  vec3 l2 = normalize(vec3(-0.6, -0.4, 0.3));   // fill
  float diff = max(dot(n, l1), 0.0) * 0.75 + max(dot(n, l2), 0.0) * 0.2;
  vec3 h = normalize(l1 + v);
  float spec = pow(max(dot(n, h), 0.0), 48.0) * 0.25;
  vec3 base = v_color.rgb;
  vec3 c = base * (0.22 + diff) * side + vec3(spec) * side;
  frag_color = vec4(c, v_color.a * u_opacity);
}
