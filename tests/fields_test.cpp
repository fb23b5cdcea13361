#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "core/fields.h"
#include "core/noise.h"
#include "core/occupancy.h"
#include "core/phantom.h"
#include "core/shapes.h"
#include "volumes/load.h"
#include "test_support.h"

using namespace isopoint;

TEST(SobelGradient, LinearRampGivesItsSlopeInMillimetres) {
  Grid g;
  g.dims = {8, 9, 10};
  g.spacing = {0.5, 1.0, 2.0};
  g.values.resize(g.voxelCount());
  for (int k = 0; k < 10; ++k)
    for (int j = 0; j < 9; ++j)
      for (int i = 0; i < 8; ++i) {
        glm::dvec3 p = g.world(glm::dvec3(i, j, k));
        g.values[g.index(i, j, k)] = float(3 * p.x - 2 * p.y + 0.5 * p.z);
      }
  auto grad = sobelGradient(g);
  for (glm::ivec3 v : {glm::ivec3(3, 4, 5), glm::ivec3(0, 0, 0), glm::ivec3(7, 8, 9)}) {
    glm::vec3 d = grad[g.index(v.x, v.y, v.z)];
    EXPECT_NEAR(d.x, 3.0, 1e-4);
    EXPECT_NEAR(d.y, -2.0, 1e-4);
    EXPECT_NEAR(d.z, 0.5, 1e-4);
  }
}

TEST(SobelGradient, SphereGradientPointsInwardsAlongTheRadius) {
  Grid g = makeSynthetic("synthetic:sphere,n=48");
  auto grad = sobelGradient(g);
  glm::dvec3 c(23.5);
  double worst = 0;
  for (glm::ivec3 v : {glm::ivec3(40, 24, 24), glm::ivec3(24, 8, 30), glm::ivec3(35, 35, 30)}) {
    glm::dvec3 d = glm::normalize(glm::dvec3(grad[g.index(v.x, v.y, v.z)]));
    glm::dvec3 radial = glm::normalize(glm::dvec3(v) - c);
    worst = std::max(worst, 1.0 - glm::dot(-d, radial));
  }
  EXPECT_LT(worst, 1e-3);  // values fall outwards: the gradient points to the centre
}

namespace {

// The per-voxel 3x3x3 clamped Sobel formula sobelGradient computed before it became separable,
// kept verbatim (serial) as the reference the fast code must reproduce.
std::vector<glm::vec3> referenceSobel(const Grid& grid) {
  std::vector<glm::vec3> out(grid.voxelCount());
  const glm::ivec3 n = grid.dims;
  const double smooth[3] = {0.25, 0.5, 0.25};
  for (int k = 0; k < n.z; ++k)
    for (int j = 0; j < n.y; ++j)
      for (int i = 0; i < n.x; ++i) {
        glm::dvec3 g(0.0);
        for (int b = -1; b <= 1; ++b)
          for (int a = -1; a <= 1; ++a) {
            double w = smooth[a + 1] * smooth[b + 1];
            g.x += w * (grid.atClamped(i + 1, j + a, k + b) - grid.atClamped(i - 1, j + a, k + b));
            g.y += w * (grid.atClamped(i + a, j + 1, k + b) - grid.atClamped(i + a, j - 1, k + b));
            g.z += w * (grid.atClamped(i + a, j + b, k + 1) - grid.atClamped(i + a, j + b, k - 1));
          }
        glm::dvec3 span(i == 0 || i == n.x - 1 ? 1 : 2, j == 0 || j == n.y - 1 ? 1 : 2, k == 0 || k == n.z - 1 ? 1 : 2);
        if (n.x == 1) span.x = 1e300;
        if (n.y == 1) span.y = 1e300;
        if (n.z == 1) span.z = 1e300;
        out[grid.index(i, j, k)] = glm::vec3(g / (span * grid.spacing));
      }
  return out;
}

Grid randomGrid(glm::ivec3 dims, glm::dvec3 spacing, unsigned seed, float scale = 1.0f, float offset = 0.0f) {
  Grid g;
  g.dims = dims;
  g.spacing = spacing;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  g.values.resize(g.voxelCount());
  for (float& v : g.values) v = offset + scale * u(rng);
  return g;
}

// Largest per-component deviation of the gradient from the reference, relative to the
// component's magnitude (an exact zero in the reference must stay exactly zero).
double worstRelativeError(const Grid& grid) {
  const std::vector<glm::vec3> got = sobelGradient(grid), want = referenceSobel(grid);
  EXPECT_EQ(got.size(), want.size());
  double worst = 0;
  for (std::size_t v = 0; v < want.size(); ++v)
    for (int a = 0; a < 3; ++a) {
      const double d = std::abs(double(got[v][a]) - double(want[v][a]));
      if (d == 0) continue;
      worst = std::max(worst, want[v][a] == 0 ? INFINITY : d / std::abs(double(want[v][a])));
    }
  return worst;
}

}  // namespace

