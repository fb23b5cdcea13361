// SLIM's two stages (paper 002 section 3). Stage 1: the pixel ray's nearest intersection with the
// surfel's surface inside its alpha-shrunk ball, kept by the depth test (writes g^ and depth).
// Stage 2: each surfel whose full ball holds g^ adds its intersection nearest to g^ (within r / 4
// of it, as the CPU reference) with the weight G(|q - c| / (alpha r)) and its unit gradient to the
// accumulation targets; the renderer's normalisation divides (eq. 6, 7).
// SLIM_STAGE (1 or 2) is defined by the program: only stage 1 writes depth, so stage 2 keeps the
// early depth test.
#if SLIM_STAGE == 1
layout(depth_greater) out float gl_FragDepth;
#endif
layout(binding = 2) uniform sampler2D uStageOne;  // stage 2 reads stage 1's positions (w = 1 where hit)
flat in vec4 vSurfelData[7];  // the instance's SlimSurfel (slim.vert)
layout(location = 0) out vec4 outPosition;
layout(location = 1) out vec4 outNormal;
void main() {
  SlimSurfel s = SlimSurfel(vSurfelData[0], vSurfelData[1], vSurfelData[2], vSurfelData[3], vSurfelData[4], vSurfelData[5],
                            vSurfelData[6]);
  vec3 o, d;
  pixelRay(gl_FragCoord.xy, o, d);
  vec3 c = s.centreRadius.xyz;
  float r = s.centreRadius.w;
  float roots[3];
#if SLIM_STAGE == 1
  {
    float tc, span;
    if (!ballSpan(o, d, c, uAlpha * r, tc, span)) discard;
    float s0 = max(-span, -tc);  // not behind the eye
    if (!(s0 < span)) discard;
    if (cubicRoots(slimCubic(s, o, d, tc), s0, span, roots) == 0) discard;
    vec3 g = o + (tc + roots[0]) * d;
    outPosition = vec4(g, 1.0);
    vec3 n = slimUnitGradient(s, g);
    outNormal = vec4(dot(n, d) > 0.0 ? -n : n, 0.0);
    gl_FragDepth = depthOf(g);
    return;
  }
#else
  vec4 first = texelFetch(uStageOne, ivec2(gl_FragCoord.xy), 0);
  if (!(first.w > 0.5)) discard;
  vec3 g = first.xyz;
  // The intersection q kept lies within r / 4 of g and inside the alpha-ball (else its weight is
  // 0), so g lies within (alpha + 1/4) r of the centre; and the root nearest g within the ball's
  // span, if it is within r / 4, is the nearest root in that window: solve there alone.
  if (!(length(g - c) < (uAlpha + 0.25) * r)) discard;
  float tc, span;
  if (!ballSpan(o, d, c, r, tc, span)) discard;
  float sHat = dot(g - o, d) - tc;
  int count = cubicRoots(slimCubic(s, o, d, tc), max(-span, sHat - 0.25 * r), min(span, sHat + 0.25 * r), roots);
  if (count == 0) discard;
  float best = roots[0];
  for (int i = 1; i < count; ++i)
    if (abs(roots[i] - sHat) < abs(best - sHat)) best = roots[i];
  if (abs(best - sHat) > 0.25 * r) discard;
  vec3 q = o + (tc + best) * d;
  float w = slimWeight(length(q - c), uAlpha * r);
  if (!(w > 0.0)) discard;
  outPosition = vec4(w * q, w);
  outNormal = vec4(w * slimUnitGradient(s, q), 0.0);
#endif
}
