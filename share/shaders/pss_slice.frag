// One fragment of one slice: threshold, then the PSS ray step (paper 001, section 5.1). The hit
// goes to float colour attachments; gl_FragDepth is never written, so early depth rejection keeps
// skipping pixels already hit by a nearer slice.
in vec3 vWorld;
uniform vec3 uEye;
uniform vec3 uForward;
uniform int uOrtho;
uniform float uBand;
layout(location = 0) out vec4 outPosition;
layout(location = 1) out vec4 outNormal;

#if COUNT_FRAGMENTS
// The counting pass runs after the timed pass against its final depth (GL_LEQUAL, no depth
// writes), so the depth test may run before the shader: exactly the fragments the timed pass
// shaded are counted, and the timed pass itself carries no atomics (atomics would turn its early
// depth test into a late one: measured 2.5x slower on llvmpipe).
layout(early_fragment_tests) in;
layout(std430, binding = 0) buffer Counters {
  uint fragments, candidates, projected, projections, hits, guardRejected;
} counters;
#define COUNT(field, n) atomicAdd(counters.field, uint(n))
#else
#define COUNT(field, n)
#endif

void main() {
  vec3 r = vWorld;
  COUNT(fragments, 1);
  vec4 s = sampleVolume(r);
#if SURFACE_GRADIENT
  vec3 gn = s.gba * uGradScale + uGradBias;
  if (!(dot(gn, gn) >= uThreshold)) discard;
#else
  float dv = abs(uIso - decodeValue(s.r));
  if (!(dv <= uThreshold)) discard;
  // Distance band (core/ray_extract.cpp isCandidate; not in paper 001).
  if (uBand > 0.0 && !(dv <= uBand * length(decodeGradient(s.gba)))) discard;
#endif
  COUNT(candidates, 1);
  vec3 dir = uOrtho != 0 ? uForward : normalize(r - uEye);
  vec3 hit, normal;
  int projections;
  int status = pssRayStep(r, dir, hit, normal, projections);
  COUNT(projected, projections > 0 ? 1 : 0);
  COUNT(projections, projections);
  if (status == STATUS_GUARD_REJECTED) COUNT(guardRejected, 1);
  if (status != STATUS_HIT) discard;
  COUNT(hits, 1);
  outPosition = vec4(hit, 1.0);
  outNormal = vec4(normal, 0.0);
}