// Tolerance: 1e-6 relative per component. Measured: the same float bits on unit spacing, one
// float ulp (< 1e-7 relative) on spacings like 0.7 mm, where a reciprocal replaces the division.
TEST(SobelGradient, MatchesThePerVoxelReferenceOnOddGrids) {
  const struct {
    glm::ivec3 dims;
    glm::dvec3 spacing;
  } cases[] = {{{1, 7, 5}, {1, 1, 1}},       {{2, 2, 2}, {1, 1, 1}},         {{17, 9, 33}, {1, 1, 1}},
               {{37, 41, 23}, {0.7, 1.3, 2.9}}, {{1, 1, 1}, {1, 1, 1}},     {{3, 1, 4}, {0.5, 2, 1}},
               {{5, 6, 1}, {1, 1, 0.3}},     {{67, 203, 3}, {1.1, 0.9, 1}}, {{2, 130, 2}, {1, 1, 1}}};
  unsigned seed = 1;
  for (const auto& c : cases) {
    const Grid g = randomGrid(c.dims, c.spacing, seed++);
    EXPECT_LE(worstRelativeError(g), 1e-6) << c.dims.x << "x" << c.dims.y << "x" << c.dims.z;
  }
  // CT-like values: large offsets make the float differences round, and the fast code must round
  // them where the formula does.
  EXPECT_LE(worstRelativeError(randomGrid({19, 21, 17}, {0.8, 0.8, 2.5}, 99, 300.0f, 1000.0f)), 1e-6);
  Grid smooth = test::gridFrom({17, 9, 33}, glm::dvec3(1.0, 0.5, 1.5), [](const glm::dvec3& p) {
    return std::sin(0.3 * p.x) * std::cos(0.2 * p.y) + 0.01 * p.z * p.z;
  });
  EXPECT_LE(worstRelativeError(smooth), 1e-6);
}

TEST(SobelGradient, AxesOfLengthOneHaveNoDerivativeAndBordersAreOneSided) {
  const Grid g = randomGrid({1, 7, 5}, glm::dvec3(1.0), 7);
  for (const glm::vec3& d : sobelGradient(g)) EXPECT_EQ(d.x, 0.0f);
  // On a ramp along x the border voxels see the slope through a one-voxel difference.
  const Grid ramp = test::gridFrom({4, 3, 2}, glm::dvec3(2.0), [](const glm::dvec3& p) { return p.x * p.x; });
  const auto grad = sobelGradient(ramp);
  EXPECT_FLOAT_EQ(grad[ramp.index(0, 1, 1)].x, (4.0f - 0.0f) / 2.0f);
  EXPECT_FLOAT_EQ(grad[ramp.index(1, 1, 1)].x, (16.0f - 0.0f) / 4.0f);
  EXPECT_FLOAT_EQ(grad[ramp.index(3, 0, 0)].x, (36.0f - 16.0f) / 2.0f);
  EXPECT_EQ(grad[ramp.index(2, 2, 1)].y, 0.0f);
}

