// The CPU and GPU twins agree: every shared kernel (share/shaders/kernel/) in float GLSL against
// its double C++ build over a table of inputs, degenerate ones included; and whole PSS renders on
// both backends over the parameter grid.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <random>

#include "app/render_command.h"
#include "core/kernel_cpp.h"
#include "core/kernel_dialect_end.h"
#include "gpu/kernel_probe.h"
#include "gpu/lattice_probe.h"
#include "tests/test_support.h"
#include "volumes/load.h"

using namespace isopoint;

namespace {

gpu::Context& context() { return test::headlessContext(); }

gpu::KernelProbe& probe() {
  (void)context();
  static gpu::KernelProbe p;
  return p;
}

// One probe row: up to eight vec4 inputs.
struct Row {
  glm::vec4 in[gpu::KernelProbe::kInputsPerRow] = {};
};

std::vector<glm::vec4> flatten(const std::vector<Row>& rows) {
  std::vector<glm::vec4> out;
  for (const Row& r : rows) out.insert(out.end(), std::begin(r.in), std::end(r.in));
  return out;
}

glm::vec4 output(const std::vector<glm::vec4>& out, std::size_t row, int i) {
  return out[row * gpu::KernelProbe::kOutputsPerRow + std::size_t(i)];
}

glm::dmat3 rotatedDiagonal(double a, double b, double c, const glm::dvec3& axis) {
  glm::dvec3 e0 = glm::normalize(axis), t = std::abs(e0.x) < 0.6 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
  glm::dvec3 e1 = glm::normalize(glm::cross(e0, t)), e2 = glm::cross(e0, e1);
  return a * glm::outerProduct(e0, e0) + b * glm::outerProduct(e1, e1) + c * glm::outerProduct(e2, e2);
}

double rayleigh(const glm::dmat3& m, const glm::dvec3& v) { return glm::dot(v, m * v) / glm::dot(v, v); }

}  // namespace

TEST(KernelTwins, SmallestEigenvectorAgreesOnEveryRow) {
  struct Case {
    glm::dmat3 m;
    glm::dvec3 guess;
    enum { Unique, Degenerate, Guess } expect;
    double lambdaMin;
    double tolerance = 1e-9;  // of the trace, on the Rayleigh quotient in double
  };
  const glm::dvec3 g = glm::normalize(glm::dvec3(0.3, 0.2, 0.9));
  std::vector<Case> cases = {
      {rotatedDiagonal(0.1, 5, 2, {1, 1, 0}), g, Case::Unique, 0.1},
      {rotatedDiagonal(1e-4, 1, 1, {0.2, -0.5, 1}), g, Case::Unique, 1e-4},
      {rotatedDiagonal(0.0, 3, 1, {0, 0, 1}), g, Case::Unique, 0.0},       // an exact plane
      // Eigenvalues close: EIGEN_ITERATIONS inverse power steps shrink the error by (0.5/0.6)^16.
      {rotatedDiagonal(0.5, 0.6, 40, {1, 2, 3}), g, Case::Unique, 0.5, 0.1 * std::pow(0.5 / 0.6, 16) / 41.1},
      {rotatedDiagonal(1e-3, 1e-3, 1, {1, 0, 1}), g, Case::Degenerate, 1e-3},  // a line: any normal to it
      {glm::dmat3(2.0), g, Case::Guess, 2.0},                               // isotropic
      {glm::dmat3(0.0), g, Case::Guess, 0.0},                               // no neighbours
      {glm::dmat3(std::nan("")), g, Case::Guess, 0.0},                      // poisoned
      {rotatedDiagonal(1e-7, 2e3, 7e2, {3, -1, 0.5}), g, Case::Unique, 1e-7},  // large range of scales
  };
  std::vector<Row> rows;
  for (const Case& c : cases) {
    Row r;
    for (int k = 0; k < 3; ++k) r.in[k] = glm::vec4(glm::vec3(c.m[k]), 0.0f);
    r.in[3] = glm::vec4(glm::vec3(c.guess), 0.0f);
    rows.push_back(r);
  }
  std::vector<glm::vec4> out = probe().run(gpu::ProbeKernel::Eigenvector, flatten(rows));
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const Case& c = cases[i];
    glm::dvec3 cpu = kernel::smallestEigenvector(c.m, c.guess);
    glm::dvec3 gpu(glm::vec3(output(out, i, 0)));
    if (c.expect == Case::Guess) {  // the guess itself (rounded, for the isotropic matrix's iterations)
      EXPECT_NEAR(glm::length(cpu - c.guess), 0.0, 1e-12) << "row " << i;
      EXPECT_NEAR(glm::length(gpu - c.guess), 0.0, 1e-6) << "row " << i;
      continue;
    }
    EXPECT_NEAR(glm::length(cpu), 1.0, 1e-12) << "row " << i;
    EXPECT_NEAR(glm::length(gpu), 1.0, 1e-5) << "row " << i;
    const double trace = c.m[0][0] + c.m[1][1] + c.m[2][2];
    // Both reach the smallest eigenvalue (the Rayleigh quotient); float to 1e-5 of the trace.
    EXPECT_NEAR(rayleigh(c.m, cpu), c.lambdaMin, c.tolerance * trace) << "row " << i;
    EXPECT_NEAR(rayleigh(c.m, gpu), c.lambdaMin, (c.tolerance + 1e-5) * trace) << "row " << i;
    if (c.expect == Case::Unique) EXPECT_GT(std::abs(glm::dot(cpu, gpu)), 1.0 - 1e-4) << "row " << i;
  }
}

