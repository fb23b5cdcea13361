// Normal estimation (core/normal_estimation): the eigen solver and the PCA fit against exact
// answers, and normals estimated on clouds sampled from analytic surfaces (sphere, torus, two
// spheres, a plane) against those surfaces' normals; degenerate and invalid clouds.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <stdexcept>
#include <vector>

#include <glm/gtc/matrix_transform.hpp>
#include <tbb/global_control.h>

#include "core/normal_estimation.h"

using namespace isopoint;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kR = 20.0;  // the test spheres' radius (mm)

/// A cloud without normals and the analytic unit normal of each of its points.
struct Sampled {
  PointCloud cloud;
  std::vector<glm::dvec3> truth;
};

/// n points uniformly on the sphere of `radius` about `centre`, each moved along its normal by
/// Gaussian noise of deviation sigma.
void addSphere(Sampled& s, int n, glm::dvec3 centre, double radius, double sigma, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> gauss;
  for (int i = 0; i < n; ++i) {
    glm::dvec3 d;
    do d = glm::dvec3(gauss(rng), gauss(rng), gauss(rng));
    while (glm::length(d) < 1e-6);
    d = glm::normalize(d);
    s.cloud.positions.push_back(glm::vec3(centre + d * (radius + sigma * gauss(rng))));
    s.truth.push_back(d);
  }
}

/// n points uniformly (by area) on the torus of radii big > small about the z axis.
Sampled sampleTorus(int n, double big, double small, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  Sampled s;
  while (int(s.cloud.size()) < n) {
    const double u = 2.0 * kPi * unit(rng), v = 2.0 * kPi * unit(rng);
    // The area element is proportional to big + small cos v: keep v with that probability.
    if (unit(rng) * (big + small) > big + small * std::cos(v)) continue;
    const glm::dvec3 normal(std::cos(v) * std::cos(u), std::cos(v) * std::sin(u), std::sin(v));
    s.cloud.positions.push_back(glm::vec3(glm::dvec3(big * std::cos(u), big * std::sin(u), 0.0) + small * normal));
    s.truth.push_back(normal);
  }
  return s;
}

struct Agreement {
  double meanDegrees = 0.0, maxDegrees = 0.0;
  std::size_t outward = 0;  // dot with the truth > 0
};

Agreement compare(const PointCloud& cloud, const std::vector<glm::dvec3>& truth, std::size_t from = 0,
                  std::size_t to = std::numeric_limits<std::size_t>::max()) {
  Agreement a;
  to = std::min(to, truth.size());
  for (std::size_t i = from; i < to; ++i) {
    const double c = glm::dot(glm::dvec3(cloud.normals[i]), truth[i]);
    const double degrees = std::acos(std::clamp(c, -1.0, 1.0)) * 180.0 / kPi;
    a.meanDegrees += degrees;
    a.maxDegrees = std::max(a.maxDegrees, degrees);
    if (c > 0.0) ++a.outward;
  }
  a.meanDegrees /= double(to - from);
  return a;
}

void expectUnitAndFinite(const PointCloud& cloud) {
  ASSERT_EQ(cloud.normals.size(), cloud.size());
  EXPECT_NO_THROW(validatePointCloud(cloud));  // finite, unit within 1e-3
}

double secondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

TEST(SymmetricEigen, RecoversARotatedSpectrum) {
  const glm::dmat3 q(glm::rotate(glm::dmat4(1.0), 0.7, glm::normalize(glm::dvec3(1.0, -2.0, 0.5))));
  const glm::dvec3 lambda(5.0, 1.0, 2.0);
  const glm::dmat3 a = q * glm::dmat3(lambda.x, 0, 0, 0, lambda.y, 0, 0, 0, lambda.z) * glm::transpose(q);
  const SymmetricEigen3 e = symmetricEigen(a);
  EXPECT_NEAR(e.values[0], 1.0, 1e-12);
  EXPECT_NEAR(e.values[1], 2.0, 1e-12);
  EXPECT_NEAR(e.values[2], 5.0, 1e-12);
  EXPECT_NEAR(std::abs(glm::dot(e.vectors[0], q[1])), 1.0, 1e-12);
  EXPECT_NEAR(std::abs(glm::dot(e.vectors[1], q[2])), 1.0, 1e-12);
  EXPECT_NEAR(std::abs(glm::dot(e.vectors[2], q[0])), 1.0, 1e-12);
}