TEST(MaxGradientNorm, EqualsTheSerialScanAndSkipsNaN) {
  auto reference = [](const std::vector<glm::vec3>& gradient) {
    double m = 0.0;
    for (const glm::vec3& g : gradient) m = std::max(m, double(glm::length(g)));
    return m;
  };
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(-3.0f, 3.0f);
  std::vector<glm::vec3> many(1'000'003);
  for (glm::vec3& g : many) g = glm::vec3(u(rng), u(rng), u(rng));
  EXPECT_EQ(maxGradientNorm(many), reference(many));
  many[777'777] = glm::vec3(std::numeric_limits<float>::quiet_NaN(), 9.0f, 9.0f);
  many[12] = glm::vec3(4.0f, -4.0f, 4.5f);
  EXPECT_EQ(maxGradientNorm(many), reference(many));
  EXPECT_EQ(maxGradientNorm(sobelGradient(randomGrid({37, 41, 23}, {0.7, 1.3, 2.9}, 3))),
            reference(referenceSobel(randomGrid({37, 41, 23}, {0.7, 1.3, 2.9}, 3))));
  EXPECT_EQ(maxGradientNorm({}), 0.0);
  EXPECT_EQ(maxGradientNorm(std::vector<glm::vec3>(10, glm::vec3(0.0f))), 0.0);
}

TEST(FeatureMeasure, IsoAndGradientThresholds) {
  SurfaceSpec iso{SurfaceKind::Iso, 0.5, 0.2};
  EXPECT_TRUE(featurePasses(featureAt(iso, 0.6, {}, 1.0), iso));
  EXPECT_FALSE(featurePasses(featureAt(iso, 0.75, {}, 1.0), iso));
  SurfaceSpec grad{SurfaceKind::Gradient, 0, 0.5};
  EXPECT_TRUE(featurePasses(featureAt(grad, 0, {0.8, 0, 0}, 1.0), grad));
  EXPECT_FALSE(featurePasses(featureAt(grad, 0, {0.6, 0, 0}, 1.0), grad));
  EXPECT_FALSE(featurePasses(featureAt(grad, 0, {0.6, 0, 0}, 0.0), grad));  // flat volume: never
}

TEST(Shapes, SphereAndTorusValuesAreHalfOnTheSurface) {
  Sphere s({10, 10, 10}, 5, 1);
  EXPECT_NEAR(s.value({15, 10, 10}), 0.5, 1e-12);
  EXPECT_GT(s.value({10, 10, 10}), 0.99);
  EXPECT_NEAR(s.distance({10, 10, 18}), 3.0, 1e-12);
  Torus t({0, 0, 0}, 8, 2, 1);
  EXPECT_NEAR(t.value({10, 0, 0}), 0.5, 1e-12);
  EXPECT_NEAR(t.distance({8, 0, 5}), 3.0, 1e-12);
  EXPECT_NEAR(t.distance({0, 0, 0}), std::hypot(8.0, 0.0) - 2.0, 1e-12);
}

// synthetic:shell: its two spheres are where the value is the level, its signed field is the
// distance to the nearer of them (negative in the wall), and it is refused where the wall's peak
// does not reach the level.
TEST(Shapes, TheShellsSurfaceIsWhereItsValueIsTheLevel) {
  const glm::dvec3 c(30, 30, 30);
  for (double level : {0.5, 0.7})
    for (double blur : {0.3, 0.75, 0.9}) {  // a 2-voxel wall's peak: 0.68 at blur 1
      const Shell shell(c, 20, 2, blur, level);
      const double x = shell.isoHalfThickness();
      SCOPED_TRACE(testing::Message() << "level " << level << ", blur " << blur);
      // The wall's profile written out with std::erfc, independently of ctProfile.
      const auto profile = [&](double r) {
        const auto cdf = [](double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); };
        return cdf((r - 19.0) / blur) - cdf((r - 21.0) / blur);
      };
      EXPECT_NEAR(profile(20 + x), level, 1e-12);
      EXPECT_NEAR(profile(20 - x), level, 1e-12);
      EXPECT_NEAR(shell.value(c + glm::dvec3(0, 20 + x, 0)), level, 1e-12);
      EXPECT_GT(shell.value(c + glm::dvec3(0, 0, 20)), level);
      EXPECT_NEAR(shell.signedField(c + glm::dvec3(20 + x + 1.5, 0, 0)), 1.5, 1e-12);
      EXPECT_NEAR(shell.signedField(c + glm::dvec3(0, 0, 20 - x - 2.0)), 2.0, 1e-12);
      EXPECT_LT(shell.signedField(c + glm::dvec3(20, 0, 0)), 0.0);
      EXPECT_NEAR(glm::dot(shell.normal(c + glm::dvec3(0, 0, 18.5)), glm::dvec3(0, 0, -1)), 1.0, 1e-12);
      EXPECT_EQ(shell.isoValue(), level);
    }
  // A sharp wall's level-0.5 surface is the wall's faces; a blurred one's lies inside them.
  EXPECT_NEAR(Shell(c, 20, 2, 0.05).isoHalfThickness(), 1.0, 1e-9);
  EXPECT_LT(Shell(c, 20, 2, 1.0).isoHalfThickness(), 0.99);
  EXPECT_THROW(Shell(c, 20, 1, 1.0, 0.5), std::invalid_argument);  // peak 0.38
  EXPECT_THROW(Shell(c, 20, 2, 0.5, 1.0), std::invalid_argument);
  const Grid g = makeSynthetic("synthetic:shell,n=32,radius=10,thickness=3,blur=0.5,level=0.6");
  ASSERT_TRUE(g.truth);
  EXPECT_EQ(*g.suggestedIso, 0.6);
  EXPECT_THROW((void)makeSynthetic("synthetic:shell,n=32,thickness=0.5"), VolumeError);
  EXPECT_THROW((void)makeSynthetic("synthetic:shell,n=32,radius=4,thickness=9"), VolumeError);
  EXPECT_THROW((void)makeSynthetic("synthetic:shell,n=32,R=4"), VolumeError);
}

