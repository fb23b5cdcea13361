// GLSL twin of core/pss.cpp and core/solvers.h: the same functions by name, argument order and
// constants, in float (DESIGN.md style rule 1). Compile-time defines: NB_RADIUS, SURFACE_GRADIENT,
// METHOD_CORRECTOR. Positions are world mm, relative to the current point where it matters.

layout(binding = 0) uniform sampler3D uVolume;  // r: normalised value, gba: encoded gradient
uniform ivec3 uDims;
uniform vec3 uOrigin;
uniform vec3 uSpacing;
uniform float uValueMin;
uniform float uValueScale;
uniform float uGradScale;
uniform float uGradBias;
uniform float uMaxGradient;
uniform float uIso;
uniform float uThreshold;
uniform float uKappa;
uniform float uH;
uniform float uB;
uniform float uEpsilon;
uniform float uGuard;
uniform float uA1;
uniform float uTolT;
uniform int uPredictorIterations;
uniform int uCorrectorIterations;
uniform int uCorrectorInnerIterations;
uniform int uReintersections;
uniform float uWindowRadius;  // voxel indices; 0: the paper's box of NB_RADIUS
uniform int uProjectVoxels;
uniform int uPolish;
uniform float uMaxShift;

const int NB_SIDE = 2 * NB_RADIUS + 1;
const int NB_MAX = (NB_SIDE + 1) * (NB_SIDE + 1) * (NB_SIDE + 1);

// Status codes, as core/pss.h PssStatus.
const int STATUS_HIT = 0;
const int STATUS_ZERO_GRADIENT = 1;
const int STATUS_NO_WEIGHT = 2;
const int STATUS_LEFT_BALL = 3;
const int STATUS_NO_INTERSECTION = 4;
const int STATUS_GUARD_REJECTED = 5;
const int STATUS_EXHAUSTED = 6;

vec3 nbD[NB_MAX];   // neighbour position relative to the gather origin
float nbG[NB_MAX];  // feature weight g_j(p_i) times the window
float nbW[NB_MAX];  // window weight
int nbCount;

vec4 sampleVolume(vec3 p) {
  vec3 tc = ((p - uOrigin) / uSpacing + 0.5) / vec3(uDims);
  return texture(uVolume, tc);
}
float decodeValue(float t) { return uValueMin + uValueScale * t; }
vec3 decodeGradient(vec3 t) { return uMaxGradient * (t * uGradScale + uGradBias); }
vec3 trilinearGradient(vec3 p) { return decodeGradient(sampleVolume(p).gba); }

// g1 = exp(-(v - f)^2 / kappa) (iso) or g2 = |grad f|^2 / max^2 (gradient), paper 001 section 4.
float featureWeight(vec4 texel) {
#if SURFACE_GRADIENT
  vec3 g = texel.gba * uGradScale + uGradBias;
  return dot(g, g);
#else
  float dv = uIso - decodeValue(texel.r);
  return exp(-dv * dv / uKappa);
#endif
}


// Voxel centre, or its first-order projection onto the iso-surface (core/pss.cpp fitPoint).
vec3 fitPoint(vec3 p, vec4 texel) {
#if SURFACE_GRADIENT
  return p;
#else
  if (uProjectVoxels == 0) return p;
  vec3 g = decodeGradient(texel.gba);
  float g2 = dot(g, g);
  if (!(g2 > 0.0)) return p;
  vec3 shift = (decodeValue(texel.r) - uIso) / g2 * g;
  float len = length(shift);
  if (len > uMaxShift) shift *= uMaxShift / len;
  return p - shift;
#endif
}

// Voxel range and window of the neighbourhood of `centre`, as core/pss.cpp gatherNeighbours.
void neighbourRange(vec3 centre, out ivec3 lo, out ivec3 hi) {
  vec3 idx = (centre - uOrigin) / uSpacing;
  if (uWindowRadius > 0.0) {
    lo = ivec3(ceil(idx - uWindowRadius));
    hi = ivec3(floor(idx + uWindowRadius));
  } else {
    ivec3 ci = ivec3(floor(idx + 0.5));
    lo = ci - NB_RADIUS;
    hi = ci + NB_RADIUS;
  }
  lo = max(lo, ivec3(0));
  hi = min(hi, uDims - 1);
}

