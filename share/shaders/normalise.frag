// The normalisation pass after blending methods: position = sum w p / sum w and the normalised
// sum of w n, written where anything accumulated (elsewhere the targets keep what other methods
// drew).
layout(binding = 0) uniform sampler2D uAccumPosition;  // xyz: sum w p, w: sum w
layout(binding = 1) uniform sampler2D uAccumNormal;    // xyz: sum w n
layout(location = 0) out vec4 outPosition;
layout(location = 1) out vec4 outNormal;
void main() {
  ivec2 px = ivec2(gl_FragCoord.xy);
  vec4 p = texelFetch(uAccumPosition, px, 0);
  if (!(p.w > 0.0)) discard;
  vec3 position = p.xyz / p.w;
  vec3 dir = viewRayThrough(position);
  vec4 accumulated = texelFetch(uAccumNormal, px, 0);
  vec3 n = accumulated.xyz;
  float len = length(n);
  n = len > 0.0 ? n / len : -dir;
  if (dot(n, dir) > 0.0) n = -n;
  outPosition = vec4(position, 1.0);
  outNormal = vec4(n, accumulated.w > 0.5 ? 1.0 : 0.0);  // w: the PSS fallback's flag
}
