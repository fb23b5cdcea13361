// SLIM surfels on the GPU (paper 002; the GLSL twin of core/slim_blend.cpp): one per instance in
// an SSBO, the ray's intersections with a surfel's surface f = w - poly(u, v) = 0 as a cubic in
// the ray parameter, and the blend weight. Float; the CPU reference runs the same steps in double.
// SLIM_CUBIC (defined by the program) is 0 for a model without cubic terms: the cubic's root
// finder is then left out, not branched around (llvmpipe runs a branch's code under lane masks
// whether any lane takes it or not).
struct SlimSurfel {
  vec4 centreRadius;  // xyz centre, w radius r
  vec4 u, v, n;       // the frame (xyz)
  vec4 a0, a1, a2;    // coefficients 0-3, 4-7, 8-9 of poly: 1, u, v, u^2, uv, v^2, u^3, u^2v, uv^2, v^3;
                      // a2.zw: the range of w over the surface inside the alpha-ball (gpu/slim_method.cpp)
};
layout(std430, binding = 6) readonly buffer SlimSurfels { SlimSurfel uSurfels[]; };
uniform float uAlpha;

float slimCoefficient(SlimSurfel s, int k) {
  return k < 4 ? s.a0[k] : k < 8 ? s.a1[k - 4] : s.a2[k - 8];
}

// Products of polynomials in the ray offset (x0 + x1 s + x2 s^2 + x3 s^3), truncated at degree 3.
vec4 polyMul(vec4 a, vec4 b) {
  return vec4(a.x * b.x, a.x * b.y + a.y * b.x, a.x * b.z + a.y * b.y + a.z * b.x,
              a.x * b.w + a.y * b.z + a.z * b.y + a.w * b.x);
}

// f along the ray o + (tc + s) d, tc the ray's closest approach to the centre (so s is of the
// order of r and the cubic is well conditioned in float): its coefficients in s.
vec4 slimCubic(SlimSurfel s, vec3 o, vec3 d, float tc) {
  vec3 p = o + tc * d - s.centreRadius.xyz;
  vec4 U = vec4(dot(p, s.u.xyz), dot(d, s.u.xyz), 0.0, 0.0);
  vec4 V = vec4(dot(p, s.v.xyz), dot(d, s.v.xyz), 0.0, 0.0);
  vec4 W = vec4(dot(p, s.n.xyz), dot(d, s.n.xyz), 0.0, 0.0);
  vec4 UU = polyMul(U, U), UV = polyMul(U, V), VV = polyMul(V, V);
  vec4 poly = vec4(slimCoefficient(s, 0), 0.0, 0.0, 0.0) + slimCoefficient(s, 1) * U + slimCoefficient(s, 2) * V +
              slimCoefficient(s, 3) * UU + slimCoefficient(s, 4) * UV + slimCoefficient(s, 5) * VV;
#if SLIM_CUBIC
  poly += slimCoefficient(s, 6) * polyMul(UU, U) + slimCoefficient(s, 7) * polyMul(UU, V) +
          slimCoefficient(s, 8) * polyMul(VV, U) + slimCoefficient(s, 9) * polyMul(VV, V);
#endif
  return W - poly;
}

float cubicAt(vec4 k, float s) { return k.x + s * (k.y + s * (k.z + s * k.w)); }

// The root of the cubic in [lo, hi] where it changes sign (monotone there): eight bisections, then
// Newton's steps kept inside the bracket until they stall (float resolution of the span).
float bisectRoot(vec4 k, float lo, float hi) {
  float flo = cubicAt(k, lo);
  for (int i = 0; i < 8; ++i) {
    float m = 0.5 * (lo + hi), fm = cubicAt(k, m);
    if ((fm < 0.0) == (flo < 0.0)) { lo = m; flo = fm; } else { hi = m; }
  }
  float x = 0.5 * (lo + hi);
  for (int i = 0; i < 16; ++i) {
    float fx = cubicAt(k, x), dfx = k.y + x * (2.0 * k.z + 3.0 * k.w * x);
    if ((fx < 0.0) == (flo < 0.0)) lo = x; else hi = x;
    float next = dfx != 0.0 ? x - fx / dfx : 0.5 * (lo + hi);
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    if (abs(next - x) <= 1e-6 * (abs(x) + 1.0)) { x = next; break; }
    x = next;
  }
  return x;
}

