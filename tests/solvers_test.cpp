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

TEST(SolveSymmetric, SolvesAWellPosedSystem) {
  double a[4][4] = {{4, 1, 0, 0}, {1, 3, 1, 0}, {0, 1, 2, 0.5}, {0, 0, 0.5, 1}};
  double x0[4] = {1, -2, 0.5, 3};
  double b[4] = {};
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) b[i] += a[i][j] * x0[j];
  double x[4];
  EXPECT_EQ(solveSymmetric<4>(a, b, x), FitStatus::Ok);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(x[i], x0[i], 1e-7);
}

TEST(SolveSymmetric, SingularSystemGivesFiniteSolutionAndSaysSo) {
  // Collinear samples: the x^2 and xy columns coincide with nothing to tell them apart.
  double a[4][4] = {{1, 1, 0, 0}, {1, 1, 0, 0}, {0, 0, 0, 0}, {0, 0, 0, 2}};
  double b[4] = {2, 2, 0, 4};
  double x[4];
  EXPECT_EQ(solveSymmetric<4>(a, b, x), FitStatus::Singular);
  for (double v : x) EXPECT_TRUE(std::isfinite(v));
  EXPECT_NEAR(x[0] + x[1], 2.0, 1e-6);
  EXPECT_NEAR(x[3], 2.0, 1e-6);
}

TEST(SolveSymmetric, ZeroOrNanMatrixIsSingularNotNan) {
  double a[4][4] = {};
  double b[4] = {1, 1, 1, 1}, x[4];
  EXPECT_EQ(solveSymmetric<4>(a, b, x), FitStatus::Singular);
  for (double v : x) EXPECT_EQ(v, 0.0);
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
