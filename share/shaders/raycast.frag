// Baseline: first-hit iso-surface ray casting, the GLSL twin of core/raycast.cpp. Marches each
// pixel's ray through the trilinear volume with a fixed step, skips empty bricks, refines the
// first crossing by bisection, and takes the normal from the interpolated gradient.
layout(binding = 0) uniform sampler3D uVolume;     // r: normalised value, gba: encoded gradient
layout(binding = 1) uniform usampler3D uBricks;    // 1 where a brick can hold the surface
uniform ivec3 uDims;
uniform vec3 uOrigin;
uniform vec3 uSpacing;
uniform float uValueMin;
uniform float uValueScale;
uniform float uGradScale;
uniform float uGradBias;
uniform float uMaxGradient;
uniform float uIso;
uniform float uStep;
uniform int uBisections;
uniform int uBrickSize;
uniform ivec3 uBrickDims;
layout(location = 0) out vec4 outPosition;
layout(location = 1) out vec4 outNormal;

float valueAt(vec3 p) {
  vec3 tc = ((p - uOrigin) / uSpacing + 0.5) / vec3(uDims);
  return uValueMin + uValueScale * texture(uVolume, tc).r;
}

vec3 gradientAt(vec3 p) {
  vec3 tc = ((p - uOrigin) / uSpacing + 0.5) / vec3(uDims);
  return uMaxGradient * (texture(uVolume, tc).gba * uGradScale + uGradBias);
}

bool rayBox(vec3 o, vec3 d, vec3 lo, vec3 hi, out float t0, out float t1) {
  t0 = 0.0;
  t1 = 1e30;
  for (int a = 0; a < 3; ++a) {
    if (abs(d[a]) < 1e-15) {
      if (o[a] < lo[a] || o[a] > hi[a]) return false;
      continue;
    }
    float ta = (lo[a] - o[a]) / d[a], tb = (hi[a] - o[a]) / d[a];
    t0 = max(t0, min(ta, tb));
    t1 = min(t1, max(ta, tb));
  }
  return t0 <= t1;
}

ivec3 brickOf(vec3 p) {
  vec3 idx = (p - uOrigin) / uSpacing;
  return clamp(ivec3(floor(idx / float(uBrickSize))), ivec3(0), uBrickDims - 1);
}

float exitDistance(vec3 p, vec3 d) {
  ivec3 b = brickOf(p);
  vec3 lo = uOrigin + vec3(b * uBrickSize) * uSpacing;
  vec3 hi = uOrigin + vec3(max(min(b * uBrickSize + uBrickSize, uDims - 1), b * uBrickSize)) * uSpacing;
  float t = 1e30;
  for (int a = 0; a < 3; ++a) {
    if (d[a] > 1e-12) t = min(t, (hi[a] - p[a]) / d[a]);
    else if (d[a] < -1e-12) t = min(t, (lo[a] - p[a]) / d[a]);
  }
  return max(t, 0.0);
}

void main() {
  vec3 o, d;
  pixelRay(gl_FragCoord.xy, o, d);
  vec3 boxMax = uOrigin + vec3(uDims - 1) * uSpacing;
  float t0, t1;
  if (!rayBox(o, d, uOrigin, boxMax, t0, t1)) discard;
  float dt = uStep;
  float tPrev = t0, sPrev = 0.0;
  float t = t0;
  for (int it = 0; it < 1 << 20; ++it) {
    vec3 here = o + t * d;
    if (t < t1 && texelFetch(uBricks, brickOf(here), 0).r == 0u) {
      tPrev = t;
      sPrev = valueAt(here) - uIso;
      float exitT = t + exitDistance(here, d);
      t = t0 + (floor((exitT - t0) / dt) + 1.0) * dt;
      if (t > t1 && tPrev < t1) t = t1;
      else if (t > t1) discard;
      continue;
    }
    float s = valueAt(here) - uIso;
    if (t > t0 && ((sPrev < 0.0) != (s < 0.0) || s == 0.0)) {
      float a = tPrev, b = t, sa = sPrev;
      for (int i = 0; i < uBisections; ++i) {
        float m = 0.5 * (a + b);
        float sm = valueAt(o + m * d) - uIso;
        if ((sm < 0.0) == (sa < 0.0)) {
          a = m;
          sa = sm;
        } else {
          b = m;
        }
      }
      vec3 hit = o + 0.5 * (a + b) * d;
      vec3 g = gradientAt(hit);
      float len = length(g);
      vec3 n = len > 0.0 ? g / len : -d;
      if (dot(n, d) > 0.0) n = -n;
      outPosition = vec4(hit, 1.0);
      outNormal = vec4(n, 0.0);
      gl_FragDepth = depthOf(hit);  // so that methods drawn after it are depth-tested against the hit
      return;
    }
    if (t >= t1) discard;
    tPrev = t;
    sPrev = s;
    t = min(t + dt, t1);
  }
  discard;
}