TEST(SymmetricEigen, RepeatedAndZeroEigenvaluesGiveOrthonormalVectors) {
  const glm::dmat3 q(glm::rotate(glm::dmat4(1.0), 1.1, glm::normalize(glm::dvec3(0.3, 1.0, -0.4))));
  for (const glm::dvec3& lambda : {glm::dvec3(3.0, 3.0, 1.0), glm::dvec3(0.0, 0.0, 4.0), glm::dvec3(2.0), glm::dvec3(0.0)}) {
    const glm::dmat3 a = q * glm::dmat3(lambda.x, 0, 0, 0, lambda.y, 0, 0, 0, lambda.z) * glm::transpose(q);
    const SymmetricEigen3 e = symmetricEigen(a);
    for (int i = 0; i < 3; ++i) {
      EXPECT_TRUE(std::isfinite(e.values[i]));
      EXPECT_LT(glm::length(a * e.vectors[i] - e.values[i] * e.vectors[i]), 1e-12) << "eigenpair " << i;
      for (int j = 0; j < 3; ++j) EXPECT_NEAR(glm::dot(e.vectors[i], e.vectors[j]), i == j ? 1.0 : 0.0, 1e-12);
    }
    EXPECT_LE(e.values[0], e.values[1]);
    EXPECT_LE(e.values[1], e.values[2]);
  }
}

TEST(PcaNormalFit, PlanesLinesAndPoints) {
  const glm::dvec3 normal = glm::normalize(glm::dvec3(1.0, 2.0, 3.0));
  const glm::dvec3 u = glm::normalize(glm::cross(normal, glm::dvec3(1.0, 0.0, 0.0))), v = glm::cross(normal, u);
  PcaNormalFit fit;
  // A plane far from the origin: the shifted sums keep its millimetre spread.
  fit.init();
  for (int i = 0; i < 10; ++i) fit.add(glm::dvec3(1e4, -2e4, 3e4) + std::cos(i * 1.3) * u + std::sin(i * 2.1) * v);
  ASSERT_EQ(fit.finalize(), FitStatus::Ok);
  EXPECT_NEAR(std::abs(glm::dot(fit.normal(), normal)), 1.0, 1e-9);

  fit.init();
  for (int i = 0; i < 10; ++i) fit.add(glm::dvec3(glm::vec3(glm::dvec3(5.0, 1.0, -2.0) + 0.37 * i * u)));
  EXPECT_EQ(fit.finalize(), FitStatus::Singular) << "collinear points, rounded to float";
  fit.init();
  for (int i = 0; i < 10; ++i) fit.add(glm::dvec3(3.0, 4.0, 5.0));
  EXPECT_EQ(fit.finalize(), FitStatus::Singular) << "coincident points";
  fit.init();
  fit.add(glm::dvec3(0.0));
  fit.add(glm::dvec3(1.0));
  EXPECT_EQ(fit.finalize(), FitStatus::TooFewNeighbours);
  EXPECT_NEAR(glm::length(fit.normal()), 1.0, 1e-12);
}

TEST(NormalEstimation, SphereOf35000PointsIsOutwardWithinOneDegree) {
  Sampled s;
  addSphere(s, 35000, glm::dvec3(0.0), kR, 0.0, 1);
  const auto start = std::chrono::steady_clock::now();
  const NormalEstimate r = estimateNormals(s.cloud);
  const double seconds = secondsSince(start);
  expectUnitAndFinite(s.cloud);
  const Agreement a = compare(s.cloud, s.truth);
  std::printf("[normals] sphere, 35000 points, noise-free: mean %.4f deg, max %.4f deg, %zu/%zu outward, %.3f s\n",
              a.meanDegrees, a.maxDegrees, a.outward, s.cloud.size(), seconds);
  EXPECT_EQ(a.outward, s.cloud.size());
  EXPECT_LT(a.meanDegrees, 1.0);
  EXPECT_EQ(r.oriented, s.cloud.size());
  EXPECT_EQ(r.unoriented, 0u);
  EXPECT_EQ(r.degenerate, 0u);
  EXPECT_EQ(r.components, 1u);
}