TEST(KernelTwins, SymmetricSolveAgreesIncludingSingularSystems) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  auto spd = [&](double conditioning) {
    glm::dmat4 q(0.0);  // A = sum of 4 rank-one terms with weights from 1 down to 1/conditioning
    glm::dmat4 a(0.0);
    for (int k = 0; k < 4; ++k) {
      glm::dvec4 v(u(rng), u(rng), u(rng), u(rng));
      a += std::pow(conditioning, -k / 3.0) * glm::outerProduct(v, v);
    }
    (void)q;
    return a;
  };
  struct Case {
    glm::dmat4 a;
    glm::dvec4 b;
    int status;
  };
  glm::dmat4 collinear(0.0);
  collinear[0][0] = collinear[0][1] = collinear[1][0] = collinear[1][1] = 1.0;
  collinear[3][3] = 2.0;
  glm::dmat4 nanMatrix(1.0);
  nanMatrix[2][2] = std::nan("");
  std::vector<Case> cases = {
      {spd(1.0), {1, -2, 0.5, 3}, kernel::FIT_OK},
      {spd(10.0), {0.3, 0.1, -0.7, 1}, kernel::FIT_OK},
      {spd(1e3), {1, 1, 1, 1}, kernel::FIT_OK},
      {glm::dmat4(4.0), {4, 8, -4, 2}, kernel::FIT_OK},
      {collinear, {2, 2, 0, 4}, kernel::FIT_SINGULAR},  // x0 and x1 indistinguishable, x2 unconstrained
      {glm::dmat4(0.0), {1, 1, 1, 1}, kernel::FIT_SINGULAR},
      {nanMatrix, {1, 1, 1, 1}, kernel::FIT_SINGULAR},
  };
  std::vector<Row> rows;
  for (const Case& c : cases) {
    Row r;
    for (int k = 0; k < 4; ++k) r.in[k] = glm::vec4(c.a[k]);
    r.in[4] = glm::vec4(c.b);
    rows.push_back(r);
  }
  std::vector<glm::vec4> out = probe().run(gpu::ProbeKernel::Solve4, flatten(rows));
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const Case& c = cases[i];
    kernel::Solve4 cpu = kernel::solveSymmetric4(c.a, c.b);
    glm::dvec4 gpu(output(out, i, 0));
    EXPECT_EQ(cpu.status, c.status) << "row " << i;
    EXPECT_EQ(int(output(out, i, 1).x), c.status) << "row " << i;
    for (int k = 0; k < 4; ++k) EXPECT_TRUE(std::isfinite(gpu[k]) && std::isfinite(cpu.x[k])) << "row " << i;
    if (c.status != kernel::FIT_OK) {
      // Both give the same regularised answer: the small-norm solution.
      EXPECT_LT(glm::length(gpu - cpu.x), 1e-3 * (1.0 + glm::length(cpu.x))) << "row " << i;
      continue;
    }
    // The double solve has the small residual of its Tikhonov shift; float within its precision
    // times the conditioning.
    glm::dvec4 residual = c.a * cpu.x - c.b;
    EXPECT_LT(glm::length(residual), 1e-5 * glm::length(c.b) * 1e3) << "row " << i;
    EXPECT_LT(glm::length(gpu - cpu.x), 2e-3 * (1.0 + glm::length(cpu.x))) << "row " << i;
  }
}