// The same for f of degree <= 2 (k.w = 0: every surfel of a degree 1 or 2 model), in closed form:
// the cancellation-free pair of roots (Numerical Recipes 5.6), a double root left out as above.
int quadraticRoots(vec4 k, float s0, float s1, out float roots[3]) {
  int found = 0;
  if (k.z == 0.0) {
    if (k.y == 0.0) return 0;
    float x = -k.x / k.y;
    if (x >= s0 && x <= s1) roots[found++] = x;
    return found;
  }
  float disc = k.y * k.y - 4.0 * k.z * k.x;
  if (!(disc > 0.0)) return 0;
  float q = -0.5 * (k.y + (k.y >= 0.0 ? sqrt(disc) : -sqrt(disc)));
  float x1 = q / k.z, x2 = q != 0.0 ? k.x / q : x1;
  float lo = min(x1, x2), hi = max(x1, x2);
  if (lo >= s0 && lo <= s1) roots[found++] = lo;
  if (hi >= s0 && hi <= s1 && hi != lo) roots[found++] = hi;
  return found;
}

// Roots of the cubic in [s0, s1] in increasing order (up to 3; tangent double roots are not
// reported): the interval split where f' = 0, a root on each piece whose ends differ in sign.
int cubicRoots(vec4 k, float s0, float s1, out float roots[3]) {
#if !SLIM_CUBIC
  return quadraticRoots(k, s0, s1, roots);
#else
  if (k.w == 0.0) return quadraticRoots(k, s0, s1, roots);
  float cuts[4];
  int count = 0;
  cuts[count++] = s0;
  // f' = k.y + 2 k.z s + 3 k.w s^2
  float qa = 3.0 * k.w, qb = 2.0 * k.z, qc = k.y;
  float c1 = s1, c2 = s1;
  if (abs(qa) > 1e-20) {
    float disc = qb * qb - 4.0 * qa * qc;
    if (disc > 0.0) {
      float r = sqrt(disc);
      float qq = -0.5 * (qb + (qb >= 0.0 ? r : -r));
      float x1 = qq / qa, x2 = qq != 0.0 ? qc / qq : x1;
      c1 = min(x1, x2);
      c2 = max(x1, x2);
    }
  } else if (abs(qb) > 1e-20) {
    c1 = -qc / qb;
  }
  if (c1 > s0 && c1 < s1) cuts[count++] = c1;
  if (c2 > s0 && c2 < s1 && c2 != c1) cuts[count++] = c2;
  cuts[count++] = s1;
  int found = 0;
  for (int i = 0; i + 1 < count; ++i) {
    float a = cuts[i], b = cuts[i + 1];
    float fa = cubicAt(k, a), fb = cubicAt(k, b);
    if (fa == 0.0) { roots[found++] = a; continue; }
    if ((fa < 0.0) != (fb < 0.0)) roots[found++] = bisectRoot(k, a, b);
  }
  return found;
#endif
}

// The ray's interval inside a ball, as offsets from the closest approach tc; false when it misses.
bool ballSpan(vec3 o, vec3 d, vec3 c, float R, out float tc, out float span) {
  tc = dot(c - o, d);
  vec3 p = o + tc * d - c;
  float h2 = R * R - dot(p, p);
  span = h2 > 0.0 ? sqrt(h2) : 0.0;
  return h2 > 0.0;
}

// The quadratic B-spline weight of core/slim.h slimWeight: 1 at the centre, 0 from R on.
float slimWeight(float dist, float R) {
  if (!(R > 0.0)) return 0.0;
  float t = 1.5 * dist / R;
  if (t >= 1.5) return 0.0;
  float b = t < 0.5 ? 0.75 - t * t : 0.5 * (1.5 - t) * (1.5 - t);
  return b / 0.75;
}

// The unit gradient of f at a world point q (the outward normal side: n . grad > 0).
vec3 slimUnitGradient(SlimSurfel s, vec3 q) {
  vec3 p = q - s.centreRadius.xyz;
  float x = dot(p, s.u.xyz), y = dot(p, s.v.xyz);
  float px = slimCoefficient(s, 1) + 2.0 * slimCoefficient(s, 3) * x + slimCoefficient(s, 4) * y;
  float py = slimCoefficient(s, 2) + slimCoefficient(s, 4) * x + 2.0 * slimCoefficient(s, 5) * y;
#if SLIM_CUBIC
  px += 3.0 * slimCoefficient(s, 6) * x * x + 2.0 * slimCoefficient(s, 7) * x * y + slimCoefficient(s, 8) * y * y;
  py += slimCoefficient(s, 7) * x * x + 2.0 * slimCoefficient(s, 8) * x * y + 3.0 * slimCoefficient(s, 9) * y * y;
#endif
  return normalize(s.n.xyz - px * s.u.xyz - py * s.v.xyz);
}
