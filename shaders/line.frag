#version 330 core
in vec4 v_color;

uniform int u_round;  // 1: points drawn as discs with a dark rim

out vec4 frag_color;

void main() {
  if (u_round == 1) {
    vec2 d = gl_PointCoord * 2.0 - 1.0;
    float r = dot(d, d);
    if (r > 1.0) discard;
    frag_color = (r > 0.55) ? vec4(0.05, 0.05, 0.05, v_color.a) : v_color;
    return;
  }
  frag_color = v_color;
}
