#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "core/pss.h"
#include "core/ray_extract.h"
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

// ---- Hard cases of issue 3: each asserts a correct hit or a clean miss, finite outputs, and
// that no loop ran past its bound.

namespace {

void expectWithinBounds(const RayStep& step, const PssParams& p) {
  EXPECT_LE(step.worst.predictor, p.predictorIterations);
  EXPECT_LE(step.worst.corrector, p.correctorIterations * p.correctorInnerIterations);
  EXPECT_LE(step.worst.brentEvaluations, step.worst.corrector * (kBrentIterations + 1));
  EXPECT_LE(step.projections, p.reintersections + 1 + (p.polish ? 1 : 0));
}

// What a pixel's ray does in the slice passes: candidates every b along the ray, the ray logic at
// each, the first hit wins. Returns the first hit's step, or the last step when none hit.
RayStep firstHitAlongRay(const VolumeFixture& fx, const PssParams& params, const glm::dvec3& origin,
                         const glm::dvec3& dir, double length, int* candidates = nullptr) {
  PssConstants c = pssConstants(params, fx.grid);
  PssVolume vol = fx.volume();
  RayStep last;
  last.status = PssStatus::NoWeight;
  for (double s = 0; s <= length; s += c.b) {
    glm::dvec3 r = origin + s * dir;
    if (!isCandidate(vol, c, r)) continue;
    if (candidates) ++*candidates;
    RayStep step = pssRayStep(vol, params, c, r, dir);
    EXPECT_TRUE(finite(step.hit) && finite(step.normal)) << "at s = " << s;
    expectWithinBounds(step, params);
    if (step.status == PssStatus::Hit) return step;
    last = step;
  }
  return last;
}

// A grid of zeros with ones where `inside(i, j, k)`: iso 1 is exactly the voxel value, and the
// only voxels with weight are those ones (the rest weigh exp(-1 / kappa) ~ 1e-15).
Grid indicatorGrid(int n, const std::function<bool(int, int, int)>& inside) {
  Grid g = test::gridFrom({n, n, n}, glm::dvec3(1.0), [&](const glm::dvec3& p) {
    return inside(int(std::lround(p.x)), int(std::lround(p.y)), int(std::lround(p.z))) ? 1.0 : 0.0;
  });
  g.nominalMin = 0;
  g.nominalMax = 1;
  return g;
}

}  // namespace

TEST(PssHardCases, CollinearNeighboursMakeThePolynomialSystemSingular) {
  // A wire of single voxels along x, iso 0.9: the wire's voxels weigh exp(-0.01 / 0.03) = 0.72 and
  // every other voxel exp(-0.81 / 0.03) ~ 2e-12, so the weighted neighbours lie on one line and
  // the 4x4 system of z = A x^2 + B y^2 + C x y + D is singular (rank 2) in any frame.
  VolumeFixture fx(indicatorGrid(20, [](int, int j, int k) { return j == 10 && k == 10; }), 0.9);
  PssParams params;
  params.band = 0;  // the band would skip most of these candidates: here the projection is on trial
  PssConstants c = pssConstants(params, fx.grid);
  int direct = 0;
  for (glm::dvec3 r : {glm::dvec3(7.0, 10.2, 10.1), glm::dvec3(9.3, 10.0, 10.3), glm::dvec3(12.0, 9.8, 10.0)}) {
    Projection pr = pssProject(fx.volume(), params, c, r);
    EXPECT_TRUE(finite(pr.point) && finite(pr.poly.n));
    EXPECT_LE(pr.counts.predictor, params.predictorIterations);
    EXPECT_LE(pr.counts.corrector, params.correctorInnerIterations);
    if (pr.status == PssStatus::Hit) {
      ++direct;
      EXPECT_LT(std::hypot(pr.point.y - 10.0, pr.point.z - 10.0), 0.5) << "projected away from the wire";
    }
  }
  EXPECT_GT(direct, 0);
  int hits = 0, candidates = 0;
  for (double y : {10.0, 10.2, 10.3})
    for (double x : {5.0, 8.3, 12.7}) {
      RayStep step = firstHitAlongRay(fx, params, glm::dvec3(x, y, 3.1), glm::dvec3(0, 0, 1), 14.0, &candidates);
      if (step.status != PssStatus::Hit) continue;
      ++hits;
      EXPECT_LT(std::hypot(step.hit.y - 10.0, step.hit.z - 10.0), 0.5) << "hit away from the wire";
    }
  EXPECT_GT(candidates, 0);  // the rays did reach the degenerate neighbourhoods
  std::printf("wire: %d direct projections hit, %d of 9 rays hit, %d candidates\n", direct, hits, candidates);
}