TEST(KernelTwins, BrentAgreesOnBracketedUnbracketedFlatAndTruncatedSearches) {
  struct Case {
    double c, a, s, tol, lo, hi, x0;
    int maxIterations;
    double expected;  // where the minimum of (x - c)^4 + a (x - c)^2 + s x on [lo, hi] lies
    bool converges;
  };
  std::vector<Case> cases = {
      {0.3, 1.0, 0.0, 1e-5, -1, 1, 0.0, 20, 0.3, true},
      {-0.7, 0.1, 0.0, 1e-5, -1, 1, 0.9, 20, -0.7, true},
      {3.0, 0.0, 0.0, 1e-5, -1, 1, 0.0, 30, 1.0, true},       // decreasing on [lo, hi]: the right end
      {-3.0, 0.0, 0.0, 1e-5, -1, 1, 0.0, 30, -1.0, true},     // increasing: the left end
      {0.0, 0.0, -1.0, 1e-5, -1, 1, 0.0, 30, std::cbrt(0.25), true},  // x^4 - x: 4 x^3 = 1
      {0.2, 0.0, 0.0, 1e-3, -1, 1, -0.5, 40, 0.2, true},      // quartic: flat at the minimum
      {0.3, 1.0, 0.0, 1e-6, -1, 1, -0.9, 2, 0.3, false},      // two iterations are not enough
      {0.95, 1.0, 0.0, 1e-5, -1, 1, 0.0, 20, 0.95, true},     // close to the end
  };
  std::vector<Row> rows;
  for (const Case& c : cases) {
    Row r;
    r.in[0] = glm::vec4(float(c.c), float(c.a), float(c.s), float(c.tol));
    r.in[1] = glm::vec4(float(c.lo), float(c.hi), float(c.x0), float(c.maxIterations));
    rows.push_back(r);
  }
  std::vector<glm::vec4> out = probe().run(gpu::ProbeKernel::Brent, flatten(rows));
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const Case& c = cases[i];
    auto f = [&](double x, double& df) {
      double d = x - c.c;
      df = 4 * d * d * d + 2 * c.a * d + c.s;
      return d * d * d * d + c.a * d * d + c.s * x;
    };
    kernel::BrentSearch s;
    double d0, f0 = f(c.x0, d0);
    kernel::brentStart(s, c.lo, c.hi, c.x0, f0, d0, c.tol, c.maxIterations);
    while (kernel::brentPropose(s)) {
      double du, fu = f(s.u, du);
      kernel::brentTell(s, fu, du);
    }
    glm::vec4 g = output(out, i, 0);
    EXPECT_EQ(s.converged, c.converges) << "row " << i;
    EXPECT_EQ(g.w > 0.5f, c.converges) << "row " << i;
    EXPECT_LE(s.evaluations, c.maxIterations + 1) << "row " << i;
    EXPECT_LE(int(g.z), c.maxIterations + 1) << "row " << i;
    EXPECT_GE(s.x, c.lo);
    EXPECT_LE(s.x, c.hi);
    if (!c.converges) continue;
    // A flat quartic minimum is found to the cube root of the tolerance in f; else to a few tol.
    const double slack = c.a == 0.0 && c.s == 0.0 && std::abs(c.c) < 1 ? 0.05 : 10 * c.tol;
    EXPECT_NEAR(s.x, c.expected, slack) << "row " << i;
    EXPECT_NEAR(g.x, c.expected, slack + 1e-4) << "row " << i;
  }
}

