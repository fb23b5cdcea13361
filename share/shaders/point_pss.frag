// The PSS of a point cloud (paper 001 section 5.2; core/point_pss.h): one full-screen pass, each
// fragment its ray through kernel/point_pss.glsl over the grid in storage buffers.
uniform vec3 uShadowLight;  // towards a directional light, zero: no shadow rays
uniform int uReflect;       // 1: trace each hit's mirror ray into the reflection targets
layout(location = 0) out vec4 outPosition;
layout(location = 1) out vec4 outNormal;
layout(location = 2) out vec4 outReflectedPosition;  // gpu/frame_targets.h bindExtractionWithReflection
layout(location = 3) out vec4 outReflectedNormal;

void main() {
  vec3 o, d;
  pixelRay(gl_FragCoord.xy, o, d);
  vec3 hit, n;
  int outcome = pointSurfaceHit(o, d, hit, n);
  if (outcome == POINT_MISSED || outcome == POINT_BUDGET) discard;
  outPosition = vec4(hit, 1.0);
  bool dark = uShadowLight != vec3(0.0) && pointInShadow(hit, n, uShadowLight);
  outNormal = vec4(n, dark ? -1.0 : 0.0);  // core/shading.h kShadowFlag
  outReflectedPosition = vec4(0.0);
  outReflectedNormal = vec4(0.0);
  vec3 q, nq;
  if (uReflect != 0 && pointMirrorHit(hit, n, d, q, nq)) {
    bool qDark = uShadowLight != vec3(0.0) && pointInShadow(q, nq, uShadowLight);
    outReflectedPosition = vec4(q, 1.0);
    outReflectedNormal = vec4(nq, qDark ? -1.0 : 0.0);
  }
  gl_FragDepth = depthOf(hit);
}
