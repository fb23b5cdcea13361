// The small dense solvers of the projection, for C++ callers and tests. They are the kernels of
// share/shaders/kernel/solvers.glsl compiled in double (core/kernel_cpp.h): the shaders run the
// same source in float. None divides by zero: degenerate input gives a status, not NaN.
#pragma once

#include <functional>

#include <glm/glm.hpp>

namespace isopoint {

/// Outcome of a fit or a solve (Ponca-style status, DESIGN.md style rule 2); the values are the
/// kernels' FIT_* constants.
enum class FitStatus { Ok = 0, TooFewNeighbours = 1, Singular = 2, NoConvergence = 3, NeedAnotherPass = 4 };

/// Unit eigenvector of the smallest eigenvalue of a symmetric positive semi-definite 3x3 matrix
/// by the inverse power method (paper 001, section 5.1, "[PTVF94]"), started from `guess`; the
/// guess itself for a zero, singular or isotropic matrix.
[[nodiscard]] glm::dvec3 smallestEigenvector(const glm::dmat3& c, const glm::dvec3& guess);

/// Solves the symmetric positive semi-definite system a x = b by LDL^T with a small Tikhonov
/// shift, so rank-deficient normal equations give the small-norm solution; Singular when a pivot
/// vanished (x then holds that regularised solution; zeros for a zero or non-finite matrix).
[[nodiscard]] FitStatus solveSymmetric4(const glm::dmat4& a, const glm::dvec4& b, glm::dvec4& x);

/// Result of a bounded one-dimensional minimisation.
struct Minimum1D {
  double x = 0.0;
  double f = 0.0;
  int evaluations = 0;
  bool converged = false;
};

/// Brent's method with derivatives (Numerical Recipes "dbrent", cited by paper 001, section 5.1)
/// on [lo, hi] started at x0, absolute tolerance `tol`. `fdf(x, df)` returns f and writes f'. The
/// answer never leaves [lo, hi] (an unbracketed minimum ends at the nearer end); converged is
/// false when maxIterations ran out first; at most maxIterations + 1 evaluations.
[[nodiscard]] Minimum1D brentWithDerivative(const std::function<double(double, double&)>& fdf, double lo, double hi,
                                            double x0, double tol, int maxIterations);

}  // namespace isopoint
