#include "core/solvers.h"

#include "core/kernel_cpp.h"
#include "core/kernel_dialect_end.h"

namespace isopoint {

static_assert(int(FitStatus::Ok) == kernel::FIT_OK && int(FitStatus::TooFewNeighbours) == kernel::FIT_TOO_FEW &&
              int(FitStatus::Singular) == kernel::FIT_SINGULAR && int(FitStatus::NoConvergence) == kernel::FIT_NO_CONVERGENCE &&
              int(FitStatus::NeedAnotherPass) == kernel::FIT_NEED_ANOTHER_PASS);

glm::dvec3 smallestEigenvector(const glm::dmat3& c, const glm::dvec3& guess) { return kernel::smallestEigenvector(c, guess); }

FitStatus solveSymmetric4(const glm::dmat4& a, const glm::dvec4& b, glm::dvec4& x) {
  kernel::Solve4 s = kernel::solveSymmetric4(a, b);
  x = s.x;
  return FitStatus(s.status);
}

Minimum1D brentWithDerivative(const std::function<double(double, double&)>& fdf, double lo, double hi, double x0,
                              double tol, int maxIterations) {
  kernel::BrentSearch s;
  double d0;
  double f0 = fdf(x0, d0);
  kernel::brentStart(s, lo, hi, x0, f0, d0, tol, maxIterations);
  for (int k = 0; k < maxIterations; ++k) {
    if (!kernel::brentPropose(s)) break;
    double du;
    double fu = fdf(s.u, du);
    kernel::brentTell(s, fu, du);
  }
  Minimum1D m;
  m.x = s.x;
  m.f = s.fx;
  m.evaluations = s.evaluations;
  m.converged = s.converged;
  return m;
}

}  // namespace isopoint
