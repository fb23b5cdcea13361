// Baseline: first-hit iso-surface ray casting (raycast_march.glsl), one full-screen pass.
layout(location = 0) out vec4 outPosition;
layout(location = 1) out vec4 outNormal;

void main() {
  vec3 o, d;
  pixelRay(gl_FragCoord.xy, o, d);
  vec3 boxMax = uOrigin + vec3(uDims - 1) * uSpacing;
  float t0, t1;
  if (!rayBox(o, d, uOrigin, boxMax, t0, t1)) discard;
  vec3 hit;
  if (!marchFirstCrossing(o, d, t0, t1, hit)) discard;
  vec3 n = crossingNormal(hit, d);
  outPosition = vec4(hit, 1.0);
  outNormal = vec4(n, 0.0);
  gl_FragDepth = depthOf(hit);  // so that methods drawn after it are depth-tested against the hit
}