// (1 - d^2/rho^2)^2 inside the window (d in voxel indices), 0 outside; 1 for the box.
float windowWeight(vec3 fromCentre) {
  if (!(uWindowRadius > 0.0)) return 1.0;
  vec3 di = fromCentre / uSpacing;
  float u = 1.0 - dot(di, di) / (uWindowRadius * uWindowRadius);
  return u > 0.0 ? u * u : 0.0;
}

void gatherNeighbours(vec3 centre, vec3 relativeTo) {
  ivec3 lo, hi;
  neighbourRange(centre, lo, hi);
  nbCount = 0;
  for (int z = lo.z; z <= hi.z; ++z)
    for (int y = lo.y; y <= hi.y; ++y)
      for (int x = lo.x; x <= hi.x; ++x) {
        ivec3 v = ivec3(x, y, z);
        vec3 p = uOrigin + vec3(v) * uSpacing;
        float w = windowWeight(p - centre);
        if (!(w > 0.0)) continue;
        vec4 texel = texelFetch(uVolume, v, 0);
        nbD[nbCount] = fitPoint(p, texel) - relativeTo;
        nbW[nbCount] = w;
        nbG[nbCount] = w * featureWeight(texel);
        ++nbCount;
      }
}

mat3 outerProduct3(vec3 a, vec3 b) { return mat3(a * b.x, a * b.y, a * b.z); }

// The predictor's sums straight from the texture: W = sum g, S1 = sum g d, S2 = sum g d d^T with
// d = p_i - relativeTo over the block around `centre`. Same values as gatherNeighbours + a loop,
// without the private arrays, which llvmpipe keeps in scratch memory: the predictor measured
// 1.25x faster this way (128^2 sphere, 590 -> 480 ms), so the gather loop is repeated on purpose.
void predictorMoments(vec3 centre, vec3 relativeTo, out float W, out vec3 S1, out mat3 S2) {
  ivec3 lo, hi;
  neighbourRange(centre, lo, hi);
  W = 0.0;
  S1 = vec3(0.0);
  S2 = mat3(0.0);
  for (int z = lo.z; z <= hi.z; ++z)
    for (int y = lo.y; y <= hi.y; ++y)
      for (int x = lo.x; x <= hi.x; ++x) {
        ivec3 v = ivec3(x, y, z);
        vec3 p = uOrigin + vec3(v) * uSpacing;
        float w = windowWeight(p - centre);
        if (!(w > 0.0)) continue;
        vec4 texel = texelFetch(uVolume, v, 0);
        vec3 d = fitPoint(p, texel) - relativeTo;
        float g = w * featureWeight(texel);
        W += g;
        S1 += g * d;
        S2 += g * outerProduct3(d, d);
      }
}

vec3 smallestEigenvector(mat3 c, vec3 guess) {
  float trace = c[0][0] + c[1][1] + c[2][2];
  if (!(trace > 0.0)) return guess;
  mat3 a = c + mat3(1e-6 * trace);
  float det = determinant(a);
  if (!(abs(det) > 1e-30 * trace * trace * trace)) return guess;
  mat3 inv = inverse(a);
  vec3 x = guess;
  for (int i = 0; i < 8; ++i) {
    vec3 y = inv * x;
    float len = length(y);
    if (!(len > 0.0) || isinf(len) || isnan(len)) return guess;
    x = y / len;
  }
  return x;
}

