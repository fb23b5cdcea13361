// The PSS by the cell scheme (core/cell_fits.h): one full-screen pass. The ray's first trilinear
// crossing (raycast_march.glsl) seeds Newton on the blend of the cells' PSS fits
// (kernel/cell_surface.glsl), then the next crossings while no fit covers them;
// where none does the first crossing itself is drawn, flagged in the normal's w (the fallback,
// counted and tinted like the slice scheme's).
uniform int uFallback;
uniform int uFitSilhouettes;  // 1: rays without a trilinear crossing try the fits' surface (core/pss.h fitSilhouettes)
uniform int uGradientNormals;  // 1: the hit's normal is the volume's gradient there (core/pss.h gradientNormals)
layout(location = 0) out vec4 outPosition;
layout(location = 1) out vec4 outNormal;

// The pixel's one write. A hit of the fits' blend keeps the fits' normal unless uGradientNormals
// asks for the volume's gradient there; the fallback's normal is always the gradient's (flagged in
// w). One call site of gradientAt for both: with a value-only texture it is 24 taps of code.
void writeHit(vec3 hit, vec3 n, vec3 d, bool fallback) {
  outPosition = vec4(hit, 1.0);
  if (fallback || uGradientNormals != 0) {
    // crossingNormal's arithmetic, on the one gradient
    vec3 g = gradientAt(hit);
    float len = length(g);
    if (len > 0.0) n = g / len;
    else if (fallback) n = -d;
    if (dot(n, d) > 0.0) n = -n;
  }
  outNormal = vec4(n, fallback ? 1.0 : 0.0);
  gl_FragDepth = depthOf(hit);
}

void main() {
  vec3 o, d;
  pixelRay(gl_FragCoord.xy, o, d);
  vec3 boxMax = uOrigin + vec3(uDims - 1) * uSpacing;
  float t0, t1;
  if (!rayBox(o, d, uOrigin, boxMax, t0, t1)) discard;
  vec3 first;
  if (!marchFirstCrossing(o, d, t0, t1, first)) {
    // No trilinear crossing: the fits' surface may still cross the ray beside the nearest sample
    // (kernel/cell_surface.glsl cellSilhouetteHit).
    if (uFitSilhouettes == 0 || !(marchClosestAbs < 1e30)) discard;
    vec3 near = o + marchClosestT * d, g = gradientAt(near), hit, n;
    float across = dot(g, g) > 0.0 ? marchClosestAbs / length(g) : 1e30;
    if (cellSilhouetteHit(o, d, marchClosestT, across, hit, n) != CELL_HIT) discard;
    writeHit(hit, n, d, false);
    return;
  }
  // A crossing that no fit covers (a noise blob the PSS smooths away) hands over to the next one
  // along the ray, as the slice passes move on to the next slice; one the fits cover but Newton
  // cannot settle on keeps the fallback at the first crossing (a thin wall seen edge-on must not
  // give way to the wall behind it).
  vec3 seed = first, hit, n;
  bool fitted = false;
  for (int attempt = 0; attempt < CELL_SEED_ATTEMPTS; ++attempt) {
    if (attempt > 0) {
      vec3 from = seed + uStep * d;
      float a0, a1;
      if (!rayBox(from, d, uOrigin, boxMax, a0, a1) || !marchFirstCrossing(from, d, a0, a1, seed)) break;
    }
    int outcome = cellSurfaceHit(o, d, dot(seed - o, d), hit, n);
    if (outcome == CELL_HIT) {
      fitted = true;
      break;
    }
    if (outcome != CELL_NO_FITS) break;
  }
  if (!fitted && uFallback == 0) discard;
  writeHit(fitted ? hit : first, n, d, !fitted);
}
