// Small dense solvers of the projection (paper 001, section 5.1), in the kernel dialect: compiled
// as GLSL (float) and as C++ (double) from this one source. None divides by zero: degenerate
// input gives a status or the fallback the comment names, never NaN.

// Unit eigenvector of the smallest eigenvalue of a symmetric positive semi-definite 3x3 matrix by
// the inverse power method ("[PTVF94]" in paper 001), started from `guess`. The shift of
// EIGEN_SHIFT of the trace keeps an exactly planar neighbourhood (smallest eigenvalue 0)
// invertible; an isotropic matrix has every vector as eigenvector and returns the guess, as does
// a zero or singular matrix.
vec3 smallestEigenvector(mat3 c, vec3 guess) {
  real trace = c[0][0] + c[1][1] + c[2][2];
  if (!(trace > 0.0)) return guess;
  mat3 a = c + mat3(EIGEN_SHIFT * trace);
  real det = determinant(a);
  if (!(abs(det) > EIGEN_DETERMINANT_FLOOR * trace * trace * trace)) return guess;
  mat3 inv = inverse(a);
  vec3 x = guess;
  for (int i = 0; i < EIGEN_ITERATIONS; ++i) {
    vec3 y = inv * x;
    real len = length(y);
    if (!(len > 0.0) || isinf(len) || isnan(len)) return guess;
    x = y / len;
  }
  return x;
}

// The solution of a symmetric positive semi-definite 4x4 system a x = b, with its status.
struct Solve4 {
  vec4 x;
  int status;  // FIT_OK, or FIT_SINGULAR when a pivot vanished (x is then the regularised solution)
};

// LDL^T with a Tikhonov shift of TIKHONOV_SHIFT of the mean diagonal, so rank-deficient normal
// equations (collinear or coplanar neighbours) give the small-norm solution instead of NaN.
Solve4 solveSymmetric4(mat4 a, vec4 b) {
  Solve4 res;
  res.x = vec4(0.0);
  res.status = FIT_SINGULAR;
  real diag = 0.25 * (a[0][0] + a[1][1] + a[2][2] + a[3][3]);
  if (!(diag > 0.0) || isinf(diag)) return res;
  real shift = TIKHONOV_SHIFT * diag;
  real l[16];
  real d[4];
  for (int i = 0; i < 16; ++i) l[i] = 0.0;
  res.status = FIT_OK;
  for (int j = 0; j < 4; ++j) {
    real s = a[j][j] + shift;
    for (int k = 0; k < j; ++k) s -= l[j * 4 + k] * l[j * 4 + k] * d[k];
    if (s - shift < SINGULAR_PIVOT * diag) res.status = FIT_SINGULAR;
    d[j] = max(s, shift);
    for (int i = j + 1; i < 4; ++i) {
      real t = a[i][j];
      for (int k = 0; k < j; ++k) t -= l[i * 4 + k] * l[j * 4 + k] * d[k];
      l[i * 4 + j] = t / d[j];
    }
  }
  real y[4];
  for (int i = 0; i < 4; ++i) {
    y[i] = b[i];
    for (int k = 0; k < i; ++k) y[i] -= l[i * 4 + k] * y[k];
  }
  for (int i = 3; i >= 0; --i) {
    real xi = y[i] / d[i];
    for (int k = i + 1; k < 4; ++k) xi -= l[k * 4 + i] * res.x[k];
    res.x[i] = xi;
  }
  return res;
}

// Brent's method with derivatives (Numerical Recipes "dbrent", cited by paper 001, section 5.1),
// by reverse communication so that one source serves any function on both backends:
//   brentStart(s, lo, hi, x0, f(x0), f'(x0), tol, maxIterations);
//   for (k < maxIterations) { if (!brentPropose(s)) break; fu = f(s.u, du); brentTell(s, fu, du); }
// then s.x is the minimum. The answer never leaves [lo, hi] (an unbracketed minimum ends at the
// nearer end); s.converged is false when maxIterations ran out first. tol is absolute.
struct BrentSearch {
  real a, b, x, w, v, fx, fw, fv, dx, dw, dv, d, e, tol, u;
  int iterations, maxIterations, evaluations;
  bool smallStep, done, converged;
};

