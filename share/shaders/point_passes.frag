// The paper's multi-pass PSS of a point cloud (paper 001 section 5.2), one pass per PASS (1-6,
// gpu/point_pss_passes.cpp): the neighbours of a ray's point are the points whose discs of radius
// 2h cover its pixel and lie within 2h of it, their sums blended into float targets. The maths is
// kernel/point_pss.glsl's (the grid version): the same fits, solver and tests in another order.
// A ray's state, in R.w: 0 no hit, 1 projecting, 2 converged, 3 drawn at its first intersection.
uniform float uPointTolerance;  // POINT_EPSILON h (mm)

#if PASS == 1
// Intersection: the ray against this point's quadric inside its ball (nearest by the depth test).
flat in int vSlot;
layout(depth_greater) out float gl_FragDepth;
layout(location = 0) out vec4 outR0;  // the first intersection, w: the point's slot
layout(location = 1) out vec4 outN0;  // the quadric's normal there
layout(location = 2) out vec4 outR;   // the ray's point, w: its state
layout(location = 3) out vec4 outG;   // the normal that starts the next inverse power iteration
void main() {
  vec3 o, d;
  pixelRay(gl_FragCoord.xy, o, d);
  LocalPolynomial p;
  if (!pointPolynomialAt(vSlot, p)) discard;
  vec3 centre = gridPoint(vSlot);
  float tc = dot(centre - o, d);
  vec3 rc = o + tc * d;
  float b2 = uPointBall * uPointBall;
  if (dot(rc - centre, rc - centre) > b2) discard;
  float s;
  if (!intersectRayPolynomial(p, rc, d, s)) discard;
  float t = tc + s;
  vec3 x = o + t * d;
  if (!(t > 0.0) || dot(x - centre, x - centre) > b2) discard;
  vec3 local = x - p.q;
  vec3 n = polynomialNormalAt(p, dot(local, p.u), dot(local, p.w));
  outR0 = vec4(x, float(vSlot));  // exact below 2^24 points (the method refuses more)
  outN0 = vec4(n, 1.0);
  outR = vec4(x, 1.0);
  outG = vec4(p.n, 0.0);
  gl_FragDepth = depthOf(x);
}

#elif PASS == 2
// Covariance: this point's weighted moments about the ray's point, summed by additive blending.
flat in int vSlot;
layout(binding = 0) uniform sampler2D uR;
layout(location = 0) out vec4 outC0;  // W, sum w d
layout(location = 1) out vec4 outC1;  // sum w d d^T: xx xy xz yy
layout(location = 2) out vec4 outC2;  // yz zz, count
void main() {
  vec4 r = texelFetch(uR, ivec2(gl_FragCoord.xy), 0);
  if (r.w != 1.0) discard;
  vec3 dd = gridPoint(vSlot) - r.xyz;
  float d2 = dot(dd, dd);
  float radius = POINT_NEIGHBOUR_RADIUS * uPointH;
  if (d2 > radius * radius) discard;
  float w = exp(-d2 / (uPointH * uPointH));
  outC0 = vec4(w, w * dd);
  outC1 = w * vec4(dd.x * dd.x, dd.x * dd.y, dd.x * dd.z, dd.y * dd.y);
  outC2 = vec4(w * dd.y * dd.z, w * dd.z * dd.z, 1.0, 0.0);
}

#elif PASS == 3
// Normals: the inverse power iteration on the covariance about the weighted mean.
layout(binding = 0) uniform sampler2D uR;
layout(binding = 1) uniform sampler2D uC0;
layout(binding = 2) uniform sampler2D uC1;
layout(binding = 3) uniform sampler2D uC2;
layout(binding = 4) uniform sampler2D uG;
layout(location = 0) out vec4 outN;  // n, w: 1 where the neighbourhood holds a fit
void main() {
  ivec2 px = ivec2(gl_FragCoord.xy);
  outN = vec4(0.0);
  if (texelFetch(uR, px, 0).w != 1.0) return;
  vec4 c0 = texelFetch(uC0, px, 0), c1 = texelFetch(uC1, px, 0), c2 = texelFetch(uC2, px, 0);
  PlaneFit f;
  f.W = c0.x;
  f.S1 = c0.yzw;
  f.S2 = mat3(c1.x, c1.y, c1.z, c1.y, c1.w, c2.x, c1.z, c2.x, c2.y);
  f.count = int(c2.z + 0.5);
  if (f.count < POINT_MIN_NEIGHBOURS || planeFitFinalize(f) != FIT_OK) return;
  vec3 n = smallestEigenvector(planeFitCovarianceAbout(f, f.S1 / f.W), texelFetch(uG, px, 0).xyz);
  outN = vec4(n, 1.0);
}