TEST(NormalEstimation, NoisySphereIsOutwardWithinTwoDegreesAtK20) {
  // Noise of 0.5 % of R along the normal. PCA's error is the noise over the neighbourhood's spread
  // divided by the root of its size: at the default k = 10 it stays above 2 degrees at every
  // density (2.3 at 1000-2000 points, 2.8 at 4000, 8 at 35000, where 0.1 mm of noise meets 0.38 mm
  // spacing), so the two-degree bound is asked of k = 20; k = 10 is held to outward and 3.5 degrees.
  Sampled s;
  addSphere(s, 4000, glm::dvec3(0.0), kR, 0.005 * kR, 2);
  for (int k : {10, 20}) {
    NormalEstimationParams params;
    params.k = k;
    const NormalEstimate r = estimateNormals(s.cloud, params);
    expectUnitAndFinite(s.cloud);
    const Agreement a = compare(s.cloud, s.truth);
    std::printf("[normals] sphere, 4000 points, noise 0.5%% of R, k %d: mean %.4f deg, max %.4f deg, %zu/%zu outward\n",
                k, a.meanDegrees, a.maxDegrees, a.outward, s.cloud.size());
    EXPECT_EQ(a.outward, s.cloud.size()) << "k " << k;
    EXPECT_LT(a.meanDegrees, k == 10 ? 3.5 : 2.0) << "k " << k;
    EXPECT_EQ(r.unoriented, 0u);
    EXPECT_EQ(r.components, 1u);
  }
}

TEST(NormalEstimation, TorusIsOutward) {
  Sampled s = sampleTorus(20000, 20.0, 7.0, 3);
  const NormalEstimate r = estimateNormals(s.cloud);
  expectUnitAndFinite(s.cloud);
  const Agreement a = compare(s.cloud, s.truth);
  std::printf("[normals] torus 20/7, 20000 points: mean %.4f deg, max %.4f deg, %zu/%zu outward\n", a.meanDegrees,
              a.maxDegrees, a.outward, s.cloud.size());
  EXPECT_GE(double(a.outward), 0.995 * double(s.cloud.size()));
  EXPECT_LT(a.meanDegrees, 2.0);  // 1.14 measured: PCA's bias where the tube's curvature 1/7 mm^-1 is strong
  EXPECT_EQ(r.components, 1u);
  EXPECT_EQ(r.unoriented, 0u);
}

TEST(NormalEstimation, TwoSpheresAreTwoComponentsEachOutward) {
  Sampled s;
  addSphere(s, 6000, glm::dvec3(-40.0, 0.0, 0.0), kR, 0.0, 4);
  addSphere(s, 3000, glm::dvec3(30.0, 5.0, 0.0), 0.5 * kR, 0.0, 5);
  const NormalEstimate r = estimateNormals(s.cloud);
  expectUnitAndFinite(s.cloud);
  const Agreement big = compare(s.cloud, s.truth, 0, 6000), small = compare(s.cloud, s.truth, 6000);
  std::printf("[normals] two spheres: mean %.4f / %.4f deg, outward %zu/6000 and %zu/3000\n", big.meanDegrees,
              small.meanDegrees, big.outward, small.outward);
  EXPECT_EQ(big.outward, 6000u);
  EXPECT_EQ(small.outward, 3000u);
  EXPECT_EQ(r.components, 2u);
  EXPECT_EQ(r.oriented, 9000u);
}

TEST(NormalEstimation, NoisyPlaneIsConsistentlyOneSide) {
  std::mt19937 rng(6);
  std::uniform_real_distribution<double> jitter(-0.3, 0.3);
  std::normal_distribution<double> gauss(0.0, 0.05);
  PointCloud cloud;
  for (int i = 0; i < 60; ++i)
    for (int j = 0; j < 60; ++j) cloud.positions.emplace_back(0.5 * (i + jitter(rng)), 0.5 * (j + jitter(rng)), gauss(rng));
  const NormalEstimate r = estimateNormals(cloud);
  expectUnitAndFinite(cloud);
  std::size_t up = 0;
  double meanDegrees = 0.0;
  for (const glm::vec3& n : cloud.normals) {
    up += n.z > 0.0f;
    meanDegrees += std::acos(std::min(1.0, std::abs(double(n.z)))) * 180.0 / kPi / double(cloud.size());
  }
  std::printf("[normals] noisy plane, 3600 points: mean %.4f deg from the z axis, %zu up\n", meanDegrees, up);
  EXPECT_TRUE(up == 0 || up == cloud.size()) << up << " of " << cloud.size() << " face +z";
  EXPECT_LT(meanDegrees, 5.0);
  EXPECT_EQ(r.components, 1u);
}

