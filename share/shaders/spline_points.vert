// Budget-sampled patch points (paper 000): each sample a square GL point of the patch's size.
// Everything a point's pixels write is the sample's own, so it is all made here, once a point:
// the fragment stage only stores it (flat: no interpolation is set up for it).
layout(location = 0) in vec3 aWorld;
layout(location = 1) in vec3 aNormal;
uniform float uPointSize;  // pixels
flat out vec3 vWorld;
flat out vec3 vNormal;
void main() {
  vWorld = aWorld;
  vNormal = dot(aNormal, viewRayThrough(aWorld)) > 0.0 ? -aNormal : aNormal;  // facing the viewer
  gl_Position = uViewProj * vec4(aWorld, 1.0);
  gl_PointSize = uPointSize;
}