#elif PASS == 4
// The polynomial system: this point's share of the height quadric's normal equations in the frame
// (r, n), coordinates over h as kernel/fits.glsl's QuadricFit, summed by additive blending.
flat in int vSlot;
layout(binding = 0) uniform sampler2D uR;
layout(binding = 1) uniform sampler2D uN;
layout(location = 0) out vec4 outM0;  // m00 m01 m02 m03
layout(location = 1) out vec4 outM1;  // m11 m12 m13 m22
layout(location = 2) out vec4 outM2;  // m23 m33
layout(location = 3) out vec4 outM3;  // the right-hand side
void main() {
  ivec2 px = ivec2(gl_FragCoord.xy);
  vec4 r = texelFetch(uR, px, 0);
  vec4 n = texelFetch(uN, px, 0);
  if (r.w != 1.0 || n.w < 0.5) discard;
  vec3 dd = gridPoint(vSlot) - r.xyz;
  float d2 = dot(dd, dd);
  float radius = POINT_NEIGHBOUR_RADIUS * uPointH;
  if (d2 > radius * radius) discard;
  float w = exp(-d2 / (uPointH * uPointH));
  vec3 u, v;
  tangentFrame(n.xyz, u, v);
  vec3 l = dd / uPointH;
  float x = dot(l, u), y = dot(l, v), z = dot(l, n.xyz);
  vec4 a = vec4(x * x, y * y, x * y, 1.0);
  outM0 = w * a.x * a;
  outM1 = w * vec4(a.y * a.y, a.y * a.z, a.y * a.w, a.z * a.z);
  outM2 = w * vec4(a.z * a.w, a.w * a.w, 0.0, 0.0);
  outM3 = w * z * a;
}

#elif PASS == 5
// Solve and project (kernel/point_pss.glsl pointSurfaceHit's loop body): converged within
// epsilon, or the ray's intersection with the quadric is the next point, unless it leaves
// POINT_BALL_SLACK times the first ball.
layout(binding = 0) uniform sampler2D uR;
layout(binding = 1) uniform sampler2D uR0;
layout(binding = 2) uniform sampler2D uN;
layout(binding = 3) uniform sampler2D uM0;
layout(binding = 4) uniform sampler2D uM1;
layout(binding = 5) uniform sampler2D uM2;
layout(binding = 6) uniform sampler2D uM3;
layout(binding = 7) uniform sampler2D uG;
layout(binding = 8) uniform sampler2D uF;
layout(location = 0) out vec4 outR;
layout(location = 1) out vec4 outG;
layout(location = 2) out vec4 outF;  // the hit's normal
void main() {
  ivec2 px = ivec2(gl_FragCoord.xy);
  vec4 r = texelFetch(uR, px, 0);
  outR = r;
  outG = texelFetch(uG, px, 0);
  outF = texelFetch(uF, px, 0);
  if (r.w != 1.0) return;
  vec4 n = texelFetch(uN, px, 0);
  if (n.w < 0.5) {
    outR.w = 3.0;
    return;
  }
  vec4 m0 = texelFetch(uM0, px, 0), m1 = texelFetch(uM1, px, 0), m2 = texelFetch(uM2, px, 0);
  mat4 m = mat4(m0.x, m0.y, m0.z, m0.w, m0.y, m1.x, m1.y, m1.z, m0.z, m1.y, m1.w, m2.x, m0.w, m1.z, m2.x, m2.y);
  Solve4 sol = solveSymmetric4(m, texelFetch(uM3, px, 0));
  LocalPolynomial p;
  p.q = r.xyz;
  p.n = n.xyz;
  tangentFrame(p.n, p.u, p.w);
  float h = uPointH;
  p.coeff = vec4(sol.x.x / h, sol.x.y / h, sol.x.z / h, sol.x.w * h);
  outG = vec4(p.n, 0.0);
  if (abs(p.coeff.w) < uPointTolerance) {
    outR.w = 2.0;
    outF = vec4(polynomialNormalAt(p, 0.0, 0.0), 0.0);
    return;
  }
  vec3 o, d;
  pixelRay(gl_FragCoord.xy, o, d);
  float s;
  bool met = intersectRayPolynomial(p, r.xyz, d, s);
  vec3 next = r.xyz + s * d;
  vec3 centre = gridPoint(int(texelFetch(uR0, px, 0).w + 0.5));
  float slack = POINT_BALL_SLACK * uPointBall;
  if (!met || dot(next - centre, next - centre) > slack * slack) {
    outR.w = 3.0;
    return;
  }
  vec3 local = next - p.q;
  outR = vec4(next, 1.0);
  outF = vec4(polynomialNormalAt(p, dot(local, p.u), dot(local, p.w)), 0.0);
}

#else
// Resolve into the frame's targets: converged and unsettled rays at their point, the others that
// hit at their first intersection.
layout(binding = 0) uniform sampler2D uR;
layout(binding = 1) uniform sampler2D uR0;
layout(binding = 2) uniform sampler2D uN0;
layout(binding = 3) uniform sampler2D uF;
layout(location = 0) out vec4 outPosition;
layout(location = 1) out vec4 outNormal;
void main() {
  ivec2 px = ivec2(gl_FragCoord.xy);
  vec4 r = texelFetch(uR, px, 0);
  if (r.w < 0.5) discard;
  vec3 hit = r.w > 2.5 ? texelFetch(uR0, px, 0).xyz : r.xyz;
  vec3 n = r.w > 2.5 ? texelFetch(uN0, px, 0).xyz : texelFetch(uF, px, 0).xyz;
  vec3 o, d;
  pixelRay(gl_FragCoord.xy, o, d);
  if (dot(n, d) > 0.0) n = -n;
  outPosition = vec4(hit, 1.0);
  outNormal = vec4(n, 0.0);
  gl_FragDepth = depthOf(hit);
}
#endif