TEST(Shapes, MarschnerLobbDistanceIsZeroOnItsIsoSurface) {
  MarschnerLobb ml({20, 20, 20}, 20);
  // Walk down the z axis until rho crosses 0.5; the crossing is on the surface.
  ASSERT_GT(ml.value({20, 20, 0}), 0.5);  // the walk's bracket holds a crossing
  ASSERT_LT(ml.value({20, 20, 40}), 0.5);
  double lo = 0, hi = 40;
  for (int i = 0; i < 60; ++i) {
    double m = 0.5 * (lo + hi);
    (ml.value({20, 20, m}) > 0.5 ? lo : hi) = m;
  }
  // On the axis r = 0, rho_r = cos(2 pi 6) = 1, so rho = (1.5 - sin(pi z' / 2)) / 2.5 with
  // z' = (z - 20) / 20: rho = 0.5 at sin(pi z' / 2) = 0.25.
  EXPECT_NEAR(lo, 20.0 + 20.0 * 2.0 / M_PI * std::asin(0.25), 1e-6);
  EXPECT_LT(ml.distance({20, 20, lo}), 1e-6);
  EXPECT_GT(ml.distance({20, 20, lo + 2.0}), 0.5);
}

TEST(Phantom, SkullIsBoneAirOutsideBrainInside) {
  EXPECT_LT(headPhantomHU({0, 0, 0.98}, 0.01), -900);  // outside the head
  EXPECT_GT(headPhantomHU({0.66, 0, 0}, 0.005), kPhantomBoneIso);  // in the skull's side wall
  double brain = headPhantomHU({0, 0.2, 0.3}, 0.01);
  EXPECT_GT(brain, -100);
  EXPECT_LT(brain, 100);
  EXPECT_GT(headPhantomHU({0.0, -0.83, 0.30}, 0.005), kPhantomBoneIso);  // frontal bone...
  EXPECT_LT(headPhantomHU({-0.26, -0.80, 0.12}, 0.005), kPhantomBoneIso);  // ...with an orbit cut through it
}

