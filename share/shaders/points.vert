// Point splats as instanced quads (four strip vertices per point, no size limit): discs in the
// tangent plane of each point's normal, or, without normals, sprites facing the camera.
layout(location = 0) in vec3 aPosition;  // per instance
layout(location = 1) in vec3 aNormal;    // per instance; unused by sprites
uniform float uRadius;       // world mm
uniform int uOriented;       // 1: oriented discs, 0: camera-facing sprites
uniform float uDepthOffset;  // the visibility pass pushes splats back along the view ray (mm)
out vec2 vLocal;             // disc coordinates, unit radius at the rim
out vec3 vWorld;
flat out vec3 vNormal;
void main() {
  vec2 corner = vec2((gl_VertexID & 1) != 0 ? 1.0 : -1.0, (gl_VertexID & 2) != 0 ? 1.0 : -1.0);
  vec3 u = uRight, w = uUp, n = -uForward;
  if (uOriented != 0) {
    n = aNormal;
    vec3 a = abs(n.x) < 0.6 ? vec3(1.0, 0.0, 0.0) : (abs(n.y) < 0.6 ? vec3(0.0, 1.0, 0.0) : vec3(0.0, 0.0, 1.0));
    u = normalize(cross(n, a));
    w = cross(n, u);
  }
  vec3 world = aPosition + uRadius * (corner.x * u + corner.y * w);
  vLocal = corner;
  vWorld = world;
  vNormal = n;
  gl_Position = uViewProj * vec4(world + uDepthOffset * viewRayThrough(world), 1.0);
}