TEST(PssHardCases, CoplanarNeighboursProjectOntoTheirPlane) {
  // A staircase 0 | 1 | 2 across the layer z = 10, iso 1: f rises linearly through the layer, so
  // the surface is the plane z = 10 with a real gradient; with a narrow value window (kappa) only
  // the layer's voxels weigh (the others exp(-1 / (0.003 * 4)) ~ 1e-36), so the weighted
  // neighbours are exactly coplanar and their covariance has a zero eigenvalue.
  Grid g = test::gridFrom({20, 20, 20}, glm::dvec3(1.0), [](const glm::dvec3& p) {
    return p.z < 9.5 ? 0.0 : p.z < 10.5 ? 1.0 : 2.0;
  });
  g.nominalMin = 0;
  g.nominalMax = 2;
  VolumeFixture fx(std::move(g), 1.0);
  PssParams params;
  params.kappa = 0.003;
  for (double x : {6.0, 9.5, 13.2}) {
    glm::dvec3 dir = glm::normalize(glm::dvec3(0.3, 0.2, 1.0));
    RayStep step = firstHitAlongRay(fx, params, glm::dvec3(x, 8.0, 3.0), dir, 14.0);
    ASSERT_EQ(step.status, PssStatus::Hit) << "x = " << x;
    EXPECT_NEAR(step.hit.z, 10.0, 0.06);
    EXPECT_NEAR(std::abs(step.normal.z), 1.0, 1e-3);
  }
}

TEST(PssHardCases, OneVoxelSheetThinnerThanHIsACleanMiss) {
  // The same layer as ones in zeros, iso 0.9: two iso planes 0.2 voxel apart. The fit merges them
  // onto the ridge z = 10, where the gradient vanishes, so the restart there has no normal: a
  // clean miss, never a NaN (README, weak spots: structures thinner than h vanish).
  VolumeFixture fx(indicatorGrid(20, [](int, int, int k) { return k == 10; }), 0.9);
  PssParams params;
  for (double x : {6.0, 9.5, 13.2}) {
    RayStep step = firstHitAlongRay(fx, params, glm::dvec3(x, 8.0, 3.0), glm::normalize(glm::dvec3(0.3, 0.2, 1.0)), 14.0);
    if (step.status == PssStatus::Hit) EXPECT_NEAR(step.hit.z, 10.0, 0.2);
    else EXPECT_TRUE(step.status == PssStatus::ZeroGradient || step.status == PssStatus::GuardRejected) << int(step.status);
  }
}

TEST(PssHardCases, IsotropicClusterHasNoUniqueNormalAndStaysFinite) {
  // A 3x3x3 block of ones: about its centre the weighted covariance is a multiple of the identity,
  // so the smallest eigenvalue is not unique and no normal is preferred.
  VolumeFixture fx(indicatorGrid(20, [](int i, int j, int k) {
                     return std::abs(i - 10) <= 1 && std::abs(j - 10) <= 1 && std::abs(k - 10) <= 1;
                   }),
                   0.9);
  PssParams params;
  PssConstants c = pssConstants(params, fx.grid);
  Projection atCentre = pssProject(fx.volume(), params, c, glm::dvec3(10.0));
  EXPECT_TRUE(finite(atCentre.point));
  EXPECT_LE(atCentre.counts.predictor, params.predictorIterations);
  for (glm::dvec3 dir : {glm::dvec3(0, 0, 1), glm::normalize(glm::dvec3(1, 1, 1)), glm::normalize(glm::dvec3(0.2, -0.4, 1))}) {
    RayStep step = firstHitAlongRay(fx, params, glm::dvec3(10.0) - 8.0 * dir, dir, 16.0);
    if (step.status != PssStatus::Hit) continue;
    glm::dvec3 d = glm::abs(step.hit - glm::dvec3(10.0));
    EXPECT_LE(std::max(d.x, std::max(d.y, d.z)), 1.6) << "hit outside the block";
  }
}