TEST(KernelTwins, RayPolynomialIntersectionAgreesOnHitsMissesAndGrazes) {
  struct Case {
    glm::dvec4 coeff;
    glm::dvec3 r, dir;
    bool met;
    double s;  // expected parameter when met
  };
  // Frame: q at the origin, (u, w, n) the axes; z = A x^2 + B y^2 + C x y + D.
  std::vector<Case> cases = {
      {{0, 0, 0, 0}, {0.2, 0.1, 1.0}, {0, 0, -1}, true, 1.0},                    // plane from above
      {{0, 0, 0, 0.5}, {0, 0, -2}, {0, 0, 1}, true, 2.5},                        // raised plane from below
      {{1, 1, 0, 0}, {0, 0, 2}, {0, 0, -1}, true, 2.0},                          // paraboloid apex
      {{1, 1, 0, 0}, {-3, 0, 4}, glm::normalize(glm::dvec3(1, 0, -1)), true, 0},  // oblique: s by the quadratic
      {{1, 1, 0, 0}, {0, 0, -1}, {1, 0, 0}, false, 0},                           // below the bowl, sideways
      {{0, 0, 0, 0}, {0, 0, 1}, {1, 0, 0}, false, 0},                            // parallel to the plane
      {{-0.5, 0.2, 0.3, 0.1}, {0.4, -0.3, 3}, glm::normalize(glm::dvec3(0.1, 0.2, -1)), true, 0},
  };
  // The oblique rows' expected s solved independently: substitute the ray into the polynomial.
  for (Case& c : cases) {
    if (!c.met || c.s != 0) continue;
    auto h = [&](double s) {
      glm::dvec3 p = c.r + s * c.dir;
      return c.coeff.x * p.x * p.x + c.coeff.y * p.y * p.y + c.coeff.z * p.x * p.y + c.coeff.w - p.z;
    };
    double lo = 0, hi = 20;  // the first sign change from s = 0, by bisection
    for (double s = 0; s < 20; s += 0.01)
      if ((h(s) < 0) != (h(0) < 0)) {
        lo = s - 0.01;
        hi = s;
        break;
      }
    for (int k = 0; k < 60; ++k) ((h(0.5 * (lo + hi)) < 0) == (h(lo) < 0) ? lo : hi) = 0.5 * (lo + hi);
    c.s = 0.5 * (lo + hi);
  }
  std::vector<Row> rows;
  for (const Case& c : cases) {
    Row r;
    r.in[0] = glm::vec4(0, 0, 0, 0);
    r.in[1] = glm::vec4(1, 0, 0, 0);
    r.in[2] = glm::vec4(0, 1, 0, 0);
    r.in[3] = glm::vec4(0, 0, 1, 0);
    r.in[4] = glm::vec4(c.coeff);
    r.in[5] = glm::vec4(glm::vec3(c.r), 0);
    r.in[6] = glm::vec4(glm::vec3(c.dir), 0);
    rows.push_back(r);
  }
  std::vector<glm::vec4> out = probe().run(gpu::ProbeKernel::RayPolynomial, flatten(rows));
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const Case& c = cases[i];
    kernel::LocalPolynomial p;
    p.q = glm::dvec3(0.0);
    p.u = {1, 0, 0};
    p.w = {0, 1, 0};
    p.n = {0, 0, 1};
    p.coeff = c.coeff;
    double s = 0;
    bool met = kernel::intersectRayPolynomial(p, c.r, c.dir, s);
    EXPECT_EQ(met, c.met) << "row " << i;
    EXPECT_EQ(output(out, i, 0).y > 0.5f, c.met) << "row " << i;
    if (!c.met) continue;
    EXPECT_NEAR(s, c.s, 1e-9 * (1 + std::abs(c.s))) << "row " << i;
    EXPECT_NEAR(output(out, i, 0).x, c.s, 1e-5 * (1 + std::abs(c.s))) << "row " << i;
  }
}

