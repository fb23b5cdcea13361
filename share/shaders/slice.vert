// View-aligned slice polygons in world space (paper 001, section 5.1).
layout(location = 0) in vec3 aWorld;
out vec3 vWorld;
void main() {
  vWorld = aWorld;
  gl_Position = uViewProj * vec4(aWorld, 1.0);
}