// LDL^T of a symmetric 4x4 system with a Tikhonov shift of 1e-6 of the mean diagonal (float: the
// CPU twin uses 1e-9 in double).
vec4 solveSymmetric4(mat4 a, vec4 b) {
  float diag = 0.25 * (a[0][0] + a[1][1] + a[2][2] + a[3][3]);
  if (!(diag > 0.0)) return vec4(0.0);
  float shift = 1e-6 * diag;
  float l[16];
  float d[4];
  for (int i = 0; i < 16; ++i) l[i] = 0.0;
  for (int j = 0; j < 4; ++j) {
    float s = a[j][j] + shift;
    for (int k = 0; k < j; ++k) s -= l[j * 4 + k] * l[j * 4 + k] * d[k];
    d[j] = max(s, shift);
    for (int i = j + 1; i < 4; ++i) {
      float t = a[i][j];
      for (int k = 0; k < j; ++k) t -= l[i * 4 + k] * l[j * 4 + k] * d[k];
      l[i * 4 + j] = t / d[j];
    }
  }
  float y[4];
  for (int i = 0; i < 4; ++i) {
    y[i] = b[i];
    for (int k = 0; k < i; ++k) y[i] -= l[i * 4 + k] * y[k];
  }
  vec4 x;
  for (int i = 3; i >= 0; --i) {
    x[i] = y[i] / d[i];
    for (int k = i + 1; k < 4; ++k) x[i] -= l[k * 4 + i] * x[k];
  }
  return x;
}

struct LocalPolynomial {
  vec3 q, u, w, n;
  vec4 coeff;  // A, B, C, D of z = A x^2 + B y^2 + C x y + D
};

void tangentFrame(vec3 n, out vec3 u, out vec3 w) {
  vec3 a = abs(n.x) < 0.6 ? vec3(1, 0, 0) : (abs(n.y) < 0.6 ? vec3(0, 1, 0) : vec3(0, 0, 1));
  u = normalize(cross(n, a));
  w = cross(n, u);
}

// Weights come from fitWeight(i) so the predictor (g) and corrector (Q) share the loop.
float fitWeights[NB_MAX];

LocalPolynomial fitPolynomial(vec3 q, vec3 n, vec3 toQ, float h) {
  LocalPolynomial poly;
  poly.q = q;
  poly.n = n;
  tangentFrame(n, poly.u, poly.w);
  mat4 m = mat4(0.0);
  vec4 rhs = vec4(0.0);
  for (int i = 0; i < nbCount; ++i) {
    float wgt = fitWeights[i];
    if (!(wgt > 0.0)) continue;
    vec3 d = (nbD[i] - toQ) / h;
    float x = dot(d, poly.u), y = dot(d, poly.w), z = dot(d, n);
    vec4 a = vec4(x * x, y * y, x * y, 1.0);
    rhs += wgt * a * z;
    m += wgt * outerProduct(a, a);
  }
  vec4 x4 = solveSymmetric4(m, rhs);
  poly.coeff = vec4(x4.x / h, x4.y / h, x4.z / h, x4.w * h);
  return poly;
}


// fitPolynomial with the feature weights g, read straight from the texture (see predictorMoments).
LocalPolynomial fitPolynomialFeatureWeights(vec3 q, vec3 n, float h, out float W) {
  LocalPolynomial poly;
  poly.q = q;
  poly.n = n;
  tangentFrame(n, poly.u, poly.w);
  mat4 m = mat4(0.0);
  vec4 rhs = vec4(0.0);
  W = 0.0;
  ivec3 lo, hi;
  neighbourRange(q, lo, hi);
  for (int z = lo.z; z <= hi.z; ++z)
    for (int y = lo.y; y <= hi.y; ++y)
      for (int x = lo.x; x <= hi.x; ++x) {
        ivec3 v = ivec3(x, y, z);
        vec3 p = uOrigin + vec3(v) * uSpacing;
        float wgt = windowWeight(p - q);
        if (!(wgt > 0.0)) continue;
        vec4 texel = texelFetch(uVolume, v, 0);
        wgt *= featureWeight(texel);
        W += wgt;
        if (!(wgt > 0.0)) continue;
        vec3 d = (fitPoint(p, texel) - q) / h;
        float x2 = dot(d, poly.u), y2 = dot(d, poly.w), z2 = dot(d, n);
        vec4 a = vec4(x2 * x2, y2 * y2, x2 * y2, 1.0);
        rhs += wgt * a * z2;
        m += wgt * outerProduct(a, a);
      }
  vec4 x4 = solveSymmetric4(m, rhs);
  poly.coeff = vec4(x4.x / h, x4.y / h, x4.z / h, x4.w * h);
  return poly;
}