TEST(KernelTwins, PlaneAndQuadricFitsAgreeAndRecoverKnownSurfaces) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<glm::vec4> points;
  // Point sets, each a range [first, first + count) of `points`.
  auto add = [&](const std::vector<glm::dvec4>& set) {
    glm::ivec2 range(int(points.size()), int(set.size()));
    for (const glm::dvec4& p : set) points.emplace_back(p);
    return range;
  };
  const glm::dvec4 quadric(0.3, -0.2, 0.15, 0.05);  // A, B, C, D over the frame of q = 0, n = z
  std::vector<glm::dvec4> onQuadric, planar, collinear, unweighted;
  for (int i = 0; i < 40; ++i) {
    double x = u(rng), y = u(rng);
    onQuadric.emplace_back(x, y, quadric.x * x * x + quadric.y * y * y + quadric.z * x * y + quadric.w, 0.5 + 0.5 * std::abs(u(rng)));
    planar.emplace_back(x, y, 0.25, 1.0);
    collinear.emplace_back(x, 0.0, 0.0, 1.0);
    unweighted.emplace_back(x, y, 1.0, 0.0);
  }
  const glm::ivec2 sets[] = {add(onQuadric), add(planar), add(collinear), add(unweighted)};
  const int expectedQuadricStatus[] = {kernel::FIT_OK, kernel::FIT_OK, kernel::FIT_SINGULAR, kernel::FIT_TOO_FEW};
  const glm::dvec3 n(0, 0, 1), about(0.1, -0.2, 0.3);
  std::vector<Row> planeRows, quadricRows;
  for (const glm::ivec2& set : sets) {
    Row p;
    p.in[0] = glm::vec4(float(set.x), float(set.y), 0, 0);
    p.in[1] = glm::vec4(glm::vec3(n), 0);
    p.in[2] = glm::vec4(glm::vec3(about), 0);
    planeRows.push_back(p);
    Row q;
    q.in[0] = glm::vec4(float(set.x), float(set.y), 0.7f, 0);
    q.in[1] = glm::vec4(0, 0, 0, 0);
    q.in[2] = glm::vec4(glm::vec3(n), 0);
    quadricRows.push_back(q);
  }
  std::vector<glm::vec4> planeOut = probe().run(gpu::ProbeKernel::PlaneFit, flatten(planeRows), points);
  std::vector<glm::vec4> quadricOut = probe().run(gpu::ProbeKernel::QuadricFit, flatten(quadricRows), points);
  for (std::size_t s = 0; s < std::size(sets); ++s) {
    kernel::PlaneFit plane;
    kernel::planeFitInit(plane);
    kernel::QuadricFit fit;
    kernel::quadricFitInit(fit, glm::dvec3(0.0), n, 0.7);
    double W = 0;
    glm::dvec3 S1(0.0);
    for (int i = sets[s].x; i < sets[s].x + sets[s].y; ++i) {
      glm::dvec4 p(points[std::size_t(i)]);
      kernel::planeFitAdd(plane, glm::dvec3(p), p.w);
      kernel::quadricFitAdd(fit, glm::dvec3(p), p.w);
      W += p.w;
      S1 += p.w * glm::dvec3(p);
    }
    // Plane: moments against sums taken here, the GPU's against the CPU's.
    const int planeStatus = kernel::planeFitFinalize(plane);
    EXPECT_EQ(planeStatus, s == 3 ? kernel::FIT_TOO_FEW : kernel::FIT_OK) << "set " << s;
    EXPECT_EQ(int(output(planeOut, s, 0).z), planeStatus) << "set " << s;
    EXPECT_NEAR(plane.W, W, 1e-12);
    EXPECT_NEAR(output(planeOut, s, 0).x, W, 1e-5 * (1 + W)) << "set " << s;
    EXPECT_EQ(int(output(planeOut, s, 0).w), plane.count) << "set " << s;
    if (planeStatus == kernel::FIT_OK) {
      EXPECT_NEAR(kernel::planeFitOffset(plane, n), S1.z / W, 1e-12);
      EXPECT_NEAR(output(planeOut, s, 0).y, S1.z / W, 1e-5) << "set " << s;
    }
    glm::dmat3 cov = kernel::planeFitCovarianceAbout(plane, about);
    for (int c = 0; c < 3; ++c)
      for (int r = 0; r < 3; ++r) EXPECT_NEAR(output(planeOut, s, 1 + c)[r], cov[c][r], 1e-4 * (1 + W)) << "set " << s;
    // Quadric: the known coefficients come back from points on it; the GPU's match the CPU's.
    const int status = kernel::quadricFitFinalize(fit);
    EXPECT_EQ(status, expectedQuadricStatus[s]) << "set " << s;
    EXPECT_EQ(int(output(quadricOut, s, 1).x), status) << "set " << s;
    if (s == 0) {
      // The known quadric in the fit's own frame (u, w) about n = z: x = x' u.x + y' w.x, y = x' u.y + y' w.y.
      const glm::dvec3 fu = fit.poly.u, fw = fit.poly.w;
      const double A = quadric.x, B = quadric.y, C = quadric.z;
      const glm::dvec4 inFrame(A * fu.x * fu.x + B * fu.y * fu.y + C * fu.x * fu.y, A * fw.x * fw.x + B * fw.y * fw.y + C * fw.x * fw.y,
                               2 * A * fu.x * fw.x + 2 * B * fu.y * fw.y + C * (fu.x * fw.y + fu.y * fw.x), quadric.w);
      for (int k = 0; k < 4; ++k) EXPECT_NEAR(fit.poly.coeff[k], inFrame[k], 2e-5) << "coefficient " << k;
    }
    if (s == 1) EXPECT_NEAR(fit.poly.coeff.w, 0.25, 1e-6);
    for (int k = 0; k < 4; ++k)
      EXPECT_NEAR(output(quadricOut, s, 0)[k], fit.poly.coeff[k], 2e-4 * (1 + std::abs(fit.poly.coeff[k]))) << "set " << s;
  }
}

