// Mesh baseline: world-space triangles with per-vertex normals from the volume gradient.
layout(location = 0) in vec3 aWorld;
layout(location = 1) in vec3 aNormal;
out vec3 vWorld;
out vec3 vNormal;
void main() {
  vWorld = aWorld;
  vNormal = aNormal;
  gl_Position = uViewProj * vec4(aWorld, 1.0);
}