void brentStart(INOUT(BrentSearch) s, real lo, real hi, real x0, real fx0, real dx0, real tol, int maxIterations) {
  s.a = lo;
  s.b = hi;
  s.x = x0;
  s.w = x0;
  s.v = x0;
  s.fx = fx0;
  s.fw = fx0;
  s.fv = fx0;
  s.dx = dx0;
  s.dw = dx0;
  s.dv = dx0;
  s.d = 0.0;
  s.e = 0.0;
  s.u = x0;
  s.tol = tol;
  s.iterations = 0;
  s.maxIterations = maxIterations;
  s.evaluations = 1;
  s.smallStep = false;
  s.done = false;
  s.converged = false;
}

// False when the search has ended; otherwise s.u is the next point to evaluate.
bool brentPropose(INOUT(BrentSearch) s) {
  if (s.done) return false;
  if (s.iterations >= s.maxIterations) {
    s.done = true;
    return false;
  }
  real xm = 0.5 * (s.a + s.b);
  real tol1 = s.tol + BRENT_ZEPS, tol2 = 2.0 * tol1;
  if (abs(s.x - xm) <= (tol2 - 0.5 * (s.b - s.a))) {
    s.done = true;
    s.converged = true;
    return false;
  }
  if (abs(s.e) > tol1) {
    real d1 = 2.0 * (s.b - s.a), d2 = d1;
    if (s.dw != s.dx) d1 = (s.w - s.x) * s.dx / (s.dx - s.dw);
    if (s.dv != s.dx) d2 = (s.v - s.x) * s.dx / (s.dx - s.dv);
    real u1 = s.x + d1, u2 = s.x + d2;
    bool ok1 = (s.a - u1) * (u1 - s.b) > 0.0 && s.dx * d1 <= 0.0;
    bool ok2 = (s.a - u2) * (u2 - s.b) > 0.0 && s.dx * d2 <= 0.0;
    real olde = s.e;
    s.e = s.d;
    if (ok1 || ok2) {
      s.d = (ok1 && ok2) ? (abs(d1) < abs(d2) ? d1 : d2) : (ok1 ? d1 : d2);
      if (abs(s.d) <= abs(0.5 * olde)) {
        real u = s.x + s.d;
        if (u - s.a < tol2 || s.b - u < tol2) s.d = (xm - s.x) >= 0.0 ? tol1 : -tol1;
      } else {
        s.e = s.dx >= 0.0 ? s.a - s.x : s.b - s.x;
        s.d = 0.5 * s.e;
      }
    } else {
      s.e = s.dx >= 0.0 ? s.a - s.x : s.b - s.x;
      s.d = 0.5 * s.e;
    }
  } else {
    s.e = s.dx >= 0.0 ? s.a - s.x : s.b - s.x;
    s.d = 0.5 * s.e;
  }
  s.smallStep = !(abs(s.d) >= tol1);
  s.u = s.smallStep ? s.x + (s.d >= 0.0 ? tol1 : -tol1) : s.x + s.d;
  s.iterations += 1;
  return true;
}

// The function's value and derivative at the point brentPropose gave.
void brentTell(INOUT(BrentSearch) s, real fu, real du) {
  s.evaluations += 1;
  // A step of the tolerance that goes uphill: the minimum is bracketed within tol.
  if (s.smallStep && fu > s.fx) {
    s.done = true;
    s.converged = true;
    return;
  }
  real u = s.u;
  if (fu <= s.fx) {
    if (u >= s.x) s.a = s.x; else s.b = s.x;
    s.v = s.w; s.fv = s.fw; s.dv = s.dw;
    s.w = s.x; s.fw = s.fx; s.dw = s.dx;
    s.x = u; s.fx = fu; s.dx = du;
  } else {
    if (u < s.x) s.a = u; else s.b = u;
    if (fu <= s.fw || s.w == s.x) {
      s.v = s.w; s.fv = s.fw; s.dv = s.dw;
      s.w = u; s.fw = fu; s.dw = du;
    } else if (fu < s.fv || s.v == s.x || s.v == s.w) {
      s.v = u; s.fv = fu; s.dv = du;
    }
  }
}
