// Fits as streams (Ponca's init / add(p, w) / finalize() -> status), in the kernel dialect: the
// weighted plane and covariance fit, and the height quadric over a tangent plane (paper 001,
// section 5.1). A neighbour provider (the voxel lattice today, a point grid later) feeds them;
// points are given relative to an origin the caller chooses, which keeps float sums small.

// Weighted moments W = sum w, S1 = sum w p, S2 = sum w p p^T: the plane fit through them and
// the covariance about any point.
struct PlaneFit {
  real W;
  vec3 S1;
  mat3 S2;
  int count;  // points with a positive weight
};

void planeFitInit(INOUT(PlaneFit) f) {
  f.W = 0.0;
  f.S1 = vec3(0.0);
  f.S2 = mat3(0.0);
  f.count = 0;
}

void planeFitAdd(INOUT(PlaneFit) f, vec3 p, real w) {
  f.W += w;
  f.S1 += w * p;
  f.S2 += w * outerProduct(p, p);
  f.count += w > 0.0 ? 1 : 0;
}

// FIT_OK, or FIT_TOO_FEW when the weights vanish.
int planeFitFinalize(IN(PlaneFit) f) { return f.W > WEIGHT_FLOOR ? FIT_OK : FIT_TOO_FEW; }

// Offset t along n of the plane through the weighted mean: eq. 3 of paper 001 with n fixed,
// minimising sum w <n, p - t n>^2 (closed form).
real planeFitOffset(IN(PlaneFit) f, vec3 n) { return dot(n, f.S1) / f.W; }

// Weighted covariance about the point a: sum w (p - a)(p - a)^T, expanded from the moments.
mat3 planeFitCovarianceAbout(IN(PlaneFit) f, vec3 a) {
  return f.S2 - (outerProduct(f.S1, a) + outerProduct(a, f.S1)) + f.W * outerProduct(a, a);
}

// Local frame and polynomial z = A x^2 + B y^2 + C x y + D over H(n, q) (paper 001, section 5.1).
struct LocalPolynomial {
  vec3 q, u, w, n;
  vec4 coeff;  // A, B, C, D
};

// An orthonormal pair (u, w) spanning the plane normal to n.
void tangentFrame(vec3 n, OUT(vec3) u, OUT(vec3) w) {
  vec3 a = abs(n.x) < 0.6 ? vec3(1.0, 0.0, 0.0) : (abs(n.y) < 0.6 ? vec3(0.0, 1.0, 0.0) : vec3(0.0, 0.0, 1.0));
  u = normalize(cross(n, a));
  w = cross(n, u);
}

// World point of the projection of q onto the polynomial: q + g(0, 0) n.
vec3 polynomialProjection(IN(LocalPolynomial) p) { return p.q + p.coeff.w * p.n; }

// Unit normal of the polynomial surface above the local point (x, y).
vec3 polynomialNormalAt(IN(LocalPolynomial) p, real x, real y) {
  vec3 local = vec3(-(2.0 * p.coeff.x * x + p.coeff.z * y), -(2.0 * p.coeff.y * y + p.coeff.z * x), 1.0);
  return normalize(local.x * p.u + local.y * p.w + local.z * p.n);
}

// Parameter s of the ray r + s dir nearest to 0 where it meets the polynomial; false if none.
bool intersectRayPolynomial(IN(LocalPolynomial) p, vec3 r, vec3 dir, OUT(real) s) {
  vec3 o = r - p.q;
  real x0 = dot(o, p.u), y0 = dot(o, p.w), z0 = dot(o, p.n);
  real dx = dot(dir, p.u), dy = dot(dir, p.w), dz = dot(dir, p.n);
  real A = p.coeff.x, B = p.coeff.y, C = p.coeff.z, D = p.coeff.w;
  real a2 = A * dx * dx + B * dy * dy + C * dx * dy;
  real a1 = 2.0 * A * x0 * dx + 2.0 * B * y0 * dy + C * (x0 * dy + y0 * dx) - dz;
  real a0 = A * x0 * x0 + B * y0 * y0 + C * x0 * y0 + D - z0;
  s = 0.0;
  if (abs(a2) <= RAY_QUADRATIC_DEGENERACY * (abs(a1) + 1e-30)) {
    if (!(abs(a1) > 1e-30)) return false;
    s = -a0 / a1;
    return !(isinf(s) || isnan(s));
  }
  real disc = a1 * a1 - 4.0 * a2 * a0;
  if (disc < 0.0) return false;
  real qq = -0.5 * (a1 + (a1 >= 0.0 ? sqrt(disc) : -sqrt(disc)));
  real s1 = qq / a2;
  real s2 = qq != 0.0 ? a0 / qq : s1;
  s = abs(s1) < abs(s2) ? s1 : s2;
  return !(isinf(s) || isnan(s));
}

// Weighted least squares of the height quadric in the frame of (q, n), coordinates scaled by 1/h
// for conditioning: the 4x4 normal equations of paper 001, section 5.1.
struct QuadricFit {
  LocalPolynomial poly;
  real invH;
  mat4 M;
  vec4 rhs;
  real W;
  int count;
};

void quadricFitInit(INOUT(QuadricFit) f, vec3 q, vec3 n, real h) {
  f.poly.q = q;
  f.poly.n = n;
  tangentFrame(n, f.poly.u, f.poly.w);
  f.poly.coeff = vec4(0.0);
  f.invH = 1.0 / h;
  f.M = mat4(0.0);
  f.rhs = vec4(0.0);
  f.W = 0.0;
  f.count = 0;
}

// A point given relative to q, with its weight.
void quadricFitAdd(INOUT(QuadricFit) f, vec3 fromQ, real w) {
  vec3 d = fromQ * f.invH;
  real x = dot(d, f.poly.u), y = dot(d, f.poly.w), z = dot(d, f.poly.n);
  vec4 a = vec4(x * x, y * y, x * y, 1.0);
  f.rhs += w * z * a;
  f.M += w * outerProduct(a, a);
  f.W += w;
  f.count += w > 0.0 ? 1 : 0;
}

// Solves for A, B, C, D: FIT_OK, FIT_TOO_FEW (no weight: the coefficients stay 0) or
// FIT_SINGULAR (fewer independent points than unknowns: the regularised solution is kept).
int quadricFitFinalize(INOUT(QuadricFit) f) {
  if (!(f.W > WEIGHT_FLOOR)) return FIT_TOO_FEW;
  Solve4 s = solveSymmetric4(f.M, f.rhs);
  real h = 1.0 / f.invH;
  f.poly.coeff = vec4(s.x.x / h, s.x.y / h, s.x.z / h, s.x.w * h);
  return s.status;
}
