// Writes the rasterised surface point and its interpolated normal (facing the viewer) to the same
// targets as the PSS, so shading and error metrics are shared.
in vec3 vWorld;
in vec3 vNormal;
layout(location = 0) out vec4 outPosition;
layout(location = 1) out vec4 outNormal;
void main() {
  vec3 dir = viewRayThrough(vWorld);
  float len = length(vNormal);
  vec3 n = len > 0.0 ? vNormal / len : -dir;
  if (dot(n, dir) > 0.0) n = -n;
  outPosition = vec4(vWorld, 1.0);
  outNormal = vec4(n, 0.0);
}
