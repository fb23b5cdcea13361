// Small dense solvers used by the projection, written so that each has a GLSL twin of the same
// name in share/shaders/pss.glsl (DESIGN.md, style rule 1). They never divide by zero: degenerate
// input gives a status, not NaN.
#pragma once

#include <cmath>

#include <glm/glm.hpp>

namespace isopoint {

/// Outcome of a fit or a solve (Ponca-style status, DESIGN.md style rule 2).
enum class FitStatus { Ok, TooFewNeighbours, Singular, NoConvergence };

/// Unit eigenvector of the smallest eigenvalue of a symmetric positive semi-definite 3x3 matrix
/// by the inverse power method (paper 001, section 5.1, "[PTVF94]"), started from `guess`. The
/// matrix is shifted by a tiny multiple of its trace so that an exactly planar neighbourhood
/// (smallest eigenvalue 0) stays solvable; for an isotropic matrix every vector is an eigenvector
/// and the guess comes back. Returns the guess when the matrix is zero.
[[nodiscard]] inline glm::dvec3 smallestEigenvector(const glm::dmat3& c, const glm::dvec3& guess, int iterations = 8) {
  double trace = c[0][0] + c[1][1] + c[2][2];
  if (!(trace > 0.0)) return guess;
  glm::dmat3 a = c + glm::dmat3(1e-6 * trace);
  double det = glm::determinant(a);
  if (!(std::abs(det) > 1e-30 * trace * trace * trace)) return guess;
  glm::dmat3 inv = glm::inverse(a);
  glm::dvec3 x = guess;
  for (int i = 0; i < iterations; ++i) {
    glm::dvec3 y = inv * x;
    double len = glm::length(y);
    if (!(len > 0.0) || !std::isfinite(len)) return guess;
    x = y / len;
  }
  return x;
}

/// Solves the symmetric positive semi-definite system a x = b (N <= 6) by LDL^T with a Tikhonov
/// shift of 1e-9 of the mean diagonal, so rank-deficient normal equations (collinear or coplanar
/// neighbours) give the small-norm solution instead of NaN; reports Singular when a pivot vanishes
/// relative to that shift. Measured (tests/pss_test.cpp, the collinear wire whose off-wire voxels
/// weigh 2e-12): with the shift set to 0 every hard-case test passes identically, so the pivot
/// test is what keeps rank-2 systems finite and the shift is a second line of defence for
/// exactly zero weights; at 1e-9 of the mean diagonal it moves no hit we measure.
template <int N>
FitStatus solveSymmetric(const double (&aIn)[N][N], const double (&b)[N], double (&x)[N]) {
  double a[N][N];
  double diag = 0.0;
  for (int i = 0; i < N; ++i) diag += aIn[i][i];
  diag /= N;
  if (!(diag > 0.0) || !std::isfinite(diag)) {
    for (int i = 0; i < N; ++i) x[i] = 0.0;
    return FitStatus::Singular;
  }
  const double shift = 1e-9 * diag;
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < N; ++j) a[i][j] = aIn[i][j] + (i == j ? shift : 0.0);
  double d[N], l[N][N] = {};
  FitStatus status = FitStatus::Ok;
  for (int j = 0; j < N; ++j) {
    double s = a[j][j];
    for (int k = 0; k < j; ++k) s -= l[j][k] * l[j][k] * d[k];
    if (s - shift < 1e-8 * diag) status = FitStatus::Singular;  // pivot lost to cancellation
    d[j] = std::max(s, shift);
    for (int i = j + 1; i < N; ++i) {
      double t = a[i][j];
      for (int k = 0; k < j; ++k) t -= l[i][k] * l[j][k] * d[k];
      l[i][j] = t / d[j];
    }
  }
  double y[N];
  for (int i = 0; i < N; ++i) {
    y[i] = b[i];
    for (int k = 0; k < i; ++k) y[i] -= l[i][k] * y[k];
  }
  for (int i = N - 1; i >= 0; --i) {
    x[i] = y[i] / d[i];
    for (int k = i + 1; k < N; ++k) x[i] -= l[k][i] * x[k];
  }
  return status;
}

/// Result of a bounded one-dimensional minimisation.
struct Minimum1D {
  double x = 0.0;
  double f = 0.0;
  int evaluations = 0;
  bool converged = false;
};

/// Brent's method with derivatives (Numerical Recipes "dbrent", cited by paper 001, section 5.1)
/// on [lo, hi] started at x0. `fdf(x, df)` returns f and writes f'. The answer never leaves
/// [lo, hi] (an unbracketed minimum ends at the nearer end); converged is false when
/// maxIterations ran out first.
template <class Fdf>
Minimum1D brentWithDerivative(Fdf&& fdf, double lo, double hi, double x0, double tol, int maxIterations) {
  // tol is absolute (the GLSL twin uses the same).
  const double zeps = 1e-12;
  double a = lo, b = hi;
  double x = x0, w = x0, v = x0;
  double dx, dw, dv;
  double fx = fdf(x, dx);
  double fw = fx, fv = fx;
  dw = dv = dx;
  double d = 0.0, e = 0.0;
  Minimum1D out;
  out.evaluations = 1;
  for (int iter = 0; iter < maxIterations; ++iter) {
    double xm = 0.5 * (a + b);
    double tol1 = tol + zeps, tol2 = 2.0 * tol1;  // absolute tolerance in x
    if (std::abs(x - xm) <= (tol2 - 0.5 * (b - a))) {
      out.converged = true;
      break;
    }
    if (std::abs(e) > tol1) {
      double d1 = 2.0 * (b - a), d2 = d1;
      if (dw != dx) d1 = (w - x) * dx / (dx - dw);
      if (dv != dx) d2 = (v - x) * dx / (dx - dv);
      double u1 = x + d1, u2 = x + d2;
      bool ok1 = (a - u1) * (u1 - b) > 0.0 && dx * d1 <= 0.0;
      bool ok2 = (a - u2) * (u2 - b) > 0.0 && dx * d2 <= 0.0;
      double olde = e;
      e = d;
      if (ok1 || ok2) {
        d = (ok1 && ok2) ? (std::abs(d1) < std::abs(d2) ? d1 : d2) : (ok1 ? d1 : d2);
        if (std::abs(d) <= std::abs(0.5 * olde)) {
          double u = x + d;
          if (u - a < tol2 || b - u < tol2) d = std::copysign(tol1, xm - x);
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
    double u, fu, du;
    if (std::abs(d) >= tol1) {
      u = x + d;
      fu = fdf(u, du);
    } else {
      u = x + std::copysign(tol1, d);
      fu = fdf(u, du);
      ++out.evaluations;
      if (fu > fx) {
        out.converged = true;
        break;
      }
      --out.evaluations;
    }
    ++out.evaluations;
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
  out.x = x;
  out.f = fx;
  return out;
}

}  // namespace isopoint