// The edge crossings (kernel/crossings.glsl) in float against double: blurred steps of several
// widths, isos and phases, rising and falling, a parabola, and walls thinner than the samples. Both
// take the same branch on every row (the blurred step fitted or not) and the same crossing to
// float's precision over a step of unit height.
TEST(KernelTwins, EdgeCrossingsAgreeOnStepsParabolasAndThinWalls) {
  std::vector<std::array<double, 7>> cases;  // fm2, fm, f0, f1, f2, f3, iso
  const auto phi = [](double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); };
  for (double sigma : {0.5, 0.8, 1.3})
    for (double mu : {-0.4, 0.2, 0.5, 0.9, 1.6})
      for (double sign : {1.0, -1.0}) {
        std::array<double, 7> c{};
        for (int i = 0; i < 6; ++i) c[std::size_t(i)] = 0.5 + sign * (phi((i - 2 - mu) / sigma) - 0.5);
        c[6] = 0.5 * (c[2] + c[3]) + 0.1 * (c[3] - c[2]);  // an iso between f0 and f1
        cases.push_back(c);
      }
  cases.push_back({-1.6, -0.9, 0.0, 1.1, 2.4, 3.9, 0.3});  // 0.1 x^2 + x at x = -2..3: a parabola rising throughout
  cases.push_back({0, 0, 0, 1, 0, 0, 0.9});             // a one-voxel sheet
  cases.push_back({0, 0.1, 0.3, 0.8, 0.7, 0.2, 0.5});   // a shell's peak two voxels on
  cases.push_back({0, 0.02, 0.3, 0.7, 0.98, 0.3, 0.5}); // a step whose far side falls back
  cases.push_back({0.0, 0.07, 0.47, 0.79, 0.52, 0.1, 0.7});  // a two-voxel wall at 70 % of its peak (order 4: Lanczos-3)
  cases.push_back({0.9, -0.4, 0.45, 0.55, -0.3, 1.2, 0.5});  // noise
  std::vector<Row> rows;
  for (const auto& c : cases)
    for (int order : {1, 2, 3, 4}) {
      Row r;
      r.in[0] = glm::vec4(float(c[0]), float(c[1]), float(c[2]), float(c[3]));
      r.in[1] = glm::vec4(float(c[4]), float(c[5]), float(c[6]), float(order));
      r.in[2] = glm::vec4(1.0f);
      rows.push_back(r);
    }
  const std::vector<glm::vec4> out = probe().run(gpu::ProbeKernel::Crossing, flatten(rows));
  std::size_t row = 0, fitted = 0;
  for (const auto& c : cases)
    for (int order : {1, 2, 3, 4}) {
      const glm::vec4 gpu = output(out, row++, 0);
      const double cpu = kernel::crossingAlongEdge(c[0], c[1], c[2], c[3], c[4], c[5], true, c[6], order);
      const double profile = kernel::profileCrossing(c[0], c[1], c[2], c[3], c[4], c[5], c[6]);
      EXPECT_NEAR(gpu.x, cpu, 2e-4) << "row " << row - 1 << " order " << order;
      EXPECT_EQ(gpu.y >= 0.0f, profile >= 0.0) << "row " << row - 1;
      fitted += order == 3 && profile >= 0.0;
    }
  EXPECT_GT(fitted, 20u);  // most of the 30 steps are fitted...
  EXPECT_LT(fitted, cases.size());  // ...and the thin walls are not
}

