// Budget-sampled patch points (paper 000): each sample a square GL point of the patch's size.
layout(location = 0) in vec3 aWorld;
layout(location = 1) in vec3 aNormal;
uniform float uPointSize;  // pixels
out vec3 vWorld;
flat out vec3 vNormal;
void main() {
  vWorld = aWorld;
  vNormal = aNormal;
  gl_Position = uViewProj * vec4(aWorld, 1.0);
  gl_PointSize = uPointSize;
}