TEST(NoiseEstimate, RecoversTheAddedDeviationAndIsZeroWhenClean) {
  for (double noise : {0.02, 0.05, 0.1}) {
    Grid g = makeSynthetic("synthetic:sphere,n=48,noise=" + std::to_string(noise));
    EXPECT_NEAR(estimateNoise(g), noise, 0.1 * noise) << noise;
  }
  EXPECT_LT(estimateNoise(makeSynthetic("synthetic:sphere,n=48")), 0.002);
  EXPECT_LT(estimateNoise(makeSynthetic("synthetic:torus,n=48")), 0.002);
  // Subsampled to a few thousand voxels it still finds the same deviation.
  EXPECT_NEAR(estimateNoise(makeSynthetic("synthetic:torus,n=48,noise=0.05"), 4000), 0.05, 0.006);
  // A linear ramp has no residual against its neighbours' mean; a constant has none either.
  Grid ramp = test::gridFrom({10, 10, 10}, glm::dvec3(1.0), [](const glm::dvec3& p) { return 3 * p.x + p.z; });
  EXPECT_LT(estimateNoise(ramp), 1e-5);
}

TEST(NoiseEstimate, EqualsTheSerialStridedScan) {
  // The estimate as a serial scan with a per-voxel stride test computed it: the parallel gather
  // must pick the same voxels and drop the same non-finite residuals.
  auto reference = [](const Grid& grid, std::size_t maxSamples) {
    const glm::ivec3 d = grid.dims;
    if (d.x < 3 || d.y < 3 || d.z < 3) return 0.0;
    const std::size_t interior = std::size_t(d.x - 2) * std::size_t(d.y - 2) * std::size_t(d.z - 2);
    const std::size_t stride = std::max<std::size_t>(1, interior / std::max<std::size_t>(maxSamples, 1));
    std::vector<double> residual;
    std::size_t n = 0;
    for (int k = 1; k < d.z - 1; ++k)
      for (int j = 1; j < d.y - 1; ++j)
        for (int i = 1; i < d.x - 1; ++i, ++n) {
          if (n % stride) continue;
          double mean6 = (double(grid.at(i - 1, j, k)) + grid.at(i + 1, j, k) + grid.at(i, j - 1, k) +
                          grid.at(i, j + 1, k) + grid.at(i, j, k - 1) + grid.at(i, j, k + 1)) / 6.0;
          double r = grid.at(i, j, k) - mean6;
          if (std::isfinite(r)) residual.push_back(r);
        }
    if (residual.empty()) return 0.0;
    auto median = [](std::vector<double>& v) {
      auto mid = v.begin() + std::ptrdiff_t(v.size() / 2);
      std::nth_element(v.begin(), mid, v.end());
      return *mid;
    };
    double centre = median(residual);
    for (double& r : residual) r = std::abs(r - centre);
    return 1.4826 * median(residual) / std::sqrt(7.0 / 6.0);
  };
  Grid g = randomGrid({37, 41, 23}, {0.7, 1.3, 2.9}, 21);
  for (std::size_t maxSamples : {std::size_t(1) << 20, std::size_t(4000), std::size_t(777), std::size_t(1)})
    EXPECT_EQ(estimateNoise(g, maxSamples), reference(g, maxSamples)) << maxSamples;
  g.values[g.index(5, 5, 5)] = INFINITY;  // its residual and its six neighbours' are dropped
  EXPECT_EQ(estimateNoise(g), reference(g, std::size_t(1) << 20));
  for (glm::ivec3 dims : {glm::ivec3(3, 3, 3), glm::ivec3(2, 9, 9), glm::ivec3(130, 4, 3)}) {
    const Grid small = randomGrid(dims, glm::dvec3(1.0), 4);
    EXPECT_EQ(estimateNoise(small, 50), reference(small, 50)) << dims.x << "x" << dims.y << "x" << dims.z;
  }
}