namespace {

// Pixels agree when both miss, or both hit within kSamePosition voxels and kSameNormal degrees.
constexpr double kSamePosition = 0.05, kSameNormal = 2.0;

struct TwinFigures {
  int differ = 0, both = 0, gpuHits = 0, cpuHits = 0;
  double worstPosition = 0, worstAngle = 0;  // over the agreeing pixels: voxels of the smallest spacing, degrees
};

TwinFigures compareHits(const HitImage& g, const HitImage& c, double unit) {
  TwinFigures f;
  for (int y = 0; y < g.height; ++y)
    for (int x = 0; x < g.width; ++x) {
      f.gpuHits += g.hit(x, y);
      f.cpuHits += c.hit(x, y);
      if (g.hit(x, y) != c.hit(x, y)) {
        ++f.differ;
        continue;
      }
      if (!g.hit(x, y)) continue;
      std::size_t i = std::size_t(y) * g.width + x;
      const double position = double(glm::length(glm::vec3(g.position[i]) - glm::vec3(c.position[i]))) / unit;
      const double angle = std::acos(std::min(double(glm::dot(glm::vec3(g.normal[i]), glm::vec3(c.normal[i]))), 1.0)) * 180 / M_PI;
      if (position > kSamePosition || angle > kSameNormal) {
        ++f.differ;
        continue;
      }
      ++f.both;
      f.worstPosition = std::max(f.worstPosition, position);
      f.worstAngle = std::max(f.worstAngle, angle);
    }
  return f;
}

// The candidates of the CPU's slice walk (every fragment that passes the candidate test, not only
// each pixel's first), every `stride`-th pixel in each direction.
void sliceCandidates(const PreparedScene& p, const PssParams& params, const Camera& camera, int stride,
                     std::vector<glm::dvec3>& points, std::vector<glm::dvec3>& directions) {
  const PreparedVolume& v = *p.volume;
  const PssConstants c = pssConstants(params, v.grid);
  const SlicePlan plan = makeSlicePlan(camera, v.grid, c.b);
  for (int y = 0; y < camera.height(); y += stride)
    for (int x = 0; x < camera.width(); x += stride) {
      Ray ray = camera.ray(x, y);
      const double along = glm::dot(ray.dir, plan.forward), base = glm::dot(ray.origin - plan.eye, plan.forward);
      for (int k = 0; k < plan.count; ++k) {
        glm::dvec3 r = ray.origin + ((plan.depth(k) - base) / along) * ray.dir;
        if (!v.occupancy->occupiedAt(r) || !isCandidate(v.volume(), c, r)) continue;
        points.push_back(r);
        directions.push_back(ray.dir);
      }
    }
}

}  // namespace

// GPU = CPU over the parameter grid: window smooth/box x fit points (crossings with and without
// polish, projected, centres with polish) x
// isotropic/anisotropic spacing, for each radius 1-4 and both surface kinds (one test each, so
// ctest runs them in parallel; the shader variants are the radius and the surface kind). Two
// levels: every ray step of the CPU's slice walk run by the GPU's kernel (a compute probe) against
// the CPU's, and whole renders (from radius 3 for the default fit only). The radius-4 box with the corrector is compared at the kernel level
// only: its ray steps run up to LOOP_BUDGET loop iterations, and its llvmpipe renders differ from
// the CPU's on 1-38 % of the pixels while the same kernel in the compute probe agrees, and so do
// the predictor's renders at that radius: consistent with llvmpipe ending all loops of a fragment
// shader invocation after 65535 iterations (README, GL facts).
class RenderTwins : public ::testing::TestWithParam<std::tuple<int, bool>> {};