TEST(PssHardCases, SharpCubeCornerIsRoundedByLessThanAVoxel) {
  VolumeFixture fx(makeSynthetic("synthetic:cube,n=32"), 0.5);
  const Shape& truth = *fx.grid.truth;
  PssParams params;
  // The cube spans 15.5 +- 8 on each axis; rays come in along the diagonal onto the corner at 23.5.
  const glm::dvec3 dir = -glm::normalize(glm::dvec3(1, 1, 1));
  double worstCorner = 0, worstFace = 0;
  int hits = 0;
  for (double u = -4.5; u <= 4.5; u += 1.5)
    for (double v = -4.5; v <= 4.5; v += 1.5) {
      glm::dvec3 side1 = glm::normalize(glm::dvec3(1, -1, 0)), side2 = glm::normalize(glm::cross(dir, side1));
      glm::dvec3 origin = glm::dvec3(23.5) - 6.0 * dir + u * side1 + v * side2;
      RayStep step = firstHitAlongRay(fx, params, origin, dir, 25.0);
      if (u == 0 && v == 0) {
        // The apex itself: the fit rounds it 0.43 voxel inward, past the guard (0.5 voxel of
        // first-order distance): a clean miss. --guard 0.75 hits it (README, guard).
        EXPECT_EQ(step.status, PssStatus::GuardRejected);
        PssParams wider = params;
        wider.guard = 0.75;
        RayStep again = firstHitAlongRay(fx, wider, origin, dir, 25.0);
        ASSERT_EQ(again.status, PssStatus::Hit);
        EXPECT_LT(truth.distance(again.hit), 0.45);
        continue;
      }
      ASSERT_EQ(step.status, PssStatus::Hit) << "u " << u << " v " << v;
      ++hits;
      // Distance to the nearest edge of the cube decides how much rounding is allowed.
      glm::dvec3 q = glm::abs(step.hit - glm::dvec3(15.5)) - glm::dvec3(8.0);
      double sorted[3] = {q.x, q.y, q.z};
      std::sort(sorted, sorted + 3);
      double edgeDistance = -sorted[1];  // second largest excess: how far in from an edge
      double& worst = edgeDistance > 3 ? worstFace : worstCorner;
      worst = std::max(worst, truth.distance(step.hit));
    }
  EXPECT_EQ(hits, 48);
  EXPECT_LT(worstFace, 0.08);    // flat faces away from edges: epsilon plus the plane bias
  EXPECT_LT(worstCorner, 0.75);  // the smooth fit rounds the corner, by under a voxel
  std::printf("cube: worst distance on faces %.3f, near edges %.3f voxel\n", worstFace, worstCorner);
}

TEST(PssHardCases, BrentWithoutABracketEndsInsideItsIntervalAndStaysFinite) {
  // Start the corrector 3 voxels off the sphere: the minimum of eq. 4 lies beyond the search
  // interval [-b, b], so Brent cannot bracket it and must stop at the interval's end.
  VolumeFixture fx(makeSynthetic("synthetic:sphere,n=48"), 0.5);
  PssParams params;
  PssConstants c = pssConstants(params, fx.grid);
  const Shape& truth = *fx.grid.truth;
  glm::dvec3 onSurface = glm::dvec3(23.5) + 16.0 * glm::normalize(glm::dvec3(0.3, 0.5, 0.8));
  Projection predicted = predictorProject(fx.volume(), c, onSurface);
  ASSERT_EQ(predicted.status, PssStatus::Hit);
  predicted.point = onSurface + 3.0 * truth.normal(onSurface);
  Projection corrected = correctorProject(fx.volume(), c, predicted);
  EXPECT_TRUE(finite(corrected.point) && finite(corrected.poly.n));
  EXPECT_LE(glm::length(corrected.poly.q - predicted.point), c.b + 1e-9);
  EXPECT_LE(corrected.counts.corrector, c.correctorInnerIterations);
  EXPECT_LE(corrected.counts.brentEvaluations, corrected.counts.corrector * (kBrentIterations + 1));
  // The ray logic then refuses it: from 3 voxels out, the fit's shift exceeds epsilon and its
  // re-intersection leaves the ball, or it hits the sphere itself.
  RayStep step = pssRayStep(fx.volume(), params, c, predicted.point, -truth.normal(onSurface));
  expectWithinBounds(step, params);
  if (step.status == PssStatus::Hit) EXPECT_LT(truth.distance(step.hit), 0.1);
}

TEST(PssHardCases, HundredthOfAMillimetreSpacingIsTheSameSurfaceScaled) {
  // Lengths are in voxels of the smallest spacing and kappa/tau in fractions of the range, so a
  // grid at 0.01 mm must give the unit-spacing answer scaled by 0.01 (no absolute epsilon hides).
  VolumeFixture unit(makeSynthetic("synthetic:sphere,n=40"), 0.5);
  VolumeFixture tiny(makeSynthetic("synthetic:sphere,n=40,sx=0.01,sy=0.01,sz=0.01"), 0.5);
  PssParams params;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 20; ++i) {
    glm::dvec3 dir = glm::normalize(glm::dvec3(u(rng), u(rng), u(rng)));
    glm::dvec3 origin = glm::dvec3(19.5) - 19.0 * dir + glm::dvec3(u(rng), u(rng), u(rng));
    RayStep a = firstHitAlongRay(unit, params, origin, dir, 30.0);
    RayStep b = firstHitAlongRay(tiny, params, 0.01 * origin, dir, 0.30);
    ASSERT_EQ(a.status, PssStatus::Hit);
    ASSERT_EQ(b.status, PssStatus::Hit);
    EXPECT_LT(unit.grid.truth->distance(a.hit), 0.06);
    EXPECT_LT(tiny.grid.truth->distance(b.hit) / 0.01, 0.06);
    EXPECT_LT(glm::length(b.hit / 0.01 - a.hit), 1e-3) << "ray " << i;
    EXPECT_GT(glm::dot(a.normal, b.normal), 1.0 - 1e-6);
  }
}