vec3 polynomialProjection(LocalPolynomial p) { return p.q + p.coeff.w * p.n; }

vec3 polynomialNormalAt(LocalPolynomial p, float x, float y) {
  vec3 local = vec3(-(2.0 * p.coeff.x * x + p.coeff.z * y), -(2.0 * p.coeff.y * y + p.coeff.z * x), 1.0);
  return normalize(local.x * p.u + local.y * p.w + local.z * p.n);
}

// Predictor (WLS), paper 001 section 5.1: eq. 3 in t (closed form), covariance normal about
// q = r + t n, iterated; then the polynomial with weights g_j.
int predictorProject(vec3 r, out LocalPolynomial poly) {
  vec3 g = trilinearGradient(r);
  float glen = length(g);
  if (!(glen > 1e-9 * uMaxGradient) || !(uMaxGradient > 0.0)) return STATUS_ZERO_GRADIENT;
  vec3 n = g / glen;
  vec3 q = r;
  float t = 0.0;
  for (int it = 0; it < uPredictorIterations; ++it) {
    float W;
    vec3 S1;
    mat3 S2;
    predictorMoments(q, r, W, S1, S2);
    if (!(W > 1e-12)) return STATUS_NO_WEIGHT;
    float tNew = dot(n, S1) / W;
    mat3 cov = S2 - tNew * (outerProduct3(S1, n) + outerProduct3(n, S1)) + (tNew * tNew * W) * outerProduct3(n, n);
    vec3 nNew = smallestEigenvector(cov, n);
    if (dot(nNew, n) < 0.0) nNew = -nNew;
    q = r + tNew * n;
    bool settled = abs(tNew - t) < uTolT;
    t = tNew;
    n = nNew;
    if (settled) break;
  }
  float W;
  poly = fitPolynomialFeatureWeights(q, n, uH, W);
  if (!(W > 1e-12)) return STATUS_NO_WEIGHT;
  return STATUS_HIT;
}

#if METHOD_CORRECTOR
float nbSqLen[NB_MAX];

// Eq. 4 of paper 001 and its derivative in t, Q = a1 g + a2 exp(-|p - (P + t n)|^2 / h^2).
float correctorEnergy(float t, vec3 n, out float dE) {
  float invH2 = 1.0 / (uH * uH);
  float a2 = 1.0 - uA1;
  float E = 0.0;
  dE = 0.0;
  for (int i = 0; i < nbCount; ++i) {
    float delta = dot(n, nbD[i]);
    float e = delta - t;
    float g3 = exp(-(nbSqLen[i] - 2.0 * t * delta + t * t) * invH2);
    float Q = uA1 * nbG[i] + a2 * nbW[i] * g3;
    float dQ = a2 * nbW[i] * g3 * 2.0 * e * invH2;
    E += Q * e * e;
    dE += dQ * e * e - 2.0 * Q * e;
  }
  return E;
}

