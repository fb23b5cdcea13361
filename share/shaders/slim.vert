// One camera-facing quad per leaf surfel covering the projection of its ball: radius alpha r in
// stage 1, r in stage 2 (the instance's SlimSurfel in the SSBO, share/shaders/slim_surfel.glsl),
// drawn in the frame's front-to-back order. The quad lies at the depth of the ball's front, so
// every point inside is behind it: in stage 1 the conservative depth_greater hit depth lets the
// depth test reject hidden quads before their cubic is solved, and in stage 2 (no depth write) a
// ball whose front lies behind the first hit cannot hold it and is rejected the same way.
// SLIM_STAGE (1 or 2) is defined by the program (gpu/slim_method.cpp).
layout(std430, binding = 7) readonly buffer SlimOrder { int uOrder[]; };
// The surfel itself as flat varyings: read once per vertex, where each fragment reading it from
// the storage buffer cost 16 % of the tooth's frame on llvmpipe.
flat out vec4 vSurfelData[7];
void main() {
  SlimSurfel s = uSurfels[uOrder[gl_InstanceID]];
  vSurfelData[0] = s.centreRadius;
  vSurfelData[1] = s.u;
  vSurfelData[2] = s.v;
  vSurfelData[3] = s.n;
  vSurfelData[4] = s.a0;
  vSurfelData[5] = s.a1;
  vSurfelData[6] = s.a2;
  vec3 c = s.centreRadius.xyz;
  float R = (SLIM_STAGE == 1 ? uAlpha : 1.0) * s.centreRadius.w;
  vec2 corner = vec2((gl_VertexID & 1) != 0 ? 1.0 : -1.0, (gl_VertexID & 2) != 0 ? 1.0 : -1.0);
  vec3 toC = c - uEye;
  float dist = length(toC);
  if (uOrtho == 0 && dist <= 1.01 * R) {
    gl_Position = vec4(corner, -1.0, 1.0);  // the eye is inside the ball: the whole screen
    return;
  }
  // The tangent cone's trace on the plane through c facing the eye holds the ball's silhouette.
  vec3 axis = uOrtho != 0 ? uForward : toC / dist;
  vec3 a = normalize(cross(axis, abs(axis.y) < 0.9 ? vec3(0.0, 1.0, 0.0) : vec3(1.0, 0.0, 0.0)));
  vec3 b = cross(axis, a);
  float extent = uOrtho != 0 ? R : R * dist / sqrt(dist * dist - R * R);
  gl_Position = uViewProj * vec4(c + extent * (corner.x * a + corner.y * b), 1.0);
  vec4 front = uViewProj * vec4(uEye + max(dot(toC, uForward) - R, uNear) * uForward, 1.0);
  gl_Position.z = clamp(front.z / front.w, -1.0, 1.0) * gl_Position.w;
}
