// Deferred shading of the hit targets: Phong with a head light or a directional light, optionally
// tinted by screen-space mean curvature. GLSL twin of core/shading.h (same names and constants).
// Compiled per variant (gpu/shading.cpp): SHADE_COLOUR_MAP 0 none, 1 curvature, 2 method (the
// fallback's hits in kFallbackColour); SHADE_REFLECT 1 mixes in the mirror rays' hits. llvmpipe runs
// a branch's code under lane masks whether a lane takes it or not: 3-4 ms of a 10 ms pass at 512^2
// went to the map and mirror code of a frame that had neither.
layout(binding = 0) uniform sampler2D uPosition;
layout(binding = 1) uniform sampler2D uNormal;
layout(binding = 2) uniform sampler2D uReflectedPosition;  // the mirror rays' hits (SHADE_REFLECT)
layout(binding = 3) uniform sampler2D uReflectedNormal;
uniform float uReflectivity;    // core/shading.h ShadingOptions::reflectivity (SHADE_REFLECT)
uniform vec3 uBaseColour;
uniform vec3 uBackground;
uniform vec3 uLightDir;         // towards the light; zero: the head light
uniform float uCurvatureScale;  // |H| * scale = 1 saturates the map (mm; SHADE_COLOUR_MAP 1)
layout(location = 0) out vec4 outColour;

vec3 phongHeadLight(vec3 p, vec3 n, vec3 eye, vec3 forward, bool ortho, vec3 base) {
  vec3 l = ortho ? -forward : normalize(eye - p);
  float diffuse = abs(dot(n, l));
  float specular = pow(diffuse, 48.0);
  return min(base * (0.12 + 0.78 * diffuse) + vec3(0.22 * specular), vec3(1.0));
}

vec3 phongDirectional(vec3 p, vec3 n, vec3 l, vec3 eye, vec3 forward, bool ortho, vec3 base) {
  vec3 v = ortho ? -forward : normalize(eye - p);
  vec3 nf = dot(n, v) < 0.0 ? -n : n;
  float diffuse = max(dot(nf, l), 0.0);
  vec3 r = 2.0 * dot(nf, l) * nf - l;
  float specular = diffuse > 0.0 ? pow(max(dot(r, v), 0.0), 48.0) : 0.0;
  return min(base * (0.12 + 0.78 * diffuse) + vec3(0.22 * specular), vec3(1.0));
}

// core/shading.h mirrorColour.
vec3 mirrorColour(vec3 p, vec3 q, vec3 nq, float nqFlag, vec3 l, vec3 eye, vec3 forward, bool ortho, vec3 base) {
  if (nqFlag < -0.5) return 0.12 * base;
  vec3 light = l != vec3(0.0) ? l : ortho ? -forward : normalize(eye - q);
  return phongDirectional(q, nq, light, p, forward, false, base);
}

float screenCurvature(ivec2 px) {
  ivec2 size = textureSize(uPosition, 0);
  float sum = 0.0;
  int axes = 0;
  for (int axis = 0; axis < 2; ++axis) {
    ivec2 d = axis == 0 ? ivec2(1, 0) : ivec2(0, 1);
    ivec2 a = px - d, b = px + d;
    if (a.x < 0 || a.y < 0 || b.x >= size.x || b.y >= size.y) continue;
    vec4 pa = texelFetch(uPosition, a, 0), pb = texelFetch(uPosition, b, 0);
    if (pa.w < 0.5 || pb.w < 0.5) continue;
    vec3 dp = pb.xyz - pa.xyz;
    vec3 dn = texelFetch(uNormal, b, 0).xyz - texelFetch(uNormal, a, 0).xyz;
    float len2 = dot(dp, dp);
    if (!(len2 > 0.0)) continue;
    sum += dot(dn, dp) / len2;
    ++axes;
  }
  return axes > 0 ? sum / float(axes) : 0.0;
}

vec3 curvatureTint(vec3 base, float t) {
  const vec3 convex = vec3(0.85, 0.25, 0.20), concave = vec3(0.20, 0.40, 0.90);
  return t >= 0.0 ? mix(base, convex, min(t, 1.0)) : mix(base, concave, min(-t, 1.0));
}

// core/shading.h methodTint and kFallbackColour.
vec3 methodTint(vec3 base, float fallbackFlag) { return fallbackFlag > 0.5 ? vec3(0.95, 0.55, 0.10) : base; }

void main() {
  ivec2 px = ivec2(gl_FragCoord.xy);
  vec4 p = texelFetch(uPosition, px, 0);
  if (p.w < 0.5) {
    outColour = vec4(uBackground, 0.0);
    return;
  }
  vec4 normal = texelFetch(uNormal, px, 0);
  vec3 n = normal.xyz;
  vec3 base = uBaseColour;
#if SHADE_COLOUR_MAP == 1
  base = curvatureTint(base, screenCurvature(px) * uCurvatureScale);
#elif SHADE_COLOUR_MAP == 2
  base = methodTint(base, normal.w);
#endif
  vec3 c = normal.w < -0.5 ? 0.12 * base  // in shadow (core/shading.h kShadowFlag, kAmbient)
          : uLightDir == vec3(0.0) ? phongHeadLight(p.xyz, n, uEye, uForward, uOrtho != 0, base)
                                   : phongDirectional(p.xyz, n, uLightDir, uEye, uForward, uOrtho != 0, base);
#if SHADE_REFLECT
  {
    vec4 q = texelFetch(uReflectedPosition, px, 0);
    vec4 nq = texelFetch(uReflectedNormal, px, 0);
    vec3 mirror = q.w > 0.5 ? mirrorColour(p.xyz, q.xyz, nq.xyz, nq.w, uLightDir, uEye, uForward, uOrtho != 0, uBaseColour)
                            : uBackground;
    c = mix(c, mirror, uReflectivity);
  }
#endif
  outColour = vec4(c, 1.0);
}
