#include <gtest/gtest.h>

#include <cmath>

#include "core/solvers.h"

using namespace isopoint;

TEST(SmallestEigenvector, FindsTheAxisOfLeastSpread) {
  // Rotated diagonal matrix with eigenvalues 5, 2, 0.1 along known axes.
  glm::dvec3 a = glm::normalize(glm::dvec3(1, 1, 0)), b = glm::normalize(glm::dvec3(-1, 1, 1)), c = glm::cross(a, b);
  glm::dmat3 m = 5.0 * glm::outerProduct(a, a) + 2.0 * glm::outerProduct(b, b) + 0.1 * glm::outerProduct(c, c);
  glm::dvec3 v = smallestEigenvector(m, glm::normalize(glm::dvec3(0.3, 0.2, 0.9)));
  EXPECT_NEAR(std::abs(glm::dot(v, c)), 1.0, 1e-9);
}

TEST(SmallestEigenvector, ExactPlaneHasZeroEigenvalueAndStillWorks) {
  glm::dmat3 m(0.0);
  m[0][0] = 3.0;
  m[1][1] = 1.0;  // points spread in x and y only: normal is z
  glm::dvec3 v = smallestEigenvector(m, glm::normalize(glm::dvec3(0.4, 0.4, 0.5)));
  EXPECT_NEAR(std::abs(v.z), 1.0, 1e-9);
}

TEST(SmallestEigenvector, IsotropicAndZeroMatricesReturnTheGuess) {
  glm::dvec3 guess = glm::normalize(glm::dvec3(1, 2, 3));
  glm::dvec3 iso = smallestEigenvector(glm::dmat3(2.0), guess);
  EXPECT_NEAR(glm::dot(iso, guess), 1.0, 1e-12);
  glm::dvec3 zero = smallestEigenvector(glm::dmat3(0.0), guess);
  EXPECT_EQ(zero, guess);
}

namespace {
glm::dmat4 symmetric(const double (&a)[4][4]) {
  glm::dmat4 m;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) m[j][i] = a[i][j];
  return m;
}
}  // namespace

TEST(SolveSymmetric, SolvesAWellPosedSystem) {
  double a[4][4] = {{4, 1, 0, 0}, {1, 3, 1, 0}, {0, 1, 2, 0.5}, {0, 0, 0.5, 1}};
  glm::dvec4 x0(1, -2, 0.5, 3), b(0.0), x;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) b[i] += a[i][j] * x0[j];
  EXPECT_EQ(solveSymmetric4(symmetric(a), b, x), FitStatus::Ok);
  // The Tikhonov shift (1e-6 of the mean diagonal) moves the solution by about that much.
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(x[i], x0[i], 2e-5);
}

TEST(SolveSymmetric, SingularSystemGivesFiniteSolutionAndSaysSo) {
  // Collinear samples: the x^2 and xy columns coincide with nothing to tell them apart.
  double a[4][4] = {{1, 1, 0, 0}, {1, 1, 0, 0}, {0, 0, 0, 0}, {0, 0, 0, 2}};
  glm::dvec4 b(2, 2, 0, 4), x;
  EXPECT_EQ(solveSymmetric4(symmetric(a), b, x), FitStatus::Singular);
  for (int i = 0; i < 4; ++i) EXPECT_TRUE(std::isfinite(x[i]));
  // The small-norm solution of x0 + x1 = 2: both 1; x3 = 2.
  EXPECT_NEAR(x[0], 1.0, 1e-5);
  EXPECT_NEAR(x[1], 1.0, 1e-5);
  EXPECT_NEAR(x[2], 0.0, 1e-9);
  EXPECT_NEAR(x[3], 2.0, 1e-5);
}

TEST(SolveSymmetric, ZeroOrNanMatrixIsSingularNotNan) {
  glm::dvec4 b(1, 1, 1, 1), x(7.0);
  EXPECT_EQ(solveSymmetric4(glm::dmat4(0.0), b, x), FitStatus::Singular);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(x[i], 0.0);
  glm::dmat4 nan(1.0);
  nan[1][1] = std::nan("");
  EXPECT_EQ(solveSymmetric4(nan, b, x), FitStatus::Singular);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(x[i], 0.0);
}

TEST(BrentWithDerivative, FindsTheMinimumOfAQuartic) {
  auto f = [](double x, double& df) {
    df = 4 * std::pow(x - 0.3, 3) + 2 * (x - 0.3);
    return std::pow(x - 0.3, 4) + std::pow(x - 0.3, 2);
  };
  Minimum1D m = brentWithDerivative(f, -1.0, 1.0, 0.0, 1e-8, 50);
  EXPECT_TRUE(m.converged);
  EXPECT_NEAR(m.x, 0.3, 1e-6);
}

TEST(BrentWithDerivative, UnbracketedMinimumStaysInsideTheInterval) {
  // Monotone decreasing on [-1, 1]: the minimum is past the right end.
  auto f = [](double x, double& df) {
    df = -1.0;
    return -x;
  };
  Minimum1D m = brentWithDerivative(f, -1.0, 1.0, 0.0, 1e-6, 30);
  EXPECT_LE(m.x, 1.0);
  EXPECT_GE(m.x, 0.99);
  EXPECT_LE(m.evaluations, 31);
}
