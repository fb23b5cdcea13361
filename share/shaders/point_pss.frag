// The PSS of a point cloud (paper 001 section 5.2; core/point_pss.h): one full-screen pass, each
// fragment its ray through kernel/point_pss.glsl over the grid in storage buffers. The primary
// ray's nearest ball is uPlaneSlot's texel (the rasterised tangent planes of point_plane.vert, -1
// none); shadow and mirror rays walk the grid for theirs.
// Compiled per variant (gpu/point_pss_method.cpp), because llvmpipe runs a shader's straight-line
// code under lane masks whether any lane needs it or not: a pixel that discards at once still pays
// for every branch the source holds (measured on the bunny at 512^2: with every pixel discarding
// on the first line, the pass with the shadow and mirror code in it took 100-125 ms; an empty
// pass takes 1 ms).
//   SHADOWS  1: every hit traces a shadow ray towards uShadowLight
//   REFLECT  1: every hit traces its mirror ray into the reflection targets
uniform vec3 uShadowLight;  // towards a directional light (SHADOWS)
layout(binding = 0) uniform isampler2D uPlaneSlot;
layout(location = 0) out vec4 outPosition;
layout(location = 1) out vec4 outNormal;
layout(location = 2) out vec4 outReflectedPosition;  // gpu/frame_targets.h bindExtractionWithReflection
layout(location = 3) out vec4 outReflectedNormal;

void main() {
  vec3 o, d;
  pixelRay(gl_FragCoord.xy, o, d);
  vec3 hit, n;
  int slot = texelFetch(uPlaneSlot, ivec2(gl_FragCoord.xy), 0).x;
  if (slot < 0) discard;
  int outcome = pointSurfaceHitOnBall(o, d, slot, hit, n);
  if (outcome == POINT_MISSED || outcome == POINT_BUDGET) discard;
  outPosition = vec4(hit, 1.0);
#if SHADOWS
  bool dark = pointInShadow(hit, n, uShadowLight);
#else
  bool dark = false;
#endif
  outNormal = vec4(n, dark ? -1.0 : 0.0);  // core/shading.h kShadowFlag
  outReflectedPosition = vec4(0.0);
  outReflectedNormal = vec4(0.0);
#if REFLECT
  vec3 q, nq;
  if (pointMirrorHit(hit, n, d, q, nq)) {
#if SHADOWS
    bool qDark = pointInShadow(q, nq, uShadowLight);
#else
    bool qDark = false;
#endif
    outReflectedPosition = vec4(q, 1.0);
    outReflectedNormal = vec4(nq, qDark ? -1.0 : 0.0);
  }
#endif
  gl_FragDepth = depthOf(hit);
}