TEST(NoiseEstimate, TheNeighbourDifferencesTellWhiteNoiseFromFineDetail) {
  // Added white noise: the differences agree with the residual, and the white deviation is it.
  for (const char* spec : {"synthetic:sphere,n=48,noise=0.02", "synthetic:torus,n=48,noise=0.1",
                           "synthetic:sphere,n=48,noise=0.05,sx=0.5,sy=0.5,sz=2.5"}) {
    const NoiseEstimate e = estimateNoiseAndStructure(makeSynthetic(spec));
    EXPECT_NEAR(e.differenceDeviation / e.deviation, 1.0, 0.1) << spec;
    EXPECT_EQ(e.whiteDeviation(), e.deviation) << spec;
  }
  // Marschner-Lobb's ripples, a few voxels long, read as 3-6 % noise to the residual alone; the
  // differences along an axis see they are not, and nothing is white.
  for (const char* spec : {"synthetic:ml,n=41", "synthetic:ml,n=64"}) {
    const NoiseEstimate e = estimateNoiseAndStructure(makeSynthetic(spec));
    EXPECT_GT(e.deviation, 0.02) << spec;
    EXPECT_GT(e.differenceDeviation, kWhiteNoiseRatio * e.deviation) << spec;
    EXPECT_EQ(e.whiteDeviation(), 0.0) << spec;
  }
  EXPECT_EQ(estimateNoiseAndStructure(makeSynthetic("synthetic:sphere,n=48")).whiteDeviation(), 0.0);
}

TEST(NoiseEstimate, TheAutoWindowIsTheBoxOnlyOnNoisyNearlyIsotropicVoxels) {
  // The estimate on anisotropic voxels still finds the added noise, and the rule takes the box
  // there only below 2:1 (README, hard cases: at 3:1 and 5:1 the smooth window won under noise).
  for (const char* spacing : {"sz=1", "sz=1.5", "sz=3"}) {
    const Grid g = makeSynthetic(std::string("synthetic:sphere,n=48,noise=0.05,sx=1,sy=1,") + spacing);
    const double noise = estimateNoise(g) / g.nominalRange();
    EXPECT_NEAR(noise, 0.05, 0.01) << spacing;
    EXPECT_EQ(autoWindowIsBox(noise, g.spacing), g.spacing.z < 2.0) << spacing;
  }
  EXPECT_FALSE(autoWindowIsBox(estimateNoise(makeSynthetic("synthetic:sphere,n=48")), glm::dvec3(1.0)));
}

