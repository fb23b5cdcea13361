// The PSS by the cell scheme (core/cell_fits.h): one full-screen pass. The ray's first trilinear
// crossing (raycast_march.glsl) seeds Newton on the blend of the cells' PSS fits
// (kernel/cell_surface.glsl); where the fits do not hold the crossing itself is drawn, flagged in
// the normal's w (the fallback, counted and tinted like the slice scheme's).
uniform int uFallback;
layout(location = 0) out vec4 outPosition;
layout(location = 1) out vec4 outNormal;

void main() {
  vec3 o, d;
  pixelRay(gl_FragCoord.xy, o, d);
  vec3 boxMax = uOrigin + vec3(uDims - 1) * uSpacing;
  float t0, t1;
  if (!rayBox(o, d, uOrigin, boxMax, t0, t1)) discard;
  vec3 seed, seedNormal;
  if (!marchFirstCrossing(o, d, t0, t1, seed, seedNormal)) discard;
  vec3 hit, n;
  if (cellSurfaceHit(o, d, dot(seed - o, d), hit, n)) {
    outPosition = vec4(hit, 1.0);
    outNormal = vec4(n, 0.0);
  } else {
    if (uFallback == 0) discard;
    hit = seed;
    outPosition = vec4(seed, 1.0);
    outNormal = vec4(seedNormal, 1.0);
  }
  gl_FragDepth = depthOf(hit);
}
