#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/pss.h"
#include "core/shapes.h"
#include "test_support.h"
#include "volumes/load.h"

using namespace isopoint;
using isopoint::test::VolumeFixture;

namespace {

bool finite(const glm::dvec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

// Projects points within `band` voxels of the true surface and returns the worst distance of the
// projection to the surface and the worst normal angle (degrees).
std::pair<double, double> projectNearSurface(const VolumeFixture& fx, PssMethod method, double band, int count,
                                             unsigned seed) {
  const Shape& truth = *fx.grid.truth;
  PssParams params;
  params.method = method;
  PssConstants c = pssConstants(params, fx.grid);
  PssVolume vol = fx.volume();
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  double worstDist = 0, worstAngle = 0;
  int tried = 0;
  while (tried < count) {
    glm::dvec3 p = fx.grid.boxMin() + glm::dvec3(u(rng), u(rng), u(rng)) * (fx.grid.boxMax() - fx.grid.boxMin());
    // Move p onto the surface along the normal, then off it by a random offset in the band.
    for (int i = 0; i < 30; ++i) p -= truth.signedField(p) * truth.normal(p);
    if (truth.distance(p) > 1e-6) continue;
    p += (2 * u(rng) - 1) * band * truth.normal(p);
    Projection pr = pssProject(vol, params, c, p);
    EXPECT_EQ(pr.status, PssStatus::Hit);
    EXPECT_TRUE(finite(pr.point));
    worstDist = std::max(worstDist, truth.distance(pr.point));
    double cosine = std::abs(glm::dot(pr.poly.n, truth.normal(pr.point)));
    worstAngle = std::max(worstAngle, std::acos(std::min(cosine, 1.0)) * 180 / M_PI);
    ++tried;
  }
  return {worstDist, worstAngle};
}

}  // namespace

TEST(PssProjection, PointsNearASampledSphereLandOnIt) {
  VolumeFixture fx(makeSynthetic("synthetic:sphere,n=48"), 0.5);
  for (PssMethod m : {PssMethod::Predictor, PssMethod::PredictorCorrector}) {
    auto [dist, angle] = projectNearSurface(fx, m, 0.6, 60, 7);
    EXPECT_LT(dist, 0.1) << "method " << int(m);
    EXPECT_LT(angle, 4.0) << "method " << int(m);
  }
}

TEST(PssProjection, PointsNearASampledTorusLandOnIt) {
  VolumeFixture fx(makeSynthetic("synthetic:torus,n=64"), 0.5);
  for (PssMethod m : {PssMethod::Predictor, PssMethod::PredictorCorrector}) {
    auto [dist, angle] = projectNearSurface(fx, m, 0.6, 60, 11);
    EXPECT_LT(dist, 0.15) << "method " << int(m);
    EXPECT_LT(angle, 5.0) << "method " << int(m);
  }
}

TEST(PssProjection, AnisotropicSpacingIsHonoured) {
  // The same sphere (radius 12 mm) sampled at 1 x 1 x 2 mm, blurred over 2 mm as a 2 mm slice would be
  // (a 1 mm blur is not representable at 2 mm sampling: every variant then errs by 0.1 voxel).
  VolumeFixture fx(makeSynthetic("synthetic:sphere,n=40,radius=12,sz=2,blur=2"), 0.5);
  auto [dist, angle] = projectNearSurface(fx, PssMethod::PredictorCorrector, 0.5, 40, 3);
  EXPECT_LT(dist, 0.3);    // worst of 40; the isotropic 1 mm grid of the same sphere stays under 0.1
  EXPECT_LT(angle, 10.0);
}

TEST(PssRayStep, RayTowardsTheSphereHitsItsNearSide) {
  VolumeFixture fx(makeSynthetic("synthetic:sphere,n=48"), 0.5);
  PssParams params;
  PssConstants c = pssConstants(params, fx.grid);
  glm::dvec3 centre(23.5), dir = glm::normalize(glm::dvec3(0.2, 1.0, 0.1));
  double R = 16.0;
  // Start on the ray a third of a voxel before the true surface crossing.
  glm::dvec3 start = centre - dir * (R + 0.35);
  RayStep step = pssRayStep(fx.volume(), params, c, start, dir);
  ASSERT_EQ(step.status, PssStatus::Hit);
  EXPECT_LT(fx.grid.truth->distance(step.hit), 0.06);
  EXPECT_GT(glm::dot(step.normal, -dir), 0.9);  // faces the viewer
}

TEST(PssHardCases, AxisAlignedPlaneHasDegenerateCovarianceAndStillProjects) {
  // f = Phi(-(z - 10.3)): an exact plane; the covariance of the weighted voxels has two equal
  // large eigenvalues and one near zero.
  Grid g = test::gridFrom({20, 20, 20}, glm::dvec3(1.0), [](const glm::dvec3& p) { return ctProfile(p.z - 10.3, 1.0); });
  VolumeFixture fx(std::move(g), 0.5);
  PssParams params;
  PssConstants c = pssConstants(params, fx.grid);
  for (glm::dvec3 r : {glm::dvec3(9.5, 9.5, 10.0), glm::dvec3(4.2, 12.7, 11.0), glm::dvec3(10, 10, 10.3)}) {
    Projection pr = pssProject(fx.volume(), params, c, r);
    ASSERT_EQ(pr.status, PssStatus::Hit);
    EXPECT_NEAR(pr.point.z, 10.3, 0.03);  // measured bias of the projected voxels: 0.021
    EXPECT_NEAR(std::abs(pr.poly.n.z), 1.0, 1e-4);
  }
}

TEST(PssHardCases, PlateauWithoutGradientIsACleanMiss) {
  Grid g = test::gridFrom({12, 12, 12}, glm::dvec3(1.0), [](const glm::dvec3&) { return 0.5; });
  VolumeFixture fx(std::move(g), 0.5);
  PssParams params;
  PssConstants c = pssConstants(params, fx.grid);
  RayStep step = pssRayStep(fx.volume(), params, c, glm::dvec3(5.5), glm::dvec3(0, 0, 1));
  EXPECT_EQ(step.status, PssStatus::ZeroGradient);
  EXPECT_TRUE(finite(step.hit));
}

TEST(PssHardCases, CentreOfASphereHasZeroGradient) {
  VolumeFixture fx(makeSynthetic("synthetic:sphere,n=33"), 0.5);
  PssParams params;
  PssConstants c = pssConstants(params, fx.grid);
  Projection pr = pssProject(fx.volume(), params, c, glm::dvec3(16.0));
  EXPECT_NE(pr.status, PssStatus::Hit);
}

TEST(PssHardCases, FarFromAnySurfaceAllWeightsUnderflow) {
  // A step far away; at the query point every neighbour is 0.0 with iso 0.5 and a tiny kappa.
  Grid g = test::gridFrom({24, 24, 24}, glm::dvec3(1.0), [](const glm::dvec3& p) { return ctProfile(p.x - 20.0, 0.5) + 1e-3 * p.y; });
  VolumeFixture fx(std::move(g), 0.5);
  PssParams params;
  params.kappa = 1e-6;
  PssConstants c = pssConstants(params, fx.grid);
  Projection pr = pssProject(fx.volume(), params, c, glm::dvec3(3.0, 12.0, 12.0));
  EXPECT_EQ(pr.status, PssStatus::NoWeight);
}

TEST(PssHardCases, ThinShellGivesAHitOnTheNearSurface) {
  // A spherical shell 1.2 voxels thick (two iso crossings closer than 2h): the near one is hit.
  glm::dvec3 centre(15.5);
  Grid g = test::gridFrom({32, 32, 32}, glm::dvec3(1.0), [&](const glm::dvec3& p) {
    double d = std::abs(glm::length(p - centre) - 10.0) - 0.6;
    return ctProfile(d, 0.6);
  });
  VolumeFixture fx(std::move(g), 0.3);
  PssParams params;
  PssConstants c = pssConstants(params, fx.grid);
  glm::dvec3 dir(0, 1, 0);
  int hits = 0;
  for (double s = 2.0; s < 8.0; s += c.b) {
    glm::dvec3 r = glm::dvec3(15.5, 0.0, 15.5) + s * dir;
    RayStep step = pssRayStep(fx.volume(), params, c, r, dir);
    EXPECT_TRUE(finite(step.hit) && finite(step.normal));
    if (step.status != PssStatus::Hit) continue;
    ++hits;
    double radius = glm::length(step.hit - centre);
    EXPECT_LT(std::abs(radius - 10.0), 1.5) << "hit at radius " << radius;
    break;
  }
  EXPECT_EQ(hits, 1);
}

TEST(PssHardCases, IsoExactlyOnVoxelValuesAndExtremeValuesStayFinite) {
  // u16-like CT values over -1024..3071 HU with iso equal to a voxel value.
  Grid g = test::gridFrom({20, 20, 20}, glm::dvec3(0.01), [](const glm::dvec3& p) { return p.x < 0.1 ? -1024.0 : 3071.0; });
  auto [lo, hi] = finiteRange(g.values);
  g.nominalMin = lo;
  g.nominalMax = hi;
  VolumeFixture fx(std::move(g), 3071.0);
  PssParams params;
  PssConstants c = pssConstants(params, fx.grid);
  for (double x : {0.05, 0.095, 0.1, 0.105, 0.15}) {
    RayStep step = pssRayStep(fx.volume(), params, c, glm::dvec3(x, 0.095, 0.095), glm::dvec3(1, 0, 0));
    EXPECT_TRUE(finite(step.hit) && finite(step.normal));
    if (step.status == PssStatus::Hit) EXPECT_NEAR(step.hit.x, 0.1, 0.02);
  }
}

TEST(PssHardCases, TenMillimetreSpacingWorksInWorldUnits) {
  VolumeFixture fx(makeSynthetic("synthetic:sphere,n=40,radius=130,sx=10,sy=10,sz=10"), 0.5);
  auto [dist, angle] = projectNearSurface(fx, PssMethod::PredictorCorrector, 5.0, 20, 5);
  EXPECT_LT(dist, 1.0);  // 0.1 voxel
  EXPECT_LT(angle, 4.0);
}

TEST(IntersectRayPolynomial, PlaneAndParaboloid) {
  LocalPolynomial flat;
  flat.D = 0.5;  // z = 0.5
  double s;
  ASSERT_TRUE(intersectRayPolynomial(flat, glm::dvec3(0, 0, -1), glm::dvec3(0, 0, 1), s));
  EXPECT_NEAR(s, 1.5, 1e-12);
  EXPECT_FALSE(intersectRayPolynomial(flat, glm::dvec3(0, 0, -1), glm::dvec3(1, 0, 0), s));  // parallel
  LocalPolynomial bowl;
  bowl.A = bowl.B = 1.0;  // z = x^2 + y^2
  ASSERT_TRUE(intersectRayPolynomial(bowl, glm::dvec3(-2, 0, 1), glm::dvec3(1, 0, 0), s));
  EXPECT_NEAR(s, 1.0, 1e-12);  // nearest root: x = -1
}
