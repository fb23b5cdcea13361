// One fragment of one slice: the candidate test, then the PSS ray step (paper 001, section 5.1;
// kernel/pss_lattice.glsl). The hit goes to float colour attachments; gl_FragDepth is never
// written, so early depth rejection keeps skipping pixels already hit by a nearer slice.
in vec3 vWorld;
layout(location = 0) out vec4 outPosition;
layout(location = 1) out vec4 outNormal;

#if COUNT_FRAGMENTS
// The counting pass runs after the timed pass against its final depth (GL_LEQUAL, no depth
// writes), so the depth test may run before the shader: exactly the fragments the timed pass
// shaded are counted, and the timed pass itself carries no atomics (atomics would turn its early
// depth test into a late one; README, GL facts). The layout is
// gpu/pss_slice_method.cpp's Counter table.
layout(early_fragment_tests) in;
layout(std430, binding = 0) buffer Counters {
  uint fragments, candidates, projected, projections;
  uint outcomes[STATUS_COUNT];
  uint events[EVENT_COUNT];
} counters;
#define COUNT(field, n) atomicAdd(counters.field, uint(n))
#else
#define COUNT(field, n)
#endif

void main() {
  vec3 r = vWorld;
  COUNT(fragments, 1);
  if (!pssIsCandidate(r)) discard;
  COUNT(candidates, 1);
  vec3 dir = viewRayThrough(r);
  RayStepResult step = pssRayStep(r, dir);
  COUNT(projected, step.projections > 0 ? 1 : 0);
  COUNT(projections, step.projections);
#if COUNT_FRAGMENTS
  COUNT(outcomes[step.status], 1);
  for (int e = 0; e < EVENT_COUNT; ++e)
    if ((step.worst.events & (1 << e)) != 0) COUNT(events[e], 1);
#endif
  if (step.status != STATUS_HIT) discard;
  outPosition = vec4(step.hit, 1.0);
  outNormal = vec4(step.normal, 0.0);
}
