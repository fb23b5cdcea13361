// First-hit iso-surface ray marching through the trilinear volume: a fixed step, bricks the
// iso-value does not cross skipped a cube at a time, the first crossing refined by bisection, the
// normal from the interpolated gradient (crossingNormal).
// The GLSL twin of core/raycast.cpp; the ray-cast baseline (raycast.frag) and the PSS's fallback
// (fallback.frag) share it.
// The volume texture and its uniforms: volume_texture.glsl.
layout(binding = 1) uniform usampler3D uBricks;    // 0 where the iso-value crosses a brick, else its Chebyshev distance in bricks to one it crosses
uniform float uIso;
uniform float uStep;
uniform int uBisections;
uniform int uBrickSize;
uniform ivec3 uBrickDims;

float valueAt(vec3 p) {
  vec3 tc = ((p - uOrigin) / uSpacing + 0.5) / vec3(uDims);
  return uValueMin + uValueScale * texture(uVolume, tc).r;
}

vec3 gradientAt(vec3 p) {
#ifdef VOLUME_VALUES_ONLY
  return sobelGradientAtIndex((p - uOrigin) / uSpacing);
#else
  vec3 tc = ((p - uOrigin) / uSpacing + 0.5) / vec3(uDims);
  return uMaxGradient * (texture(uVolume, tc).gba * uGradScale + uGradBias);
#endif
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

// The cube around p's brick, whose distance r to a crossed brick is given: no brick within r - 1
// of it is crossed; the distance along d to where the ray leaves the cube's voxels
// (core/occupancy.cpp emptyExitDistance).
float emptyExitDistance(vec3 p, vec3 d, ivec3 b, int r) {
  ivec3 c0 = max(b - (r - 1), ivec3(0)), c1 = min(b + r, uBrickDims);
  ivec3 l = c0 * uBrickSize, h = max(min(c1 * uBrickSize, uDims - 1), l);
  vec3 lo = uOrigin + vec3(l) * uSpacing;
  vec3 hi = uOrigin + vec3(h) * uSpacing;
  float t = 1e30;
  for (int a = 0; a < 3; ++a) {
    if (d[a] > 1e-12) t = min(t, (hi[a] - p[a]) / d[a]);
    else if (d[a] < -1e-12) t = min(t, (lo[a] - p[a]) / d[a]);
  }
  return max(t, 0.0);
}


// The last march's sample nearest the iso-value (|f - iso| smallest, over the samples in bricks the
// iso-value crosses; core/raycast.h RayApproach): where a ray finds no crossing, the cell scheme
// looks for the fits' surface beside it (a silhouette the trilinear surface falls short of).
float marchClosestT;
float marchClosestAbs;

// The normal at a crossing: the interpolated gradient, facing the ray (-d where it vanishes).
// Apart from the march so a shader computes it once, where it draws.
vec3 crossingNormal(vec3 hit, vec3 d) {
  vec3 g = gradientAt(hit);
  float len = length(g);
  vec3 normal = len > 0.0 ? g / len : -d;
  return dot(normal, d) > 0.0 ? -normal : normal;
}

// The first crossing of the ray o + t d with the iso-surface for t in [t0, tEnd] (tEnd within the
// box); false when there is none. Its normal: crossingNormal.
bool marchFirstCrossing(vec3 o, vec3 d, float t0, float tEnd, out vec3 hit) {
  hit = vec3(0.0);
  marchClosestT = t0;
  marchClosestAbs = 1e30;
  float dt = uStep;
  float tPrev = t0, sPrev = 0.0;
  bool sPrevKnown = true;  // after a skip the bracketing value is read only if it is needed
  float t = t0;
  for (int it = 0; it < 1 << 20; ++it) {
    vec3 here = o + t * d;
    ivec3 b = brickOf(here);
    int r = int(texelFetch(uBricks, b, 0).r);
    if (t < tEnd && r != 0) {
      float exitT = t + emptyExitDistance(here, d, b, r);
      float next = t0 + (floor((exitT - t0) / dt) + 1.0) * dt;
      tPrev = max(t, next - dt);
      sPrevKnown = false;
      t = next;
      if (t > tEnd && tPrev < tEnd) t = tEnd;
      else if (t > tEnd) return false;
      continue;
    }
    float s = valueAt(here) - uIso;
    if (abs(s) < marchClosestAbs) {
      marchClosestAbs = abs(s);
      marchClosestT = t;
    }
    if (!sPrevKnown) {
      sPrev = valueAt(o + tPrev * d) - uIso;
      sPrevKnown = true;
    }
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
      hit = o + 0.5 * (a + b) * d;
      return true;
    }
    if (t >= tEnd) return false;
    tPrev = t;
    sPrev = s;
    t = min(t + dt, tEnd);
  }
  return false;
}