TEST(NormalEstimation, DegenerateNeighbourhoodsAreCountedAndGetFiniteNormals) {
  PointCloud line;
  for (int i = 0; i < 50; ++i) line.positions.emplace_back(1.0f + 0.3f * i, 2.0f + 0.6f * i, -0.9f * i);
  NormalEstimate r = estimateNormals(line);
  expectUnitAndFinite(line);
  EXPECT_EQ(r.unoriented, 50u);
  EXPECT_EQ(r.degenerate, 50u);
  EXPECT_EQ(r.components, 0u);

  PointCloud same;
  same.positions.assign(20, glm::vec3(7.0f, -3.0f, 2.0f));
  r = estimateNormals(same);
  expectUnitAndFinite(same);
  EXPECT_EQ(r.degenerate, 20u);

  // A sphere with a line far off: the line is counted, the sphere oriented as it would be alone.
  Sampled s;
  addSphere(s, 5000, glm::dvec3(0.0), kR, 0.0, 7);
  for (int i = 0; i < 30; ++i) s.cloud.positions.emplace_back(100.0f + 0.5f * i, 0.0f, 0.0f);
  r = estimateNormals(s.cloud);
  expectUnitAndFinite(s.cloud);
  EXPECT_EQ(compare(s.cloud, s.truth).outward, 5000u);
  EXPECT_EQ(r.oriented, 5000u);
  EXPECT_EQ(r.unoriented, 30u);
  EXPECT_EQ(r.degenerate, 30u);
  EXPECT_EQ(r.components, 1u);
}

TEST(NormalEstimation, InvalidCloudsThrow) {
  PointCloud cloud;
  EXPECT_THROW(estimateNormals(cloud), std::invalid_argument);
  cloud.positions = {glm::vec3(0.0f), glm::vec3(1.0f, 0.0f, 0.0f)};
  EXPECT_THROW(estimateNormals(cloud), std::invalid_argument);
  cloud.positions.emplace_back(0.0f, 1.0f, 0.0f);
  NormalEstimationParams tooFew;
  tooFew.k = 1;
  EXPECT_THROW(estimateNormals(cloud, tooFew), std::invalid_argument);
  cloud.positions.emplace_back(std::numeric_limits<float>::quiet_NaN(), 0.0f, 0.0f);
  EXPECT_THROW(estimateNormals(cloud), std::invalid_argument);
  cloud.positions.back() = glm::vec3(0.0f, std::numeric_limits<float>::infinity(), 0.0f);
  EXPECT_THROW(estimateNormals(cloud), std::invalid_argument);
  EXPECT_TRUE(cloud.normals.empty()) << "a refused cloud is left as it was";
}

TEST(NormalEstimation, ThreePointsAreAPlane) {
  PointCloud cloud;
  cloud.positions = {glm::vec3(0.0f), glm::vec3(1.0f, 0.0f, 0.0f), glm::vec3(0.0f, 1.0f, 0.0f)};
  const NormalEstimate r = estimateNormals(cloud);
  expectUnitAndFinite(cloud);
  for (const glm::vec3& n : cloud.normals) EXPECT_NEAR(std::abs(n.z), 1.0f, 1e-6f);
  EXPECT_EQ(r.oriented + r.unoriented, 3u);
}

TEST(NormalEstimation, DeterministicWhateverTheThreadCount) {
  Sampled s = sampleTorus(8000, 20.0, 7.0, 8);
  PointCloud parallel = s.cloud, serial = s.cloud;
  const NormalEstimate a = estimateNormals(parallel);
  NormalEstimate b;
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    b = estimateNormals(serial);
  }
  EXPECT_EQ(a.oriented, b.oriented);
  EXPECT_EQ(a.components, b.components);
  ASSERT_EQ(parallel.normals.size(), serial.normals.size());
  for (std::size_t i = 0; i < parallel.size(); ++i) ASSERT_EQ(parallel.normals[i], serial.normals[i]) << "point " << i;
}
