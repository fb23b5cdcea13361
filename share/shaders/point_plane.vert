// Step 2's nearest ball rasterised (kernel/point_pss.glsl pointNearestPlane): per point the disc
// where its quadric's tangent plane lies inside its ball of radius b, drawn as a quad in that
// plane (four strip vertices per instance). The depth of a plane's fragment is the ray's depth on
// that plane, so the depth test keeps what the grid walk finds: the first tangent-plane hit inside
// a ball. A point without a quadric draws nothing.
layout(std430, binding = 3) readonly buffer GridPoints { vec4 gridPoints[]; };
layout(std430, binding = 7) readonly buffer PointFits { vec4 pointFits[]; };
uniform float uPointBall;
flat out int vSlot;
out vec2 vDisc;  // the quad's coordinates, the disc's rim at unit radius
void main() {
  vSlot = gl_InstanceID;
  vec2 corner = vec2((gl_VertexID & 1) != 0 ? 1.0 : -1.0, (gl_VertexID & 2) != 0 ? 1.0 : -1.0);
  vDisc = corner;
  vec4 qa = pointFits[3 * vSlot], nb = pointFits[3 * vSlot + 1], uc = pointFits[3 * vSlot + 2];
  vec3 centre = gridPoints[vSlot].xyz;
  // The ball meets the plane through q (normal n) in the disc about centre's foot of radius
  // sqrt(b^2 - offset^2).
  float offset = dot(centre - qa.xyz, nb.xyz);
  float rho2 = uPointBall * uPointBall - offset * offset;
  if (dot(nb.xyz, nb.xyz) == 0.0 || !(rho2 > 0.0)) {
    gl_Position = vec4(2.0, 2.0, 2.0, 1.0);  // outside the clip volume: nothing drawn
    return;
  }
  vec3 u = uc.xyz, w = cross(nb.xyz, uc.xyz);
  vec3 foot = centre - offset * nb.xyz;
  gl_Position = uViewProj * vec4(foot + sqrt(rho2) * (corner.x * u + corner.y * w), 1.0);
}
