// The PSS of a point cloud (paper 001 section 5.2; core/point_pss.h): one full-screen pass, each
// fragment its ray through kernel/point_pss.glsl over the grid in storage buffers.
uniform vec3 uShadowLight;  // towards a directional light, zero: no shadow rays
layout(location = 0) out vec4 outPosition;
layout(location = 1) out vec4 outNormal;

void main() {
  vec3 o, d;
  pixelRay(gl_FragCoord.xy, o, d);
  vec3 hit, n;
  int outcome = pointSurfaceHit(o, d, hit, n);
  if (outcome == POINT_MISSED || outcome == POINT_BUDGET) discard;
  outPosition = vec4(hit, 1.0);
  bool dark = uShadowLight != vec3(0.0) && pointInShadow(hit, n, uShadowLight);
  outNormal = vec4(n, dark ? -1.0 : 0.0);  // core/shading.h kShadowFlag
  gl_FragDepth = depthOf(hit);
}
