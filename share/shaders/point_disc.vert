// The paper's view-aligned discs (paper 001 section 5.2): one camera-facing quad per point that
// covers the projection of the sphere of radius uDiscRadius about it (b for the intersection pass,
// 2h for the passes that gather neighbours), at the depth of the sphere's front.
layout(std430, binding = 3) readonly buffer DiscPoints { vec4 discPoints[]; };
uniform float uDiscRadius;
flat out int vSlot;
void main() {
  vSlot = gl_InstanceID;
  vec3 c = discPoints[vSlot].xyz;
  float R = uDiscRadius;
  vec2 corner = vec2((gl_VertexID & 1) != 0 ? 1.0 : -1.0, (gl_VertexID & 2) != 0 ? 1.0 : -1.0);
  vec3 toC = c - uEye;
  float dist = length(toC);
  if (uOrtho == 0 && dist <= 1.01 * R) {
    gl_Position = vec4(corner, -1.0, 1.0);  // the eye is inside the sphere: the whole screen
    return;
  }
  // The tangent cone's trace on the plane through c facing the eye holds the sphere's silhouette.
  vec3 axis = uOrtho != 0 ? uForward : toC / dist;
  vec3 a = normalize(cross(axis, abs(axis.y) < 0.9 ? vec3(0.0, 1.0, 0.0) : vec3(1.0, 0.0, 0.0)));
  vec3 b = cross(axis, a);
  float extent = uOrtho != 0 ? R : R * dist / sqrt(dist * dist - R * R);
  gl_Position = uViewProj * vec4(c + extent * (corner.x * a + corner.y * b), 1.0);
  vec4 front = uViewProj * vec4(uEye + max(dot(toC, uForward) - R, uNear) * uForward, 1.0);
  gl_Position.z = clamp(front.z / front.w, -1.0, 1.0) * gl_Position.w;
}
