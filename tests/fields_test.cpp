#include <gtest/gtest.h>

#include <cmath>

#include "core/fields.h"
#include "core/noise.h"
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
