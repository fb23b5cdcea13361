// The PSS's fallback (not in paper 001): where the slice passes left a pixel empty, or hit it
// further than uFallbackSlack behind the ray's first crossing of the trilinear iso-surface (the
// projection was rejected at the surface the ray meets first), the pixel gets that crossing,
// refined as the ray caster does. Written to the accumulation targets with weight 1 and the
// fallback flag in the normal's w, which the renderer's normalisation pass copies into the hit
// targets; the slices' own hits are read from uPssPosition.
layout(binding = 2) uniform sampler2D uPssPosition;
uniform float uFallbackSlack;  // mm along the ray
layout(location = 0) out vec4 outPosition;
layout(location = 1) out vec4 outNormal;

void main() {
  vec3 o, d;
  pixelRay(gl_FragCoord.xy, o, d);
  vec3 boxMax = uOrigin + vec3(uDims - 1) * uSpacing;
  float t0, t1;
  if (!rayBox(o, d, uOrigin, boxMax, t0, t1)) discard;
  vec4 pss = texelFetch(uPssPosition, ivec2(gl_FragCoord.xy), 0);
  // Only a crossing clearly in front of the slices' hit replaces it.
  float tEnd = pss.w > 0.5 ? min(t1, dot(pss.xyz - o, d) - uFallbackSlack) : t1;
  if (!(tEnd > t0)) discard;
  vec3 hit;
  if (!marchFirstCrossing(o, d, t0, tEnd, hit)) discard;
  vec3 n = crossingNormal(hit, d);
  outPosition = vec4(hit, 1.0);
  outNormal = vec4(n, 1.0);
}