// Brent's method with derivatives (Numerical Recipes dbrent), absolute tolerance, bounded.
float brentWithDerivative(vec3 n, float lo, float hi, float x0, float tol, int maxIterations) {
  const float zeps = 1e-12;
  float a = lo, b = hi;
  float x = x0, w = x0, v = x0;
  float dx, dw, dv, du;
  float fx = correctorEnergy(x, n, dx);
  float fw = fx, fv = fx;
  dw = dx;
  dv = dx;
  float d = 0.0, e = 0.0;
  for (int iter = 0; iter < maxIterations; ++iter) {
    float xm = 0.5 * (a + b);
    float tol1 = tol + zeps, tol2 = 2.0 * tol1;
    if (abs(x - xm) <= (tol2 - 0.5 * (b - a))) break;
    if (abs(e) > tol1) {
      float d1 = 2.0 * (b - a), d2 = d1;
      if (dw != dx) d1 = (w - x) * dx / (dx - dw);
      if (dv != dx) d2 = (v - x) * dx / (dx - dv);
      float u1 = x + d1, u2 = x + d2;
      bool ok1 = (a - u1) * (u1 - b) > 0.0 && dx * d1 <= 0.0;
      bool ok2 = (a - u2) * (u2 - b) > 0.0 && dx * d2 <= 0.0;
      float olde = e;
      e = d;
      if (ok1 || ok2) {
        d = (ok1 && ok2) ? (abs(d1) < abs(d2) ? d1 : d2) : (ok1 ? d1 : d2);
        if (abs(d) <= abs(0.5 * olde)) {
          float u = x + d;
          if (u - a < tol2 || b - u < tol2) d = (xm - x) >= 0.0 ? tol1 : -tol1;
        } else {
          e = dx >= 0.0 ? a - x : b - x;
          d = 0.5 * e;
        }
      } else {
        e = dx >= 0.0 ? a - x : b - x;
        d = 0.5 * e;
      }
    } else {
      e = dx >= 0.0 ? a - x : b - x;
      d = 0.5 * e;
    }
    float u, fu;
    if (abs(d) >= tol1) {
      u = x + d;
      fu = correctorEnergy(u, n, du);
    } else {
      u = x + (d >= 0.0 ? tol1 : -tol1);
      fu = correctorEnergy(u, n, du);
      if (fu > fx) break;
    }
    if (fu <= fx) {
      if (u >= x) a = x; else b = x;
      v = w; fv = fw; dv = dw;
      w = x; fw = fx; dw = dx;
      x = u; fx = fu; dx = du;
    } else {
      if (u < x) a = u; else b = u;
      if (fu <= fw || w == x) {
        v = w; fv = fw; dv = dw;
        w = u; fw = fu; dw = du;
      } else if (fu < fv || v == x || v == w) {
        v = u; fv = fu; dv = du;
      }
    }
  }
  return x;
}

// Corrector (MLS), paper 001 section 5.1.
int correctorProject(inout LocalPolynomial poly) {
  vec3 P = polynomialProjection(poly);
  vec3 n = poly.n;
  gatherNeighbours(P, P);
  float invH2 = 1.0 / (uH * uH);
  float a2 = 1.0 - uA1;
  for (int i = 0; i < nbCount; ++i) nbSqLen[i] = dot(nbD[i], nbD[i]);
  float t = 0.0;
  for (int it = 0; it < uCorrectorInnerIterations; ++it) {
    float tNew = brentWithDerivative(n, -uB, uB, clamp(t, -uB, uB), 1e-4 * uH, 20);
    mat3 cov = mat3(0.0);
    float W = 0.0;
    for (int i = 0; i < nbCount; ++i) {
      float delta = dot(n, nbD[i]);
      float Q = uA1 * nbG[i] + a2 * nbW[i] * exp(-(nbSqLen[i] - 2.0 * tNew * delta + tNew * tNew) * invH2);
      cov += Q * outerProduct3(nbD[i], nbD[i]);
      W += Q;
    }
    if (!(W > 1e-12)) return STATUS_NO_WEIGHT;
    vec3 nNew = smallestEigenvector(cov, n);
    if (dot(nNew, n) < 0.0) nNew = -nNew;
    bool settled = abs(tNew - t) < uTolT;
    t = tNew;
    n = nNew;
    if (settled) break;
  }
  vec3 q = P + t * n;
  for (int i = 0; i < nbCount; ++i) {
    vec3 dq = nbD[i] - t * n;
    fitWeights[i] = uA1 * nbG[i] + a2 * nbW[i] * exp(-dot(dq, dq) * invH2);
  }
  poly = fitPolynomial(q, n, t * n, uH);
  return STATUS_HIT;
}
#endif