TEST(GradientField, NearSurfaceHoldsTheDenseBitsAroundEveryOccupiedBrickAndZeroElsewhere) {
  // Odd sizes and anisotropic spacing, so partial bricks and every border case are met.
  Grid g = makeSynthetic("synthetic:sphere,n=53,radius=11,noise=0.02,sx=0.7,sy=1,sz=1.9");
  const SurfaceSpec surface{SurfaceKind::Iso, 0.5, 0.1};
  const BrickOccupancy occupancy(g, {}, surface, 0.0);
  const std::vector<glm::vec3> dense = sobelGradient(g);
  const GradientField near = GradientField::nearSurface(g, occupancy);
  ASSERT_FALSE(near.isDense());
  // Where reads can happen: voxels within one cell brick of an occupied one (computed here from
  // the occupancy flags, independently of the field's voxel bricks).
  const int s = occupancy.brickSize();
  auto required = [&](int i, int j, int k) {
    const glm::ivec3 v(i, j, k), b = glm::ivec3(v) / s;
    for (int dz = -2; dz <= 1; ++dz)
      for (int dy = -2; dy <= 1; ++dy)
        for (int dx = -2; dx <= 1; ++dx) {
          const glm::ivec3 o = b + glm::ivec3(dx, dy, dz);
          if (glm::any(glm::lessThan(o, glm::ivec3(0))) || glm::any(glm::greaterThanEqual(o, occupancy.brickDims()))) continue;
          if (!occupancy.occupied(o.x, o.y, o.z)) continue;
          if (glm::all(glm::greaterThanEqual(v, (o - 1) * s)) && glm::all(glm::lessThanEqual(v, (o + 2) * s))) return true;
        }
    return false;
  };
  std::size_t needed = 0, zero = 0;
  for (int k = 0; k < g.dims.z; ++k)
    for (int j = 0; j < g.dims.y; ++j)
      for (int i = 0; i < g.dims.x; ++i) {
        const glm::vec3 want = dense[g.index(i, j, k)], got = near.at(i, j, k);
        const bool same = got == want, isZero = got == glm::vec3(0.0f);
        if (required(i, j, k)) {
          ++needed;
          ASSERT_TRUE(same) << i << "," << j << "," << k;
        } else {
          ASSERT_TRUE(same || isZero) << i << "," << j << "," << k;
          zero += isZero && !same;
        }
      }
  EXPECT_GT(needed, 0u);
  EXPECT_GT(zero, 0u);  // the corners of the box lie far from the sphere
  EXPECT_LT(near.bytes(), dense.size() * sizeof(glm::vec3));
  EXPECT_GT(near.storedFraction(), double(needed) / double(g.voxelCount()) - 1e-12);
  EXPECT_LT(near.storedFraction(), 1.0);
  // The sphere's steepest voxels lie at its surface, so the kept field has the dense maximum.
  EXPECT_EQ(near.maxNorm(), maxGradientNorm(dense));
  const GradientField all = GradientField::dense(g);
  EXPECT_TRUE(all.isDense());
  EXPECT_EQ(all.at(7, 3, 11), dense[g.index(7, 3, 11)]);
  EXPECT_EQ(all.storedFraction(), 1.0);
}

TEST(GradientField, SlabsAreTheStoredBitsBeforeAndAfterTheValuesAreReleased) {
  // What the texture upload reads: every slab of slices equals at() voxel for voxel, from the held
  // values and, once released, computed again from the grid (the field keeps only its brick table).
  Grid g = makeSynthetic("synthetic:sphere,n=45,radius=9,noise=0.03,sx=0.8,sy=1,sz=1.7");
  const SurfaceSpec surface{SurfaceKind::Iso, 0.5, 0.1};
  const BrickOccupancy occupancy(g, {}, surface, 0.0);
  for (const bool nearSurface : {true, false}) {
    GradientField field = nearSurface ? GradientField::nearSurface(g, occupancy) : GradientField::dense(g);
    std::vector<glm::vec3> stored(g.voxelCount());
    for (int k = 0; k < g.dims.z; ++k)
      for (int j = 0; j < g.dims.y; ++j)
        for (int i = 0; i < g.dims.x; ++i) stored[g.index(i, j, k)] = field.at(i, j, k);
    const std::size_t slice = std::size_t(g.dims.x) * g.dims.y;
    auto slabsMatch = [&](const GradientField& f) {
      std::vector<glm::vec3> slab;
      for (const auto& [z0, z1] : std::vector<std::pair<int, int>>{{0, 7}, {7, 8}, {8, 30}, {30, g.dims.z}}) {
        slab.assign(std::size_t(z1 - z0) * slice, glm::vec3(-1.0f));
        f.slab(g, z0, z1, slab.data());
        for (std::size_t v = 0; v < slab.size(); ++v)
          if (slab[v] != stored[std::size_t(z0) * slice + v]) return false;
      }
      return true;
    };
    EXPECT_TRUE(slabsMatch(field)) << nearSurface;
    field.release();
    EXPECT_TRUE(field.released());
    EXPECT_EQ(field.bytes() == 0, !nearSurface);            // a near field keeps its brick table,
    EXPECT_LT(field.bytes(), std::size_t(g.voxelCount()));  // 4 bytes a brick
    EXPECT_TRUE(slabsMatch(field)) << nearSurface;
    // What reads the dropped values says so instead of answering from nothing.
    EXPECT_THROW((void)field.maxNorm(), std::logic_error);
    EXPECT_THROW((void)field.denseValues(), std::logic_error);
  }
}