TEST_P(RenderTwins, GpuMatchesCpuOnEveryCombination) {
  const auto [radius, gradient] = GetParam();
  for (const char* spec : {"synthetic:sphere,n=40,radius=15", "synthetic:sphere,n=40,radius=15,sz=2"}) {
    const Grid grid = makeSynthetic(spec);
    for (NeighbourWindow window : {NeighbourWindow::Smooth, NeighbourWindow::Box})
      for (auto [fit, polish] : {std::pair{FitPoints::Crossings, false}, std::pair{FitPoints::Crossings, true},
                                 std::pair{FitPoints::Projected, false}, std::pair{FitPoints::Centres, true}}) {
          RenderSettings s;
          s.width = s.height = 48;
          s.autoWindow = false;
          s.pss.window = window;
          s.pss.fitPoints = fit;
          s.pss.polish = polish;
          s.pss.radius = radius;
          // The slice passes run the whole ray step per fragment on each backend; the cell
          // scheme's twins (one table of fits, built in double) are cell_scheme_test's.
          s.pss.scheme = PssScheme::Slices;
          s.precision = gpu::TexturePrecision::F32;  // the CPU twin reads the grid itself
          s.countFragments = false;
          if (gradient) s.gradientThreshold = 0.5;
          const std::string what = std::string(spec) + " radius " + std::to_string(radius) + (gradient ? " gradient" : " iso") +
                                   (window == NeighbourWindow::Box ? " box" : " smooth") +
                                   " " + fitPointsName(fit) + (polish ? " polish" : "");
          // Kernel level.
          (void)context();
          RenderRun info;
          auto prepared = prepareScene(Scene::volume(grid), s, info);
          PssParams params = info.pss;
          const Camera camera = prepared->camera(s.camera, s.width, s.height);
          std::vector<glm::dvec3> points, directions;
          sliceCandidates(*prepared, params, camera, 2, points, directions);
          gpu::LatticeProbe probe(prepared->volume->volume(), params, s.precision);
          std::vector<gpu::ProbedStep> gpuSteps = probe.run(points, directions);
          const PssConstants c = pssConstants(params, prepared->volume->grid);
          int stepsDiffer = 0;
          for (std::size_t i = 0; i < points.size(); ++i) {
            RayStep cpu = pssRayStep(prepared->volume->volume(), params, c, points[i], directions[i]);
            const gpu::ProbedStep& g = gpuSteps[i];
            bool same = cpu.status == g.status;
            if (same && cpu.status == PssStatus::Hit) {
              const double position = glm::length(cpu.hit - glm::dvec3(g.hit)) / grid.minSpacing();
              const double angle = std::acos(std::min(1.0, glm::dot(cpu.normal, glm::dvec3(g.normal)))) * 180 / M_PI;
              same = position <= kSamePosition && angle <= kSameNormal;
            }
            stepsDiffer += !same;
          }
          std::printf("%s: %d of %zu ray steps differ\n", what.c_str(), stepsDiffer, points.size());
          EXPECT_GT(points.size(), 200u) << what;  // slices 2 mm apart on the 2 mm axis leave fewer
          // >= 99 % of the ray steps; 98 % for the radius-4 box, which on the 2 mm axis spans
          // 19 x 19 x 5 voxels (lengths in the largest spacing) and runs into LOOP_BUDGET (measured
          // 5 of 454 differ).
          const int stepSlack = window == NeighbourWindow::Box && radius == 4 ? 50 : 100;
          EXPECT_LE(stepsDiffer, std::max<int>(1, int(points.size()) / stepSlack)) << what;
          // Render level. The box window with polish on anisotropic spacing is compared at the
          // kernel level only: the polished point picks its box by rounding to the nearest voxel,
          // and where it lies on a voxel midpoint float and double pick different boxes (measured
          // 6-11 of 276 pixels differ, by at most 0.032 voxel).
          if (window == NeighbourWindow::Box && radius == 4) continue;
          if (window == NeighbourWindow::Box && polish && grid.spacing.z != grid.spacing.x) continue;
          // From radius 3 the renders (10-14 s each on llvmpipe) run for the default fit only: the
          // slice passes around the kernel are the same code at every radius, and radius 1 and 2
          // render every combination; the kernel level above still runs every one.
          const bool defaultFit = window == NeighbourWindow::Smooth && fit == FitPoints::Crossings && !polish;
          if (radius >= 3 && !defaultFit) continue;
          RenderRun gpuRun = renderGrid(grid, s, &context());
          s.backend = "cpu";
          RenderRun cpuRun = renderGrid(grid, s);
          TwinFigures f = compareHits(gpuRun.hits, cpuRun.hits, grid.minSpacing());
          std::printf("%s: %d GPU / %d CPU hits, %d differ, worst %.5f voxel, %.3f deg\n", what.c_str(), f.gpuHits, f.cpuHits,
                      f.differ, f.worstPosition, f.worstAngle);
          EXPECT_GT(f.both, 150) << what;
          // >= 99 % of hit pixels; polish refits at the hit, where a silhouette pixel's fit can go
          // either way in float (measured: 4 of 280 at radius 4), so 98 % with it.
          EXPECT_LE(f.differ, std::max(1, std::max(f.gpuHits, f.cpuHits) / (polish ? 50 : 100))) << what;
        }
  }
}

INSTANTIATE_TEST_SUITE_P(Grid, RenderTwins, ::testing::Combine(::testing::Values(1, 2, 3, 4), ::testing::Bool()),
                         [](const ::testing::TestParamInfo<std::tuple<int, bool>>& info) {
                           return "radius" + std::to_string(std::get<0>(info.param)) + (std::get<1>(info.param) ? "Gradient" : "Iso");
                         });