int pssProject(vec3 r, out LocalPolynomial poly) {
  int status = predictorProject(r, poly);
#if METHOD_CORRECTOR
  for (int i = 0; i < uCorrectorIterations && status == STATUS_HIT; ++i) status = correctorProject(poly);
#endif
  return status;
}

bool intersectRayPolynomial(LocalPolynomial p, vec3 r, vec3 dir, out float s) {
  vec3 o = r - p.q;
  float x0 = dot(o, p.u), y0 = dot(o, p.w), z0 = dot(o, p.n);
  float dx = dot(dir, p.u), dy = dot(dir, p.w), dz = dot(dir, p.n);
  float A = p.coeff.x, B = p.coeff.y, C = p.coeff.z, D = p.coeff.w;
  float a2 = A * dx * dx + B * dy * dy + C * dx * dy;
  float a1 = 2.0 * A * x0 * dx + 2.0 * B * y0 * dy + C * (x0 * dy + y0 * dx) - dz;
  float a0 = A * x0 * x0 + B * y0 * y0 + C * x0 * y0 + D - z0;
  s = 0.0;
  if (abs(a2) <= 1e-6 * (abs(a1) + 1e-30)) {
    if (!(abs(a1) > 1e-30)) return false;
    s = -a0 / a1;
    return !(isinf(s) || isnan(s));
  }
  float disc = a1 * a1 - 4.0 * a2 * a0;
  if (disc < 0.0) return false;
  float qq = -0.5 * (a1 + (a1 >= 0.0 ? sqrt(disc) : -sqrt(disc)));
  float s1 = qq / a2;
  float s2 = qq != 0.0 ? a0 / qq : s1;
  s = abs(s1) < abs(s2) ? s1 : s2;
  return !(isinf(s) || isnan(s));
}

// Acceptance, re-intersection inside the ball of radius b (bounded) and the consistency guard
// (the guard is not in paper 001; see core/pss.cpp).
int pssRayStep(vec3 r, vec3 dir, out vec3 hit, out vec3 normal, out int projections) {
  projections = 0;
  hit = vec3(0.0);
  normal = vec3(0.0);
  for (int attempt = 0; attempt <= uReintersections; ++attempt) {
    LocalPolynomial poly;
    int status = pssProject(r, poly);
    if (status != STATUS_HIT) return status;
    ++projections;
    if (length(polynomialProjection(poly) - r) <= uEpsilon) {
      vec4 s = sampleVolume(r);
      vec3 g = decodeGradient(s.gba);
#if SURFACE_GRADIENT
      vec3 gn = g / uMaxGradient;
      bool consistent = dot(gn, gn) >= 0.5 * uThreshold;
#else
      bool consistent = abs(decodeValue(s.r) - uIso) <= uGuard * length(g);
#endif
      if (!consistent) return STATUS_GUARD_REJECTED;
      // Polish (core/pss.cpp): onto the ray-polynomial hit, and fit once more there.
      float sPolish;
      if (uPolish != 0 && intersectRayPolynomial(poly, r, dir, sPolish) && abs(sPolish) <= uEpsilon) {
        LocalPolynomial again;
        if (pssProject(r + sPolish * dir, again) == STATUS_HIT) {
          ++projections;
          r += sPolish * dir;
          poly = again;
        }
      }
      vec3 o = r - poly.q;
      vec3 nrm = polynomialNormalAt(poly, dot(o, poly.u), dot(o, poly.w));
      normal = dot(nrm, dir) > 0.0 ? -nrm : nrm;
      hit = r;
      return STATUS_HIT;
    }
    float s;
    if (!intersectRayPolynomial(poly, r, dir, s)) return STATUS_NO_INTERSECTION;
    if (abs(s) > uB) return STATUS_LEFT_BALL;
    r += s * dir;
  }
  return STATUS_EXHAUSTED;
}
